"""Command line: ``warpsph cases | run CASE | resume RUN_DIR | verify CASE | report | check | sweep CASE |
materials`` (also ``python -m warpsph``). Exit codes: 0 done, 1 a check probe or report row not as expected,
2 bad input (one line naming the parameter, before any work), 3 the run went unstable, 4 a sweep with failed or
refused points, 130 interrupted (Ctrl-C), 143 terminated (SIGTERM); both write a checkpoint, ``warpsph resume``
continues."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import pathlib
import shutil
import signal
import sys
import tempfile
import time

from warpsph.checkpoint import FILE_NAME as CHECKPOINT

EXIT_OK, EXIT_USER_ERROR, EXIT_UNSTABLE, EXIT_INTERRUPTED, EXIT_TERMINATED = 0, 2, 3, 130, 143  # README "Exit codes"


def _parser():
    ap = argparse.ArgumentParser(prog="warpsph", description=(
        "GPU SPH for hot droplets on substrates (SI units; a few times are in a case's own scale, e.g. "
        "droplet_impact's end_time in t_c = D / v0: `warpsph cases` lists every parameter with its unit)"))
    ap.add_argument("--verbose", action="store_true",
                    help="show Warp's start-up banner and module loads (as WARPSPH_VERBOSE=1)")
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("cases", help="list the cases and their parameters")
    run = sub.add_parser("run", help="run a case and write its outputs")
    run.add_argument("case")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="change a parameter")
    run.add_argument("--params", default=None, metavar="FILE",
                     help="parameters from a JSON file (a run's params.json, or {key: value}); --set overrides them")
    run.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: CUDA if present)")
    run.add_argument("--out", default=None, help="output folder (default: runs/CASE)")
    run.add_argument("--overwrite", action="store_true", help="replace an earlier run in --out (emptied first)")
    resume = sub.add_parser("resume", help="continue an interrupted run from its checkpoint (same folder)")
    resume.add_argument("run_dir", metavar="RUN_DIR")
    resume.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: the run's own device)")
    for p in (run, resume):
        p.add_argument("--no-progress", action="store_true", help="no progress bar")
        p.add_argument("--viz", default=None, metavar="TARGET",
                       help="live rerun visualization: 'spawn' (open a viewer), 'serve' (gRPC server) or FILE.rrd")
        p.add_argument("--checkpoint-every", default=300.0, type=float, metavar="SECONDS",
                       help="write a checkpoint every SECONDS of wall-clock time (default 300; 0: only at Ctrl-C)")
    sub.add_parser("materials", help="list the material presets (inks, substrates) with their sources")
    swp = sub.add_parser("sweep", help="run a case over a grid of parameters on Dask (docs/sweep.md)")
    swp.add_argument("case")
    swp.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...", help="a swept parameter")
    swp.add_argument("--points", default=None, metavar="FILE", help="points list (CSV with a header, or JSON list)")
    swp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a parameter of every point")
    swp.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a running Dask scheduler (tcp://...); "
                     "default: a local cluster")
    swp.add_argument("--workers", type=int, default=None, help="local workers (default: one per GPU, else per core)")
    swp.add_argument("--device", default=None, help="device of every task (default: each worker's own)")
    swp.add_argument("--out", default=None, help="sweep folder (default: runs/sweep_CASE); rerun to resume")
    swp.add_argument("--no-progress", action="store_true", help="no progress bar")
    ver = sub.add_parser("verify", help="run a case's verification over resolutions ('fem': the substrate FEM)")
    ver.add_argument("case", help="a case with a verification (warpsph cases) or fem (the substrate FEM)")
    ver.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: CUDA if present)")
    ver.add_argument("--precision", default=None, choices=("float32", "float64"),
                     help="floating-point precision (default: the case's own, float32 unless it says otherwise)")
    ver.add_argument("--levels", default=None, help="comma-separated resolutions (case-specific meaning)")
    ver.add_argument("--json", action="store_true", help="print the result as a JSON list")
    chk = sub.add_parser("check", help="the stiff/extreme suite: every probe against its expected outcome "
                                       "(docs/robustness.md)")
    chk.add_argument("--quick", action="store_true", help="the quick set (CI; under a minute on 2 cores), no long runs")
    chk.add_argument("--json", action="store_true", help="print the rows as JSON")
    chk.add_argument("--markdown", action="store_true", help="print the rows as the table of docs/robustness.md")
    chk.add_argument("--only", action="append", default=[], metavar="NAME", help="run only this probe (repeatable)")
    chk.add_argument("--list", action="store_true", help="list the probes (name, set, expected outcome, command); "
                                                       "run nothing")
    chk.add_argument("--device", default="cpu")
    rep = sub.add_parser("report", help="every case's verification in one folder: tables, work-precision plots, JSON")
    rep.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: CUDA if present)")
    rep.add_argument("--quick", action="store_true", help="coarser and fewer levels (what CI runs, minutes on a CPU)")
    rep.add_argument("--out", default=None, help="report folder (default: runs/report or runs/report_quick)")
    rep.add_argument("--cases", default=None, help="comma-separated subset of the cases (default: all)")
    rep.add_argument("--merge", action="append", default=[], metavar="DIR",
                     help="add the rows of another report folder or verify --json file (e.g. a GPU run)")
    rep.add_argument("--merge-only", action="store_true", help="run nothing: a report of the --merge rows alone")
    for p in (run, resume, ver, chk, rep):
        p.add_argument("--threads", default=None, metavar="N",
                       help="CPU threads of the particle passes (default: WARPSPH_CPU_THREADS, else every core, one "
                            "left to a droplet run's FE worker)")
    return ap


def cmd_cases():
    from .registry import CASE_MODULES, get_case
    from warpsph.scene import describe_params

    for name in CASE_MODULES:
        mod = get_case(name)
        print(f"{name}: {mod.DESCRIPTION}")
        for pname, tname, default, help_ in describe_params(mod.Params):
            print(f"    {pname} ({tname}, default {default!r}): {help_}")
    return 0


def holds_a_run(folder: pathlib.Path) -> bool:
    """Whether ``folder`` holds a warpsph run: its params.json is a JSON object naming a known case and its
    parameters (what OutputWriter writes first), beside that run's run.log. Anything else is a foreign folder
    that --overwrite must not empty."""
    from .registry import CASE_MODULES

    try:
        data = json.loads((folder / "params.json").read_text())
    except (OSError, ValueError):
        return False
    return (isinstance(data, dict) and data.get("case") in CASE_MODULES and isinstance(data.get("params"), dict)
            and (folder / "run.log").is_file())


def prepare_out(folder: pathlib.Path, overwrite: bool = False, empty_now: bool = True) -> str | None:
    """Make ``--out`` ready before any work: a writable folder holding nothing of an earlier run. A folder of an
    earlier warpsph run (``holds_a_run``) is refused unless ``overwrite``; then it is emptied (so files of two runs
    never mix), at once or, with ``empty_now`` False, by ``empty_folder`` once the new run is built (a run
    refused or interrupted while building leaves the earlier one whole); any other non-empty folder is refused.
    Returns a note for the user, or None."""
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"--out {folder} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder):
            pass
    except OSError as err:
        raise ValueError(f"--out {folder} is not a writable folder ({err.strerror or err})") from None
    entries = list(folder.iterdir())
    if not entries:
        return None
    if not holds_a_run(folder):
        raise ValueError(f"--out {folder} is a non-empty folder that holds no earlier warpsph run: choose a new or "
                         "empty folder")
    if not overwrite:
        resumable = (folder / CHECKPOINT).is_file()
        raise ValueError(f"--out {folder} holds an earlier run: add --overwrite to replace it"
                         + (f", or continue it with `warpsph resume {folder}`" if resumable else "")
                         + ", or choose another folder")
    if not empty_now:
        return None
    return empty_folder(folder)


def empty_folder(folder: pathlib.Path) -> str:
    """Remove everything in ``folder`` (an earlier run's files, for --overwrite); a note for the user."""
    for entry in list(folder.iterdir()):
        shutil.rmtree(entry) if entry.is_dir() and not entry.is_symlink() else entry.unlink()
    return f"warpsph: --overwrite: emptied {folder} (it held an earlier run)"


def params_file(path: str, case: str) -> dict:
    """Parameters from a JSON file for ``run --params``: a run's params.json (its "params" for the same case) or a
    plain {key: value} object. ValueError naming the file for anything else."""
    try:
        data = json.loads(pathlib.Path(path).read_text())
    except OSError as err:
        raise ValueError(f"--params {path}: cannot read it ({err.strerror or err})") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"--params {path}: not valid JSON ({err.msg}, line {err.lineno})") from None
    if isinstance(data, dict) and "case" in data and not isinstance(data.get("params"), dict):
        raise ValueError(f"--params {path} names a case but holds no \"params\" object (a run's params.json has "
                         "both; a plain file holds {key: value} only)")
    if isinstance(data, dict) and isinstance(data.get("params"), dict):  # a run's params.json
        if data.get("case", case) != case:
            raise ValueError(f"--params {path} holds parameters of case {data['case']!r}, not {case!r}")
        derived = set(data.get("derived_params") or ())  # filled in by the case: derived again (scene.derived_fields)
        data = {k: v for k, v in data["params"].items() if k not in derived}
    if not isinstance(data, dict):
        raise ValueError(f"--params {path} must hold a JSON object of parameters (or a run's params.json)")
    return data


def check_param_resources(params):
    """The parameters that name a device or a folder, checked before any work: ``fe_device`` must exist on this
    machine (as --device), ``fe_cache`` must be a folder that can be written or made. ValueError naming the key."""
    from warpsph.precision import resolve_device

    fe_device = getattr(params, "fe_device", "")
    if fe_device:
        try:
            resolve_device(fe_device)
        except ValueError as err:
            raise ValueError(f"fe_device: {err}".replace(" (--device)", "").replace(
                "(use --device cpu)", "(leave fe_device unset for the host solve, or set it to cpu)")) from None
    cache = getattr(params, "fe_cache", "")
    if cache:
        folder = pathlib.Path(cache).expanduser()
        if folder.exists() and not folder.is_dir():
            raise ValueError(f"fe_cache {cache} is a file, not a folder")
        existing = folder
        while not existing.exists():  # nothing is made here: a file in the nearest folder that exists
            existing = existing.parent
        try:
            with tempfile.NamedTemporaryFile(dir=existing):
                pass
        except OSError as err:
            raise ValueError(f"fe_cache {cache}: cannot write there ({err.strerror or err})") from None


def _check_common(args):
    """The checks every run and resume makes before any work: --viz and --checkpoint-every."""
    if args.viz and not (args.viz in ("spawn", "serve") or args.viz.endswith(".rrd")):
        raise ValueError(f"--viz must be 'spawn', 'serve' or a path ending in .rrd, got {args.viz!r}")
    if (args.viz == "spawn" and sys.platform.startswith("linux")
            and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))):
        raise ValueError("--viz spawn opens a viewer window, but this machine has no display (DISPLAY and "
                         "WAYLAND_DISPLAY are unset): record with --viz FILE.rrd, or use --viz serve")
    if args.viz and args.viz.endswith(".rrd"):  # the recording's folder must take a new file, before any work
        target = pathlib.Path(args.viz)
        if target.is_dir():
            raise ValueError(f"--viz {args.viz} is a folder, not a .rrd file path")
        existed = target.exists()
        try:
            with open(target, "ab"):
                pass
        except OSError as err:
            raise ValueError(f"--viz {args.viz}: cannot write the recording there ({err.strerror or err})") from None
        if not existed:
            target.unlink()
    every = args.checkpoint_every
    if not (math.isfinite(every) and every >= 0):
        raise ValueError(f"--checkpoint-every must be a number of seconds >= 0 (0: only at Ctrl-C), got {every}")


class _PipeSafe:
    """stdout for a run: once its reader has gone (a broken pipe), what the run prints goes to /dev/null and the
    run goes on (its results are in its folder)."""

    def __init__(self, stream):
        self._stream = stream

    def _drop(self):
        try:
            null = os.open(os.devnull, os.O_WRONLY)
            try:
                os.dup2(null, self._stream.fileno())
            finally:
                os.close(null)
        except (OSError, ValueError):
            pass

    def write(self, text):
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._drop()
            return len(text)

    def flush(self):
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._drop()

    def __getattr__(self, name):
        return getattr(self._stream, name)


class _Terminated(BaseException):
    """SIGTERM while a run builds its scene (the stepping has its own stop-after-this-step handler)."""


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


class RunStopped(Exception):
    """A run stopped early (a SimulationError, or Ctrl-C: ``interrupted``); the outputs so far are kept."""

    def __init__(self, message: str, interrupted: bool):
        super().__init__(message)
        self.interrupted = interrupted


def run_in_folder(case: str, params, out: pathlib.Path, device: str, progress: bool = True, viz_target=None,
                  say=print) -> tuple[dict, list[str]]:
    """Build case ``case`` with ``params`` on ``device``, run it and write its outputs into the prepared folder
    ``out``; summary.json is written last, so its presence marks a finished run. Returns (summary, warnings).
    Raises RunStopped when the run stops early (the outputs so far stay, closed). The sweep's task (no
    checkpoints, no resume: a sweep point that did not finish is run again); ``warpsph run`` uses _execute."""
    from .registry import get_case
    from warpsph.output import OutputWriter
    from warpsph.simulation import Simulation, SimulationError

    mod = get_case(case)
    t0 = time.perf_counter()
    scene = mod.build(params, device)
    build_s = time.perf_counter() - t0
    viz = None
    extra_observers, extra_monitors = (), ()
    if viz_target:
        from .viz import RerunLogger

        viz = RerunLogger(viz_target, scene)
        extra_observers, extra_monitors = (viz,), (viz.monitor,)
    say(f"warpsph: {case} with {scene.model.n} particles on {device}, to t = {scene.t_end:.4g} s")
    writer = OutputWriter(out, {"case": case, "params": params, "device": device,
                                "t_end_s": scene.t_end, "particles": scene.model.n,
                                "time_stepping": scene.time_stepping})
    sim = Simulation.from_scene(scene, writer, progress=progress, extra_observers=extra_observers,
                                extra_monitors=extra_monitors)
    try:
        result = sim.run()
    except (SimulationError, KeyboardInterrupt) as err:
        interrupted = isinstance(err, KeyboardInterrupt)
        if interrupted:
            stopped = f"interrupted (Ctrl-C) at t = {sim.state.time:.6g} s, step {sim.steps}"
            writer.log.error(stopped)
        else:
            stopped = f"simulation stopped: {err}"  # the message names the quantity, where and when
        writer.close()
        _close_viz(viz)
        raise RunStopped(stopped, interrupted) from None
    summary = scene.finish(result, writer) if scene.finish else {}
    summary.update({"steps": result.steps, "wall_time_s": result.wall_time, "build_s": build_s,
                    "particles": scene.model.n, "ms_per_step": 1e3 * result.wall_time / max(result.steps, 1),
                    "device": device, "removed": result.diagnostics.removed})
    if viz is not None:
        summary["viz_overhead_fraction"] = viz.overhead
    summary["run_warnings"] = list(result.warnings)  # always present (docs/outputs.md): [] for a clean run
    writer.json("summary.json", summary)
    writer.close()
    _close_viz(viz)
    return summary, list(result.warnings)


def cmd_run(args):
    from .registry import get_case
    from warpsph.precision import resolve_device
    from warpsph.scene import derived_fields, make_params

    mod = get_case(args.case)
    overrides = params_file(args.params, args.case) if args.params else None
    params = make_params(mod.Params, overrides, strings=args.set, parse_text=False)  # ValueError before any work
    args.derived_params = derived_fields(params, overrides, args.set)
    _check_common(args)
    check_param_resources(params)
    notices: list[str] = []
    device = resolve_device(args.device, notice=notices.append)
    if args.out is not None and not args.out.strip():
        raise ValueError("--out must name a folder (leave it out for runs/CASE), got an empty string")
    out = pathlib.Path(args.out or f"runs/{args.case}")
    args.created_out = not out.exists()  # a run interrupted while it builds removes a folder it made itself
    prepare_out(out, args.overwrite, empty_now=False)
    args.empty_out = bool(args.overwrite) and any(out.iterdir())  # an earlier run: emptied once the scene is built
    args.notices = notices  # printed once the scene is built: a run refused while building says only why
    return _execute(args, args.case, mod, params, device, out, resume=False)


def cmd_resume(args):
    from .registry import get_case
    from warpsph.precision import resolve_device
    from warpsph.scene import make_params

    if not args.run_dir.strip():
        raise ValueError("resume needs the folder of a run (RUN_DIR), got an empty string")
    out = pathlib.Path(args.run_dir)
    if not out.exists():
        raise ValueError(f"{out} does not exist (resume takes the --out folder of an interrupted run)")
    if not out.is_dir():
        raise ValueError(f"{out} is a file, not a run's folder")
    if not holds_a_run(out):
        raise ValueError(f"{out} holds no warpsph run (no params.json of one, or no run.log)")
    if not (out / CHECKPOINT).is_file():
        done = (out / "summary.json").is_file() and '"finished"' in (out / "summary.json").read_text()
        raise ValueError(f"{out} holds no checkpoint to resume from: " + (
            "the run finished" if done else "it stopped before its first checkpoint, or as unstable"))
    try:
        recorded = json.loads((out / "params.json").read_text())
        case, values = recorded["case"], recorded["params"]
    except (json.JSONDecodeError, KeyError, TypeError):
        raise ValueError(f"{out / 'params.json'} is not a warpsph params.json") from None
    from warpsph import checkpoint

    checkpoint.read(out / CHECKPOINT)  # a torn or foreign checkpoint: refused before anything is built or written
    mod = get_case(case)
    params = make_params(mod.Params, values)
    args.derived_params = recorded.get("derived_params")  # kept in the resumed run's params.json
    _check_common(args)
    check_param_resources(params)
    device = resolve_device(args.device or recorded.get("device"))
    return _execute(args, case, mod, params, device, out, resume=True)


def _execute(args, case, mod, params, device, out, resume: bool):
    """Build the scene, run it (from the checkpoint when resuming) and write the outputs; the exit code."""
    from warpsph.checkpoint import Schedule
    from warpsph.output import OutputWriter, jsonable
    from warpsph.scene import format_summary
    from warpsph.simulation import RunInterrupted, Simulation, SimulationError

    viz = None

    def terminated(signum, frame):
        raise _Terminated

    previous = signal.signal(signal.SIGTERM, terminated) if _main_thread() else None
    try:
        scene = mod.build(params, device)
        extra_observers, extra_monitors = (), ()
        if args.viz:
            from .viz import RerunLogger

            viz = RerunLogger(args.viz, scene)
            extra_observers, extra_monitors = (viz,), (viz.monitor,)
    except (KeyboardInterrupt, _Terminated, ValueError) as err:
        # nothing of the run is written yet: no folder left behind, a checkpoint untouched
        _close_viz(viz)
        removed = False
        if not resume and getattr(args, "created_out", False) and out.is_dir() and not any(out.iterdir()):
            out.rmdir()
            removed = True
        if isinstance(err, ValueError):  # a parameter the case refuses only while building: one line, exit 2
            raise
        if resume:
            what = f"the run in {out} is unchanged; continue it with: warpsph resume {out}"
        elif getattr(args, "empty_out", False):
            what = f"the earlier run in {out} is left as it was"
        else:
            what = f"nothing written ({out} removed)" if removed else f"nothing written into {out}"
        how, code = ("SIGTERM", EXIT_TERMINATED) if isinstance(err, _Terminated) else ("Ctrl-C", EXIT_INTERRUPTED)
        print(f"warpsph: interrupted ({how}) while building the scene: {what}", file=sys.stderr)
        return code
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    if getattr(args, "empty_out", False):
        print(empty_folder(out))
    for line in getattr(args, "notices", ()):
        print(line)
    header = {"case": case, "params": params, "device": device, "t_end_s": scene.t_end, "particles": scene.model.n,
              "time_stepping": scene.time_stepping}
    if getattr(args, "derived_params", None) is not None:
        header["derived_params"] = args.derived_params
    writer = OutputWriter(out, header, resume=resume)
    schedule = Schedule(out / CHECKPOINT, args.checkpoint_every)
    sim = Simulation.from_scene(scene, writer, progress=not args.no_progress, extra_observers=extra_observers,
                                extra_monitors=extra_monitors, checkpoints=schedule)
    sim.echo_warnings = True  # each validity warning on stderr when it happens; the summary lists them again
    if resume:
        try:
            sim.restore(schedule.path)
        except ValueError:
            writer.close()
            raise
        print(f"warpsph: resuming {case} in {out} at t = {sim.state.time:.4g} s (step {sim.steps}) of "
              f"{scene.t_end:.4g} s, {scene.model.n} particles on {device}")
    else:
        print(f"warpsph: {case} with {scene.model.n} particles on {device}, to t = {scene.t_end:.4g} s")
    base = {"case": case, "t_end_s": scene.t_end, "particles": scene.model.n, "device": device}
    try:
        result = sim.run()
    except (SimulationError, RunInterrupted, KeyboardInterrupt) as err:
        have_checkpoint = schedule.path.is_file()
        so_far = {**base, "time_s": sim.state.time, "steps": sim.steps, "run_warnings": sim.warnings}
        if isinstance(err, SimulationError):
            status, code, line = "unstable", EXIT_UNSTABLE, f"simulation stopped: {err}"
            so_far["error"] = str(err)  # the message names the quantity, where and when
            if have_checkpoint:  # resuming would repeat the blow-up: the run is over
                schedule.path.unlink()
                have_checkpoint = False
        else:
            status = "interrupted"
            term = isinstance(err, RunInterrupted) and err.signal == "SIGTERM"
            code = EXIT_TERMINATED if term else EXIT_INTERRUPTED
            line = f"interrupted ({'SIGTERM' if term else 'Ctrl-C'}) at t = {sim.state.time:.6g} s, step {sim.steps}"
            if not isinstance(err, RunInterrupted):  # a second Ctrl-C: stopped inside a step (or a checkpoint write)
                writer.log.error(line + " (inside a step)")
                schedule.path.with_name(schedule.path.name + ".tmp").unlink(missing_ok=True)
            if have_checkpoint:
                line += (f"; checkpoint {schedule.path}" if isinstance(err, RunInterrupted) else
                         f"; the last checkpoint ({schedule.path}) is kept")
                line += f"\ncontinue with: warpsph resume {out}"
                so_far["checkpoint"] = str(schedule.path)
                so_far["resume_command"] = f"warpsph resume {out}"
        return _end_early(writer, viz, out, status, so_far, line, code)
    try:
        summary = {"status": "finished", **(scene.finish(result, writer) if scene.finish else {})}
    except KeyboardInterrupt:  # Ctrl-C while the case writes its final outputs: the stepping is complete
        so_far = {**base, "time_s": sim.state.time, "steps": sim.steps, "run_warnings": sim.warnings}
        line = (f"interrupted (Ctrl-C) while writing the final outputs (the stepping had finished: t = "
                f"{sim.state.time:.6g} s, step {sim.steps})")
        try:
            sim.save_checkpoint(schedule.path)
            line += f"; checkpoint {schedule.path}\ncontinue with: warpsph resume {out}"
            so_far.update(checkpoint=str(schedule.path), resume_command=f"warpsph resume {out}")
        except BaseException:  # a second Ctrl-C: no new checkpoint, the summary so far still written
            schedule.path.with_name(schedule.path.name + ".tmp").unlink(missing_ok=True)
            if schedule.path.is_file():  # an earlier periodic checkpoint: resume repeats the steps after it
                line += f"; the last checkpoint ({schedule.path}) is kept\ncontinue with: warpsph resume {out}"
                so_far.update(checkpoint=str(schedule.path), resume_command=f"warpsph resume {out}")
        writer.log.error(line.split("\n")[0])
        return _end_early(writer, viz, out, "interrupted", so_far, line, EXIT_INTERRUPTED)
    summary.update({"steps": result.steps, "wall_time_s": result.wall_time, "particles": scene.model.n,
                    "ms_per_step": 1e3 * result.wall_time / max(result.steps, 1), "device": device,
                    "removed": result.diagnostics.removed, "checkpoints_written": schedule.written})
    if sim.resumed_from is not None:  # wall_time_s and steps count every segment; this one's share apart
        summary["resumed_at_s"] = sim.resumed_from["time"]
        summary["wall_time_before_resume_s"] = sim.resumed_from["wall_s"]
        summary["steps_before_resume"] = sim.resumed_from["steps"]
    if viz is not None:
        summary["viz_overhead_fraction"] = viz.overhead
    summary["run_warnings"] = list(result.warnings)  # always present (docs/outputs.md): [] for a clean run
    if result.warnings:  # the run's validity warnings also join the case's in the summary's one list
        summary["warnings"] = list(summary.get("warnings") or []) + result.warnings
    writer.json("summary.json", summary)
    if schedule.path.is_file():  # the run is complete: nothing left to resume
        schedule.path.unlink()
    writer.close()
    _close_viz(viz)
    print(format_summary(jsonable(summary)))  # its WARNING lines: the run's validity warnings and the case's
    print(f"outputs in {out} (open {out / 'series.pvd'} in ParaView; every number in {out / 'summary.json'})")
    return EXIT_OK


def _end_early(writer, viz, out, status: str, so_far: dict, line: str, code: int) -> int:
    """A run that ended before its finished summary: summary.json with the status and what is known so far, the
    line on stderr, the writer and viewer closed; the exit code."""
    writer.json("summary.json", {"status": status, **so_far})
    print(f"warpsph: {line}\noutputs so far are in {out}", file=sys.stderr)
    writer.close()
    _close_viz(viz)
    return code


def _close_viz(viz):
    note = viz.close() if viz is not None else None
    if note:
        print(f"warpsph: warning: {note}", file=sys.stderr)


def cmd_sweep(args):
    from . import sweep

    sets = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set expects key=value, got {item!r}")
        sets[key.strip()] = value.strip()
    grid = sweep.parse_grid(args.grid)
    points = sweep.read_points(args.points) if args.points else None
    if not grid and not points:
        raise ValueError("give at least one --grid key=v1,v2,... or --points FILE")
    result = sweep.run_sweep(args.case, grid, points, sets, args.out or f"runs/sweep_{args.case}",
                             scheduler=args.scheduler, workers=args.workers, device=args.device,
                             progress=not args.no_progress)
    counts = {s: sum(r["status"] == s for r in result.rows) for s in ("ok", "failed", "refused")}
    fails = sum(r.get("verdict") == "fails" for r in result.rows)
    checked = any(r.get("verdict") is not None for r in result.rows)  # only a case with a substrate has the check
    print(f"warpsph: {len(result.rows)} points ({counts['ok']} ok, {counts['failed']} failed, {counts['refused']} "
          f"refused; {result.ran} run now, {result.resumed} earlier) in {result.wall_s:.1f} s"
          + (f"; {fails} fail the substrate check" if checked else ""))
    print(f"table {result.out / 'results.csv'}" + "".join(f", map {m}" for m in result.maps))
    for r in result.rows:
        if r["status"] != "ok":
            print(f"warpsph: {r['status']}: {r['error']}", file=sys.stderr)
    return 0 if counts["failed"] == counts["refused"] == 0 else 4


def cmd_verify(args):
    from .registry import get_case
    from warpsph.precision import resolve_device

    if args.case == "fem":
        import solid.verification as mod
    else:
        try:
            mod = get_case(args.case)
        except ValueError as err:
            raise ValueError(str(err).split("; cases:")[0] + f"; cases with a verification: {', '.join(verifiable())}"
                             ) from None
    if not hasattr(mod, "verify"):
        raise ValueError(f"case {args.case!r} has no verification; cases with one: {', '.join(verifiable())}")
    levels = None
    if args.levels and args.case == "heat_laplacian":
        raise ValueError("--levels does not apply to heat_laplacian (the fixed grid of the paper's Fig. 3)")
    if args.levels:
        try:
            levels = tuple(int(v) for v in args.levels.split(","))
        except ValueError:
            raise ValueError(f"--levels expects comma-separated integers, got {args.levels!r}") from None
        if len(set(levels)) != len(levels):
            raise ValueError(f"--levels repeats a level ({args.levels!r}): each resolution once, for the rates")
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(sys.stderr):  # Warp's banners and module-load lines stay off the JSON
        device = resolve_device(args.device)
        kwargs = {} if args.precision is None else {"precision": args.precision}
        rows = mod.verify(device=device, levels=levels, **kwargs)
    if args.json:
        print(json.dumps(rows, indent=1, default=float))
    else:
        for r in rows:
            print(verify_row_line(r))
        print(f"total {time.perf_counter() - t0:.1f} s (--json: every field)")
    return 0


def verifiable() -> list[str]:
    """The cases that have a verification, and fem."""
    import importlib

    from .registry import CASE_MODULES

    return [name for name, module in CASE_MODULES.items()
            if hasattr(importlib.import_module(module), "verify")] + ["fem"]


def verify_row_line(row: dict) -> str:
    """One verification row in words for the console: its scalar fields (numbers to 4 digits), those of a
    nested record (the errors) one level down; lists and deeper records left to --json."""
    parts = []
    items = []
    for key, value in row.items():
        if isinstance(value, dict):
            items += [(k, v) for k, v in value.items() if not isinstance(v, (dict, list))]
        else:
            items.append((key, value))
    for key, value in items:
        if isinstance(value, bool) or value is None:
            parts.append(f"{key} {value}")
        elif isinstance(value, float):
            parts.append(f"{key} {value:.4g}")
        elif isinstance(value, (int, str)):
            parts.append(f"{key} {value}")
    return ", ".join(parts)


def cmd_check(args):
    from . import check

    from warpsph.precision import resolve_device

    resolve_device(args.device)  # a bad --device: one line, before any probe
    known = {p.name for p in check.probes()}
    unknown = [n for n in args.only if n not in known]
    if unknown:
        raise ValueError(f"--only: no probe named {unknown[0]!r} (warpsph check --list shows them)")
    if args.list:
        print(check.listing(quick=args.quick))
        return 0
    show = None if args.json or args.markdown else (lambda r: print(check.format_row(r), flush=True))
    with contextlib.redirect_stdout(sys.stderr) if args.json or args.markdown else contextlib.nullcontext():
        results = check.run_suite(full=not args.quick, device=args.device, names=tuple(args.only), progress=show)
    c = check.counts(results)
    if args.json:
        print(json.dumps({"counts": c, "rows": [r.row() for r in results]}, indent=1, default=str))
    elif args.markdown:
        print(check.markdown_table(results))
    else:
        print(f"{c['probes']} probes: {c['stable']} stable, {c['refused']} refused, {c['stopped']} stopped, "
              f"{c['warned']} warned; {c['passed']} as expected, {c['failed']} not")
    return 0 if c["failed"] == 0 else 1


NO_DRIVER_NOTE = "Could not find or load the NVIDIA CUDA driver"


def init_warp_quietly(wp):
    """wp.init() with its native stderr captured: Warp's note that a machine has no CUDA driver (printed by its C
    library on every CPU-only run) is dropped, anything else it says is passed on."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            wp.init()
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        tmp.seek(0)
        said = tmp.read().decode(errors="replace")
    for line in said.splitlines():
        if line.strip() and NO_DRIVER_NOTE not in line:
            print(line, file=sys.stderr)


def cmd_report(args):
    from . import report
    from warpsph.precision import resolve_device

    cases = report.select_cases(args.cases)  # every check before any work: ValueError naming the option
    merged = [row for path in args.merge for row in report.load_merge(pathlib.Path(path))]
    if args.merge_only and not merged:
        raise ValueError("--merge-only needs at least one --merge DIR")
    notices: list[str] = []
    device = resolve_device(args.device, notice=notices.append)
    out = pathlib.Path(args.out or ("runs/report_quick" if args.quick else "runs/report"))
    report.prepare_report_out(out)
    for line in notices if not args.merge_only else ():  # after the --out check: bad input gets one line
        print(line, file=sys.stderr)
    with contextlib.redirect_stdout(sys.stderr):  # Warp's module-load lines stay off the summary
        result = report.build_report(device, args.quick, cases, merged,
                                     progress=lambda line: print(f"warpsph: {line}", file=sys.stderr),
                                     run=not args.merge_only)
    report.write_report(result, out, cases)
    for line in report.row_lines(result, cases):  # one line per case and level (stdout: the log of the report)
        print(f"warpsph: {line}")
    bad = report.outside(result)
    shown = sum(1 for c in cases if result["cases"].get(c.case, {}).get("rows"))
    print(f"warpsph: report of {shown} case(s) in {result['meta']['total_wall_time_s']:.0f} s: "
          f"{out / 'report.md'}, {out / 'report.json'}")
    for line in bad:
        print(f"warpsph: outside tolerance: {line}")
    return 1 if bad else 0


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    import warp as wp

    if not (args.verbose or os.environ.get("WARPSPH_VERBOSE")):  # Warp's banner and module loads on request
        wp.config.quiet = True  # warp-lang <= 1.x
        if hasattr(wp, "LOG_WARNING"):  # newer releases: log levels
            wp.config.log_level = wp.LOG_WARNING
        if args.command not in ("cases", "materials"):
            init_warp_quietly(wp)
    try:
        if hasattr(args, "threads"):  # the commands that step particles
            from warpsph import threads

            if args.threads is not None:
                threads.set_cpu_threads(threads.parse_count(args.threads, "--threads"))
            threads.cpu_threads()  # a bad WARPSPH_CPU_THREADS is refused here, before any work
            from warpsph.solver import reuse_pairs_default

            reuse_pairs_default()  # and a bad WARPSPH_REUSE_PAIRS
        if args.command == "cases":
            return cmd_cases()
        if args.command in ("run", "resume"):  # a closed stdout (`| head`) must not end a run: its outputs are files
            saved, sys.stdout = sys.stdout, _PipeSafe(sys.stdout)
            try:
                return cmd_run(args) if args.command == "run" else cmd_resume(args)
            finally:
                sys.stdout = saved
        if args.command == "materials":
            from warpsph.materials import describe

            print(describe())
            return 0
        if args.command == "sweep":
            return cmd_sweep(args)
        if args.command == "check":
            return cmd_check(args)
        if args.command == "report":
            return cmd_report(args)
        return cmd_verify(args)
    except ValueError as err:
        print(f"warpsph: error: {err}", file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print("warpsph: interrupted (Ctrl-C)", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `warpsph cases | head -1`: the reader left; say nothing more
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
