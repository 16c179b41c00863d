"""Where one FE solve of the CPU main job goes, and a float32 copy of its AMG hierarchy as the preconditioner of
the float64 CG (docs/performance.md, "Where an FE solve of the main job goes"). Builds the droplet case's
substrate at its defaults (or --set key=value), times one K x, one V-cycle of each precision and CG to 1e-6 on a
random load with each preconditioner.

    python -m tools.bench_amg_precision [--set dx=...]
"""

import argparse
import time

import numpy as np
import pyamg
from pyamg.krylov import cg
from scipy.sparse.linalg import LinearOperator

from cases.droplet_impact import Params, physics
from cases.droplet_impact.geometry import substrate_mesh
from solid.substrate import AMG_OPTIONS, rigid_body_modes
from warpsph.scene import make_params


def timed(f, repeat=5):
    t = time.perf_counter()
    for _ in range(repeat):
        f()
    return (time.perf_counter() - t) / repeat


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    p = make_params(Params, strings=args.set)
    mesh = substrate_mesh(p)
    t = time.perf_counter()
    sub = physics.substrate(p, mesh)
    print(f"float64 substrate: {sub.ndof} dofs, assembly + set-up {time.perf_counter() - t:.1f} s")
    A, M64 = sub._K_free, sub._M
    B = rigid_body_modes(mesh.nodes) * (~sub._fixed)[:, None]
    t = time.perf_counter()
    np.random.seed(1)
    ml32 = pyamg.smoothed_aggregation_solver(A.astype(np.float32), B=B.astype(np.float32), **AMG_OPTIONS)
    print(f"float32 hierarchy set-up {time.perf_counter() - t:.1f} s, levels {[lv.A.shape[0] for lv in ml32.levels]}")
    v32 = ml32.aspreconditioner(cycle="V")
    M32 = LinearOperator(A.shape, matvec=lambda r: (v32 @ r.astype(np.float32)).astype(np.float64), dtype=np.float64)
    x = np.random.default_rng(0).normal(size=sub.ndof)
    M32 @ x
    print(f"K x {timed(lambda: A @ x):.3f} s, V-cycle float64 {timed(lambda: M64 @ x):.3f} s, "
          f"float32 {timed(lambda: M32 @ x):.3f} s")
    rhs = A @ np.random.default_rng(1).normal(size=sub.ndof)
    rhs[sub._fixed] = 0.0
    for name, m in (("float64", M64), ("float32", M32)):
        res = []
        t = time.perf_counter()
        _, status = cg(A, rhs, x0=np.zeros_like(rhs), tol=1e-6, maxiter=200, M=m, residuals=res)
        print(f"CG to 1e-6, {name} V-cycle: {len(res) - 1} iterations, {time.perf_counter() - t:.1f} s, status {status}")


if __name__ == "__main__":
    main()
