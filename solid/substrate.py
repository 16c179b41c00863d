"""Quasi-static linear thermoelastic substrate (paper Sections 2.2, 3.3, 4.4; Eqs. 11-13, 34-37).

The stiffness matrix is assembled once (vectorized over elements in chunks: COO triplets, then CSR). Dirichlet
constraints are imposed by symmetric elimination (constrained rows and columns replaced by identity) so the
node-block structure stays intact for the smoothed-aggregation AMG hierarchy (pyamg, rigid-body modes as
near-nullspace), which is built once. Each solve is a CG iteration preconditioned by one AMG V-cycle and
warm-started from the previous displacement; a direct sparse factorization (factored once) is available for
small meshes and for checking. SI units.

``device=None`` solves on the host (pyamg, symmetric block Gauss-Seidel smoothing). ``device="cuda"`` (or
``"cpu"``, any Warp device) runs the V-cycle and CG on that device with Warp (``solid.device_amg``, float64), the
hierarchy still built by pyamg on the host, with block-Jacobi-preconditioned Chebyshev smoothing
(``DEVICE_SMOOTHER``) because it is parallel. With ``cache_dir`` the eliminated stiffness matrix and the AMG hierarchy are stored there (numpy npz,
no pickle) under a key of the mesh, material, constraints and solver settings, so a second substrate of the
same geometry skips assembly and set-up.
"""

from __future__ import annotations

import hashlib
import itertools
import os
import pathlib
import time
from functools import partial
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.sparse as sp

from .fem import (Elastic, ElementShapes, element_stiffness, element_thermal_load, gauss_stress, rigid_body_modes,
                  shape_functions, von_mises)
from .mesh import Mesh

CHUNK = 20000  # elements per vectorized chunk (bounds the memory of the element arrays)
AMG_OPTIONS = {"symmetry": "hermitian", "max_coarse": 500}  # pyamg.smoothed_aggregation_solver settings
# Chebyshev of degree 4 on [0.02, 1.1] rho(D^-1 A), D the 3 x 3 / 6 x 6 node blocks (line blocks in the thin top
# layers): parallel, so the device V-cycle can run it. Degree 3 on [0.1, 1.1] before session 16 (droplet mesh, 57,624
# dofs: 22 iterations against 20 with Gauss-Seidel); the default graded droplet meshes at dx = 6.25 / 5 / 2.5 um
# (host mirror, cold CG to 1e-6, bench_solid's loads) take 17 / 21 / 23 iterations instead of 22 / 27 / 34, in
# less time (docs/performance.md, "GPU session 16")
DEVICE_SMOOTHER = {"degree": 4, "lower": 0.02}
AMG_SEED = 20190601  # numpy seed of the hierarchy set-up (see _setup_solver)
CACHE_VERSION = 1  # bump when what is cached (assembly, elimination, hierarchy) changes meaning


@dataclass(frozen=True)
class Constraint:
    """Prescribed displacement: components ``components`` (0=x, 1=y, 2=z) of ``nodes`` set to ``value`` [m]."""

    nodes: np.ndarray
    components: tuple[int, ...]
    value: float = 0.0


def clamp(mesh: Mesh, face: str) -> Constraint:
    """All displacement components zero on a box face ('-x', '+x', ...)."""
    return Constraint(mesh.face_nodes(face), tuple(range(mesh.dim)))


def roller(mesh: Mesh, face: str) -> Constraint:
    """Normal displacement zero on a box face (symmetry plane / frictionless support)."""
    return Constraint(mesh.face_nodes(face), ("xyz".index(face[1]),))


@dataclass(frozen=True)
class Traction:
    """Surface traction on a box face: ``traction(x, n) -> t`` with x, n, t arrays (Q, dim) [Pa], or a
    constant vector."""

    face: str
    traction: Callable | tuple

    def evaluate(self, x, n):
        if callable(self.traction):
            return np.asarray(self.traction(x, n), float)
        return np.broadcast_to(np.asarray(self.traction, float), x.shape)


def pressure(face: str, p: float) -> Traction:
    """Uniform pressure p [Pa] pushing on a face (traction -p n)."""
    return Traction(face, lambda x, n: -p * n)


@dataclass
class SolveInfo:
    iterations: int
    relative_residual: float
    seconds: float
    method: str


@dataclass
class Timings:
    assembly_s: float = 0.0
    setup_s: float = 0.0
    setup_method: str = ""
    device_copy_s: float = 0.0
    solves: list = field(default_factory=list)


class Substrate:
    """A meshed elastic body with its constraints, ready to solve K v = f for many load cases.

    method: 'amg' (pyamg smoothed aggregation + CG, the default) or 'direct' (sparse LU, factored once).
    tol: relative residual ||f - K v|| / ||f|| at which CG stops.
    device: None (host pyamg CG) or a Warp device ('cuda', 'cuda:1', 'cpu') for the AMG-CG on that device.
    cache_dir: folder for the cached assembly and hierarchy (None: no cache).
    smoother: 'point' (symmetric point-block Gauss-Seidel on every level; on a device, Chebyshev on point-block
    Jacobi) or 'columns' (on the finest level, the columns of a structured box mesh's thin top layers relaxed as
    blocks, by Gauss-Seidel on the host and by Jacobi under Chebyshev on a device: ``solid.column_smoother``; for a
    mesh refined at its surface).
    """

    def __init__(self, mesh: Mesh, material: Elastic, constraints: list[Constraint], bbar: bool = True,
                 method: str = "amg", tol: float = 1e-8, maxiter: int = 2000, device: str | None = None,
                 cache_dir=None, smoother: str = "point"):
        if method not in ("amg", "direct"):
            raise ValueError(f"method must be 'amg' or 'direct', got {method!r}")
        if smoother not in ("point", "columns"):
            raise ValueError(f"smoother must be 'point' or 'columns', got {smoother!r}")
        if smoother == "columns" and mesh.axes is None:
            raise ValueError("smoother 'columns' needs a structured box mesh (solid.box_mesh)")
        self.smoother = smoother
        if device is not None and method != "amg":
            raise ValueError("device solves use method 'amg'")
        if not 0 < tol < 1:
            raise ValueError(f"tol must be in (0, 1), got {tol}")
        if not isinstance(material, Elastic):
            raise ValueError("material must be a solid.Elastic")
        self.mesh, self.material, self.bbar = mesh, material, bbar
        self.method, self.tol, self.maxiter = method, tol, maxiter
        self.device = device
        self.dim = mesh.dim
        self.ndof = mesh.n_nodes * self.dim
        self.timings = Timings()
        self._fixed, self._fixed_values = self._collect_constraints(constraints)
        self._check_constraints()
        self._u = np.zeros(self.ndof)
        self._shapes = None
        cache_file = None
        if cache_dir is not None and method == "amg":
            cache_file = pathlib.Path(cache_dir).expanduser() / f"substrate_{self._cache_key()}.npz"
            if cache_file.exists():
                self._load_cache(cache_file)
                self._set_preconditioner(f"cached pyamg smoothed aggregation ({cache_file.name})")
                self._setup_device()
                return
        t0 = time.perf_counter()
        K = self.assemble()
        self.timings.assembly_s = time.perf_counter() - t0
        self._setup_solver(K)
        if cache_file is not None:  # the hierarchy as built, before _set_preconditioner adds the column smoother
            self._save_cache(cache_file)
        if self.method == "amg":
            self._set_preconditioner("pyamg smoothed aggregation")
        self._setup_device()

    # ------------------------------------------------------------------------------------------------------
    @property
    def shapes(self) -> ElementShapes:
        """The mesh's elements grouped by shape (their geometry computed once per shape, on first use)."""
        if self._shapes is None:
            self._shapes = ElementShapes(self.mesh)
        return self._shapes

    def _chunks(self):
        E = len(self.mesh.elements)
        for start in range(0, E, CHUNK):
            yield np.arange(start, min(start + CHUNK, E))

    def _heated_chunks(self, dT):
        """Chunks of the elements with a non-zero nodal temperature rise (the others carry no thermal load)."""
        heated = np.flatnonzero(np.any(dT[self.mesh.elements] != 0.0, axis=1))
        for start in range(0, len(heated), CHUNK):
            yield heated[start:start + CHUNK]

    def _dofs(self, elements):
        conn = self.mesh.elements[elements]
        return (conn[:, :, None] * self.dim + np.arange(self.dim)[None, None, :]).reshape(len(elements), -1)

    def _collect_constraints(self, constraints):
        fixed = np.zeros(self.ndof, bool)
        values = np.zeros(self.ndof)
        for c in constraints:
            nodes = np.asarray(c.nodes, np.int64)
            if nodes.size and (nodes.min() < 0 or nodes.max() >= self.mesh.n_nodes):
                raise ValueError("a constraint names a node that is not in the mesh")
            for comp in c.components:
                if not 0 <= comp < self.dim:
                    raise ValueError(f"constraint component {comp} out of range for a {self.dim}D mesh")
                fixed[nodes * self.dim + comp] = True
                values[nodes * self.dim + comp] = c.value
        return fixed, values

    def _check_constraints(self):
        """K is singular unless the constraints remove every rigid-body mode."""
        R = rigid_body_modes(self.mesh.nodes)[self._fixed]
        n_modes = R.shape[1]
        rank = np.linalg.matrix_rank(R.T @ R) if len(R) else 0
        if rank < n_modes:
            raise ValueError(
                f"the constraints leave {n_modes - rank} rigid-body mode(s) free, so the stiffness matrix is "
                "singular: clamp or roller enough faces (e.g. clamp one face, or rollers on -x, -y and -z)"
            )

    def assemble(self) -> sp.csr_matrix:
        """Global K (CSR) from element matrices: COO triplets per chunk of elements, summed into CSR chunk by
        chunk (merged pairwise so that memory stays near the final matrix); refuses inverted elements."""
        stack: list[tuple[int, sp.csr_matrix]] = []
        shape_Ke = element_stiffness(self.shapes.geometry, self.material, self.bbar)  # one per element shape
        for chunk in self._chunks():
            Ke = shape_Ke[self.shapes.shape[chunk]]
            dofs = self._dofs(chunk).astype(np.int32 if self.ndof < 2**31 else np.int64)
            nd = dofs.shape[1]
            part = sp.coo_matrix((Ke.ravel(), (np.repeat(dofs, nd, axis=1).ravel(), np.tile(dofs, (1, nd)).ravel())),
                                 shape=(self.ndof, self.ndof)).tocsr()
            level = 0
            while stack and stack[-1][0] == level:  # binary-counter merge of equal-sized partial sums
                part = stack.pop()[1] + part
                level += 1
            stack.append((level, part))
        K = stack.pop()[1]
        while stack:
            K = K + stack.pop()[1]
        K.sum_duplicates()
        return K

    def _setup_solver(self, K: sp.csr_matrix):
        """Eliminate the constraints in place (constrained rows and columns zeroed, diagonal set to d = mean
        free diagonal, so those rows are scaled like the rest and the CG residual measures the free dofs),
        then factor (direct) or build the AMG hierarchy (amg), once."""
        fixed = self._fixed
        self._lift = K @ self._fixed_values if np.any(self._fixed_values) else np.zeros(self.ndof)
        self._diag_scale = float(np.mean(K.diagonal()[~fixed]))
        rows = np.repeat(np.arange(self.ndof, dtype=K.indices.dtype), np.diff(K.indptr))
        touched = fixed[rows] | fixed[K.indices]
        K.data[touched] = 0.0
        K.data[touched & (rows == K.indices)] = self._diag_scale
        del rows, touched
        self.nnz = K.nnz
        t0 = time.perf_counter()
        if self.method == "direct":
            from scipy.sparse.linalg import splu

            self._lu = splu(K.tocsc())
            self._K_free = K
            self.timings.setup_method = "splu"
        else:
            import pyamg

            A = K.tobsr(blocksize=(self.dim, self.dim))
            del K
            B = rigid_body_modes(self.mesh.nodes) * (~fixed)[:, None]
            jacobi = ("block_jacobi", {"omega": 1.0})  # its set-up estimates rho(D^-1 A) for the Chebyshev smoother
            smoother = {} if self.device is None else {"presmoother": jacobi, "postsmoother": jacobi}
            # pyamg estimates spectral radii from np.random.rand start vectors: a fixed seed (the caller's global
            # random state put back after) makes the hierarchy, and so every CG iterate, the same in every process
            # (a resumed run repeats the uninterrupted one bit for bit)
            saved = np.random.get_state()
            np.random.seed(AMG_SEED)
            try:
                self._amg = pyamg.smoothed_aggregation_solver(A, B=B, **AMG_OPTIONS, **smoother)
                if self.device is not None:
                    from .device_amg import use_chebyshev

                    use_chebyshev(self._amg, **DEVICE_SMOOTHER)
            finally:
                np.random.set_state(saved)
        self.timings.setup_s = time.perf_counter() - t0

    def _set_preconditioner(self, how: str):
        """The V-cycle preconditioner of the hierarchy (built or loaded); with smoother 'columns' the finest
        level's smoother relaxes the thin top layers' node columns as blocks (host: block Gauss-Seidel,
        ColumnSmoother; device: the Chebyshev smoother on line-Jacobi blocks, column_blocks). Its time counts in
        timings.setup_s."""
        t0 = time.perf_counter()
        self.column_layers = 0
        if self.smoother == "columns":
            from .column_smoother import ColumnSmoother, column_blocks, thin_top_layers

            self.column_layers = thin_top_layers(self.mesh.axes)
            if self.column_layers >= 2 and len(self._amg.levels) > 1:
                level = self._amg.levels[0]
                if self.device is None:
                    level.presmoother = level.postsmoother = ColumnSmoother(level.A, self.mesh.shape, self.dim,
                                                                            self.column_layers)
                    # the anisotropy can stall the aggregation above max_coarse (3D, dx = 10 um, lateral 20 um
                    # over 0.31 um: 30,000 -> 2,916 dofs and no further): a sparse LU there, not pinv's dense SVD
                    from pyamg.multilevel import coarse_grid_solver

                    self._amg.coarse_solver = coarse_grid_solver("splu")
                else:
                    from .device_amg import chebyshev_smoother, spectral_radius

                    blocks = column_blocks(level.A, self.mesh.shape, self.dim, self.column_layers)
                    level.presmoother = level.postsmoother = partial(
                        chebyshev_smoother, blocks=blocks, rho=spectral_radius(level.A, blocks, AMG_SEED),
                        **DEVICE_SMOOTHER)
                how += f", columns of the top {self.column_layers} node layers on the finest level"
        self._M = self._amg.aspreconditioner(cycle="V")
        self._M @ np.ones(self.ndof)  # pyamg sets up the coarsest-level solver on first use: do it here
        self._K_free = self._amg.levels[0].A
        self.nnz = self._K_free.nnz
        self.timings.setup_method = how
        self.timings.setup_s += time.perf_counter() - t0
        self.operator_complexity = float(self._amg.operator_complexity())

    def _setup_device(self):
        """Copy the hierarchy (and, for hexahedra, the mesh for the load and stress kernels) to the Warp device
        (device solves only)."""
        self._device_cg = self._device_fe = None
        if self.device is None:
            return
        import warp as wp

        from .device_amg import DeviceAMG, DeviceCG
        from .device_fe import DeviceHexFE

        wp.init()
        t0 = time.perf_counter()
        self._device_cg = DeviceCG(DeviceAMG(self._amg, self.device))
        if self.dim == 3:
            self._device_fe = DeviceHexFE(self.mesh, self.material, self.bbar, self.device)
        self.timings.device_copy_s = time.perf_counter() - t0

    # --- on-disk cache of the assembly and the hierarchy ----------------------------------------------------
    def _cache_key(self) -> str:
        h = hashlib.sha256()
        for a in (self.mesh.nodes, self.mesh.elements, self._fixed, self._fixed_values):
            a = np.ascontiguousarray(a)
            h.update(str((a.dtype.str, a.shape)).encode())
            h.update(a.tobytes())
        m = self.material
        smoother = None if self.device is None else sorted(DEVICE_SMOOTHER.items())
        h.update(repr((CACHE_VERSION, m.E, m.nu, m.alpha, self.bbar, sorted(AMG_OPTIONS.items()), smoother)).encode())
        return h.hexdigest()[:32]

    def _save_cache(self, path: pathlib.Path):
        """Levels' A, P, R (BSR arrays) and the device smoother's D^-1 and rho, plus the constraint lift; written to a
        temporary name and renamed (a concurrent reader sees the whole file or none)."""
        arrays = {"lift": self._lift, "diag_scale": np.array(self._diag_scale), "levels": np.array(len(self._amg.levels))}
        for k, lvl in enumerate(self._amg.levels):
            for name in ("A", "P", "R") if k < len(self._amg.levels) - 1 else ("A",):
                m = sp.bsr_matrix(getattr(lvl, name))
                for part in ("data", "indices", "indptr"):
                    arrays[f"{k}_{name}_{part}"] = getattr(m, part)
                arrays[f"{k}_{name}_shape"] = np.array(m.shape)
            if self.device is not None and k < len(self._amg.levels) - 1:
                from .device_amg import smoother_settings

                blocks, rho, _, _ = smoother_settings(lvl.presmoother)
                (_, dinv), = blocks.groups  # pyamg's point blocks (the hierarchy as built)
                arrays[f"{k}_rho"], arrays[f"{k}_dinv"] = np.array(rho), dinv
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npz")
        np.savez(tmp, **arrays)
        os.replace(tmp, path)

    def _load_cache(self, path: pathlib.Path):
        from pyamg.multilevel import MultilevelSolver
        from pyamg.relaxation.smoothing import change_smoothers

        t0 = time.perf_counter()
        with np.load(path, allow_pickle=False) as z:
            self._lift = z["lift"]
            self._diag_scale = float(z["diag_scale"])
            levels = []
            for k in range(int(z["levels"])):
                lvl = MultilevelSolver.Level()
                for name in ("A", "P", "R"):
                    if f"{k}_{name}_data" in z:
                        data = z[f"{k}_{name}_data"]
                        setattr(lvl, name, sp.bsr_matrix((data, z[f"{k}_{name}_indices"], z[f"{k}_{name}_indptr"]),
                                                         shape=tuple(z[f"{k}_{name}_shape"])))
                levels.append(lvl)
            self._amg = MultilevelSolver(levels, coarse_solver="pinv")
            if self.device is None:
                change_smoothers(self._amg, ("block_gauss_seidel", {"sweep": "symmetric"}),
                                 ("block_gauss_seidel", {"sweep": "symmetric"}))
            else:
                from .device_amg import BlockJacobi, chebyshev_smoother

                for k, lvl in enumerate(levels[:-1]):
                    lvl.presmoother = lvl.postsmoother = partial(chebyshev_smoother,
                                                                 blocks=BlockJacobi.point(z[f"{k}_dinv"]),
                                                                 rho=float(z[f"{k}_rho"]), **DEVICE_SMOOTHER)
        self.timings.setup_s = time.perf_counter() - t0

    # --- loads ----------------------------------------------------------------------------------------------
    def load_vector(self, forces=None, temperature_rise=None, tractions=(), body_force=None) -> np.ndarray:
        """f of Eq. 37: nodal forces (N, dim) [N], thermal load of the nodal temperature rise (N,) [K]
        interpolated in the elements, surface tractions, body force b(x) -> (Q, dim) [N/m^3]."""
        f = np.zeros(self.ndof)
        n, dim = self.mesh.n_nodes, self.dim
        if forces is not None:
            forces = np.asarray(forces, float)
            if forces.shape != (n, dim):
                raise ValueError(f"forces must have shape ({n}, {dim}), got {forces.shape}")
            f += forces.ravel()
        if temperature_rise is not None:
            dT = np.asarray(temperature_rise, float)
            if dT.shape != (n,):
                raise ValueError(f"temperature_rise must have shape ({n},), got {dT.shape}")
            if self._device_fe is not None:
                f += self._device_fe.thermal_load(dT).ravel()
            for chunk in () if self._device_fe is not None else self._heated_chunks(dT):
                geo = self.shapes.of(chunk)
                fe = element_thermal_load(geo, self.material, dT[self.mesh.elements[chunk]], self.bbar)
                np.add.at(f, self._dofs(chunk).ravel(), fe.ravel())
        if body_force is not None:
            for chunk in self._chunks():
                geo = self.shapes.of(chunk)
                xg = np.einsum("ga,cai->cgi", geo.N, geo.X)
                b = np.asarray(body_force(xg.reshape(-1, dim)), float).reshape(xg.shape)
                fe = np.einsum("cg,ga,cgi->cai", geo.wdet, geo.N, b)
                np.add.at(f, self._dofs(chunk).ravel(), fe.ravel())
        for t in tractions:
            f += self._traction_load(t)
        return f

    def _traction_load(self, t: Traction) -> np.ndarray:
        elems, corners = self.mesh.face_elements(t.face)
        dim = self.dim
        X = self.mesh.nodes[self.mesh.elements[elems][:, corners]]  # (F, nf, dim)
        Nf, dNf = shape_functions(_face_points(dim - 1), dim - 1) if dim == 3 else _edge_shape()
        xq = np.einsum("qa,fai->fqi", Nf, X)
        if dim == 2:
            tangent = np.einsum("qa,fai->fqi", dNf[:, :, 0], X)
            jac = np.linalg.norm(tangent, axis=-1)
            normal = np.stack([tangent[..., 1], -tangent[..., 0]], axis=-1) / jac[..., None]
            w = np.ones(Nf.shape[0])
        else:
            ts = np.einsum("qa,fai->fqi", dNf[:, :, 0], X)
            tt = np.einsum("qa,fai->fqi", dNf[:, :, 1], X)
            cr = np.cross(ts, tt)
            jac = np.linalg.norm(cr, axis=-1)
            normal = cr / jac[..., None]
            w = np.ones(Nf.shape[0])
        tr = t.evaluate(xq.reshape(-1, dim), normal.reshape(-1, dim)).reshape(xq.shape)
        fe = np.einsum("q,fq,qa,fqi->fai", w, jac, Nf, tr)
        nodes = self.mesh.elements[elems][:, corners]
        f = np.zeros(self.ndof)
        np.add.at(f, (nodes[:, :, None] * dim + np.arange(dim)).ravel(), fe.ravel())
        return f

    # --- solve ----------------------------------------------------------------------------------------------
    @property
    def warm_start(self) -> np.ndarray:
        """(N, dim) [m] the displacement the next CG solve starts from: the last solution (zero at first)."""
        return self._u.reshape(-1, self.dim).copy()

    @warm_start.setter
    def warm_start(self, u):
        """Set the next solve's start (None: zero), e.g. the last displacement of a run being resumed."""
        u = np.zeros(self.ndof) if u is None else np.asarray(u, np.float64).reshape(-1).copy()
        if u.shape != (self.ndof,):
            raise ValueError(f"warm_start needs {self.ndof} displacement values, got {u.size}")
        self._u = u

    def solve(self, f: np.ndarray, warm_start: bool = True) -> tuple[np.ndarray, SolveInfo]:
        """Displacement (N, dim) [m] for load vector f, and how the solve went."""
        t0 = time.perf_counter()
        rhs = f - self._lift
        rhs[self._fixed] = self._diag_scale * self._fixed_values[self._fixed]
        norm = np.linalg.norm(rhs)
        if norm == 0.0:
            u = np.zeros(self.ndof)
            info = SolveInfo(0, 0.0, time.perf_counter() - t0, self.method)
        elif self.method == "direct":
            u = self._lu.solve(rhs)
            res = np.linalg.norm(rhs - self._K_free @ u) / norm
            info = SolveInfo(1, float(res), time.perf_counter() - t0, "direct")
        else:
            x0 = self._u.copy() if warm_start else np.zeros(self.ndof)
            x0[self._fixed] = self._fixed_values[self._fixed]
            if self._device_cg is not None:
                u, iterations, res = self._device_cg.solve(rhs, x0, self.tol, self.maxiter)
                converged, how = iterations < self.maxiter, f"amg-cg on {self.device}"
            else:
                from pyamg.krylov import cg

                residuals: list[float] = []
                u, status = cg(self._K_free, rhs, x0=x0, tol=self.tol, maxiter=self.maxiter, M=self._M,
                               residuals=residuals)
                res = float(np.linalg.norm(rhs - self._K_free @ u) / norm)
                iterations, converged, how = max(len(residuals) - 1, 0), status == 0, "amg-cg"
            if not converged and res > self.tol * 10:
                raise RuntimeError(f"CG did not converge: relative residual {res:.3g} after {iterations} iterations")
            info = SolveInfo(iterations, res, time.perf_counter() - t0, how)
        u[self._fixed] = self._fixed_values[self._fixed]
        self._u = u
        self.timings.solves.append(info)
        return u.reshape(-1, self.dim), info

    def reset_warm_start(self):
        """The next CG starts from zero (a new load history), not from the last solution."""
        self._u = np.zeros(self.ndof)

    def solve_loads(self, **loads):
        return self.solve(self.load_vector(**loads))

    # --- post-processing ------------------------------------------------------------------------------------
    def gauss_point_stress(self, u: np.ndarray, temperature_rise=None):
        """(points (E, G, dim), stress (E, G, 3, 3), weights (E, G))."""
        u = np.asarray(u).reshape(-1, self.dim)
        dT = None if temperature_rise is None else np.asarray(temperature_rise, float)
        out_x, out_s, out_w = [], [], []
        for chunk in self._chunks():
            geo = self.shapes.of(chunk)
            conn = self.mesh.elements[chunk]
            out_s.append(gauss_stress(geo, self.material, u[conn], None if dT is None else dT[conn], self.bbar))
            out_x.append(np.einsum("ga,cai->cgi", geo.N, geo.X))
            out_w.append(geo.wdet)
        return np.concatenate(out_x), np.concatenate(out_s), np.concatenate(out_w)

    def nodal_stress(self, u: np.ndarray, temperature_rise=None) -> np.ndarray:
        """Cauchy stress (N, 3, 3) [Pa] recovered to the nodes by a lumped L2 projection of the Gauss-point
        stresses (weights N_a detJ w)."""
        if self._device_fe is not None:
            return self._device_fe.nodal_stress(u, temperature_rise)
        n = self.mesh.n_nodes
        acc = np.zeros((n, 9))
        mass = np.zeros(n)
        u = np.asarray(u).reshape(-1, self.dim)
        dT = None if temperature_rise is None else np.asarray(temperature_rise, float)
        for chunk in self._chunks():
            geo = self.shapes.of(chunk)
            conn = self.mesh.elements[chunk]
            s = gauss_stress(geo, self.material, u[conn], None if dT is None else dT[conn], self.bbar)
            wN = np.einsum("cg,ga->cga", geo.wdet, geo.N)  # (C, G, n)
            contrib = np.einsum("cga,cgk->cak", wN, s.reshape(len(chunk), -1, 9))
            for k in range(9):
                acc[:, k] += np.bincount(conn.ravel(), weights=contrib[:, :, k].ravel(), minlength=n)
            mass += np.bincount(conn.ravel(), weights=wN.sum(axis=1).ravel(), minlength=n)
        return (acc / mass[:, None]).reshape(n, 3, 3)


def write_fields(path, mesh: Mesh, displacement=None, temperature_rise=None, stress=None, extra=None):
    """Write the mesh and nodal fields (displacement [m], temperature rise [K], stress tensor [Pa] with its
    von Mises and principal values) through meshio (format from the suffix: .vtu, .xdmf needs h5py, ...).
    Written to a temporary name and renamed, so a partial file never appears."""
    import os
    import pathlib

    import meshio

    path = pathlib.Path(path)
    dim = mesh.dim
    points = np.zeros((mesh.n_nodes, 3))
    points[:, :dim] = mesh.nodes
    data = {}
    if displacement is not None:
        u = np.zeros((mesh.n_nodes, 3))
        u[:, :dim] = np.asarray(displacement).reshape(-1, dim)
        data["displacement"] = u
    if temperature_rise is not None:
        data["temperature_rise"] = np.asarray(temperature_rise, float)
    if stress is not None:
        data.update(stress_fields(stress))
    data.update(extra or {})
    cell = "quad" if dim == 2 else "hexahedron"
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    meshio.write(tmp, meshio.Mesh(points, [(cell, mesh.elements)], point_data=data))
    os.replace(tmp, path)


def principal_stresses(sigma: np.ndarray) -> np.ndarray:
    """Principal stresses (..., 3), descending."""
    return np.linalg.eigvalsh(sigma)[..., ::-1]


def stress_fields(sigma: np.ndarray) -> dict[str, np.ndarray]:
    """Named nodal fields for output: the tensor components, von Mises and principal stresses [Pa]."""
    names = ["xx", "yy", "zz"]
    out = {f"sigma_{names[i]}": sigma[:, i, i] for i in range(3)}
    out.update({"sigma_xy": sigma[:, 0, 1], "sigma_yz": sigma[:, 1, 2], "sigma_xz": sigma[:, 0, 2]})
    out["von_mises"] = von_mises(sigma)
    pr = principal_stresses(sigma)
    for i in range(3):
        out[f"principal_{i + 1}"] = pr[:, i]
    return out


def sample_structured(mesh: Mesh, values: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Multilinear interpolation of nodal values (N, ...) at points (P, dim) of a structured mesh (a line
    through the depth, the top surface, ...)."""
    if mesh.axes is None:
        raise ValueError("sampling needs a structured mesh (box_mesh)")
    points = np.atleast_2d(points)
    dim = mesh.dim
    idx, frac = [], []
    for a in range(dim):
        ax = mesh.axes[a]
        p = points[:, a]
        if np.any(p < ax[0] - 1e-12) or np.any(p > ax[-1] + 1e-12):
            raise ValueError(f"sample points outside the mesh along axis {a}")
        i = np.clip(np.searchsorted(ax, p, side="right") - 1, 0, len(ax) - 2)
        idx.append(i)
        frac.append(np.clip((p - ax[i]) / (ax[i + 1] - ax[i]), 0, 1))
    out = 0.0
    for corner in itertools.product((0, 1), repeat=dim):
        w = np.ones(len(points))
        node = np.zeros(len(points), np.int64)
        stride = 1
        for a in range(dim):
            w = w * (frac[a] if corner[a] else 1 - frac[a])
            node += (idx[a] + corner[a]) * stride
            stride *= mesh.shape[a]
        out = out + values[node] * w.reshape((-1,) + (1,) * (values.ndim - 1))
    return out


def _face_points(dim):
    g = 1 / np.sqrt(3)
    return np.array(list(itertools.product(*([[-g, g]] * dim))))


def _edge_shape():
    g = 1 / np.sqrt(3)
    s = np.array([-g, g])
    N = np.stack([(1 - s) / 2, (1 + s) / 2], axis=1)
    dN = np.tile(np.array([[-0.5, 0.5]]), (2, 1))[:, :, None]
    return N, dN
