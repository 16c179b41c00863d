"""A drop at rest held together by the surface tension force of Eq. 10 (2D or 3D, no gravity).

Reference: the Laplace pressure p = (d - 1) sigma / R inside a drop of radius R. The drop is a Poisson-disk
ball (as the impact case's droplet) and starts at rest at rho0. The viscosity is set for critical damping,
Ohnesorge number mu / sqrt(rho sigma R) = 1: a larger one leaves the drop's shape and packing creeping over
mu R / sigma long after the breathing oscillation has died (measured: with mu = 0.2 Pa s two seeds of the same
drop differed by 45 %; with Oh = 1 by 7 %). After several capillary times sqrt(rho R^3 / sigma) the mechanical
pressure inside (``warpsph.surface_tension.central_pressure``) is averaged over the second half of the run. sigma_measured = p R / (d - 1) is compared with the asked surface tension, which set s through the
calibration (``warpsph.surface_tension.coefficient``) unless s is given directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cases.common import check, not_compared
from warpsph import surface_tension as st
from warpsph.geometry import lattice, poisson_disk_ball
from warpsph.model import FLUID, Domain, Fluid, Model, Numerics, Particles
from warpsph.scene import ListHistory, Scene, make_params, param, run_scene, verification_row
from warpsph.solver import TimeStepping

SLAB_PERIOD_CELLS = 12  # periodic length of the slab (x, and z in 3D) in dx: > 2 h
DESCRIPTION = "drop at rest under the Eq. 10 surface tension: Laplace pressure against the asked sigma"


@dataclass(frozen=True)
class Params:
    dim: int = param(2, "2 or 3")
    shape: str = param("drop", "drop (Laplace pressure) or slab (periodic flat film, virial; thickness 2 R)")
    radius_cells: float = param(16.0, "drop radius R in units of dx")
    dx: float = param(2.5e-6, "particle spacing [m]")
    density: float = param(1000.0, "rho0 [kg/m^3]")
    sigma: float = param(0.059, "asked surface tension [N/m] (water at 100 C); sets s through the calibration")
    s: float = param(0.0, "model constant of Eq. 10 [m/s^2]; > 0 overrides sigma (used as is)")
    ohnesorge: float = param(1.0, "mu / sqrt(rho sigma R): sets the viscosity (1: critical damping)")
    capillary_times: float = param(6.0, "drop run time in units of sqrt(rho R^3 / sigma) (a slab runs 40 R / c0)")
    compression: float = param(0.02, "sets c0 so that the cohesion pressure compresses the drop by about this "
                                     "fraction")
    seed: int = param(3, "Poisson-disk seed")
    bulk_free: bool = param(False, "bulk-free cohesion (Fluid.bulk_free_cohesion): no cohesive bulk pressure")
    precision: str = param("float32", "float32 or float64")

    def __post_init__(self):
        if self.dim not in (2, 3):
            raise ValueError(f"dim must be 2 or 3, got {self.dim}")
        if self.shape not in ("drop", "slab"):
            raise ValueError(f"shape must be 'drop' or 'slab', got {self.shape!r}")
        for name in ("dx", "density", "ohnesorge", "capillary_times", "compression"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if not self.radius_cells >= 8:
            raise ValueError(f"radius_cells must be >= 8 (the measured plane lies 2 h = 6 dx inside), got "
                             f"{self.radius_cells}")
        if not (self.sigma > 0 or self.s > 0):
            raise ValueError("give a positive sigma [N/m] or a positive model constant s [m/s^2]")

    @property
    def radius(self):
        return self.radius_cells * self.dx

    @property
    def calibration_radius(self):
        """The radius the calibration is asked for: the drop's, or None (flat) for a slab."""
        return self.radius if self.shape == "drop" else None

    @property
    def sigma_nominal(self):
        """The surface tension the run is set up for [N/m] (from s through the calibration when s is given)."""
        if self.s <= 0:
            return self.sigma
        value = st.equivalent_surface_tension(self.s, self.density, self.dx, self.dim, radius=self.calibration_radius,
                                              bulk_free=self.bulk_free)
        return value if value is not None else st.equivalent_surface_tension(self.s, self.density, self.dx, self.dim,
                                                                             bulk_free=self.bulk_free)

    @property
    def sound_speed(self):
        """c0 such that the cohesion pressure of Eq. 10 (measured: about 8 s rho dx in 2D and 3D at h = 3 dx)
        compresses the fluid by ``compression``; a slab takes a tenth of it (its lattice is held at dx along the
        periodic axes, so a compressed bulk would add a tangential stress to the virial)."""
        fraction = self.compression if self.shape == "drop" else 0.1 * self.compression
        return math.sqrt(8.0 * self.model_constant * self.dx / fraction)

    @property
    def viscosity(self):
        """Drop: Oh sqrt(rho sigma R). Slab (a flat lattice film: no shape or packing to relax): nu = c0 R / 6,
        which damps its thickness oscillation within the run."""
        if self.shape == "slab":
            return self.density * self.sound_speed * self.radius / 6.0
        return self.ohnesorge * math.sqrt(self.density * self.sigma_nominal * self.radius)

    @property
    def end_time(self):
        """Drop: capillary_times sqrt(rho R^3 / sigma); slab: 40 R / c0."""
        if self.shape == "slab":
            return 40.0 * self.radius / self.sound_speed
        return self.capillary_times * math.sqrt(self.density * self.radius**3 / self.sigma_nominal)

    @property
    def model_constant(self):
        return self.s if self.s > 0 else st.coefficient(self.sigma, self.density, self.dx, self.dim,
                                                        radius=self.calibration_radius, bulk_free=self.bulk_free)


def build(params: Params, device=None) -> Scene:
    p = params
    fluid = Fluid(density=p.density, sound_speed=p.sound_speed, viscosity=p.viscosity, surface_tension=p.model_constant,
                  bulk_free_cohesion=p.bulk_free)
    numerics = Numerics(dx=p.dx, precision=p.precision)
    box = 3.0 * p.radius
    period = SLAB_PERIOD_CELLS * p.dx
    if p.shape == "drop":
        pts = poisson_disk_ball((0.0, 0.0, 0.0), p.radius, p.dx, p.dim, seed=p.seed)
        lo = (-box, -box, -box if p.dim == 3 else 0.0)
        hi = (box, box, box if p.dim == 3 else 0.0)
        domain = Domain(lo, hi)
    else:
        third = (0.0, period) if p.dim == 3 else (0.0, 0.0)
        pts = lattice((0.0, -p.radius, third[0]), (period, p.radius, third[1]), p.dx, p.dim)
        domain = Domain((0.0, -box, 0.0), (period, box, third[1]), (True, False, p.dim == 3))
    model = Model(p.dim, Particles(pts, np.full(len(pts), FLUID, np.int32)), fluid, numerics, domain, device=device)
    t_end = p.end_time
    samples = []
    bulk_pressure = []  # Eq. 5 pressure over the inner ball (drop): the cohesion's bulk offset shows here
    mass = model.mass.numpy().astype(np.float64)

    def record(sim, state):
        if state.time >= 0.5 * t_end * (1 - 1e-9):
            rho = state.rho.numpy().astype(np.float64)
            if p.shape == "drop":  # Laplace: sigma = p R / (d - 1)
                x = state.x.numpy().astype(np.float64)
                pressure = st.central_pressure(x, rho, mass, p.dim, model.h, fluid, p.radius)
                samples.append(pressure * p.radius / (p.dim - 1))
                inner = np.linalg.norm(x - x.mean(axis=0), axis=1) < p.radius - 2.0 * model.h
                bulk_pressure.append(float(np.mean(sim.solver.pressure_of(state)[inner])))
            else:
                samples.append(st.slab_surface_tension(state.x.numpy(), state.v.numpy(), rho, mass, p.dim, model.h,
                                                       fluid, period))

    def finish(result, writer):
        measured = float(np.mean(samples))
        sigma_expected = p.sigma_nominal
        summary = {
            "shape": p.shape,
            "s_m_s2": p.model_constant,
            "viscosity_pa_s": p.viscosity,
            "sound_speed_m_s": p.sound_speed,
            "samples": len(samples),
            "sigma_sample_sd_n_m": float(np.std(samples)),
            "sigma_measured_n_m": measured,
            "sigma_asked_n_m": sigma_expected,
            "sigma_rel_error": None if sigma_expected is None else measured / sigma_expected - 1.0,
            "calibration_constant_measured": measured / (p.model_constant * p.density * p.dx**2),
        }
        if bulk_pressure:  # the SPH pressure inside against the mechanical (Laplace) pressure
            summary["sph_pressure_inner_pa"] = float(np.mean(bulk_pressure))
            summary["sph_over_laplace_pressure"] = float(np.mean(bulk_pressure)) / (measured * (p.dim - 1) / p.radius)
        summary["plausibility"] = verdicts(summary)
        if writer is not None:
            writer.json("static_drop.json", summary)
        return summary

    return Scene("static_drop", model, t_end, TimeStepping(), t_end / 40, observers=(record,), finish=finish,
                 params=params, checkpointed={"history": ListHistory(samples=samples, bulk_pressure=bulk_pressure)})


SIGMA_TOLERANCE = 0.30  # the report's bound (warpsph.app.report, CASES "static_drop")


def verdicts(summary: dict) -> dict:
    """The measured surface tension (Laplace pressure of the drop) against the asked one (a cases.common entry)."""
    e = summary["sigma_rel_error"]
    if e is None:
        return {"surface_tension": not_compared("measured surface tension against the asked one",
                                                "no asked surface tension (s given outside the calibration)")}
    return {"surface_tension": check(
        summary["sigma_measured_n_m"], summary["sigma_asked_n_m"], f"|measured / asked - 1| <= {SIGMA_TOLERANCE:g}",
        abs(e) <= SIGMA_TOLERANCE, "surface tension [N/m] from the drop's Laplace pressure against the asked one",
        "one drop, one seed: the calibration's spread over seeds is a few % (docs/verification.md)")}


def calibrate(dim: int, radii=(12.0, 16.0, 20.0), seeds=(3,), device=None, **overrides) -> dict:
    """Measure K = sigma / (s rho dx^2) over drops of several radii and seeds (the numbers behind
    ``warpsph.surface_tension.DROP`` and ``FLAT``); returns each level, the slab (flat interface) first."""
    rows = []
    cases = [("slab", 10.0, 0)] + [("drop", r, seed) for r in radii for seed in seeds]
    for shape, radius, seed in cases:
        params = make_params(Params, {"dim": dim, "shape": shape, "radius_cells": radius, "seed": seed, "s": 1.0e6,
                                      **overrides})
        scene = build(params, device)
        result, summary, wall, _ = run_scene(scene)
        rows.append({"radius_cells": radius, "seed": seed, "particles": scene.model.n, "steps": result.steps,
                     "wall_s": wall, **summary})
    return {"dim": dim, "levels": rows}


def verify(device=None, precision="float32", levels=None, seeds=(11, 12, 13, 14)):
    """Drops of radius 16 dx (``levels``: other radii) for Poisson-disk seeds 11-14 (``seeds``), not used in the calibration,
    with s calibrated for sigma = 0.059 N/m at that radius; then a flat slab at dx = 10 um and rho = 800 with s
    for sigma = 0.05 N/m. Each row: measured against asked sigma."""
    rows = []
    for radius in levels or (16,):
        for seed in seeds:
            params = make_params(Params, {"radius_cells": float(radius), "seed": seed, "precision": precision})
            scene = build(params, device)
            result, summary, wall, _ = run_scene(scene)
            rows.append(verification_row("static_drop", scene, result, summary, wall, precision,
                                         radius_cells=radius, seed=seed))
    params = make_params(Params, {"shape": "slab", "dx": 1e-5, "density": 800.0, "sigma": 0.05, "precision": precision})
    scene = build(params, device)
    result, summary, wall, _ = run_scene(scene)
    rows.append(verification_row("static_drop", scene, result, summary, wall, precision, radius_cells=10.0))
    return rows
