"""Transient 1D conduction (paper Section 5.1, Fig. 6), dimensionless: a rod on [0, 1] at T = 0 with T = 1
held at x = 0 and T = 0 at x = 1, to t = 0.03, against T = 1 - erf(x / (2 sqrt(t))).

The paper's text says T_left = 0, T_right = 1, which contradicts its own formula (T(0, t) = 1); we use the
boundary values the formula implies (T(0) = 1, T(1) = 0; at t = 0.03 the far end stays at ~3e-5).
The rod is a strip of particles periodic across (2D, rows spaced dx). Two ways to hold the ends:
* boundary='end_particles' (default, as the paper's Fig. 5 sketch): particles at x = k dx, k = 0..N, the two
  end particles held at 1 and 0, nothing beyond them (the kernel support is truncated near the ends);
* boundary='ghost_layers': free particles at (k + 1/2) dx and ceil(h / dx) layers of particles held at the
  boundary value beyond each end (full support, x = 0 midway between the last held and first free one).
rho = c = k = 1.

Precision: in float32 the corrected operator's error stops falling at N = 320 (about 17,000 steps; L2 1.19e-5
against 8.73e-6 in float64); up to N = 160 float32 and float64 agree (2.091e-5 and 2.097e-5). verify() marks
float32 rows at N >= 320 with a 'note'; use precision='float64' (``--precision float64``) there. See
docs/report.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import erf

from cases.common import check, strip
from warpsph.model import FLUID, Domain, Fluid, Heat, Model, Numerics, Particles, wall_layers
from warpsph.scene import Scene, make_params, param, run_scene, verification_row
from warpsph.solver import TimeStepping

DESCRIPTION = "1D transient conduction against 1 - erf(x / 2 sqrt t), both heat operators (paper Fig. 6)"


@dataclass(frozen=True)
class Params:
    particles: int = param(80, "free particles along the rod (dx = 1 / particles)")
    operator: str = param("corrected", "conventional (Eq. 29) or corrected (Eqs. 30-33)")
    boundary: str = param("end_particles", "end_particles or ghost_layers (see the module docstring)")
    end_time: float = param(0.03, "dimensionless end time")
    precision: str = param("float32", "float32 or float64")

    def __post_init__(self):
        if self.particles < 10:
            raise ValueError(f"particles must be at least 10, got {self.particles}")
        if self.boundary not in ("end_particles", "ghost_layers"):
            raise ValueError(f"boundary must be end_particles or ghost_layers, got {self.boundary!r}")
        if not self.end_time > 0:
            raise ValueError(f"end_time must be positive, got {self.end_time}")


def analytic(x, t):
    return 1.0 - erf(x / (2.0 * np.sqrt(t)))


def build(params: Params, device=None) -> Scene:
    n = params.particles
    dx = 1.0 / n
    numerics = Numerics(dx=dx, precision=params.precision)
    rows = int(np.ceil(2 * numerics.h / dx)) + 1
    if params.boundary == "ghost_layers":
        layers = wall_layers(dx, numerics.h)
        xc = np.concatenate([-(np.arange(layers)[::-1] + 0.5) * dx, (np.arange(n) + 0.5) * dx,
                             1 + (np.arange(layers) + 0.5) * dx])
    else:
        xc = np.arange(n + 1) * dx
    pos = strip(xc, dx, rows)
    x = pos[:, 0]
    fixed = (x < 0.25 * dx) | (x > 1 - 0.25 * dx)
    temperature = np.where(x < 0.25 * dx, 1.0, 0.0)
    ones = np.ones(len(x))
    particles = Particles(pos, np.full(len(x), FLUID), density=ones, temperature=temperature, specific_heat=ones,
                          conductivity=ones, fixed_temperature=fixed)
    domain = Domain((-1.0, 0.0, 0.0), (2.0, rows * dx, 0.0), (False, True, False))
    model = Model(2, particles, Fluid(density=1.0), numerics, domain, device=device,
                  heat=Heat(operator=params.operator), momentum=False)
    free = ~fixed

    def finish(result, writer):
        T = result.state.temperature.numpy().astype(np.float64)
        ref = analytic(x[free], result.time)
        err = T[free] - ref
        summary = {"l2_error": float(np.sqrt(np.mean(err**2))), "max_error": float(np.abs(err).max()),
                   "time": result.time}
        summary["plausibility"] = verdicts(summary, params)
        if writer is not None:
            row0 = free & (np.abs(pos[:, 1] - 0.5 * dx) < 1e-12)
            order = np.argsort(x[row0])
            writer.table("temperature_profile.csv", ["x", "T_sph", "T_analytic"],
                         zip(x[row0][order], T[row0][order], analytic(x[row0][order], result.time)))
            writer.json("heat_rod.json", summary)
        return summary

    return Scene("heat_rod", model, params.end_time, TimeStepping(), params.end_time / 10, finish=finish,
                 params=params)


# the run's verdict: the report's bounds (warpsph.app.report, CASES "heat_rod"): (bound at N = 40, order) per
# (boundary, operator); ghost layers: first order whatever the operator
L2_BOUNDS = {("end_particles", "corrected"): (4e-4, 2.0), ("end_particles", "conventional"): (8e-3, 0.85),
             ("ghost_layers", "corrected"): (2.4e-2, 1.0), ("ghost_layers", "conventional"): (2.4e-2, 1.0)}


def verdicts(summary: dict, params: Params) -> dict:
    """The L2 error against 1 - erf(x / 2 sqrt t) (a cases.common entry), with the float32 floor's note."""
    bound0, order = L2_BOUNDS[(params.boundary, params.operator)]
    bound = bound0 * (40 / params.particles) ** order
    e = summary["l2_error"]
    note = float32_note(params.particles, params.operator, params.precision, params.boundary) or ""
    return {"temperature_profile": check(
        e, bound, f"measured <= {bound0:g} (40 / N)^{order:g} = {bound:.3g}", e <= bound,
        f"L2 error of T against 1 - erf(x / 2 sqrt t) (analytic), {params.operator} operator, {params.boundary}",
        note)}


FLOAT32_FLOOR_PARTICLES = 320  # from here the float32 error stops falling (module docstring)
# The floor as measured (issue 13; corrected operator, end particles, CPU): L2 at N = 160 and 320 and the observed
# order between them, float32 against float64, and the steps at N = 320.
FLOAT32_FLOOR = {"float32_l2": (2.09e-5, 1.19e-5), "float64_l2": (2.10e-5, 8.73e-6), "float32_order": 0.80,
                 "float64_order": 1.27, "steps_at_320": 17000}


def float32_note(particles: int, operator: str, precision: str, boundary: str = "end_particles") -> str | None:
    """The note of a float32 run at N >= FLOAT32_FLOOR_PARTICLES (None otherwise): the round-off floor, with its
    numbers and cause."""
    if precision != "float32" or particles < FLOAT32_FLOOR_PARTICLES:
        return None
    f = FLOAT32_FLOOR
    return (f"float32 round-off floor: from N = 160 to 320 the corrected operator's observed L2 order is "
            f"{f['float32_order']:.2f} in float32 against {f['float64_order']:.2f} in float64 (L2 "
            f"{f['float32_l2'][0]:.3g} -> {f['float32_l2'][1]:.3g} against {f['float64_l2'][0]:.3g} -> "
            f"{f['float64_l2'][1]:.3g}): the round-off of about {f['steps_at_320']:,} explicit steps at N = 320 "
            f"(dt ~ dx^2) floors the float32 error; rerun with precision float64 (--precision float64)"
            + ("" if (operator, boundary) == ("corrected", "end_particles") else
               f"; in this variant ({operator}, {boundary}) the first-order error is far above the floor"))


def verify(device=None, precision="float32", levels=None):
    rows = []
    for boundary, op in [(b, o) for b in ("end_particles", "ghost_layers") for o in ("conventional", "corrected")]:
        prev = None
        for n in levels or (80, 160, 320):
            params = make_params(Params, {"particles": n, "operator": op, "precision": precision,
                                          "boundary": boundary})
            scene = build(params, device)
            result, errors, wall, sim = run_scene(scene)
            errors["fallback_particles"] = sim.solver.heat_fallback_count()
            row = verification_row("heat_rod", scene, result, errors, wall, precision, operator=op,
                                   boundary=boundary, particles_along=n)
            note = float32_note(n, op, precision, boundary)
            if note:
                row["note"] = note
            if prev is not None:
                row["errors"]["l2_rate"] = float(np.log(prev["l2_error"] / errors["l2_error"]) / np.log(n / prev["n"]))
                row["errors"]["max_rate"] = float(np.log(prev["max_error"] / errors["max_error"]) / np.log(n / prev["n"]))
            prev = {**errors, "n": n}
            rows.append(row)
    return rows
