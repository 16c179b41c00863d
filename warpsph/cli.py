"""Command line: ``warpsph cases | run CASE | verify CASE`` (also ``python -m warpsph``)."""

from __future__ import annotations

import argparse
import contextlib
import json
import pathlib
import sys
import time


def _parser():
    ap = argparse.ArgumentParser(prog="warpsph", description="GPU SPH for hot droplets on substrates (SI units)")
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("cases", help="list the cases and their parameters")
    run = sub.add_parser("run", help="run a case and write its outputs")
    run.add_argument("case")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="change a parameter")
    run.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: CUDA if present)")
    run.add_argument("--out", default=None, help="output folder (default: runs/CASE)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.add_argument("--viz", default=None, metavar="TARGET",
                     help="live rerun visualization: 'spawn' (open a viewer), 'serve' (gRPC server) or FILE.rrd")
    ver = sub.add_parser("verify", help="run a case's verification over resolutions ('fem': the substrate FEM)")
    ver.add_argument("case")
    ver.add_argument("--device", default=None)
    ver.add_argument("--precision", default="float32", choices=("float32", "float64"))
    ver.add_argument("--levels", default=None, help="comma-separated resolutions (case-specific meaning)")
    ver.add_argument("--json", action="store_true", help="print the result as a JSON list")
    return ap


def cmd_cases():
    from cases import CASE_MODULES, get_case
    from warpsph.scene import describe_params

    for name in CASE_MODULES:
        mod = get_case(name)
        print(f"{name}: {mod.DESCRIPTION}")
        for pname, tname, default, help_ in describe_params(mod.Params):
            print(f"    {pname} ({tname}, default {default!r}): {help_}")
    return 0


def cmd_run(args):
    from cases import get_case
    from warpsph.output import OutputWriter, jsonable
    from warpsph.precision import resolve_device
    from warpsph.scene import format_summary, make_params
    from warpsph.simulation import Simulation, SimulationError

    mod = get_case(args.case)
    params = make_params(mod.Params, strings=args.set)  # ValueError before any work
    device = resolve_device(args.device)
    scene = mod.build(params, device)
    out = pathlib.Path(args.out or f"runs/{args.case}")
    viz = None
    observers, monitors = scene.observers, scene.monitors
    if args.viz:
        if not (args.viz in ("spawn", "serve") or args.viz.endswith(".rrd")):
            raise ValueError(f"--viz must be 'spawn', 'serve' or a path ending in .rrd, got {args.viz!r}")
        from warpsph.viz import RerunLogger

        viz = RerunLogger(args.viz, scene)
        observers, monitors = observers + (viz,), monitors + (viz.monitor,)
    print(f"warpsph: {args.case} with {scene.model.n} particles on {device}, to t = {scene.t_end:.4g} s")
    writer = OutputWriter(out, {"case": args.case, "params": params, "device": device,
                                "t_end_s": scene.t_end, "particles": scene.model.n,
                                "time_stepping": scene.time_stepping})
    sim = Simulation(scene.model, scene.t_end, scene.time_stepping, scene.output_interval, writer,
                     observers, progress=not args.no_progress, monitors=monitors)
    try:
        result = sim.run()
    except SimulationError as err:
        print(f"warpsph: simulation stopped: {err}\noutputs so far are in {out}", file=sys.stderr)
        writer.close()
        if viz is not None:
            viz.close()
        return 3
    summary = scene.finish(result, writer) if scene.finish else {}
    summary.update({"steps": result.steps, "wall_time_s": result.wall_time, "particles": scene.model.n,
                    "ms_per_step": 1e3 * result.wall_time / max(result.steps, 1), "device": device,
                    "removed": result.diagnostics.removed})
    if viz is not None:
        summary["viz_overhead_fraction"] = viz.overhead
        viz.close()
    writer.json("summary.json", summary)
    writer.close()
    print(format_summary(jsonable(summary)))
    print(f"outputs in {out} (open {out / 'series.pvd'} in ParaView)")
    return 0


def cmd_verify(args):
    from cases import get_case
    from warpsph.precision import resolve_device

    if args.case == "fem":
        import solid.verification as mod
    else:
        mod = get_case(args.case)
    if not hasattr(mod, "verify"):
        raise ValueError(f"case {args.case!r} has no verification")
    levels = None
    if args.levels:
        try:
            levels = tuple(int(v) for v in args.levels.split(","))
        except ValueError:
            raise ValueError(f"--levels expects comma-separated integers, got {args.levels!r}") from None
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(sys.stderr):  # Warp's banners and module-load lines stay off the JSON
        device = resolve_device(args.device)
        rows = mod.verify(device=device, precision=args.precision, levels=levels)
    if args.json:
        print(json.dumps(rows, indent=1, default=float))
    else:
        for r in rows:
            print(r)
        print(f"total {time.perf_counter() - t0:.1f} s")
    return 0


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "cases":
            return cmd_cases()
        if args.command == "run":
            return cmd_run(args)
        return cmd_verify(args)
    except ValueError as err:
        print(f"warpsph: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
