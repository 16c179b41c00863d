"""Benchmark of the fluid step: ms per step of the 3D dam break (or any case) and the split between the hash
grid build and the two neighbour passes, timed with device synchronization after warm-up.

    python3 -m tools.bench_fluid --device cuda --resolution 62     # about 1e6 particles
    python3 -m tools.bench_fluid --device cpu --resolution 10 --steps 20
    python3 -m tools.bench_fluid --device cpu --case dam_break --dim 2 --resolution 37 --steps 200  # 3,977 particles

Prints one JSON object (particles, ms/step with and without the per-step monitor readback, breakdown) and the
pair throughput: ``pairs_per_step`` is the sum over the active particles of their neighbour counts within the
support (r < h, j != i, active j; every ordered pair (i, j) counted once, i.e. each unordered pair twice), and
``pairs_per_s`` = pairs_per_step / (ms_per_step / 1e3). ``pair_evaluations_per_step`` counts what the two fluid
passes actually evaluate (pass 1: fluid particles and the wall particles seen in the last step; pass 2: fluid
particles), and ``pair_evaluations_per_s`` divides it by the step time. On a shared CPU the ``_best_block`` figures use the
fastest block of 10 steps instead of the mean.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import json
import time

import numpy as np
import warp as wp

from warpsph.app import build_case
from warpsph.precision import resolve_device
from warpsph.solver import TimeStepping


def timed(fn, device, repeat):
    wp.synchronize_device(device)
    t0 = time.perf_counter()
    for _ in range(repeat):
        fn()
    wp.synchronize_device(device)
    return 1e3 * (time.perf_counter() - t0) / repeat


def timed_best(fn, device, repeat, block=10):
    """(mean, best) ms per call: the mean over repeat calls and the smallest mean of blocks of `block` calls
    (on a shared CPU the best block is the least disturbed one)."""
    means = [timed(fn, device, block) for _ in range(max(1, repeat // block))]
    return sum(means) / len(means), min(means)


def main(argv=None):
    with contextlib.redirect_stdout(sys.stderr):  # Warp's banners stay off the JSON
        result = measure(argv)
    print(json.dumps(result, indent=1))
    return result


def measure(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--device", default=None)
    ap.add_argument("--case", default="dam_break", help="a registered case with dim, resolution and precision")
    ap.add_argument("--resolution", type=int, default=62)
    ap.add_argument("--dim", type=int, default=3)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--precision", default="float32")
    ap.add_argument("--cell-ratio", type=float, default=1.0, help="hash-grid cell size / h (NeighbourGrid)")
    ap.add_argument("--threads", type=int, default=None,
                    help="CPU threads of the neighbour passes (default: warpsph.threads.cpu_threads())")
    ap.add_argument("--reuse-pairs", choices=("auto", "on", "off"), default="auto",
                    help="the rates pass replays the moments pass's neighbours (Solver.reuse_pairs; auto: the default, on)")
    args = ap.parse_args(argv)
    from warpsph import threads
    from warpsph.solver import Solver

    Solver.reuse_pairs = {"auto": None, "on": True, "off": False}[args.reuse_pairs]

    threads.set_cpu_threads(args.threads)
    device = resolve_device(args.device)
    from warpsph.neighbours import NeighbourGrid

    NeighbourGrid.cell_ratio = args.cell_ratio
    scene = build_case(args.case, device, dim=args.dim, resolution=args.resolution, precision=args.precision)
    m = scene.model

    solver = Solver(m)
    s0, s1 = m.initial_state(), m.empty_state()
    solver.initialize(s0)
    control = TimeStepping()
    dt = solver.stable_dt(solver.diagnostics(s0), control)
    for _ in range(10):  # warm-up (module load, first grid build)
        solver.step(s0, s1, dt)
        s0, s1 = s1, s0
    state = {"a": s0, "b": s1}

    def plain_step():
        solver.step(state["a"], state["b"], dt)
        state["a"], state["b"] = state["b"], state["a"]

    def monitored_step():
        plain_step()
        solver.stable_dt(solver.diagnostics(state["a"]), control)

    x = state["a"].x
    inputs = [solver._neighbourhood(state["a"]), m.params, solver._fluid_inputs(state["a"], state["b"], dt)]
    result = {
        "device": device,
        "device_name": wp.get_device(device).name,
        "warp": wp.__version__,
        "case": f"{args.case} {args.dim}D",
        "resolution": args.resolution,
        "particles": m.n,
        "precision": args.precision,
        "cell_ratio": args.cell_ratio,
        "reuse_pairs": solver.pair_list is not None,
        "dt_s": dt,
        "ms_per_step": None,
        "ms_per_step_with_adaptive_dt_readback": timed(monitored_step, device, args.steps),
        "ms_grid_build": timed(lambda: solver.grid.build(x), device, args.steps),
        "cpu_threads": threads.cpu_threads() if wp.get_device(device).is_cpu else None,
        "ms_pass1_moments": timed(lambda: threads.launch_pass(solver._moments, m.n, *inputs, device),
                                  device, args.steps),
        "ms_pass2_rates": timed(lambda: threads.launch_pass(solver._rates, m.n, *inputs, device,
                                                            serial=m.record_wall_forces), device, args.steps),
    }
    result["ms_per_step"], result["ms_per_step_best_block"] = timed_best(plain_step, device, args.steps)
    result.update(pair_counts(solver, state["a"], result["ms_per_step"]))
    best = pair_counts(solver, state["a"], result["ms_per_step_best_block"])
    result["pairs_per_s_best_block"] = best["pairs_per_s"]
    result["pair_evaluations_per_s_best_block"] = best["pair_evaluations_per_s"]
    return result


def pair_counts(solver, state, ms_per_step):
    """Neighbour pairs of one sweep over the active particles and those the two fluid passes evaluate."""
    m = solver.model
    count, _ = solver.neighbour_lists(state, max_neighbours=1)  # counts are complete; lists truncated
    count = count.astype(np.int64)
    active = state.active.numpy() != 0
    fluid = m.kind.numpy() == 0
    seen = solver.wall_seen.numpy() != 0 if m.has_walls else np.zeros(m.n, bool)
    pairs = int(count[active].sum())
    evaluations = int(count[active & (fluid | seen)].sum() + count[active & fluid].sum())
    seconds = ms_per_step / 1e3
    return {"pairs_per_step": pairs, "mean_neighbours": pairs / max(1, int(active.sum())),
            "pairs_per_s": pairs / seconds, "pair_evaluations_per_step": evaluations,
            "pair_evaluations_per_s": evaluations / seconds}


if __name__ == "__main__":
    main()
