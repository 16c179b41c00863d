"""Hot droplet impact on a thermoelastic substrate (paper Section 6, Figs. 9-14).

A water-like droplet (D = 0.1 mm, 50 m/s, 100 C) hits an alumina substrate (2 mm x 2 mm x 0.26 mm, 20 C,
clamped on its four sides, thermally insulated). The fluid is weakly compressible SPH with surface tension
(Eq. 10); heat conducts through fluid and solid particles (Eqs. 29-33); the substrate is a quasi-static
thermoelastic FE model (Eqs. 11-13) loaded, at the output times, by the forces and temperature rises of the
solid SPH particles that sit on its nodes (Sections 4.1, 4.4).

What the paper leaves open, and what is chosen here (all configurable):

* SPH-resolved patch: solid particles cover only a square patch of side ``patch_width`` (default: sized from the
  expected spread until t_end, ``measures.auto_patch_width``: 0.63 mm = 6.3 D at the paper's dx = 2.5 um,
  0.6625 mm at the CPU default)
  and ``patch_layers`` node layers (default 3; the paper case 6 = 15 um at dx = 2.5 um) under the impact
  point; that is the fine zone of a graded FE mesh (spacing exactly dx there, growing by ``mesh_growth`` per
  element outside) that covers the whole substrate. At t = 1.75 t_c the lamella has spread to about 3 D
  (sqrt(6 D v t), Riboux & Gordillo 2014), inside the patch; heat penetrates 2 sqrt(alpha_s t) = 6 um, inside
  6 layers. Below and beside the patch the substrate is adiabatic for the SPH heat (no particles there) and
  carries no temperature rise, which is what the insulated, 20 C far field would have anyway.
* Surface tension: sigma = 0.059 N/m (water at 100 C) mapped to the model constant s by the calibration of
  ``warpsph.surface_tension`` for the drop's radius, or a given s used as is (the paper's s = 1e6, read as an
  acceleration scale, is ``--set s=1e6``). At We = rho v^2 D / sigma = 4,200 it hardly matters.
* Walls: the solid particles are Adami et al. (2012) wall particles for the fluid (no-slip, extrapolated
  pressure clamped at >= 0 and the pair's pressure term too, so a wall pushes and never pulls:
  ``kernels.wall_pressure_acceleration``), conductors with the solid's rho, c, k for heat. The wall surface lies
  dx / 2 above the top node layer (z = 0), the droplet starts dx / 2 above it.
* Wetting: fluid-wall adhesion at ``contact_angle`` (default 70 deg) with the bulk-free cohesion, so the
  lamella stays on the wall and the wall does not feel the plain cohesion's bulk pressure (docs/verification.md,
  "Walls that never pull, adhesion on by default").
* Time step: adaptive (acoustic CFL 0.1 w.r.t. the support radius) unless ``dt`` is given (the paper's
  2.5e-10 s).
* Heat operator: Eq. 29 by default. The corrected operator falls back to Eq. 29 within h of the fluid-solid
  interface, and within 1.75 t_c heat penetrates less than h into either side, so both give the same answer
  here (measured at dx = 10 um: final peak surface temperature equal to 1e-6 K, peak von Mises stress to
  0.02 %), while Eq. 29 is 2.5 x faster on a CPU and conserves thermal energy (drift 2e-5 of the heat that
  entered the solid, against 3e-3 with the correction). ``--set operator=corrected`` gives the paper's choice.
* Contact heat: the thermal layers (0.3-0.7 um in water over the run) are thinner than dx, where Eq. 29 alone
  puts a fraction of the two-body heat into the substrate (7-21 % at dx = 5-10 um, 2D); by default the
  fluid-solid pairs in contact exchange the two-body flux from each wall particle's wetting time instead
  (``Heat.contact_model``, docs/verification.md "Contact heat below the thermal-layer resolution");
  ``--set contact_heat=none`` gives Eq. 29 alone.
* Fluid particles that cross the top solid layer (through the wall, or over the patch edge) are removed and
  counted (``removed_particles``).

Defaults are the scaled-down CPU case (dx = 6.25 um, D / dx = 16: a few minutes on 2 cores); the paper's
resolution is ``--set dx=2.5e-6 patch_layers=6`` (about 2e5 particles, for the GPU).

The package: ``params`` (Params, validation, derived quantities), ``materials`` (the paper's ink, presets),
``geometry`` (FE mesh, solid lattice, droplet, domain), ``physics`` (fluid model, substrate set-up),
``recorder`` (observer and monitor of the run), ``measures`` (footprints, correlations, plausibility checks),
``outputs`` (summary, files) and ``plots`` (the figures); ``build`` below puts them together.
"""

from __future__ import annotations

import numpy as np

from solid.transfer import particle_transfer
from warpsph.coupling import Coupling
from warpsph.geometry import cell_order
from warpsph.model import FLUID, WALL, Model, Particles
from warpsph.scene import Scene
from warpsph.solver import TimeStepping

from . import geometry, measures, outputs, physics, plots  # noqa: F401  (the package's parts, for its users)
from .geometry import solid_lattice, substrate_mesh
from .materials import PAPER_INK
from .params import Params
from .recorder import Recorder

DESCRIPTION = "hot droplet on a clamped alumina substrate: temperature and stress in the substrate (paper Sec. 6)"

__all__ = ["DESCRIPTION", "PAPER_INK", "Params", "Recorder", "build", "solid_lattice", "substrate_mesh"]


def build(params: Params, device=None) -> Scene:
    p = params
    dim, dx = p.dim, p.dx
    up = dim - 1  # the vertical axis
    mesh = substrate_mesh(p)
    solid_pos, nodes = geometry.solid_particles(p, mesh)
    centre, drop_pos = geometry.droplet(p)
    s_value, s_source = p.surface_tension_constant()
    fluid, numerics, heat = physics.fluid_model(p, s_value)
    if p.cell_order:
        drop_pos = drop_pos[cell_order(drop_pos, numerics.h)]
        solid_order = cell_order(solid_pos, numerics.h)
        solid_pos = solid_pos[solid_order]
        nodes = None if nodes is None else nodes[solid_order]
    n_f, n_s = len(drop_pos), len(solid_pos)
    velocity = np.zeros((n_f, 3))
    velocity[:, up] = -p.impact_velocity

    def both(fluid_value, solid_value):
        return np.concatenate([np.full(n_f, float(fluid_value)), np.full(n_s, float(solid_value))])

    particles = Particles(
        np.concatenate([drop_pos, solid_pos]),
        np.concatenate([np.full(n_f, FLUID), np.full(n_s, WALL)]).astype(np.int32),
        velocity=np.concatenate([velocity, np.zeros((n_s, 3))]),
        density=both(p.fluid_density, p.solid_density),
        temperature=both(p.fluid_temperature, p.solid_temperature),
        specific_heat=both(p.fluid_specific_heat, p.solid_specific_heat),
        conductivity=both(p.fluid_conductivity, p.solid_conductivity))
    model = Model(dim, particles, fluid, numerics, geometry.domain(p, centre, numerics.h), device=device,
                  heat=heat, record_wall_forces=True)
    reused = p.solve_substrate and physics.substrate_key(p) in physics.SUBSTRATES
    substrate = physics.substrate(p, mesh) if p.solve_substrate else physics.UnsolvedSubstrate(mesh)
    ties = ({"node_index": nodes} if p.fe_mesh == "lattice"
            else {"transfer": particle_transfer(mesh, solid_pos[:, :dim], dx)})
    coupling = Coupling(substrate, np.arange(n_f, n_f + n_s), reference_temperature=p.solid_temperature, **ties)
    coupling.check(model)
    recorder = Recorder(p, model, mesh, coupling, n_f, s_value, s_source)
    recorder.substrate_reused = reused
    t_end = p.end_time * p.contact_time
    stepping = TimeStepping(dt=p.dt if p.dt > 0 else None, max_density_deviation=p.max_density_deviation)
    scene = Scene("droplet_impact", model, t_end, stepping, t_end / p.outputs, observers=(recorder.observe,),
                  finish=recorder.finish, params=params, monitors=(recorder.monitor,),
                  checkpointed={"recorder": recorder})
    scene.extra.update({"recorder": recorder, "coupling": coupling})
    return scene
