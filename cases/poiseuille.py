"""Body-force-driven plane Poiseuille flow (2D, periodic in x) between two no-slip walls.

Reference: the steady profile u(y) = F / (2 nu) y (H - y) for walls at y = 0 and y = H and body force F per
unit mass. The run starts at rest and lasts a few viscous times H^2 / nu (the slowest transient decays as
exp(-pi^2 nu t / H^2)). Errors: relative L2 and max of u_x over the fluid particles; the least-squares
factor u_x ~ scale * u_analytic and the relative L2 error left after it (the profile's shape).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cases.common import add_rates, check, poiseuille_body_force, poiseuille_errors
from warpsph.geometry import fluid_block, wall_shell
from warpsph.model import Domain, Fluid, Model, Numerics, Particles, wall_layers
from warpsph.scene import Scene, make_params, param, run_scene, verification_row
from warpsph.solver import TimeStepping

DESCRIPTION = "periodic channel flow between walls: steady profile against the analytic parabola (2D)"


@dataclass(frozen=True)
class Params:
    height: float = param(1.0e-3, "channel height H [m]")
    resolution: int = param(20, "particles across the channel (dx = H / resolution)")
    density: float = param(1000.0, "rho0 [kg/m^3]")
    viscosity: float = param(1.0e-3, "dynamic viscosity mu [Pa s]")
    max_velocity: float = param(1.25e-3, "centre-line velocity of the steady profile [m/s] (sets the body force)")
    sound_speed: float = param(0.02, "c0 [m/s] (>= 10 x max_velocity)")
    viscous_times: float = param(1.0, "run time in units of H^2 / nu")
    precision: str = param("float32", "float32 or float64")

    def __post_init__(self):
        for name in ("height", "density", "viscosity", "max_velocity", "sound_speed", "viscous_times"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.resolution < 6:
            raise ValueError(f"resolution must be at least 6, got {self.resolution}")

    @property
    def dx(self):
        return self.height / self.resolution

    @property
    def nu(self):
        return self.viscosity / self.density

    @property
    def body_force(self):
        return poiseuille_body_force(self.nu, self.max_velocity, self.height)


def build(params: Params, device=None) -> Scene:
    dx, H = params.dx, params.height
    fluid = Fluid(density=params.density, sound_speed=params.sound_speed, viscosity=params.viscosity)
    numerics = Numerics(dx=dx, precision=params.precision)
    layers = wall_layers(dx, numerics.h)
    length = max(2, int(np.ceil(2.0 * numerics.h / dx)) + 1) * dx  # periodic length just above 2 h
    water = fluid_block((0.0, 0.0), (length, H), dx, 2)
    walls = wall_shell((0.0, 0.0), (length, H), dx, 2, layers, periodic=(0,))
    domain = Domain((0.0, -layers * dx, 0.0), (length, H + layers * dx, 0.0), (True, False, False))
    model = Model(2, Particles.concatenate(water, walls), fluid, numerics, domain,
                  gravity=(params.body_force, 0.0, 0.0), device=device)
    t_end = params.viscous_times * H * H / params.nu

    def finish(result, writer):
        summary = poiseuille_errors(model, result.state, params)
        summary["plausibility"] = verdicts(summary, params)
        if writer is not None:
            y, u_sph, u_ref = summary.pop("profile")
            writer.table("profile.csv", ["y_m", "u_sph_m_s", "u_analytic_m_s"], zip(y, u_sph, u_ref))
            writer.json("poiseuille.json", summary)
        return summary

    return Scene("poiseuille", model, t_end, TimeStepping(), t_end / 10, finish=finish, params=params)


# the run's verdict: the report's bound (warpsph.app.report, CASES "poiseuille"): first order from 3 % at dx = 0.1 mm
VELOCITY_L2_BOUND, VELOCITY_L2_DX_REF = 0.03, 1e-4


def verdicts(summary: dict, params: Params) -> dict:
    """u_x against the analytic profile (cases.common entries)."""
    bound = VELOCITY_L2_BOUND * params.dx / VELOCITY_L2_DX_REF
    e = summary["velocity_l2_rel"]
    return {"velocity_profile": check(
        e, bound, f"measured <= 0.03 (dx / 0.1 mm) = {bound:.3g}", e <= bound,
        "relative L2 error of u_x against u = F y (H - y) / (2 nu) (analytic)",
        "mostly a uniform factor (velocity_best_scale): the viscous operator's lattice quadrature "
        "(docs/report.md, floors)")}


def verify(device=None, precision="float32", levels=None):
    rows = []
    for res in levels or (10, 20, 40):
        params = make_params(Params, {"resolution": res, "precision": precision})
        scene = build(params, device)
        result, summary, wall, _ = run_scene(scene)
        summary.pop("profile")
        rows.append(verification_row("poiseuille", scene, result, summary, wall, precision))
    add_rates(rows, "velocity_l2_rel")
    return rows

