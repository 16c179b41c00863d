"""Per-kernel time of the droplet impact's SPH steps at a late state (the main job's expensive part), from a
checkpoint, for A/B timings of the passes without rerunning the whole case.

    python -m tools.bench_late_steps --make /tmp/late.npz --at 1.2          # run SPH only to 1.2 t_c, save
    python -m tools.bench_late_steps --ckpt /tmp/late.npz --steps 30 [--cell-ratio 0.5] [--set KEY=VALUE]

Prints ms per step for each kernel (CPU launches are synchronous), the hash-grid builds and the whole step, over
--steps steps after --warmup steps (the heat skip mask is not checkpointed: the first step after the restore
rebuilds it), and a checksum of the final state (x, v, rho, T) to compare variants.
"""

from __future__ import annotations

import argparse
import collections
import json
import time

import numpy as np


def build(at: float, sets):
    from cases import droplet_impact
    from warpsph.scene import make_params

    strings = [f"end_time={at}", "solve_substrate=false", "plots=false", *sets]
    params = make_params(droplet_impact.Params, strings=strings)
    return droplet_impact.build(params, "cpu")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--make", default=None, help="run to --at t_c and write the checkpoint here")
    ap.add_argument("--ckpt", default=None, help="restore this checkpoint and time --steps steps")
    ap.add_argument("--at", type=float, default=1.2)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--cell-ratio", type=float, default=None)
    ap.add_argument("--static-cell-ratio", type=float, default=None)
    ap.add_argument("--no-split", action="store_true", help="NeighbourGrid.split_static = False")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--save", default=None, help="write the final state arrays (npz) here")
    args = ap.parse_args(argv)
    import warp as wp

    from warpsph.neighbours import NeighbourGrid
    from warpsph.simulation import Simulation

    if args.cell_ratio is not None:
        NeighbourGrid.cell_ratio = args.cell_ratio
    if args.static_cell_ratio is not None:
        NeighbourGrid.static_cell_ratio = args.static_cell_ratio
    if args.no_split:
        NeighbourGrid.split_static = False
    if args.make:
        scene = build(args.at, args.set)
        sim = Simulation.from_scene(scene, None)
        t0 = time.perf_counter()
        res = sim.run()
        print(f"ran {res.steps} steps in {time.perf_counter() - t0:.1f} s")
        sim.save_checkpoint(args.make)
        meta_at = args.at
        with open(args.make + ".json", "w") as f:
            json.dump({"at": meta_at, "sets": args.set}, f)
        return
    with open(args.ckpt + ".json") as f:
        meta = json.load(f)
    scene = build(meta["at"], meta["sets"] + args.set)
    sim = Simulation.from_scene(scene, None)
    sim.restore(args.ckpt)
    solver, state, spare = sim.solver, sim.state, sim._spare
    totals = collections.defaultdict(float)
    launch = wp.launch
    recording = [False]

    def timed_launch(kernel, *a, **kw):
        t0 = time.perf_counter()
        launch(kernel, *a, **kw)
        if recording[0]:
            totals[getattr(kernel, "key", str(kernel))] += time.perf_counter() - t0

    wp.launch = timed_launch
    build_grid = NeighbourGrid.build

    def timed_build(self, x):
        t0 = time.perf_counter()
        build_grid(self, x)
        if recording[0]:
            totals["(grid build)"] += time.perf_counter() - t0

    NeighbourGrid.build = timed_build
    diag = solver.diagnostics(state)
    step_s = 0.0
    for k in range(args.warmup + args.steps):
        recording[0] = k >= args.warmup
        dt = solver.stable_dt(diag, sim.control)
        t0 = time.perf_counter()
        solver.step(state, spare, dt)
        if recording[0]:
            step_s += time.perf_counter() - t0
        state, spare = spare, state
        diag = solver.diagnostics(state)
    n = args.steps
    live = solver.heat_live_count()
    seen = int(solver.wall_seen.numpy().sum())
    print(f"t = {state.time:.6g} s, {n} steps, {1e3 * step_s / n:.2f} ms/step (solver.step), heat live {live}, "
          f"walls seen {seen}")
    for name, s in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"  {name:32s} {1e3 * s / n:8.2f} ms/step")
    arrays = {name: getattr(state, name).numpy().astype(np.float64) for name in ("x", "v", "rho", "temperature")}
    print("checksum", {k: float(np.abs(v).sum()) for k, v in arrays.items()})
    if args.save:
        np.savez(args.save, **arrays)


if __name__ == "__main__":
    main()
