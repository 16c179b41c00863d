"""AMG-preconditioned conjugate gradients on a Warp device (``cuda`` or ``cpu``), float64.

The smoothed-aggregation hierarchy is built once on the host by pyamg (rigid-body near-nullspace) and copied to
the device: the level operators A_l, prolongators P_l, restrictions R_l = P_l^T (CSR), the inverted diagonal
blocks D_l^-1 of each A_l (pyamg's node blocks with the spectral radius rho_l of D_l^-1 A_l that pyamg estimated;
on the finest level of a substrate with smoother 'columns', the node columns of its thin top layers as blocks,
``solid.column_smoother.column_blocks``, with rho estimated the same way), and the pseudo-inverse of the coarsest
operator (dense). One preconditioner application is the V-cycle of
``pyamg.MultilevelSolver.aspreconditioner(cycle='V')`` step for step (Briggs, Henson & McCormick, *A Multigrid
Tutorial*, 2000, Sec. 3):

    x = S(A_l, 0, b);  r = b - A_l x;  x += P_l V_{l+1}(R_l r);  x = S(A_l, x, b)

with S the block-Jacobi-preconditioned Chebyshev smoother of degree k on [lower rho_l, 1.1 rho_l] (Adams, Brezina,
Hu & Tuminaro, J. Comput. Phys. 188, 2003, "Parallel multigrid smoothing: polynomial versus Gauss-Seidel"; the
three-term recurrence of Saad 2003, Alg. 12.1): parallel like Jacobi, close to Gauss-Seidel per sweep.
``chebyshev_smoother`` is its host (NumPy) mirror, installed in the pyamg hierarchy by ``use_chebyshev``, so the
host solve of the same hierarchy is the reference for the device one.

and the outer iteration is preconditioned CG (Saad, *Iterative Methods for Sparse Linear Systems*, 2003,
Alg. 9.1) stopping at ||b - A x|| <= tol ||b||, with the true residual recomputed every 8 iterations as
``pyamg.krylov.cg`` does. So the host (pyamg) and device solves of the same hierarchy take the same iterations
to round-off (tests/test_device_amg.py checks it on the CPU; tools/bench_solid.py on a GPU).

Everything is float64: CG on an operator with a condition number ~1e8 (graded meshes, stiff ceramics) needs it,
and the answer must equal the host's to the solver tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np
import scipy.sparse as sp
import warp as wp

DOT_CHUNK = 256  # entries per thread in the reductions


@wp.kernel(enable_backward=False)
def _spmv(indptr: wp.array(dtype=wp.int32), indices: wp.array(dtype=wp.int32), data: wp.array(dtype=wp.float64),
          x: wp.array(dtype=wp.float64), y: wp.array(dtype=wp.float64)):
    """y = A x (one thread per row)."""
    i = wp.tid()
    s = wp.float64(0.0)
    for k in range(indptr[i], indptr[i + 1]):
        s += data[k] * x[indices[k]]
    y[i] = s


@wp.kernel(enable_backward=False)
def _spmv_add(indptr: wp.array(dtype=wp.int32), indices: wp.array(dtype=wp.int32), data: wp.array(dtype=wp.float64),
              x: wp.array(dtype=wp.float64), y: wp.array(dtype=wp.float64)):
    """y += A x (coarse-grid correction x += P e)."""
    i = wp.tid()
    s = wp.float64(0.0)
    for k in range(indptr[i], indptr[i + 1]):
        s += data[k] * x[indices[k]]
    y[i] = y[i] + s


@wp.kernel(enable_backward=False)
def _residual(indptr: wp.array(dtype=wp.int32), indices: wp.array(dtype=wp.int32), data: wp.array(dtype=wp.float64),
              x: wp.array(dtype=wp.float64), b: wp.array(dtype=wp.float64), r: wp.array(dtype=wp.float64)):
    """r = b - A x."""
    i = wp.tid()
    s = wp.float64(0.0)
    for k in range(indptr[i], indptr[i + 1]):
        s += data[k] * x[indices[k]]
    r[i] = b[i] - s


@wp.kernel(enable_backward=False)
def _spmv_sub(indptr: wp.array(dtype=wp.int32), indices: wp.array(dtype=wp.int32), data: wp.array(dtype=wp.float64),
              x: wp.array(dtype=wp.float64), r: wp.array(dtype=wp.float64)):
    """r -= A x."""
    i = wp.tid()
    s = wp.float64(0.0)
    for k in range(indptr[i], indptr[i + 1]):
        s += data[k] * x[indices[k]]
    r[i] = r[i] - s


@wp.kernel(enable_backward=False)
def _chebyshev_step(dofs: wp.array(dtype=wp.int32), dinv: wp.array(dtype=wp.float64), r: wp.array(dtype=wp.float64),
                    c_old: wp.float64, c_new: wp.float64, bs: int, d: wp.array(dtype=wp.float64),
                    x: wp.array(dtype=wp.float64)):
    """d = c_old d + c_new D^-1 r, x += d over one group of diagonal blocks (bs x bs, row-major in dinv; block k
    holds the unknowns dofs[k bs : (k + 1) bs]); one row of a block per thread."""
    t = wp.tid()
    base = (t // bs) * bs
    s = wp.float64(0.0)
    for c in range(bs):
        s += dinv[t * bs + c] * r[dofs[base + c]]
    i = dofs[t]
    step = c_old * d[i] + c_new * s
    d[i] = step
    x[i] = x[i] + step


@wp.kernel(enable_backward=False)
def _dense_mv(a: wp.array(dtype=wp.float64), n: int, x: wp.array(dtype=wp.float64), y: wp.array(dtype=wp.float64)):
    """y = A x, A dense n x n row-major (the coarsest level's pseudo-inverse)."""
    i = wp.tid()
    s = wp.float64(0.0)
    for k in range(n):
        s += a[i * n + k] * x[k]
    y[i] = s


@wp.kernel(enable_backward=False)
def _dots(a: wp.array(dtype=wp.float64), b: wp.array(dtype=wp.float64), c: wp.array(dtype=wp.float64), n: int,
          out: wp.array(dtype=wp.float64)):
    """out[0] += a.b and out[1] += c.c over this thread's chunk of DOT_CHUNK entries."""
    t = wp.tid()
    start = t * DOT_CHUNK
    end = wp.min(start + DOT_CHUNK, n)
    s0 = wp.float64(0.0)
    s1 = wp.float64(0.0)
    for k in range(start, end):
        s0 += a[k] * b[k]
        s1 += c[k] * c[k]
    wp.atomic_add(out, 0, s0)
    wp.atomic_add(out, 1, s1)


@wp.kernel(enable_backward=False)
def _update_xr(alpha: wp.float64, p: wp.array(dtype=wp.float64), ap: wp.array(dtype=wp.float64),
               x: wp.array(dtype=wp.float64), r: wp.array(dtype=wp.float64)):
    """CG steps 4-5: x += alpha p, r -= alpha A p."""
    i = wp.tid()
    x[i] = x[i] + alpha * p[i]
    r[i] = r[i] - alpha * ap[i]


@wp.kernel(enable_backward=False)
def _update_x(alpha: wp.float64, p: wp.array(dtype=wp.float64), x: wp.array(dtype=wp.float64)):
    i = wp.tid()
    x[i] = x[i] + alpha * p[i]


@wp.kernel(enable_backward=False)
def _update_p(beta: wp.float64, z: wp.array(dtype=wp.float64), p: wp.array(dtype=wp.float64)):
    """CG steps 7-8: p = z + beta p."""
    i = wp.tid()
    p[i] = z[i] + beta * p[i]


@dataclass(frozen=True)
class DeviceCSR:
    """A CSR matrix on a Warp device (int32 indices, float64 values)."""

    indptr: wp.array
    indices: wp.array
    data: wp.array
    shape: tuple[int, int]

    @staticmethod
    def from_scipy(m, device) -> "DeviceCSR":
        m = sp.csr_matrix(m)
        m.sum_duplicates()
        if m.nnz >= 2**31:
            raise ValueError(f"a device CSR matrix holds at most 2^31 - 1 entries, this one {m.nnz}")
        return DeviceCSR(wp.array(m.indptr.astype(np.int32), dtype=wp.int32, device=device),
                         wp.array(m.indices.astype(np.int32), dtype=wp.int32, device=device),
                         wp.array(m.data.astype(np.float64), dtype=wp.float64, device=device), m.shape)

    @property
    def nbytes(self) -> int:
        return self.indptr.capacity + self.indices.capacity + self.data.capacity

    def inputs(self):
        return [self.indptr, self.indices, self.data]


CHEBYSHEV_UPPER = 1.1  # upper end of the smoothing interval, times the estimated rho(D^-1 A)


def chebyshev_coefficients(rho: float, lower: float, degree: int) -> list[tuple[float, float]]:
    """(c_old, c_new) of each step d_k = c_old d_{k-1} + c_new D^-1 r_k, x += d_k, of the Chebyshev iteration on
    [lower rho, 1.1 rho] (Saad 2003, Alg. 12.1: theta, delta the interval's centre and half-width)."""
    a, b = lower * rho, CHEBYSHEV_UPPER * rho
    theta, delta = 0.5 * (b + a), 0.5 * (b - a)
    sigma = theta / delta
    coeffs = [(0.0, 1.0 / theta)]
    r_old = 1.0 / sigma
    for _ in range(degree - 1):
        r_new = 1.0 / (2.0 * sigma - r_old)
        coeffs.append((r_new * r_old, 2.0 * r_new / delta))
        r_old = r_new
    return coeffs


@dataclass(frozen=True)
class BlockJacobi:
    """D^-1 of a level's matrix as inverted diagonal blocks, in groups of one block size: ``groups`` = ((dofs, inv),
    ...), ``dofs`` (m,) the unknowns of the group's blocks in order (block k: dofs[k bs : (k + 1) bs]), ``inv``
    (m / bs, bs, bs). pyamg's block Jacobi is one group of node blocks over all unknowns (``point``); the line
    blocks of ``solid.column_smoother.column_blocks`` are a group of columns and one of the remaining nodes."""

    groups: tuple

    def __post_init__(self):
        sizes = [len(dofs) for dofs, _ in self.groups]
        covered = np.concatenate([np.asarray(dofs) for dofs, _ in self.groups])
        if covered.min() < 0 or np.any(np.bincount(covered, minlength=len(covered)) != 1):
            raise ValueError("the block groups must cover every unknown exactly once")
        for (dofs, inv), n in zip(self.groups, sizes):
            if inv.ndim != 3 or inv.shape[1] != inv.shape[2] or inv.shape[0] * inv.shape[1] != n:
                raise ValueError(f"a group of {n} unknowns needs inverses of shape (n / bs, bs, bs), got {inv.shape}")
            if n * inv.shape[1] >= 2**31:
                raise ValueError("a block group too large for the device kernel's int32 indices")

    @staticmethod
    def point(Dinv: np.ndarray) -> "BlockJacobi":
        Dinv = np.asarray(Dinv)
        return BlockJacobi(((np.arange(Dinv.shape[0] * Dinv.shape[1]), Dinv),))

    def apply(self, r: np.ndarray) -> np.ndarray:
        """D^-1 r."""
        z = np.empty_like(r)
        for dofs, inv in self.groups:
            z[dofs] = np.einsum("nij,nj->ni", inv, r[dofs].reshape(-1, inv.shape[1])).ravel()
        return z


def chebyshev_smoother(A, x, b, blocks: BlockJacobi, rho, lower, degree):
    """Host mirror of the device smoother, in the signature of a pyamg smoother (x updated in place):
    ``degree`` steps of the block-Jacobi-preconditioned Chebyshev iteration for A x = b, rho = rho(D^-1 A)."""
    r = b - A @ x
    d = np.zeros_like(x)
    for k, (c_old, c_new) in enumerate(chebyshev_coefficients(rho, lower, degree)):
        if k:
            r -= A @ d
        d = c_old * d + c_new * blocks.apply(r)
        x += d


def use_chebyshev(ml, degree: int, lower: float):
    """Replace the smoothers of a pyamg hierarchy built with ('block_jacobi', {'omega': 1.0}) (whose damping is
    then 1 / rho(D^-1 A), pyamg's estimate) by the Chebyshev smoother on the same D^-1 and rho."""
    for lvl in ml.levels[:-1]:
        kw = lvl.presmoother.keywords
        lvl.presmoother = lvl.postsmoother = partial(chebyshev_smoother, blocks=BlockJacobi.point(kw["Dinv"]),
                                                     rho=1.0 / kw["omega"], lower=lower, degree=degree)


def spectral_radius(A, blocks: BlockJacobi, seed: int) -> float:
    """rho(D^-1 A) as pyamg estimates it for its own block Jacobi (Arnoldi, ``approximate_spectral_radius``), from
    a start vector of a fixed seed (the same hierarchy in every process)."""
    from pyamg.util.linalg import approximate_spectral_radius
    from scipy.sparse.linalg import LinearOperator

    op = LinearOperator(A.shape, matvec=lambda v: blocks.apply(A @ np.ravel(v)), dtype=np.float64)
    start = np.random.default_rng(seed).random((A.shape[0], 1))
    return float(approximate_spectral_radius(op, symmetric=False, initial_guess=start))


def smoother_settings(smoother) -> tuple[BlockJacobi, float, float, int]:
    """(blocks, rho, lower, degree) of a Chebyshev smoother installed by use_chebyshev (or on column blocks)."""
    kw = getattr(smoother, "keywords", None)
    if getattr(smoother, "func", None) is not chebyshev_smoother:
        raise ValueError("the device V-cycle needs Chebyshev smoothers on every level (use_chebyshev, or "
                         "chebyshev_smoother on column blocks)")
    return kw["blocks"], float(kw["rho"]), float(kw["lower"]), int(kw["degree"])


@dataclass(frozen=True)
class _Level:
    A: DeviceCSR
    P: DeviceCSR
    R: DeviceCSR
    blocks: tuple  # ((dofs, dinv, bs), ...): each group's unknowns (int32), row-major inverted blocks, block size
    coefficients: tuple  # ((c_old, c_new), ...) of the Chebyshev steps
    x: wp.array  # work vectors of this level's size
    b: wp.array
    r: wp.array
    d: wp.array


class DeviceAMG:
    """The V-cycle of a pyamg MultilevelSolver (smoothers from use_chebyshev, pinv coarse solve) on a Warp
    device."""

    def __init__(self, ml, device):
        self.device = wp.get_device(device)
        self.levels: list[_Level] = []
        for lvl in ml.levels[:-1]:
            blocks, rho, lower, degree = smoother_settings(lvl.presmoother)
            if lvl.postsmoother is not lvl.presmoother:
                raise ValueError("the device V-cycle needs the same pre- and post-smoother")
            n = lvl.A.shape[0]
            vec = [wp.zeros(n, dtype=wp.float64, device=self.device) for _ in range(4)]
            self.levels.append(_Level(DeviceCSR.from_scipy(lvl.A, self.device), DeviceCSR.from_scipy(lvl.P, self.device),
                                      DeviceCSR.from_scipy(lvl.R, self.device),
                                      tuple((wp.array(np.asarray(dofs, np.int32), dtype=wp.int32, device=self.device),
                                             wp.array(np.ravel(inv).astype(np.float64), dtype=wp.float64,
                                                      device=self.device), int(inv.shape[1]))
                                            for dofs, inv in blocks.groups),
                                      tuple(chebyshev_coefficients(rho, lower, degree)), *vec))
        coarse = ml.levels[-1].A
        self.n_coarse = coarse.shape[0]
        pinv = np.linalg.pinv(coarse.toarray())
        self.coarse_pinv = wp.array(pinv.reshape(-1), dtype=wp.float64, device=self.device)
        self.coarse_x = wp.zeros(self.n_coarse, dtype=wp.float64, device=self.device)
        self.coarse_b = wp.zeros(self.n_coarse, dtype=wp.float64, device=self.device)
        self.A = self.levels[0].A if self.levels else DeviceCSR.from_scipy(coarse, self.device)
        self.n = self.A.shape[0]

    @property
    def nbytes(self) -> int:
        total = self.coarse_pinv.capacity
        for lv in self.levels:
            total += lv.A.nbytes + lv.P.nbytes + lv.R.nbytes + 4 * lv.x.capacity
            total += sum(dofs.capacity + dinv.capacity for dofs, dinv, _ in lv.blocks)
        return total

    def _smooth(self, lv: _Level, x, b, from_zero: bool):
        """chebyshev_smoother on the device; from x = 0 the first residual is b itself."""
        n, dev = lv.A.shape[0], self.device
        if from_zero:
            x.zero_()
            wp.copy(lv.r, b)
        else:
            wp.launch(_residual, dim=n, inputs=lv.A.inputs() + [x, b, lv.r], device=dev)
        for k, (c_old, c_new) in enumerate(lv.coefficients):
            if k:
                wp.launch(_spmv_sub, dim=n, inputs=lv.A.inputs() + [lv.d, lv.r], device=dev)
            for dofs, dinv, bs in lv.blocks:
                wp.launch(_chebyshev_step, dim=dofs.shape[0], inputs=[dofs, dinv, lv.r, wp.float64(c_old),
                                                                       wp.float64(c_new), bs, lv.d, x], device=dev)

    def _cycle(self, k: int, x, b):
        """x = V_k(b), from a zero initial guess on level k."""
        if k == len(self.levels):
            wp.launch(_dense_mv, dim=self.n_coarse, inputs=[self.coarse_pinv, self.n_coarse, b, x], device=self.device)
            return
        lv = self.levels[k]
        self._smooth(lv, x, b, from_zero=True)
        wp.launch(_residual, dim=lv.A.shape[0], inputs=lv.A.inputs() + [x, b, lv.r], device=self.device)
        nxt_x, nxt_b = (self.levels[k + 1].x, self.levels[k + 1].b) if k + 1 < len(self.levels) \
            else (self.coarse_x, self.coarse_b)
        wp.launch(_spmv, dim=lv.R.shape[0], inputs=lv.R.inputs() + [lv.r, nxt_b], device=self.device)
        self._cycle(k + 1, nxt_x, nxt_b)
        wp.launch(_spmv_add, dim=lv.P.shape[0], inputs=lv.P.inputs() + [nxt_x, x], device=self.device)
        self._smooth(lv, x, b, from_zero=False)

    def precondition(self, r, z):
        """z = M r (one V-cycle from zero)."""
        self._cycle(0, z, r)


class DeviceCG:
    """Preconditioned CG for K x = f with a DeviceAMG preconditioner; vectors stay on the device between solves
    (warm start from the previous solution)."""

    RECOMPUTE_R = 8  # true residual every 8 iterations, as pyamg.krylov.cg

    def __init__(self, amg: DeviceAMG):
        self.amg = amg
        n, dev = amg.n, amg.device
        self.device = dev
        self.x, self.b, self.r, self.z, self.p, self.ap = (wp.zeros(n, dtype=wp.float64, device=dev) for _ in range(6))
        self._acc = wp.zeros(2, dtype=wp.float64, device=dev)

    def _dots(self, a, b, c) -> tuple[float, float]:
        """(a.b, c.c)."""
        self._acc.zero_()
        n = self.amg.n
        wp.launch(_dots, dim=(n + DOT_CHUNK - 1) // DOT_CHUNK, inputs=[a, b, c, n, self._acc], device=self.device)
        out = self._acc.numpy()
        return float(out[0]), float(out[1])

    def solve(self, f: np.ndarray, x0: np.ndarray | None, tol: float, maxiter: int) -> tuple[np.ndarray, int, float]:
        """(x, iterations, ||f - K x|| / ||f||); x0 None: start from the previous solution on the device."""
        A, n, dev = self.amg.A, self.amg.n, self.device
        wp.copy(self.b, wp.array(np.asarray(f, np.float64), dtype=wp.float64, device=dev))
        if x0 is not None:
            wp.copy(self.x, wp.array(np.asarray(x0, np.float64), dtype=wp.float64, device=dev))
        norm_b = float(np.linalg.norm(f)) or 1.0
        wp.launch(_residual, dim=n, inputs=A.inputs() + [self.x, self.b, self.r], device=dev)
        self.amg.precondition(self.r, self.z)
        wp.copy(self.p, self.z)
        rz, rr = self._dots(self.r, self.z, self.r)
        it = 0
        while np.sqrt(rr) > tol * norm_b and it < maxiter:
            wp.launch(_spmv, dim=n, inputs=A.inputs() + [self.p, self.ap], device=dev)
            pap, _ = self._dots(self.ap, self.p, self.p)
            if pap <= 0.0:
                raise RuntimeError("CG: the substrate operator is not positive definite on the device")
            alpha = rz / pap
            if it % self.RECOMPUTE_R and it > 0:
                wp.launch(_update_xr, dim=n, inputs=[wp.float64(alpha), self.p, self.ap, self.x, self.r], device=dev)
            else:
                wp.launch(_update_x, dim=n, inputs=[wp.float64(alpha), self.p, self.x], device=dev)
                wp.launch(_residual, dim=n, inputs=A.inputs() + [self.x, self.b, self.r], device=dev)
            self.amg.precondition(self.r, self.z)
            rz_old = rz
            rz, rr = self._dots(self.r, self.z, self.r)
            wp.launch(_update_p, dim=n, inputs=[wp.float64(rz / rz_old), self.z, self.p], device=dev)
            it += 1
        wp.launch(_residual, dim=n, inputs=A.inputs() + [self.x, self.b, self.r], device=dev)
        _, rr = self._dots(self.r, self.r, self.r)
        return self.x.numpy().copy(), it, float(np.sqrt(rr)) / norm_b  # on "cpu" numpy() is a view of self.x
