"""Hydrostatic tank (2D or 3D): fluid at rest in a walled box under gravity, open top.

Reference: p = rho0 g (H - y) with H the fluid depth (fixed by the mass: the initial density is hydrostatic)
and y the particle's height at the time of the sample (the pressure is a field: a particle that has moved must
carry the pressure of where it is now; docs/robustness.md). Measured after many acoustic periods (H / c0): the
relative L2 error over the fluid of the pressure at the end and of the pressure averaged over the last quarter
of the run (which removes the residual acoustic sloshing; the reference averaged over the same samples), and
the largest particle drift in units of dx (from the initial lattice). ``*_initial_y`` keys: the same errors
against rho0 g (H - y0), y0 the particle's initial height (the measure before issue 12 item 3, which counts a
drifted particle's height change as a pressure error). The lattice start is not the discrete equilibrium: it rings (a vertical breathing mode,
pressure error oscillating 1-7 %) and nothing in the scheme damps that, so the run begins with a settling phase
(``settle_periods``) of dynamic relaxation; see docs/robustness.md for the measurements.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np

from cases.common import at_most, check
from warpsph.geometry import fluid_block, hydrostatic_density, wall_shell
from warpsph.model import FLUID, Domain, Fluid, Model, Numerics, Particles, wall_layers
from warpsph.scene import ListHistory, Scene, make_params, param, run_scene, verification_row
from warpsph.solver import TimeStepping

DESCRIPTION = "fluid at rest in a tank: pressure against rho g depth and particle drift (2D/3D)"
GRAVITY = 9.81
# The density diffusion's secular action on the free-surface layer (docs/robustness.md, issue 12 item 3): the
# layer leaves the lattice once delta x (run time in H / c0) reaches 40-58 (measured at delta = 0.1 ... 0.0125,
# 2D, resolution 20). By default the tank keeps that product at most DIFFUSION_BUDGET, a factor 3.2 below the
# earliest onset, with delta at most 0.1 (Antuono et al.'s value) and at least DIFFUSION_FLOOR (0.00625 held a
# 2.5e5-step tank within 0.27 dx; without diffusion an acoustic mode grows within 4 s).
MAX_WEIGHT_COMPRESSION = 0.1  # g H / c0^2: the bottom's density rise under the fluid's weight (10 %: Tait's range)
DIFFUSION_BUDGET = 12.5
DIFFUSION_FLOOR = 0.00625


@dataclass(frozen=True)
class Params:
    dim: int = param(2, "2 or 3")
    depth: float = param(0.5, "fluid depth H [m]")
    width: float = param(0.5, "tank width (x and, in 3D, z) [m]")
    resolution: int = param(20, "particles across the depth (dx = depth / resolution)")
    sound_speed: float = param(25.0, "c0 [m/s] (about 10 sqrt(g H))")
    viscosity: float = param(1.0e-3, "dynamic viscosity [Pa s]")
    density_diffusion: float | None = param(None, "delta-SPH coefficient delta of Eq. 19 (Fluid.delta; 0: none); "
                                                  "None: by the run's length, delta = DIFFUSION_BUDGET / "
                                                  "acoustic_periods within [0.00625, 0.1] (0.1 for the default "
                                                  "run): the diffusion moves the free-surface layer off the "
                                                  "lattice once delta x acoustic_periods reaches ~40 "
                                                  "(docs/robustness.md)")
    acoustic_periods: float = param(40.0, "run time in units of H / c0")
    settle_periods: float = param(10.0, "settling phase [H / c0] (at most a quarter of the run): the "
                                        "velocities relax with time constant 0.15 H / c0 until then (0: none); the lattice start is not the discrete "
                                        "equilibrium and its ring-down is otherwise never damped (docs/robustness.md)")
    precision: str = param("float32", "float32 or float64")
    smoothing_ratio: float = param(0.0, "kernel support radius h / dx; 0: 4 in 2D (at the engine's and the paper's 3 "
                                        "the 2D tank's lattice goes unstable within ~2 s: docs/robustness.md), 3 in 3D "
                                        "(h = 4 dx is half the depth at the 3D test's resolution 8)")
    wall_height: float = param(1.0, "side-wall height / depth (walls above the free surface inject energy at the "
                                    "contact line: docs/robustness.md)")

    def __post_init__(self):
        if self.dim not in (2, 3):
            raise ValueError(f"dim must be 2 or 3, got {self.dim}")
        for name in ("depth", "width", "sound_speed", "acoustic_periods"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if not self.settle_periods >= 0:
            raise ValueError(f"settle_periods must be >= 0 (0: no settling), got {self.settle_periods}")
        if self.smoothing_ratio == 0:
            object.__setattr__(self, "smoothing_ratio", 4.0 if self.dim == 2 else 3.0)
        if not 1.5 <= self.smoothing_ratio <= 6.0:
            raise ValueError(f"smoothing_ratio must be in [1.5, 6] (or 0: by dimension), got {self.smoothing_ratio}")
        if not 1.0 <= self.wall_height <= 10.0:
            raise ValueError(f"wall_height must be in [1, 10] depths, got {self.wall_height}")
        if self.density_diffusion is None:
            object.__setattr__(self, "density_diffusion",
                               min(0.1, max(DIFFUSION_FLOOR, DIFFUSION_BUDGET / self.acoustic_periods)))
        if not 0.0 <= self.density_diffusion <= 1.0:
            raise ValueError(f"density_diffusion must be in [0, 1] (0: no diffusion), got {self.density_diffusion}")
        if self.resolution < 4:
            raise ValueError(f"resolution must be at least 4 particles across the depth, got {self.resolution}")
        if GRAVITY * self.depth / self.sound_speed**2 > MAX_WEIGHT_COMPRESSION:
            raise ValueError(f"sound_speed must be at least sqrt(g H / {MAX_WEIGHT_COMPRESSION}) = "
                             f"{math.sqrt(GRAVITY * self.depth / MAX_WEIGHT_COMPRESSION):.3g} m/s for this depth (about "
                             f"10 sqrt(g H) = {10 * math.sqrt(GRAVITY * self.depth):.3g} m/s is usual): at "
                             f"{self.sound_speed:g} m/s the fluid's own weight compresses it by g H / c0^2 = "
                             f"{GRAVITY * self.depth / self.sound_speed**2:.3g}")
        if self.width < 4 * self.dx:
            raise ValueError(f"width must be at least 4 dx = {4 * self.dx:.3g} m (dx = depth / resolution), got "
                             f"{self.width:g}")

    @property
    def dx(self):
        return self.depth / self.resolution


def _tank(params: Params, fluid: Fluid, numerics: Numerics):
    dim, dx, H, W = params.dim, params.dx, params.depth, params.width
    layers = wall_layers(dx, numerics.h)
    # fluid box: x in [0, W], y in [0, H] (z in [0, W] in 3D); y is up
    upper = [W, H, W][:dim]
    lower = [0.0] * dim

    water = fluid_block(lower, upper, dx, dim, density=lambda pts: hydrostatic_density(pts, fluid, GRAVITY, H))
    inner_upper = [W, params.wall_height * H, W][:dim]
    walls = wall_shell(lower, inner_upper, dx, dim, layers, open_sides=("+y",))
    pad = layers * dx
    lo = [-pad, -pad, -pad if dim == 3 else 0.0]
    hi = [W + pad, (params.wall_height + 0.5) * H, (W + pad) if dim == 3 else 0.0]
    return Particles.concatenate(water, walls), Domain(tuple(lo), tuple(hi))


def build(params: Params, device=None) -> Scene:
    fluid = Fluid(density=1000.0, sound_speed=params.sound_speed, viscosity=params.viscosity,
                  delta=params.density_diffusion)
    # unclamped Adami walls: at rest nothing can pull fluid into a wall, and the clamp costs accuracy near the
    # free surface along the side walls (see Numerics.clamp_wall_pressure)
    numerics = Numerics(dx=params.dx, smoothing_ratio=params.smoothing_ratio, precision=params.precision,
                        clamp_wall_pressure=False)
    particles, domain = _tank(params, fluid, numerics)
    model = Model(params.dim, particles, fluid, numerics, domain, gravity=(0.0, -GRAVITY, 0.0), device=device)
    t_end = params.acoustic_periods * params.depth / params.sound_speed
    x0 = particles.positions.copy()
    fluid_mask = particles.kind == FLUID
    p_ref = fluid.density * GRAVITY * (params.depth - x0[fluid_mask, 1])
    samples = []
    heights = []  # y of the fluid particles at each sample
    settle_until = min(params.settle_periods, 0.25 * params.acoustic_periods) * params.depth / params.sound_speed
    relax_time = 0.15 * params.depth / params.sound_speed

    def settle(sim, state, diag):
        """Dynamic relaxation while t < settle_until: v <- v exp(-dt / relax_time) after every step."""
        if state.time <= settle_until and sim.steps > 0:
            dt = state.time - settle.last_time
            state.v.assign(state.v.numpy() * np.exp(-dt / relax_time))
        settle.last_time = state.time

    settle.last_time = 0.0

    def sample_pressure(sim, state):
        if state.time >= 0.75 * t_end * (1 - 1e-9):
            samples.append(sim.solver.pressure_of(state)[fluid_mask])
            heights.append(state.x.numpy().astype(np.float64)[fluid_mask, 1])

    def finish(result, writer):
        state = result.state
        x = state.x.numpy().astype(np.float64)[fluid_mask]
        p_end = samples[-1]
        p_mean = np.mean(samples, axis=0)
        ref_now = fluid.density * GRAVITY * (params.depth - np.asarray(heights))  # per sample, per particle
        summary = {
            "pressure_l2_rel": _rel_l2(p_end, ref_now[-1]),
            "pressure_time_averaged_l2_rel": _rel_l2(p_mean, ref_now.mean(axis=0)),
            "pressure_l2_rel_initial_y": _rel_l2(p_end, p_ref),
            "pressure_time_averaged_l2_rel_initial_y": _rel_l2(p_mean, p_ref),
            "max_drift_dx": float(np.linalg.norm(x - x0[fluid_mask], axis=1).max() / params.dx),
            "removed": int(np.sum(state.active.numpy()[fluid_mask] == 0)),
            "samples": len(samples),
        }
        summary["plausibility"] = verdicts(summary, params)
        if writer is not None:
            writer.json("hydrostatic.json", summary)
        return summary

    return Scene("hydrostatic", model, t_end, TimeStepping(), t_end / 40, observers=(sample_pressure,),
                 finish=finish, params=params, checkpointed={"history": ListHistory(samples=samples, heights=heights)},
                 monitors=(settle,) if settle_until > 0 else ())


# the run's verdicts: the report's bounds (warpsph.app.report, CASES "hydrostatic"): 2D first order from 3 % at
# dx = 5 cm, 3D 2 %; drift 0.5 dx
PRESSURE_BOUND_2D, PRESSURE_DX_REF_2D, PRESSURE_BOUND_3D, MAX_DRIFT_DX = 0.03, 0.05, 0.02, 0.5


def verdicts(summary: dict, params: Params) -> dict:
    """Pressure against rho0 g (H - y) and the drift of the fluid at rest (cases.common entries)."""
    if params.dim == 2:
        bound = PRESSURE_BOUND_2D * params.dx / PRESSURE_DX_REF_2D
        rule = f"measured <= 0.03 (dx / 5 cm) = {bound:.3g}"
    else:
        bound, rule = PRESSURE_BOUND_3D, f"measured <= {PRESSURE_BOUND_3D:g}"
    e = summary["pressure_time_averaged_l2_rel"]
    return {
        "pressure": check(e, bound, rule, e <= bound, "relative L2 error of the pressure, mean over the last quarter "
                          "of the run, against p = rho0 g (H - y) at the particles' heights (analytic)",
                          "the end value (pressure_l2_rel) adds the residual sloshing of that instant"),
        "drift": at_most(summary["max_drift_dx"], MAX_DRIFT_DX, "largest particle drift from the initial lattice "
                         "[dx]: the fluid stays at rest", label=f"{MAX_DRIFT_DX:g} dx"),
    }


def _rel_l2(p, p_ref) -> float:
    return float(np.sqrt(np.mean((p - p_ref) ** 2) / np.mean(p_ref**2)))


def verify(device=None, precision="float32", levels=None, dims=(2, 3)):
    """2D at resolutions `levels` (default 10, 20, 40), then 3D at (8, 12, 16) or `levels`; `dims`: which."""
    rows = []
    for dim, default in [(d, r) for d, r in ((2, (10, 20, 40)), (3, (8, 12, 16))) if d in dims]:
        for res in levels or default:
            params = make_params(Params, {"dim": dim, "resolution": res, "precision": precision})
            scene = build(params, device)
            result, summary, wall, _ = run_scene(scene)
            rows.append(verification_row("hydrostatic", scene, result, summary, wall, precision, dim=dim,
                                         acoustic_periods=params.acoustic_periods))
    return rows
