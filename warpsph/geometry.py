"""Particle placement helpers (SI units)."""

from __future__ import annotations

import os

import numpy as np

from .model import FLUID, WALL, Particles


def lattice(lower, upper, dx: float, dim: int) -> np.ndarray:
    """Points at the centres of the dx cells that tile the box [lower, upper] (first dim axes), z = 0 in 2D."""
    axes = []
    for a in range(dim):
        n = int(round((upper[a] - lower[a]) / dx))
        if n < 1:
            raise ValueError(f"box extent {upper[a] - lower[a]:.3g} m along axis {a} is below dx = {dx:.3g} m")
        axes.append(lower[a] + (np.arange(n) + 0.5) * dx)
    grids = np.meshgrid(*axes, indexing="ij")
    pts = np.zeros((grids[0].size, 3))
    for a in range(dim):
        pts[:, a] = grids[a].ravel()
    return pts


def cell_order(points: np.ndarray, cell: float) -> np.ndarray:
    """A stable permutation that puts points (N, 3) [m] in the order of the cubic cells of side cell [m] they lie
    in, cell by cell along x fastest, then y, then z, counted from the points' lowest cell: particles of one cell
    lie together and neighbouring cells near each other, so a pass over a cell's neighbours reads contiguous runs
    (memory coherence on a GPU). ``wp.HashGrid`` counts its cells from 0 modulo its dimensions, so where the points
    span negative coordinates or more cells than the grid holds its thread order is this one in wrapped blocks
    (``Solver.reorder`` follows the grid's own order exactly). Within a cell the given order is kept."""
    pts = np.asarray(points, float)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must be (N, 3), got shape {pts.shape}")
    if not cell > 0:
        raise ValueError(f"cell must be > 0, got {cell}")
    if len(pts) == 0:
        return np.zeros(0, dtype=np.int64)
    c = np.floor(pts / cell).astype(np.int64)
    c -= c.min(axis=0)
    return np.lexsort((c[:, 0], c[:, 1], c[:, 2]))


def fluid_block(lower, upper, dx: float, dim: int, density=None, velocity=None) -> Particles:
    pts = lattice(lower, upper, dx, dim)
    rho = None if density is None else np.asarray(density(pts) if callable(density) else density, float)
    vel = None if velocity is None else np.broadcast_to(np.asarray(velocity, float), pts.shape).copy()
    if rho is not None and rho.ndim == 0:
        rho = np.full(len(pts), float(rho))
    return Particles(pts, np.full(len(pts), FLUID, np.int32), vel, rho)


def wall_shell(inner_lower, inner_upper, dx: float, dim: int, layers: int, open_sides=(), periodic=()) -> Particles:
    """Boundary particles filling ``layers`` cells around the box [inner_lower, inner_upper] (walls on every
    side except those named in open_sides, e.g. ('+y',); axes named in periodic get no walls and are not
    padded)."""
    lo = np.array(inner_lower, float)[:dim]
    hi = np.array(inner_upper, float)[:dim]
    pad_lo, pad_hi = lo.copy(), hi.copy()
    for a in range(dim):
        if a not in periodic:
            pad_lo[a] -= layers * dx
            pad_hi[a] += layers * dx
    pts = lattice(pad_lo, pad_hi, dx, dim)
    keep = np.zeros(len(pts), bool)
    names = "xyz"
    for a in range(dim):
        if a in periodic:
            continue
        below = pts[:, a] < lo[a]
        above = pts[:, a] > hi[a]
        if f"-{names[a]}" not in open_sides:
            keep |= below
        if f"+{names[a]}" not in open_sides:
            keep |= above
    # drop the corner columns that stick into an open side
    for a in range(dim):
        if f"+{names[a]}" in open_sides:
            keep &= pts[:, a] < hi[a]
        if f"-{names[a]}" in open_sides:
            keep &= pts[:, a] > lo[a]
    pts = pts[keep]
    return Particles(pts, np.full(len(pts), WALL, np.int32))


def hydrostatic_density(points: np.ndarray, fluid, gravity: float, surface_height: float) -> np.ndarray:
    """Density at rest under gravity (y up): the inverse of Eq. 5 (``mirror.tait_density``) at the background
    pressure plus rho0 g (surface_height - y)."""
    from .mirror import tait_density

    return tait_density(fluid, fluid.background_pressure + fluid.density * gravity * (surface_height - points[:, 1]))


# unit-radius samples shipped with the package (the droplet case's defaults: 3D and 2D, seed 1), so that the
# README's main job on a fresh machine does not spend ~6 s sampling; the same files WARPSPH_CACHE would hold
PACKAGED_SAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "poisson_disk")


def poisson_disk_ball(center, radius: float, dx: float, dim: int, seed: int = 0) -> np.ndarray:
    """Points filling a disk (2D) or ball (3D) of ``radius`` [m] about ``center`` by Poisson-disk sampling
    (Bridson's algorithm, ``scipy.stats.qmc.PoissonDisk``; the paper's Section 4.5 uses Hinks's): no lattice
    alignment, so the surface has no aliased steps. The number of points is round(V / dx^dim) (mean spacing
    dx); the closest-packed sample is rescaled so that the N points nearest the centre fill the ball exactly.
    Deterministic for a given seed. z = 0 in 2D. Sampling 3.4e4 points in 3D takes about 45 s: with the
    environment variable WARPSPH_CACHE set to a folder, samples are stored there and reused; the droplet case's
    default samples ship with the package (PACKAGED_SAMPLES)."""

    from scipy.stats import qmc

    if dim not in (2, 3):
        raise ValueError(f"dim must be 2 or 3, got {dim}")
    if not (radius > 0 and dx > 0):
        raise ValueError(f"radius and dx must be positive, got {radius}, {dx}")
    volume = np.pi * radius**2 if dim == 2 else 4.0 / 3.0 * np.pi * radius**3
    n = int(round(volume / dx**dim))
    if n < 8:
        raise ValueError(f"a ball of radius {radius:.3g} m holds only {n} particles of spacing {dx:.3g} m")
    cache = os.environ.get("WARPSPH_CACHE")
    name = f"poisson_disk_d{dim}_n{n}_s{seed}.npy"
    cache_file = os.path.join(cache, name) if cache else None
    for stored in (cache_file, os.path.join(PACKAGED_SAMPLES, name)):
        if stored is not None and os.path.exists(stored):  # unit-radius sample about the origin
            unit = np.load(stored)
            out = np.zeros((n, 3))
            out[:, :dim] = unit * radius + np.asarray(center, float)[:dim]
            return out
    side = 2.0 * radius * 1.1  # sample a cube a little larger than the ball, then keep the n nearest points
    # Bridson's maximal sampling with minimum distance r has a number density of about 0.7 / r^2 (2D) and
    # 0.7 / r^3 (3D); aim a little below dx so that the cube holds more than n points within the ball
    r_min = (0.78 if dim == 2 else 0.85) * dx
    engine = qmc.PoissonDisk(dim, radius=r_min / side, seed=seed)
    pts = (engine.fill_space() - 0.5) * side
    dist = np.linalg.norm(pts, axis=1)
    order = np.argsort(dist)
    if len(order) < n or dist[order[n - 1]] > 0.5 * side:
        raise RuntimeError("Poisson-disk sample too sparse for the requested spacing")  # not expected
    keep = pts[order[:n]]
    # rescale so that the n points occupy the ball: their radius R_n ~ the n-th distance
    r_n = 0.5 * (dist[order[n - 1]] + dist[order[n]])
    keep *= radius / r_n
    if cache_file is not None:
        os.makedirs(cache, exist_ok=True)
        tmp = cache_file + ".tmp.npy"
        np.save(tmp, keep / radius)
        os.replace(tmp, cache_file)
    out = np.zeros((n, 3))
    out[:, :dim] = keep + np.asarray(center, float)[:dim]
    return out
