"""Physics set-up of the droplet impact case: the fluid model (weakly compressible SPH with surface tension and
adhesion, heat) and the substrate (clamped thermoelastic FE model, assembled once per process)."""

from __future__ import annotations

import os
from dataclasses import dataclass

from solid import Elastic, Substrate, clamp
from warpsph.model import WALL_MODELS, Fluid, Heat, Numerics

from .params import Params

def fluid_model(p: Params, s_value: float) -> tuple[Fluid, Numerics, Heat]:
    """The fluid (Eq. 5 with gamma = 7, viscosity, Eq. 10's surface tension s_value [m/s^2] with the chosen
    cohesion, adhesion at the contact angle), the numerics (Eq. 38 masses, the wall model) and the heat operator."""
    fluid = Fluid(density=p.fluid_density, sound_speed=p.sound_speed, viscosity=p.viscosity, gamma=7.0,
                  surface_tension=s_value, bulk_free_cohesion=p.bulk_free,
                  contact_angle=p.contact_angle if p.contact_angle else None)
    numerics = Numerics(dx=p.dx, mass="number_density", precision=p.precision, **WALL_MODELS[p.wall])
    return fluid, numerics, Heat(operator=p.operator, contact_model=p.contact_heat)


@dataclass
class UnsolvedSubstrate:
    """Stands in for solid.Substrate when the FE problem is solved later elsewhere (solve_substrate=false)."""

    mesh: object

    @property
    def dim(self):
        return self.mesh.dim


SUBSTRATES: dict = {}  # assembled substrates (stiffness, AMG hierarchy) by mesh and material, per process


def substrate_key(p: Params) -> tuple:
    return (p.dim, p.dx, p.substrate_width, p.substrate_thickness, p.patch_width, p.patch_layers, p.mesh_growth,
           p.fe_mesh, p.fe_spacing, p.fe_lateral_growth, p.fe_depth_growth, p.fe_max_aspect, p.fe_surface_spacing,
           p.young, p.poisson, p.expansion, p.fe_method, p.fe_tolerance, p.fe_device)


def substrate(p: Params, mesh):
    """The clamped substrate, assembled once per process for a given mesh and material (a second run of the same
    geometry, e.g. with another time step or in a sweep, reuses the stiffness matrix and the AMG hierarchy; its CG
    then starts from zero again, not from the last run's answer)."""
    key = substrate_key(p)
    if key not in SUBSTRATES:
        faces = ["-x", "+x"] + (["-y", "+y"] if p.dim == 3 else [])
        SUBSTRATES.clear()  # keep one: they are large
        cache = p.fe_cache or (os.path.join(os.environ["WARPSPH_CACHE"], "substrates")
                               if os.environ.get("WARPSPH_CACHE") else None)
        SUBSTRATES[key] = Substrate(mesh, Elastic(p.young, p.poisson, p.expansion), [clamp(mesh, f) for f in faces],
                                     method=p.fe_method, tol=p.fe_tolerance, device=p.fe_device or None,
                                     cache_dir=cache, smoother="columns" if p.fe_surface_spacing > 0 else "point")
    else:
        SUBSTRATES[key].reset_warm_start()
    return SUBSTRATES[key]

