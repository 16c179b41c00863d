"""Poiseuille shear transfer into finite element walls (paper Section 5.2, Figs. 7-8), 2D.

Body-force-driven plane Poiseuille flow (as ``cases.poiseuille``, periodic in x) between two walls that are
finite element meshes: the solid SPH particles that bound the fluid sit on the FE nodes and hand them the force
the fluid exerts on them (Section 4.4). Each wall is a plane-strain block of thickness T = wall_fraction H,
clamped in x on its outer face, with every y displacement held at zero (as in the paper, which rules out
volumetric deformation). Its volume-averaged shear stress (Eq. 42, divided by the volume) is compared with
the analytic wall shear of Eq. 41, tau = mu du/dy = rho F H / 2 for body force F per unit mass.

The paper's numbers do not agree with each other (H = 1, mu = 0.001 and dp/dx = 10 give tau = 5, not the
0.02 it quotes). Here, self-consistently: H = 1 mm, rho = 1000 kg/m^3, mu = 1e-3 Pa s, centre-line
velocity 1.25 mm/s, hence F = 8 nu u_max / H^2 = 0.01 m/s^2 (dp/dx = -10 Pa/m) and tau = 5e-3 Pa.

Why the average is not exactly tau at finite dx: for a block clamped in x at its outer face y_b, with free
ends, the virtual displacement u_x = y - y_b gives, exactly for the FE solution, mean(sigma_xy) =
sum_n F_x,n (y_n - y_b) / (L T). The fluid's total force on a wall is tau L at steady state, but it acts on
the ceil(h / dx) = 3 particle layers under the surface, on average about one spacing deep: the average is
low by roughly dx / T, a first-order error that the levels measure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cases.common import add_rates, check, poiseuille_body_force, poiseuille_errors
from solid import Constraint, Elastic, Substrate, box_mesh, graded_axis
from warpsph.coupling import Coupling, nodes_in_box
from warpsph.geometry import fluid_block
from warpsph.model import WALL, Domain, Fluid, Model, Numerics, Particles, wall_layers
from warpsph.scene import Scene, make_params, param, run_scene, verification_row
from warpsph.solver import TimeStepping

DESCRIPTION = "Poiseuille flow between FE walls: volume-averaged wall shear stress against mu du/dy (2D)"


@dataclass(frozen=True)
class Params:
    resolution: int = param(20, "particles across the channel (dx = H / resolution)")
    height: float = param(1.0e-3, "channel height H [m]")
    density: float = param(1000.0, "rho0 [kg/m^3]")
    viscosity: float = param(1.0e-3, "dynamic viscosity mu [Pa s]")
    max_velocity: float = param(1.25e-3, "centre-line velocity [m/s] (sets the body force)")
    sound_speed: float = param(0.02, "c0 [m/s]")
    viscous_times: float = param(1.0, "run time in units of H^2 / nu")
    wall_fraction: float = param(0.25, "FE wall thickness T / H (the paper's 0.25); at least 3 dx is used")
    young: float = param(1.0e6, "wall Young's modulus [Pa] (the average stress does not depend on it)")
    poisson: float = param(0.3, "wall Poisson's ratio")
    channel_cells: int = param(8, "periodic channel length in dx (>= 2 h / dx + 1)")
    precision: str = param("float32", "float32 or float64")

    def __post_init__(self):
        for name in ("height", "density", "viscosity", "max_velocity", "sound_speed", "viscous_times"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.resolution < 6:
            raise ValueError(f"resolution must be >= 6, got {self.resolution}")
        if not self.wall_fraction > 0:
            raise ValueError(f"wall_fraction must be positive, got {self.wall_fraction}")
        if self.channel_cells < 7:
            raise ValueError("channel_cells must be >= 7 (the periodic length must exceed 2 h = 6 dx)")

    @property
    def dx(self):
        return self.height / self.resolution

    @property
    def nu(self):
        return self.viscosity / self.density

    @property
    def body_force(self):
        """F [m/s^2] of the Poiseuille flow with centre-line velocity max_velocity."""
        return poiseuille_body_force(self.nu, self.max_velocity, self.height)

    @property
    def wall_shear(self):
        """Analytic tau = rho F H / 2 [Pa] (Eq. 41 at the wall)."""
        return self.density * self.body_force * self.height / 2


def wall_mesh(length: float, top: float, thickness_cells: int, dx: float, below: bool):
    """Q4 mesh of one wall: nodes at x = (i + 1/2) dx (under the fluid's periodic columns) plus the two end
    nodes x = 0, L; y from the face next to the fluid (top, a particle row at dx / 2 from the wall surface)
    away from the fluid, thickness_cells spacings."""
    x = graded_axis(0.0, length, dx, fine=(0.5 * dx, length - 0.5 * dx), growth=1.0)
    offsets = dx * np.arange(thickness_cells + 1)
    y = np.sort(top - offsets) if below else top + offsets
    return box_mesh(x, y)


def build(params: Params, device=None) -> Scene:
    dx, H = params.dx, params.height
    fluid = Fluid(density=params.density, sound_speed=params.sound_speed, viscosity=params.viscosity)
    numerics = Numerics(dx=dx, precision=params.precision)
    layers = wall_layers(dx, numerics.h)
    cells = max(layers, int(round(params.wall_fraction * H / dx)))
    length = params.channel_cells * dx
    water = fluid_block((0.0, 0.0), (length, H), dx, 2)
    meshes = {"bottom": wall_mesh(length, -0.5 * dx, cells, dx, below=True),
              "top": wall_mesh(length, H + 0.5 * dx, cells, dx, below=False)}
    parts, node_maps, start = [water], {}, water.positions.shape[0]
    for name, mesh in meshes.items():
        nodes = nodes_in_box(mesh, (0.25 * dx, -np.inf), (length - 0.25 * dx, np.inf))  # skip the end nodes
        pos = np.zeros((len(nodes), 3))
        pos[:, :2] = mesh.nodes[nodes]
        parts.append(Particles(pos, np.full(len(nodes), WALL, np.int32)))
        node_maps[name] = (np.arange(start, start + len(nodes)), nodes)
        start += len(nodes)
    pad = (cells + 1) * dx
    domain = Domain((0.0, -pad, 0.0), (length, H + pad, 0.0), (True, False, False))
    model = Model(2, Particles.concatenate(*parts), fluid, numerics, domain, gravity=(params.body_force, 0.0, 0.0),
                  device=device, record_wall_forces=True)
    material = Elastic(params.young, params.poisson)
    couplings = {}
    for name, mesh in meshes.items():
        outer = "-y" if name == "bottom" else "+y"
        every_node = np.arange(mesh.n_nodes)
        constraints = [Constraint(every_node, (1,)), Constraint(mesh.face_nodes(outer), (0,))]
        substrate = Substrate(mesh, material, constraints, method="direct")
        couplings[name] = Coupling(substrate, *node_maps[name], thermal=False)
        couplings[name].check(model)
    t_end = params.viscous_times * H * H / params.nu

    def finish(result, writer):
        return measure(params, couplings, result, model, meshes, cells * dx, writer)

    scene = Scene("shear_transfer", model, t_end, TimeStepping(), t_end / 10, finish=finish, params=params)
    scene.extra["couplings"] = couplings
    return scene


# the run's verdict: the report's bound (warpsph.app.report, CASES "shear_transfer")
SHEAR_BOUND, SHEAR_DX_REF, SHEAR_ORDER = 0.035, 1e-4, 0.9


def measure(params, couplings, result, model, meshes, thickness, writer) -> dict:
    solver = result.solver
    tau = params.wall_shear
    summary = {"wall_shear_analytic_pa": tau, "wall_thickness_m": thickness}
    flow_summary = poiseuille_errors(model, result.state, params)
    flow_summary.pop("profile")
    summary.update({f"flow_{k}": v for k, v in flow_summary.items()})
    errors = []
    for name, coupling in couplings.items():
        res = coupling.solve(solver, result.state)
        mesh = meshes[name]
        _, stress, weights = coupling.substrate.gauss_point_stress(res.displacement)
        mean_shear = float(np.sum(stress[..., 0, 1] * weights) / np.sum(weights))
        sign = 1.0 if name == "bottom" else -1.0  # the fluid drags the bottom wall in +x, the top one too;
        # the outward normal of the top wall's fluid face is -y, so its sigma_xy has the opposite sign
        total = float(res.forces[:, 0].sum())
        summary[f"{name}_mean_shear_pa"] = mean_shear
        summary[f"{name}_total_force_per_length_pa"] = total / (params.channel_cells * model.dx)
        summary[f"{name}_shear_rel_error"] = sign * mean_shear / tau - 1.0
        errors.append(abs(sign * mean_shear / tau - 1.0))
        if writer is not None:
            from solid import write_fields

            write_fields(writer.folder / f"wall_{name}.vtu", mesh, res.displacement, None, res.stress)
    summary["shear_rel_error"] = float(np.mean(errors))
    bound = SHEAR_BOUND * (model.dx / SHEAR_DX_REF) ** SHEAR_ORDER
    summary["plausibility"] = {"wall_shear": check(
        summary["shear_rel_error"], bound, f"measured <= 0.035 (dx / 0.1 mm)^0.9 = {bound:.3g}",
        summary["shear_rel_error"] <= bound,
        "mean over both FE walls of |mean sigma_xy / tau - 1| against tau = rho F H / 2 (analytic)")}
    if writer is not None:
        writer.json("shear_transfer.json", summary)
    return summary


def verify(device=None, precision="float32", levels=None):
    rows = []
    for res in levels or (20, 40, 80):
        params = make_params(Params, {"resolution": res, "precision": precision})
        scene = build(params, device)
        result, summary, wall, _ = run_scene(scene)
        rows.append(verification_row("shear_transfer", scene, result, summary, wall, precision))
    add_rates(rows, "shear_rel_error")
    return rows
