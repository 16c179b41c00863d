"""Benchmark of the substrate FEM: assembly, AMG set-up, cold and warm-started CG solves (iterations), load vector
and stress recovery, peak memory; host (pyamg) and device (Warp, solid.device_amg) side by side.

    python3 -m tools.bench_solid --sizes 1e4,1e5,1e6 --direct-max 2e5             # uniform box meshes, host
    python3 -m tools.bench_solid --mesh droplet --dx 8e-6,2.5e-6 --device cuda --host-max 2e6

Each size runs in its own process (clean peak-memory figure). ``--mesh box``: the paper's substrate shape (3D,
2 mm x 2 mm x 0.26 mm, clamped on its four sides) in uniform hexahedra sized to the requested dofs. ``--mesh
droplet``: the lattice-tied graded mesh of the droplet case (cases.droplet_impact.substrate_mesh, fe_mesh=lattice) at each dx. Loads: a
downward force patch on the top face under the impact plus a hot spot decaying over ~5 um in depth.
"""

from __future__ import annotations

import argparse
import json
import resource
import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def _mesh(kind: str, size: float):
    from solid import box_mesh

    if kind == "box":
        n = int(round((size / 3 / 0.13) ** (1 / 3)))  # n x n x m nodes, m ~ 0.13 n (aspect 2 : 2 : 0.26)
        m = max(3, int(round(0.13 * n)))
        return box_mesh(np.linspace(-1e-3, 1e-3, n), np.linspace(-1e-3, 1e-3, n), np.linspace(-2.6e-4, 0, m))
    from cases.droplet_impact import Params, substrate_mesh

    layers = max(3, int(np.ceil(1.5e-5 / size)))  # the fine zone holds the thermal layer (~15 um)
    return substrate_mesh(Params(dx=size, patch_layers=layers, fe_mesh="lattice"))  # the mesh the goals name


def _loads(mesh):
    x = mesh.nodes
    r = np.linalg.norm(x[:, :2], axis=1)
    forces = np.zeros((mesh.n_nodes, 3))
    top = np.abs(x[:, 2]) < 1e-12
    forces[top & (r < 5e-5), 2] = -1e-3
    dT = 60.0 * np.exp(x[:, 2] / 5e-6) * np.exp(-(r / 5e-5) ** 2)
    dT[dT < 1e-6] = 0.0
    return forces, dT


def one(kind: str, size: float, method: str, device: str | None) -> dict:
    from solid import Elastic, Substrate, clamp

    mesh = _mesh(kind, size)
    mat = Elastic(E=300e9, nu=0.21, alpha=8.1e-6)
    tol = 1e-6 if kind == "droplet" else 1e-8
    t0 = time.perf_counter()
    sub = Substrate(mesh, mat, [clamp(mesh, f) for f in ("-x", "+x", "-y", "+y")], method=method, tol=tol,
                    device=device)
    build = time.perf_counter() - t0
    forces, dT = _loads(mesh)
    t0 = time.perf_counter()
    f = sub.load_vector(forces=forces, temperature_rise=dT)
    load_s = time.perf_counter() - t0
    u, cold = sub.solve(f, warm_start=False)
    _, warm = sub.solve(sub.load_vector(forces=forces * 1.02, temperature_rise=dT * 1.02))
    t0 = time.perf_counter()
    sigma = sub.nodal_stress(u, dT)
    stress_s = time.perf_counter() - t0
    out = {"mesh": kind, "size": size, "method": method, "device": device or "host", "dofs": sub.ndof,
           "nodes": mesh.n_nodes, "elements": len(mesh.elements), "nnz": int(sub.nnz), "tol": tol,
           "assembly_s": sub.timings.assembly_s, "setup_s": sub.timings.setup_s, "setup": sub.timings.setup_method,
           "device_copy_s": sub.timings.device_copy_s, "constructor_s": build, "load_vector_s": load_s,
           "solve_cold_s": cold.seconds, "iterations_cold": cold.iterations, "residual_cold": cold.relative_residual,
           "solve_warm_s": warm.seconds, "iterations_warm": warm.iterations, "residual_warm": warm.relative_residual,
           "nodal_stress_s": stress_s, "peak_von_mises_pa": float(_von_mises(sigma).max()),
           "u_max_m": float(np.abs(u).max()), "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    if method == "amg":
        out["operator_complexity"] = sub.operator_complexity
        out["levels"] = [int(lvl.A.shape[0]) for lvl in sub._amg.levels]
    if device is not None and device.startswith("cuda"):
        import warp as wp

        out["card"] = wp.get_device(device).name
        out["device_bytes"] = sub._device_cg.amg.nbytes
    if kind == "droplet":  # displacements for the parent's host/device comparison
        tag = "host" if device is None else "device"
        np.save(os.path.join(tempfile.gettempdir(), f"bench_solid_u_{tag}_{size}.npy"), u)
    return out


def _von_mises(sigma):
    from solid.fem import von_mises

    return von_mises(sigma)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", choices=("box", "droplet"), default="box")
    ap.add_argument("--sizes", default="1e4,1e5,1e6,3e6", help="box mesh: dofs per run")
    ap.add_argument("--dx", default="8e-6,2.5e-6", help="droplet mesh: particle spacings [m]")
    ap.add_argument("--direct-max", type=float, default=2e5, help="largest dofs for the direct solve (box)")
    ap.add_argument("--device", default=None, help="also solve on this Warp device (cuda, cpu)")
    ap.add_argument("--host-max", type=float, default=2e6, help="largest dofs for the host AMG solve")
    ap.add_argument("--one", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--method", default="amg", help=argparse.SUPPRESS)
    ap.add_argument("--on", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(one(args.mesh, float(args.one), args.method, args.on)))
        return
    sizes = args.dx if args.mesh == "droplet" else args.sizes
    rows = []
    for size in (float(s) for s in sizes.split(",")):
        try:
            ndof = _mesh(args.mesh, size).n_nodes * 3
        except ValueError as err:
            sys.exit(f"bench_solid: size {size:g}: {err}")
        runs = [("amg", None), ("direct", None)] + ([("amg", args.device)] if args.device else [])
        for method, device in runs:
            if method == "direct" and (args.mesh == "droplet" or ndof > args.direct_max):
                continue
            if device is None and method == "amg" and ndof > args.host_max:
                continue
            cmd = [sys.executable, "-m", "tools.bench_solid", "--mesh", args.mesh, "--one", str(size),
                   "--method", method] + (["--on", device] if device else [])
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                rows.append({"method": method, "device": device or "host", "size": size,
                             "error": proc.stderr.strip()[-800:]})
            else:
                rows.append(json.loads(proc.stdout.strip().splitlines()[-1]))
                if device and args.mesh == "droplet":
                    try:
                        uh = np.load(os.path.join(tempfile.gettempdir(), f"bench_solid_u_host_{size}.npy"))
                        ud = np.load(os.path.join(tempfile.gettempdir(), f"bench_solid_u_device_{size}.npy"))
                        rows[-1]["max_diff_vs_host_rel"] = float(np.abs(uh - ud).max() / np.abs(uh).max())
                    except FileNotFoundError:
                        pass
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
