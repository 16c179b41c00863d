"""Structured meshes of a box: 4-node quadrilaterals (2D) and 8-node hexahedra (3D), SI units (metres).

Node numbering is lexicographic with x fastest: node (i, j[, k]) has index i + nx (j + ny k). Element corner
order follows the usual isoparametric convention (counter-clockwise bottom face, then top face).

Axes may be graded (:func:`graded_axis`): spacing exactly dx in a fine zone, where the SPH solid particles sit
on the nodes, growing geometrically away from it, so that a large substrate stays affordable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def graded_axis(lower: float, upper: float, dx: float, fine: tuple[float, float] | None = None,
                growth: float = 1.2, max_spacing: float | None = None) -> np.ndarray:
    """Node coordinates on [lower, upper]: uniform spacing dx on the fine zone [fine[0], fine[1]] (whole axis
    when fine is None), then spacings growing by ``growth`` per element towards each end. The fine zone's nodes
    are exactly fine[0] + k dx. The outermost element is adjusted to end at the box face; with max_spacing,
    once the spacing reaches it the rest of the way is split into equal elements no longer than max_spacing
    (so that an aspect-ratio cap holds strictly)."""
    if not upper > lower:
        raise ValueError(f"axis upper {upper} must exceed lower {lower}")
    if not dx > 0:
        raise ValueError(f"dx must be positive, got {dx}")
    if not growth >= 1.0:
        raise ValueError(f"growth must be >= 1, got {growth}")
    if fine is None:
        n = int(round((upper - lower) / dx))
        if n < 1 or abs(n * dx - (upper - lower)) > 1e-9 * (upper - lower):
            raise ValueError(f"axis length {upper - lower} is not a multiple of dx = {dx}")
        return lower + dx * np.arange(n + 1)
    f0, f1 = fine
    if not (lower <= f0 < f1 <= upper):
        raise ValueError(f"fine zone {fine} must lie inside [{lower}, {upper}]")
    n = int(round((f1 - f0) / dx))
    if abs(n * dx - (f1 - f0)) > 1e-9 * max(f1 - f0, dx):
        raise ValueError(f"fine zone length {f1 - f0} is not a multiple of dx = {dx}")
    core = f0 + dx * np.arange(n + 1)
    cap = max_spacing or np.inf

    def grow(start, end, direction):
        pts, h, x = [], dx, start
        while True:
            h = min(h * growth, cap)
            if h == cap:  # capped: the rest in equal elements no longer than max_spacing
                n = int(np.ceil(abs(end - x) / cap - 1e-9))
                return pts + list(x + (end - x) * np.arange(1, n + 1) / n)
            nxt = x + direction * h
            if (nxt - end) * direction >= -0.5 * h:  # close enough: end exactly at the face
                pts.append(end)
                return pts
            pts.append(nxt)
            x = nxt

    left = grow(f0, lower, -1.0)[::-1] if f0 > lower else []
    right = grow(f1, upper, 1.0) if f1 < upper else []
    return np.concatenate([left, core, right])


def refine_top(axis: np.ndarray, spacing: float, growth: float = 1.5) -> np.ndarray:
    """The ascending node coordinates ``axis`` with its upper end refined: elements of ``spacing`` at the top,
    growing by ``growth`` per element downwards until the next would reach the axis's own top spacing; below, the
    axis's nodes at least a quarter of that spacing further down are kept as they were. For a substrate whose
    heated layer (sqrt(alpha t)) is thinner than the particle spacing: the thermal stress at the surface of
    linear elements falls short of E alpha dT / (1 - nu) in proportion to the top element's depth over the
    layer's (first order: docs/verification.md, resolution study)."""
    axis = np.asarray(axis, float)
    top_spacing = axis[-1] - axis[-2]
    if not 0 < spacing <= top_spacing:
        raise ValueError(f"surface spacing must lie in (0, {top_spacing:g}] (the axis's top spacing), got {spacing}")
    if not growth > 1.0:
        raise ValueError(f"growth must be > 1 for a refined top, got {growth}")
    z, h, pts = axis[-1], spacing, []
    while h * growth < top_spacing:
        z -= h
        pts.append(z)
        h *= growth
    kept = axis[axis < z - 0.25 * top_spacing] if pts else axis[:-1]
    return np.concatenate([kept, pts[::-1], [axis[-1]]])


@dataclass(frozen=True)
class Mesh:
    """nodes (N, dim) [m]; elements (E, 4) quads or (E, 8) hexes; shape = nodes per axis (structured meshes),
    or None for meshes read from a file."""

    nodes: np.ndarray
    elements: np.ndarray
    shape: tuple[int, ...] | None = None
    axes: tuple[np.ndarray, ...] | None = None

    @property
    def dim(self) -> int:
        return self.nodes.shape[1]

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    def face_nodes(self, face: str) -> np.ndarray:
        """Node indices on a box face '-x', '+x', '-y', '+y', '-z', '+z' (structured meshes)."""
        axis, side = _face(face, self.dim)
        if self.shape is None:
            coord = self.nodes[:, axis]
            target = coord.min() if side == 0 else coord.max()
            return np.flatnonzero(np.abs(coord - target) <= 1e-12 * max(1.0, abs(target)) + 1e-15)
        idx = np.arange(self.n_nodes).reshape(self.shape[::-1])  # [k][j][i]
        sl = [slice(None)] * self.dim
        sl[self.dim - 1 - axis] = 0 if side == 0 else -1
        return idx[tuple(sl)].ravel()

    def face_elements(self, face: str) -> tuple[np.ndarray, np.ndarray]:
        """(element indices, their local corner numbers on that face) for a structured box face; the corners
        are ordered so that the face's outward normal follows from them (2D: edge from corner 0 to 1 has the
        outward normal on its right; 3D: counter-clockwise seen from outside)."""
        axis, side = _face(face, self.dim)
        on_face = np.isin(self.elements, self.face_nodes(face))
        if self.dim == 2:
            local = {("x", 0): [3, 0], ("x", 1): [1, 2], ("y", 0): [0, 1], ("y", 1): [2, 3]}
        else:
            local = {("x", 0): [0, 4, 7, 3], ("x", 1): [1, 2, 6, 5], ("y", 0): [0, 1, 5, 4],
                     ("y", 1): [3, 7, 6, 2], ("z", 0): [0, 3, 2, 1], ("z", 1): [4, 5, 6, 7]}
        corners = np.array(local[("xyz"[axis], side)])
        elems = np.flatnonzero(on_face[:, corners].all(axis=1))
        return elems, corners


def _face(face: str, dim: int) -> tuple[int, int]:
    if len(face) != 2 or face[0] not in "+-" or face[1] not in "xyz"[:dim]:
        raise ValueError(f"face must be one of {[s + a for a in 'xyz'[:dim] for s in '-+']}, got {face!r}")
    return "xyz".index(face[1]), 0 if face[0] == "-" else 1


def box_mesh(*axes: np.ndarray) -> Mesh:
    """Structured mesh from node coordinates per axis (2 axes: quads, 3 axes: hexes)."""
    axes = tuple(np.asarray(a, float) for a in axes)
    dim = len(axes)
    if dim not in (2, 3):
        raise ValueError("box_mesh takes 2 or 3 axes")
    for a in axes:
        if a.ndim != 1 or len(a) < 2 or np.any(np.diff(a) <= 0):
            raise ValueError("each axis needs at least 2 strictly increasing node coordinates")
    shape = tuple(len(a) for a in axes)
    grids = np.meshgrid(*axes[::-1], indexing="ij")[::-1]  # x fastest
    nodes = np.stack([g.ravel() for g in grids], axis=1)
    nx, ny = shape[0], shape[1]
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="xy")
    if dim == 2:
        n0 = (i + nx * j).ravel()
        elements = np.stack([n0, n0 + 1, n0 + 1 + nx, n0 + nx], axis=1)
    else:
        nz = shape[2]
        k, j, i = np.meshgrid(np.arange(nz - 1), np.arange(ny - 1), np.arange(nx - 1), indexing="ij")
        n0 = (i + nx * (j + ny * k)).ravel()
        lay = nx * ny
        elements = np.stack([n0, n0 + 1, n0 + 1 + nx, n0 + nx,
                             n0 + lay, n0 + 1 + lay, n0 + 1 + nx + lay, n0 + nx + lay], axis=1)
    return Mesh(nodes, elements.astype(np.int64), shape, axes)


def read_mesh(path) -> Mesh:
    """A quad or hex mesh from any format meshio reads (first 'quad' or 'hexahedron' block)."""
    import meshio

    m = meshio.read(path)
    for block in m.cells:
        if block.type in ("quad", "hexahedron"):
            dim = 2 if block.type == "quad" else 3
            return Mesh(np.asarray(m.points[:, :dim], float), np.asarray(block.data, np.int64))
    raise ValueError(f"{path}: no quad or hexahedron cells found")
