"""Laplacian operators on a particle grid (paper Fig. 3): f = (x^2 + y^2 [+ z^2]) / 2 on an 11 x 11 (x 11)
grid of particles on the unit square (cube), h = 3 dx; the exact Laplacian is 2 (3 in 3D).

Both heat operators are evaluated once (rho = c = k = 1, so DT/Dt = <lap T>): the conventional Eq. 29 and
the corrected Eqs. 30-33, on the regular grid and on particles displaced randomly by up to 0.2 dx.
Reports the values along y = 0.5, the maximum error in the interior (3 dx or more from the boundary) and at
the boundary, and how many particles fell back to Eq. 29.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from warpsph.model import FLUID, Domain, Fluid, Heat, Model, Numerics, Particles
from warpsph.scene import make_params, param
from warpsph.solver import Solver

DESCRIPTION = "Laplacian of (x^2+y^2)/2 on an 11x11 particle grid, both heat operators (paper Fig. 3)"


@dataclass(frozen=True)
class Params:
    dim: int = param(2, "2 or 3")
    points: int = param(11, "particles per side (grid on [0, 1], boundary included)")
    displacement: float = param(0.0, "random displacement of each particle, in units of dx (paper: 0.2)")
    operator: str = param("corrected", "conventional (Eq. 29) or corrected (Eqs. 30-33)")
    seed: int = param(0, "random seed of the displacement")
    precision: str = param("float64", "float32 or float64")

    def __post_init__(self):
        if self.dim not in (2, 3):
            raise ValueError(f"dim must be 2 or 3, got {self.dim}")
        if self.points < 4:
            raise ValueError(f"points must be at least 4, got {self.points}")
        if not 0 <= self.displacement < 0.5:
            raise ValueError(f"displacement must be in [0, 0.5) dx, got {self.displacement}")


def evaluate(params: Params, device=None) -> dict:
    dim, n = params.dim, params.points
    dx = 1.0 / (n - 1)
    axes = [np.linspace(0.0, 1.0, n)] * dim
    g = np.meshgrid(*axes, indexing="ij")
    x = np.zeros((g[0].size, 3))
    for a in range(dim):
        x[:, a] = g[a].ravel()
    grid_x = x.copy()
    rng = np.random.default_rng(params.seed)
    x[:, :dim] += rng.uniform(-params.displacement, params.displacement, (len(x), dim)) * dx
    f = 0.5 * np.sum(x**2, axis=1)
    ones = np.ones(len(x))
    particles = Particles(x, np.full(len(x), FLUID), density=ones, temperature=f, specific_heat=ones,
                          conductivity=ones)
    pad = 0.5
    lo = tuple([-pad] * dim + [0.0] * (3 - dim))
    hi = tuple([1 + pad] * dim + [0.0] * (3 - dim))
    model = Model(dim, particles, Fluid(density=1.0), Numerics(dx=dx, precision=params.precision), Domain(lo, hi),
                  device=device, heat=Heat(operator=params.operator), momentum=False)
    solver = Solver(model)
    t0 = time.perf_counter()
    solver.initialize(model.initial_state())
    lap = solver.dtdt.numpy().astype(np.float64)
    wall = time.perf_counter() - t0
    exact = float(dim)
    interior = np.all((grid_x[:, :dim] >= 3 * dx - 1e-9) & (grid_x[:, :dim] <= 1 - 3 * dx + 1e-9), axis=1)
    line = np.abs(grid_x[:, 1] - 0.5) < 1e-9
    if dim == 3:
        line &= np.abs(grid_x[:, 2] - 0.5) < 1e-9
    order = np.argsort(x[line, 0])
    return {
        "case": "heat_laplacian", "dim": dim, "operator": params.operator, "displacement_dx": params.displacement,
        "particles": len(x), "exact": exact,
        "max_error_interior": float(np.abs(lap[interior] - exact).max()),
        "max_error_boundary": float(np.abs(lap[~interior] - exact).max()),
        "fallback_particles": solver.heat_fallback_count(),
        "line_y_0.5": {"x": x[line, 0][order].tolist(), "laplacian": lap[line][order].tolist()},
        "wall_time_s": wall, "device": model.device, "precision": params.precision,
    }


def build(params: Params, device=None):
    raise ValueError("heat_laplacian is an operator test without time stepping: use `warpsph verify heat_laplacian`")


def verify(device=None, precision="float64", levels=None):
    rows = []
    for dim in (2, 3):
        for disp in (0.0, 0.2):
            for op in ("conventional", "corrected"):
                rows.append(evaluate(make_params(Params, {"dim": dim, "displacement": disp, "operator": op,
                                                          "precision": precision}), device))
    return rows
