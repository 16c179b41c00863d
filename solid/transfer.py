"""Loads from a regular particle lattice onto the nodes of a structured FE mesh that need not coincide with it
(paper Sections 4.1 and 4.4, with the FE mesh freed from the SPH lattice). SI units.

Two sparse matrices, built once per geometry, so that each output time costs two sparse products:

* forces: a particle force F_p acting at x_p is a point load; its consistent nodal forces are the element's
  shape functions at x_p, f_a = sum_p N_a(x_p) F_p. The multilinear shape functions form a partition of unity
  (sum_a N_a = 1) and reproduce linear functions (sum_a N_a(x) x_a = x), so the total force sum_a f_a = sum_p F_p
  and the total moment sum_a x_a x f_a = sum_p x_p x F_p are conserved exactly (to round-off).
* temperature rise: the particles carry T - T0 on the lattice x = origin + dx k; its multilinear interpolant is
  evaluated at every FE node inside the lattice's box (linear fields are reproduced exactly there); nodes
  outside get no rise, the insulated far field's value.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .mesh import Mesh


def _cells(axes, points):
    """Per axis: the interval index i (a[i] <= p <= a[i + 1]) and the fraction (p - a[i]) / (a[i + 1] - a[i])."""
    idx, frac = [], []
    for a, p in zip(axes, points.T):
        i = np.clip(np.searchsorted(a, p, side="right") - 1, 0, len(a) - 2)
        idx.append(i)
        frac.append(np.clip((p - a[i]) / (a[i + 1] - a[i]), 0.0, 1.0))
    return idx, frac


def _multilinear(shape, idx, frac, n_rows, rows, n_cols) -> sp.csr_matrix:
    """Sparse (n_rows, n_cols) matrix whose row rows[q] holds the 2^dim multilinear weights of the structured
    grid of ``shape`` (x fastest) at cell idx, fraction frac; duplicate (row, column) entries are summed."""
    dim = len(shape)
    r, c, w = [], [], []
    for corner in itertools.product((0, 1), repeat=dim):
        weight = np.ones(len(rows))
        col = np.zeros(len(rows), np.int64)
        stride = 1
        for a in range(dim):
            weight = weight * (frac[a] if corner[a] else 1.0 - frac[a])
            col += (idx[a] + corner[a]) * stride
            stride *= shape[a]
        r.append(rows)
        c.append(col)
        w.append(weight)
    m = sp.coo_matrix((np.concatenate(w), (np.concatenate(r), np.concatenate(c))), shape=(n_rows, n_cols)).tocsr()
    m.eliminate_zeros()
    return m


def shape_function_matrix(mesh: Mesh, points: np.ndarray) -> sp.csr_matrix:
    """(P, N) matrix of the FE shape functions N_a(x_p) of a structured box mesh (``box_mesh``) at points (P, dim)
    [m] inside it: row p holds the 2^dim multilinear weights of the element containing x_p (on an element face,
    either neighbour gives the same values)."""
    if mesh.axes is None:
        raise ValueError("the transfer needs a structured mesh (box_mesh)")
    points = np.asarray(points, float)
    if points.ndim != 2 or points.shape[1] != mesh.dim:
        raise ValueError(f"points must have shape (P, {mesh.dim}), got {points.shape}")
    lo = np.array([a[0] for a in mesh.axes])
    hi = np.array([a[-1] for a in mesh.axes])
    tol = 1e-9 * float(np.max(hi - lo))
    outside = np.any((points < lo - tol) | (points > hi + tol), axis=1)
    if np.any(outside):
        raise ValueError(f"{int(outside.sum())} particle(s) lie outside the FE mesh, e.g. at {points[outside][0]} m")
    idx, frac = _cells(mesh.axes, points)
    return _multilinear(mesh.shape, idx, frac, len(points), np.arange(len(points)), mesh.n_nodes)


@dataclass(frozen=True)
class Lattice:
    """A complete box lattice of particles: point k (per-axis integer index, x fastest) sits at origin + dx k;
    ``order[k]`` is the particle number of lattice point k in the caller's particle array."""

    origin: np.ndarray
    dx: float
    shape: tuple[int, ...]
    order: np.ndarray

    @property
    def axes(self) -> tuple[np.ndarray, ...]:
        return tuple(o + self.dx * np.arange(n) for o, n in zip(self.origin, self.shape))


def lattice_of(positions: np.ndarray, dx: float, rtol: float = 1e-6) -> Lattice:
    """The box lattice of spacing dx [m] that the particle positions (P, dim) [m] fill exactly (every lattice
    point of their bounding box present once, each within rtol dx of it)."""
    positions = np.asarray(positions, float)
    if not dx > 0:
        raise ValueError(f"dx must be positive, got {dx}")
    if positions.ndim != 2 or len(positions) < 2:
        raise ValueError("the lattice needs at least 2 particle positions (P, dim)")
    origin = positions.min(axis=0)
    k_real = (positions - origin) / dx
    k = np.rint(k_real).astype(np.int64)
    if np.abs(k_real - k).max() > rtol:
        raise ValueError(f"the particles are not on a lattice of spacing dx = {dx:.4g} m "
                         f"(up to {np.abs(k_real - k).max():.3g} dx off)")
    shape = tuple(int(n) for n in k.max(axis=0) + 1)
    if np.prod(shape) != len(positions):
        raise ValueError(f"the particles do not fill their bounding box lattice {shape} exactly "
                         f"({len(positions)} particles for {int(np.prod(shape))} lattice points)")
    flat = np.ravel_multi_index(tuple(k[:, a] for a in range(k.shape[1])[::-1]), shape[::-1])
    order = np.full(len(positions), -1, np.int64)
    order[flat] = np.arange(len(positions))
    if np.any(order < 0):
        raise ValueError("two particles sit on the same lattice point")
    return Lattice(origin, float(dx), shape, order)


def lattice_interpolation_matrix(lattice: Lattice, points: np.ndarray) -> sp.csr_matrix:
    """(Q, P) matrix of the multilinear interpolation from the particle values (in the caller's particle order)
    to points (Q, dim) [m]; points outside the lattice's box get an all-zero row."""
    points = np.asarray(points, float)
    axes = lattice.axes
    lo = np.array([a[0] for a in axes])
    hi = np.array([a[-1] for a in axes])
    tol = 1e-9 * lattice.dx
    inside = np.flatnonzero(np.all((points >= lo - tol) & (points <= hi + tol), axis=1))
    n = len(lattice.order)
    if len(inside) == 0:
        return sp.csr_matrix((len(points), n))
    idx, frac = _cells(axes, points[inside])
    on_lattice = _multilinear(lattice.shape, idx, frac, len(points), inside, n)
    # columns: lattice point number -> particle number
    perm = sp.csr_matrix((np.ones(n), (np.arange(n), lattice.order)), shape=(n, n))
    return (on_lattice @ perm).tocsr()


@dataclass(frozen=True)
class ParticleTransfer:
    """Particle loads to FE nodal loads, for one geometry.

    force: (N, P) sparse, nodal force (N, dim) [N] = force @ particle force (P, dim) [N];
    temperature: (N, P) sparse, nodal temperature rise (N,) [K] = temperature @ particle rise (P,) [K].
    """

    force: sp.csr_matrix
    temperature: sp.csr_matrix

    @property
    def loaded_nodes(self) -> np.ndarray:
        """Nodes that receive a force or a temperature rise from some particle (sorted)."""
        rows = (abs(self.force).sum(axis=1).A1 > 0) | (abs(self.temperature).sum(axis=1).A1 > 0)
        return np.flatnonzero(rows)

    def nodal_forces(self, particle_forces: np.ndarray) -> np.ndarray:
        return self.force @ np.asarray(particle_forces, float)

    def nodal_temperature_rise(self, particle_rise: np.ndarray) -> np.ndarray:
        return self.temperature @ np.asarray(particle_rise, float)


def particle_transfer(mesh: Mesh, positions: np.ndarray, dx: float) -> ParticleTransfer:
    """Transfer from solid particles on a box lattice of spacing dx (positions (P, dim) [m]) to the nodes of a
    structured mesh covering them: forces by the shape functions at the particles (force and moment exact),
    temperature rise by multilinear interpolation on the lattice (zero at nodes outside it)."""
    positions = np.asarray(positions, float)
    force = shape_function_matrix(mesh, positions).T.tocsr()
    temperature = lattice_interpolation_matrix(lattice_of(positions, dx), mesh.nodes)
    return ParticleTransfer(force, temperature)


def tied_transfer(n_nodes: int, node_index: np.ndarray) -> ParticleTransfer:
    """The transfer of particles that sit on FE nodes (particle p on node node_index[p]): both matrices the
    0/1 selection, the loads copied to their nodes."""
    node_index = np.asarray(node_index, np.int64)
    if len(np.unique(node_index)) != len(node_index):
        raise ValueError("two solid particles map onto the same FE node")
    if node_index.size and (node_index.min() < 0 or node_index.max() >= n_nodes):
        raise ValueError("node_index names a node that is not in the mesh")
    m = sp.csr_matrix((np.ones(len(node_index)), (node_index, np.arange(len(node_index)))),
                      shape=(n_nodes, len(node_index)))
    return ParticleTransfer(m, m)
