"""Smoothers over vertical node columns in a thin top layer, for the finest AMG level: block Gauss-Seidel on the
host, block Jacobi under Chebyshev on a device.

A substrate mesh refined in depth at its surface (``refine_top``: elements 0.3 um deep under 10 um wide ones, an
aspect of 30-40) couples each node to the nodes above and below it far more strongly than to its lateral
neighbours. Point-block Gauss-Seidel (pyamg's default smoother here) then leaves error that is smooth laterally
but rough in depth, which smoothed aggregation does not coarsen away: CG needs 4 x the iterations (97 against
24 on the droplet mesh). The classical cure for such anisotropy is line relaxation (Trottenberg, Oosterlee &
Schueller 2001, Multigrid, Section 5.1): solve the strongly coupled lines exactly, here each column of the top
``layers`` nodes (dim x layers unknowns) as one block, and the nodes below by point blocks as before, in one
symmetric Gauss-Seidel sweep. Measured on the droplet mesh (228,528 dofs, top element 0.31 um): 97 -> 19 CG
iterations at 1e-6, 24 -> 8 s per solve (docs/verification.md, "An FE mesh that resolves the heated layer").

The sweep is block Gauss-Seidel with the blocks ordered (top columns, then the remaining nodes) on the reordered
matrix, forward then backward, so it is symmetric and the V-cycle stays a valid CG preconditioner; the blocks
are pyamg's own ``amg_core.block_gauss_seidel`` kernels on two BSR sub-matrices.

The device V-cycle (``solid.device_amg``) smooths by Chebyshev on block Jacobi, which is parallel; with the same
columns as its blocks (``column_blocks``: line Jacobi, rho(D^-1 A) estimated as pyamg does for its point blocks) the
finest level relaxes the thin layers as the host does. 3D droplet mesh at dx = 5 um (10 um lateral, top element
0.31 um, 423,405 dofs), CG at 1e-6: 73 iterations with point blocks, 22 with columns of the top 8 node layers
(the rule of ASPECT = 2, docs/performance.md).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

# a top element counts as thin while its depth is below the smallest lateral spacing / ASPECT. 0.5 (twice the
# lateral spacing: the refined top, the patch layers and the first graded ones) rather than 2 (the refined top
# alone): the lateral spacing grows by 1.5 per element outside the patch, so far out even the dx-deep layers are
# thin. Default graded droplet mesh, CG to 1e-6 (docs/performance.md, "Device column smoother"): dx = 5 um on
# Warp cpu 36 -> 25 iterations (8 -> 13 layers), 2.5 um host 57 -> 45 (7 -> 13), 6.25 um host 21 -> 18 (9 -> 12)
ASPECT = 0.5
MAX_LAYERS = 16  # a column holds at most this many node layers (its block dim x 16 unknowns: 48 x 48 in 3D)


def thin_top_layers(axes: tuple[np.ndarray, ...]) -> int:
    """The number of top node layers of a structured box mesh (depth = the last axis, top = its upper end) joined
    by elements thinner than the smallest lateral spacing / ASPECT, at most MAX_LAYERS (a uniform plate would
    otherwise become columns over its whole depth); 0 when fewer than two."""
    depth = np.asarray(axes[-1], float)
    lateral = min(float(np.min(np.diff(a))) for a in axes[:-1])
    spacing = np.diff(depth)[::-1]  # from the top down
    thin = 0
    while thin < min(len(spacing), MAX_LAYERS - 1) and spacing[thin] < lateral / ASPECT:
        thin += 1
    return thin + 1 if thin >= 1 else 0


def column_dofs(shape: tuple[int, ...], dim: int, layers: int) -> tuple[np.ndarray, np.ndarray]:
    """(top, rest): the unknowns of the top ``layers`` node layers of a structured box mesh of ``shape`` nodes
    column by column (a column's nodes top-down in depth order, each node's dim components together), then the
    unknowns of the other nodes in their own order."""
    n_nodes = int(np.prod(shape))
    if not 2 <= layers <= shape[-1]:
        raise ValueError(f"layers must be in [2, {shape[-1]}], got {layers}")
    node = np.arange(n_nodes)
    lateral = node % int(np.prod(shape[:-1]))  # node index = lateral + (x-y size) depth, x fastest
    depth = node // int(np.prod(shape[:-1]))
    top = depth >= shape[-1] - layers
    top_nodes = np.flatnonzero(top)
    top_nodes = top_nodes[np.lexsort((depth[top_nodes], lateral[top_nodes]))]
    comps = np.arange(dim)
    return (top_nodes[:, None] * dim + comps).ravel(), (np.flatnonzero(~top)[:, None] * dim + comps).ravel()


def column_blocks(A, shape: tuple[int, ...], dim: int, layers: int):
    """The line-Jacobi D^-1 of A (``solid.device_amg.BlockJacobi``): the columns of the top ``layers`` node layers
    as blocks of dim x layers unknowns, the other nodes as dim x dim blocks. With it the device's Chebyshev
    smoother relaxes the thin layers' strong vertical coupling exactly, as ColumnSmoother does on the host, but
    every block at once (Jacobi, not Gauss-Seidel: parallel)."""
    from pyamg.util.utils import get_block_diag

    from .device_amg import BlockJacobi

    if A.shape[0] != dim * int(np.prod(shape)):
        raise ValueError(f"matrix of {A.shape[0]} rows for a mesh of {int(np.prod(shape))} nodes x {dim}")
    csr = sp.csr_matrix(A)
    groups = []
    for dofs, size in zip(column_dofs(shape, dim, layers), (dim * layers, dim)):
        sub = csr[dofs][:, dofs].tocoo()
        keep = sub.row // size == sub.col // size  # the diagonal blocks only: a BSR of the whole sub-matrix would
        diagonal = sp.coo_matrix((sub.data[keep], (sub.row[keep], sub.col[keep])), shape=sub.shape)  # store every
        blocks = sp.bsr_matrix(diagonal.tocsr(), blocksize=(size, size))  # lateral neighbour block dense (x 4)
        # the blocks are diagonal blocks of an SPD matrix: a batched LAPACK inverse, not pyamg's SVD pseudo-inverse
        # of each (inv_flag; the same blocks to 2e-14, column_blocks 3.2 -> 2.8 s at dx = 2.5 um on 2 cores)
        groups.append((dofs, np.linalg.inv(get_block_diag(blocks, blocksize=size, inv_flag=False))))
    return BlockJacobi(tuple(groups))


class ColumnSmoother:
    """Symmetric block Gauss-Seidel: columns of the top ``layers`` node layers as blocks of dim x layers unknowns,
    then the other nodes as dim x dim blocks. Called as a pyamg smoother, ``smoother(A, x, b)`` (x updated in
    place; ``A`` is the level's matrix this was built from)."""

    def __init__(self, A, shape: tuple[int, ...], dim: int, layers: int):
        from pyamg.util.utils import get_block_diag

        n_nodes = int(np.prod(shape))
        if A.shape[0] != dim * n_nodes:
            raise ValueError(f"matrix of {A.shape[0]} rows for a mesh of {n_nodes} nodes x {dim}")
        self.top, self.rest = column_dofs(shape, dim, layers)
        csr = sp.csr_matrix(A)
        A_top = csr[self.top][:, self.top]
        A_rest = csr[self.rest][:, self.rest]
        self.A_top_rest = csr[self.top][:, self.rest].tocsr()
        self.A_rest_top = csr[self.rest][:, self.top].tocsr()
        self.column = dim * layers
        self.point = dim
        self.blocks_top = sp.bsr_matrix(A_top, blocksize=(self.column, self.column))
        self.blocks_rest = sp.bsr_matrix(A_rest, blocksize=(dim, dim))
        self.dinv_top = np.ravel(get_block_diag(self.blocks_top, blocksize=self.column, inv_flag=True))
        self.dinv_rest = np.ravel(get_block_diag(self.blocks_rest, blocksize=dim, inv_flag=True))
        self.n_top = len(self.top) // self.column
        self.n_rest = len(self.rest) // dim
        self.layers = layers

    @staticmethod
    def _sweep(blocks, dinv, x, b, n, size, forward: bool):
        from pyamg import amg_core

        start, stop, step = (0, n, 1) if forward else (n - 1, -1, -1)
        amg_core.block_gauss_seidel(blocks.indptr, blocks.indices, np.ravel(blocks.data), x, b, dinv, start, stop,
                                    step, size)

    def __call__(self, A, x, b):
        x_top, x_rest = x[self.top], x[self.rest]
        b = np.ravel(b)
        b_top, b_rest = b[self.top], b[self.rest]
        # forward: the columns, then the other nodes; backward: the reverse
        self._sweep(self.blocks_top, self.dinv_top, x_top, b_top - self.A_top_rest @ x_rest, self.n_top,
                    self.column, True)
        r_rest = b_rest - self.A_rest_top @ x_top
        self._sweep(self.blocks_rest, self.dinv_rest, x_rest, r_rest, self.n_rest, self.point, True)
        self._sweep(self.blocks_rest, self.dinv_rest, x_rest, r_rest, self.n_rest, self.point, False)
        self._sweep(self.blocks_top, self.dinv_top, x_top, b_top - self.A_top_rest @ x_rest, self.n_top,
                    self.column, False)
        x[self.top] = x_top
        x[self.rest] = x_rest
