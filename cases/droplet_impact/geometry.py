"""Geometry of the droplet impact case: the substrate's graded FE mesh, the solid particle lattice over the patch
and the droplet. Heights: the top solid layer (and FE node layer) at 0 (z in 3D, y in 2D), the wall surface
dx / 2 above it, the droplet's bottom dx / 2 above the wall surface; the impact axis at lateral position 0."""

from __future__ import annotations

import numpy as np

from solid import box_mesh, graded_axis, refine_top
from warpsph.coupling import check_lattice, nodes_in_box
from warpsph.geometry import poisson_disk_ball
from warpsph.model import Domain

from .params import Params


def substrate_mesh(p: Params):
    """Graded box mesh of the substrate, top face at height 0 (z in 3D, y in 2D), lateral centre at 0 (a node line
    on the axis x [= y] = 0); the fine zone is the patch, |x|, |y| <= patch_width / 2 (graded: rounded out to
    whole elements, ``p.fe_fine_half_width``) and the top patch_layers node layers (depth spacing dx there).
    fe_mesh 'lattice': lateral spacing dx there too, the fine zone's nodes are the particle lattice, growth
    mesh_growth outside; 'graded': lateral spacing ``p.fe_spacing``, growth fe_lateral_growth / fe_depth_growth
    outside, and with fe_surface_spacing the top elements refined in depth (``solid.refine_top``). fe_max_aspect
    caps the lateral spacing at fe_max_aspect dx and
    the depth spacing at fe_max_aspect x the lateral fine spacing (elements of the tensor-product mesh pair
    every lateral spacing with every depth spacing)."""
    half = p.fe_fine_half_width
    h = p.fe_spacing
    lateral_growth, depth_growth = ((p.mesh_growth, p.mesh_growth) if p.fe_mesh == "lattice"
                                    else (p.fe_lateral_growth, p.fe_depth_growth))
    cap = p.fe_max_aspect if p.fe_max_aspect > 0 else None
    lateral = graded_axis(-0.5 * p.substrate_width, 0.5 * p.substrate_width, h, fine=(-half, half),
                          growth=lateral_growth, max_spacing=cap and cap * p.dx)
    depth = graded_axis(-p.substrate_thickness, 0.0, p.dx, fine=(-(p.patch_layers - 1) * p.dx, 0.0),
                        growth=depth_growth, max_spacing=cap and cap * h)
    if p.fe_surface_spacing > 0 and p.fe_surface_spacing < p.dx * (1 - 1e-9):  # graded only (Params checks)
        depth = refine_top(depth, p.fe_surface_spacing, growth=1.5)
    return box_mesh(lateral, lateral, depth) if p.dim == 3 else box_mesh(lateral, depth)


def solid_lattice(p: Params) -> np.ndarray:
    """Positions (n, dim) [m] of the solid SPH particles: the lattice of spacing dx over the patch (lateral
    |x|, |y| <= patch_width / 2, the top patch_layers layers), x fastest, then y, then depth (the node order of
    the lattice-tied mesh's fine zone)."""
    half = 0.5 * p.patch_width
    n = int(round(p.patch_width / p.dx)) + 1
    lateral = -half + p.dx * np.arange(n)
    depth = -(p.patch_layers - 1) * p.dx + p.dx * np.arange(p.patch_layers)
    return box_mesh(*([lateral] * (p.dim - 1)), depth).nodes


def solid_particles(p: Params, mesh) -> tuple[np.ndarray, np.ndarray | None]:
    """(positions (n, 3) [m] of the solid particles, their FE nodes on the lattice-tied mesh or None on the graded
    one): on the lattice mesh the fine zone's nodes themselves (checked to form the dx lattice), else
    ``solid_lattice``."""
    dim, dx, up = p.dim, p.dx, p.dim - 1
    half = 0.5 * p.patch_width
    lattice, nodes = solid_lattice(p), None
    if p.fe_mesh == "lattice":
        lo = [-half] * dim
        hi = [half] * dim
        lo[up], hi[up] = -(p.patch_layers - 1) * dx, 0.0
        nodes = nodes_in_box(mesh, lo, hi)
        check_lattice(mesh, nodes, dx)
        lattice = mesh.nodes[nodes]
    solid_pos = np.zeros((len(lattice), 3))
    solid_pos[:, :dim] = lattice
    return solid_pos, nodes


def droplet(p: Params) -> tuple[np.ndarray, np.ndarray]:
    """(centre (3,) [m], particle positions (n, 3) [m]) of the Poisson-disk droplet, its bottom dx / 2 above the
    wall surface."""
    up = p.dim - 1
    radius = 0.5 * p.diameter
    centre = np.zeros(3)
    centre[up] = 0.5 * p.dx + 0.5 * p.dx + radius  # wall surface at dx/2, droplet bottom dx/2 above it
    return centre, poisson_disk_ball(centre, radius, p.dx, p.dim, seed=p.seed)


def domain(p: Params, centre: np.ndarray, h: float) -> Domain:
    """The particles' domain: laterally 4 h beyond the patch or beyond the ejecta's reach by t_end
    (measures.ejecta_half_width; in 2D the fast fringe flies off the wall beyond the patch), whichever is
    further; from the top solid layer (a fluid particle that crosses it has gone through the wall, or over the
    patch edge: removed, counted) to 2 D above the droplet's centre."""
    from .measures import ejecta_half_width

    up = p.dim - 1
    half = max(0.5 * p.patch_width, ejecta_half_width(p.dim, p.diameter, p.end_time))
    margin = 4 * h
    dom_lo = [-half - margin] * 3
    dom_hi = [half + margin] * 3
    dom_lo[up] = 0.0
    dom_hi[up] = centre[up] + 2 * p.diameter
    if p.dim == 2:
        dom_lo[2] = dom_hi[2] = 0.0
    return Domain(tuple(dom_lo), tuple(dom_hi))
