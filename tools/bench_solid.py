"""Benchmark of the substrate FEM on this machine: assembly, AMG setup, cold and warm-started CG solves
(iterations), peak memory, against a direct sparse solve (factor once, back-substitute) where it fits.

    python3 -m tools.bench_solid --sizes 1e4,1e5,1e6,3e6 --direct-max 2e5 > docs/bench_solid.json

Each size runs in its own process (clean peak-memory figure). The mesh is the paper's substrate shape: a
3D box 2 mm x 2 mm x 0.26 mm, clamped on its four sides, loaded by random downward forces on the top face
plus a temperature rise near the top; uniform hexahedra sized to reach the requested number of dofs.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np


def one(dofs: float, method: str) -> dict:
    from solid import Elastic, Substrate, box_mesh, clamp

    # n x n x m nodes with m ~ 0.13 n (aspect 2 : 2 : 0.26), 3 dofs per node
    n = int(round((dofs / 3 / 0.13) ** (1 / 3)))
    m = max(3, int(round(0.13 * n)))
    mesh = box_mesh(np.linspace(0, 2e-3, n), np.linspace(0, 2e-3, n), np.linspace(0, 2.6e-4, m))
    mat = Elastic(E=300e9, nu=0.21, alpha=8.1e-6)
    t0 = time.perf_counter()
    sub = Substrate(mesh, mat, [clamp(mesh, f) for f in ("-x", "+x", "-y", "+y")], method=method, tol=1e-8)
    build = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    top = mesh.face_nodes("+z")
    forces = np.zeros((mesh.n_nodes, 3))
    forces[top, 2] = -rng.uniform(0, 1e-3, len(top))
    dT = 80.0 * np.exp(-(2.6e-4 - mesh.nodes[:, 2]) / 2e-5)
    t0 = time.perf_counter()
    f = sub.load_vector(forces=forces, temperature_rise=dT)
    load_s = time.perf_counter() - t0
    _, cold = sub.solve(f)
    _, warm = sub.solve(sub.load_vector(forces=forces * 1.02, temperature_rise=dT * 1.02))
    out = {"method": method, "dofs": sub.ndof, "nodes": mesh.n_nodes, "elements": len(mesh.elements),
           "nnz": int(sub.nnz), "assembly_s": sub.timings.assembly_s, "setup_s": sub.timings.setup_s,
           "setup": sub.timings.setup_method, "constructor_s": build, "load_vector_s": load_s,
           "solve_cold_s": cold.seconds, "iterations_cold": cold.iterations, "residual_cold": cold.relative_residual,
           "solve_warm_s": warm.seconds, "iterations_warm": warm.iterations, "residual_warm": warm.relative_residual,
           "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    if method == "amg":
        out["operator_complexity"] = sub.operator_complexity
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="1e4,1e5,1e6,3e6")
    ap.add_argument("--direct-max", type=float, default=2e5, help="largest dofs for the direct solve")
    ap.add_argument("--one", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--method", default="amg", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(one(float(args.one), args.method)))
        return
    rows = []
    for size in (float(s) for s in args.sizes.split(",")):
        for method in ("amg", "direct"):
            if method == "direct" and size > args.direct_max:
                continue
            proc = subprocess.run([sys.executable, "-m", "tools.bench_solid", "--one", str(size), "--method", method],
                                  capture_output=True, text=True)
            if proc.returncode != 0:
                rows.append({"method": method, "dofs_requested": size, "error": proc.stderr.strip()[-500:]})
            else:
                rows.append(json.loads(proc.stdout.strip().splitlines()[-1]))
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
