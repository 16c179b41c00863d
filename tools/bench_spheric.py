"""Benchmark of the SPHERIC Test 2 case (cases/spheric_dambreak.py) against DualSPHysics 5.4's ms/step.

Builds the case at a given dp, warms up (module load, first grid build), then times N steps with device
synchronization: once the step alone at a fixed dt, once as the run loop does it (step + diagnostics readback +
adaptive dt). Prints ONE JSON line: ms/step, particles (fluid, wall), mean neighbours (all particles and fluid,
at the state after warm-up), pairs/s = mean neighbours x particles / step time, peak device memory where Warp
reports it, and the DualSPHysics reference of the same dp where there is one.

    python3 -m tools.bench_spheric --device cuda --dp 0.02 --steps 200
    python3 -m tools.bench_spheric --device cpu --dp 0.08 --steps 5 --warmup 2 \\
        --set artificial_viscosity=0 --set diffusion=renormalized      # engine without the DualSPHysics options

Only Warp features of warp-lang 1.5.1 are used (memory queries are looked up and skipped when absent).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time

import numpy as np

# DualSPHysics 5.4 on an H100 (issue 11 item 4): dp [m] -> (particles, ms/step)
DUALSPHYSICS_H100 = {0.02: (0.26e6, 0.97), 0.01: (1.37e6, 3.78), 0.006: (4.99e6, 14.5)}


def device_memory(wp, device) -> dict:
    """Device memory [bytes] where this Warp version reports it: the mempool's high-water mark and the device's
    used memory (total - free), each left out when the query does not exist."""
    out = {}
    dev = wp.get_device(device)
    if not dev.is_cuda:
        return out
    high = getattr(wp, "get_mempool_used_mem_high", None)
    if high is not None:
        with contextlib.suppress(Exception):
            out["mempool_used_high_bytes"] = int(high(dev))
    free, total = getattr(dev, "free_memory", None), getattr(dev, "total_memory", None)
    if free is not None and total:
        out["device_used_bytes"] = int(total - free)
        out["device_total_bytes"] = int(total)
    return out


def measure(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--device", default=None, help="cuda, cuda:0, cpu (default: Warp's preferred)")
    ap.add_argument("--dp", type=float, default=0.02)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--precision", default="float32")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="other case parameters")
    ap.add_argument("--cell-ratio", type=float, default=None, help="hash-grid cell size / h (NeighbourGrid)")
    ap.add_argument("--reuse-pairs", choices=("auto", "on", "off"), default="auto",
                    help="the rates pass replays the moments pass's neighbours (Solver.reuse_pairs)")
    ap.add_argument("--pair-list-gib", type=float, default=None,
                    help="largest neighbour list allocated [GiB] (Solver.pair_list_bytes_max)")
    args = ap.parse_args(argv)

    import warp as wp

    from cases import spheric_dambreak as sd
    from warpsph.model import FLUID
    from warpsph.precision import resolve_device
    from warpsph.scene import make_params
    from warpsph.neighbours import NeighbourGrid
    from warpsph.solver import Solver

    if args.cell_ratio is not None:
        NeighbourGrid.cell_ratio = args.cell_ratio
    Solver.reuse_pairs = {"auto": Solver.reuse_pairs, "on": True, "off": False}[args.reuse_pairs]
    if args.pair_list_gib is not None:
        Solver.pair_list_bytes_max = int(args.pair_list_gib * 2**30)
    device = resolve_device(args.device)
    params = make_params(sd.Params, {"dp": args.dp, "precision": args.precision}, args.set)
    t0 = time.perf_counter()
    scene = sd.build(params, device)
    build_s = time.perf_counter() - t0
    m = scene.model
    solver = Solver(m)
    control = scene.time_stepping
    a, b = m.initial_state(), m.empty_state()
    solver.initialize(a)
    diag = solver.diagnostics(a)
    for _ in range(args.warmup):
        dt = solver.stable_dt(diag, control)
        solver.step(a, b, dt)
        a, b = b, a
        diag = solver.diagnostics(a)
    dt_fixed = solver.stable_dt(diag, control)
    state = {"a": a, "b": b, "diag": diag}

    def plain_step():
        solver.step(state["a"], state["b"], dt_fixed)
        state["a"], state["b"] = state["b"], state["a"]

    def loop_step():
        dt = solver.stable_dt(state["diag"], control)
        solver.step(state["a"], state["b"], dt)
        state["a"], state["b"] = state["b"], state["a"]
        state["diag"] = solver.diagnostics(state["a"])

    def timed(fn):
        wp.synchronize_device(device)
        t = time.perf_counter()
        for _ in range(args.steps):
            fn()
        wp.synchronize_device(device)
        return 1e3 * (time.perf_counter() - t) / args.steps

    ms_plain = timed(plain_step)
    ms_loop = timed(loop_step)
    count, _ = solver.neighbour_lists(state["a"], max_neighbours=1)
    fluid = m.kind.numpy() == FLUID
    mean_all = float(np.mean(count))
    geo = scene.extra["geometry"]
    ref = DUALSPHYSICS_H100.get(round(args.dp, 6))
    result = {
        "case": "spheric_dambreak", "device": str(device), "device_name": wp.get_device(device).name,
        "warp": wp.__version__, "dp_m": args.dp, "precision": args.precision, "set": args.set,
        "particles": int(m.n), "fluid_particles": int(fluid.sum()), "wall_particles": int((~fluid).sum()),
        "support_ratio": params.smoothing_ratio, "cell_ratio": NeighbourGrid.cell_ratio,
        "reuse_pairs": solver.pair_list is not None,
        "steps": args.steps, "warmup": args.warmup,
        "dt_s": dt_fixed, "build_s": build_s,
        "ms_per_step": ms_plain, "ms_per_step_run_loop": ms_loop,
        "mean_neighbours": mean_all, "mean_neighbours_fluid": float(np.mean(count[fluid])),
        "pairs_per_s": mean_all * m.n / (ms_plain * 1e-3),
        "memory": device_memory(wp, device),
        "tank_m": list(geo["tank"]),
    }
    if ref is not None:
        result["dualsphysics_5_4_h100"] = {"particles": ref[0], "ms_per_step": ref[1],
                                           "ratio_ms_per_step": ms_plain / ref[1]}
    return result


def main(argv=None):
    with contextlib.redirect_stdout(sys.stderr):  # Warp's banners stay off the JSON line
        result = measure(argv)
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
