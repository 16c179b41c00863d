"""Quasi-static thermoelastic FEM substrate (Park & Zohdi 2019, Sections 2.2, 3.3, 4.4). SI units."""

from .fem import Elastic, von_mises
from .mesh import Mesh, box_mesh, graded_axis, read_mesh, refine_top
from .substrate import (Constraint, Substrate, Traction, clamp, pressure, principal_stresses, roller,
                        sample_structured, stress_fields, write_fields)
from .transfer import ParticleTransfer, particle_transfer, tied_transfer

__all__ = ["Elastic", "Mesh", "box_mesh", "graded_axis", "read_mesh", "refine_top", "Constraint", "Substrate", "Traction",
           "clamp", "roller", "pressure", "von_mises", "principal_stresses", "stress_fields", "sample_structured", "write_fields",
           "ParticleTransfer", "particle_transfer", "tied_transfer"]
