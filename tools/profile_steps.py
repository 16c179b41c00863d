"""Where the stepping's time goes in a whole run: wall time per Warp kernel (CPU launches are synchronous; on a
GPU add --sync), the hash-grid builds, and the host-side parts of the loop (diagnostics, checks, the case's
monitors and observers), summed over every step of a run of a case. Each kernel's first launch, which loads or
compiles its module, is counted apart (and inside the totals of solver.step).

    python -m tools.profile_steps droplet_impact --set solve_substrate=false --set plots=false [--set end_time=0.3]
"""

from __future__ import annotations

import argparse
import collections
import json
import time


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--sync", action="store_true", help="synchronize after every launch (GPU)")
    ap.add_argument("--json", default=None, help="write the table here too")
    ap.add_argument("--out", default=None, help="write the case's outputs here (its observers' files, finish)")
    ap.add_argument("--no-split", action="store_true", help="NeighbourGrid.split_static = False (one grid)")
    ap.add_argument("--cell-ratio", type=float, default=None, help="hash-grid cell size / h (NeighbourGrid)")
    ap.add_argument("--reuse-pairs", choices=("auto", "on", "off"), default="auto",
                    help="the rates and heat passes replay the moments pass's neighbours (Solver.reuse_pairs)")
    args = ap.parse_args(argv)
    import warp as wp

    import warpsph.simulation as simulation
    import warpsph.solver as solver_mod
    from warpsph.app.registry import get_case
    from warpsph.scene import make_params

    if args.no_split:
        solver_mod.NeighbourGrid.split_static = False
    if args.cell_ratio is not None:
        solver_mod.NeighbourGrid.cell_ratio = args.cell_ratio
    solver_mod.Solver.reuse_pairs = {"auto": solver_mod.Solver.reuse_pairs, "on": True,
                                     "off": False}[args.reuse_pairs]
    totals = collections.defaultdict(float)
    counts = collections.Counter()
    launch = wp.launch

    launched = set()

    def timed_launch(kernel, *a, **kw):
        t0 = time.perf_counter()
        launch(kernel, *a, **kw)
        if args.sync:
            wp.synchronize()
        name = getattr(kernel, "key", str(kernel))
        if name not in launched:  # a kernel's first launch loads (or compiles) its module: counted apart
            launched.add(name)
            name = "first launches (module load / compile)"
        else:
            name = "kernel " + name
        totals[name] += time.perf_counter() - t0
        counts[name] += 1

    wp.launch = timed_launch

    def wrap(owner, attr, label):
        fn = getattr(owner, attr)

        def inner(*a, **kw):
            t0 = time.perf_counter()
            try:
                return fn(*a, **kw)
            finally:
                if args.sync:
                    wp.synchronize()
                totals[label] += time.perf_counter() - t0
                counts[label] += 1

        setattr(owner, attr, inner)

    wrap(solver_mod.NeighbourGrid, "build", "grid build")
    wrap(solver_mod.Solver, "step", "solver.step (all)")
    wrap(solver_mod.Solver, "diagnostics", "solver.diagnostics (all)")
    wrap(simulation.Simulation, "_check", "simulation._check")
    wrap(simulation.Simulation, "_output", "simulation._output (observers, snapshots)")

    mod = get_case(args.case)
    params = make_params(mod.Params, strings=args.set)
    t0 = time.perf_counter()
    scene = mod.build(params, args.device)
    build_s = time.perf_counter() - t0
    monitors = []
    for m in scene.monitors:
        def timed_monitor(*a, _m=m, **kw):
            t = time.perf_counter()
            try:
                return _m(*a, **kw)
            finally:
                totals["case monitors"] += time.perf_counter() - t
                counts["case monitors"] += 1
        monitors.append(timed_monitor)
    stamps = []  # (steps, wall) after every step: the ms/step of the run's last fifth
    monitors.append(lambda sim, state, diag: stamps.append((sim.steps, time.perf_counter())))
    scene.monitors = tuple(monitors)
    from warpsph.output import OutputWriter

    writer = OutputWriter(args.out, {"case": args.case, "params": scene.params}) if args.out else None
    sim = simulation.Simulation.from_scene(scene, writer)
    t0 = time.perf_counter()
    result = sim.run()
    run_s = time.perf_counter() - t0
    if writer is not None:
        if scene.finish:
            scene.finish(result, writer)
        writer.close()
    steps = result.steps
    rows = sorted(totals.items(), key=lambda kv: -kv[1])
    print(f"{args.case}: {scene.model.n} particles, {steps} steps, build {build_s:.1f} s, run {run_s:.1f} s "
          f"({1e3 * run_s / max(steps, 1):.1f} ms/step)")
    late_ms = None
    if len(stamps) >= 10:
        (s0, t0), (s1, t1) = stamps[(4 * len(stamps)) // 5], stamps[-1]
        late_ms = 1e3 * (t1 - t0) / max(s1 - s0, 1)
        print(f"last fifth of the steps ({s0 + 1}-{s1}): {late_ms:.2f} ms/step")
    print(f"{'part':58s} {'total s':>9s} {'calls':>7s} {'ms/step':>8s}")
    for name, s in rows:
        print(f"{name:58s} {s:9.2f} {counts[name]:7d} {1e3 * s / max(steps, 1):8.2f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"steps": steps, "run_s": run_s, "build_s": build_s, "last_fifth_ms_per_step": late_ms,
                       "parts": {k: {"s": v, "calls": counts[k]} for k, v in rows}}, f, indent=1)


if __name__ == "__main__":
    main()
