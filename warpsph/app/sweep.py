"""Process-window sweeps: many runs of one case over a grid of parameters, on Dask.distributed (issue 14).

``run_sweep(case, grid={...}, points=[...], sets={...}, out=...)`` (and ``warpsph sweep``) runs every point (the
Cartesian product of the grid, times the rows of a points list) as one task on a Dask cluster: by default a local
one (``local_cluster``: one worker per GPU, each pinned to its card by ``CUDA_VISIBLE_DEVICES``, else one per core;
one thread per worker, worker processes, a memory limit), or any running scheduler (``scheduler="tcp://..."``,
e.g. a dask-jobqueue cluster, docs/sweep.md).

Each point writes the outputs of ``warpsph run`` into ``OUT/points/<name>/`` (the name is made of the point's own
parameters) with ``summary.json`` last; ``OUT/results.csv`` and ``OUT/results.parquet`` hold one row per point
(``COLUMNS``), ``OUT/map_<key1>_<key2>.png`` the process-window maps (safety factor of the substrate's failure
check). The sweep is resumable: a point whose folder holds a summary.json of the same parameters is not run again;
a point that failed (its message is in the table and in ``points/<name>/point.json``) or whose folder was removed
is run by the next call of the same command. Validation comes first: an unknown key or a value its parameter
refuses on its own stops the sweep before any task starts (ValueError naming the key); a point whose combination
of values the case refuses (e.g. diameter < 8 dx), or a points-list row with a value the case refuses, is
recorded as ``refused`` and the others run.

Inside a task the FE solves run in line (``fe_worker=off`` unless given): Dask's worker processes are daemonic and
may not fork the FE worker process, and a worker has one core anyway. All points share one substrate cache folder
(``OUT/fe_cache`` unless ``fe_cache`` is given) and each worker process keeps Warp's compiled kernels and its last
assembled substrate, so the second point on a worker skips both.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import itertools
import json
import logging
import math
import os
import pathlib
import re
import shutil
import signal
import threading
import time
import traceback
from dataclasses import dataclass, field

DEVICE_ENV = "WARPSPH_SWEEP_DEVICE"  # set in each local worker's environment: the device its tasks use

# the results table after the point's parameters: (column, unit / meaning)
COLUMNS = (
    ("status", "ok, failed (the run stopped or crashed; see error) or refused (the parameters were refused)"),
    ("error", "the message of a failed or refused point"),
    ("resumed", "true: the result is an earlier run's (its folder held a finished summary)"),
    ("peak_surface_temperature_c", "largest substrate surface temperature over the output times [C]"),
    ("peak_von_mises_pa", "largest von Mises stress in the substrate over the FE solves of the run [Pa]"),
    ("peak_max_principal_pa", "largest maximum principal stress over the FE solves of the run [Pa]"),
    ("wetted_diameter_m", "wetted diameter (spread) at the end of the run [m]"),
    ("spread_factor", "wetted diameter at the end / droplet diameter [-]"),
    ("fluid_lost_mass_fraction", "fluid mass removed by the end of the run [-]"),
    ("plausibility_ok", "plausibility checks with verdict ok"),
    ("plausibility_suspect", "plausibility checks with verdict suspect"),
    ("substrate", "substrate material preset"),
    ("failure_criterion", "max_principal (brittle) or von_mises (ductile)"),
    ("strength_pa", "tensile (max_principal) or yield (von_mises) strength [Pa]"),
    ("peak_stress_pa", "peak over the run of the criterion's stress [Pa]"),
    ("safety_factor", "strength / peak stress [-] (empty: no tensile stress)"),
    ("required_safety_factor", "threshold of the verdict [-]"),
    ("verdict", "ok (safety factor >= required) or fails"),
    ("worst_x_m", "where the criterion's peak occurs: x [m] (impact axis at x = y = 0)"),
    ("worst_y_m", "y [m] (0 in 2D)"),
    ("worst_z_m", "height [m] (top surface at 0, negative inside the substrate)"),
    ("worst_time_s", "when the criterion's peak occurs [s]"),
    ("build_s", "scene set-up: particles, FE assembly and AMG hierarchy (or their cache) [s]"),
    ("fe_setup_s", "this point's AMG set-up [s] (0: reused the worker's substrate)"),
    ("fe_setup_method", "how the AMG hierarchy was obtained (e.g. from the cache)"),
    ("steps", "time steps"),
    ("run_wall_s", "the time-stepping loop [s]"),
    ("point_wall_s", "the whole task: build, run, outputs [s]"),
    ("device", "Warp device of the run"),
    ("worker", "Dask worker that ran it"),
)


@dataclass(frozen=True)
class Point:
    """One point of a sweep: its own parameters (those of the grid or points list) and its folder name."""

    values: dict
    name: str


@dataclass(frozen=True)
class SweepResult:
    rows: list
    out: pathlib.Path
    ran: int  # points run by this call
    resumed: int  # points taken from an earlier call
    maps: list = field(default_factory=list)
    wall_s: float = 0.0


# ------------------------------------------------------------------------------------------------------------
# the points
# ------------------------------------------------------------------------------------------------------------
def parse_grid(items: list[str]) -> dict[str, list[str]]:
    """``["key=v1,v2", ...]`` (from --grid) -> {key: ["v1", "v2"]}; ValueError naming a malformed item."""
    grid: dict[str, list[str]] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        values = [v.strip() for v in text.split(",") if v.strip()]
        if not sep or not key or not values:
            raise ValueError(f"--grid expects key=v1,v2,..., got {item!r}")
        if key in grid:
            raise ValueError(f"--grid {key} is given twice")
        if len(set(values)) != len(values):
            raise ValueError(f"--grid {key} repeats a value: {text!r}")
        grid[key] = values
    return grid


def read_points(path) -> list[dict]:
    """A points list: CSV (a header of parameter names, one point a row) or JSON (a list of objects)."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(f"--points {path}: no such file")
    if path.suffix.lower() == ".json":
        try:
            rows = json.loads(path.read_text())
        except json.JSONDecodeError as err:
            raise ValueError(f"--points {path}: not valid JSON ({err})") from None
        if not (isinstance(rows, list) and rows and all(isinstance(r, dict) and r for r in rows)):
            raise ValueError(f"--points {path}: expected a non-empty JSON list of objects (one per point)")
        return rows
    if path.suffix.lower() == ".csv":
        with open(path, newline="") as f:
            rows = [{k.strip(): v.strip() for k, v in row.items() if k and v is not None and v.strip()}
                    for row in csv.DictReader(f)]
        if not rows or not all(rows):
            raise ValueError(f"--points {path}: expected a header of parameter names and one row per point")
        return rows
    raise ValueError(f"--points {path}: expected a .csv or .json file")


def _text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.12g}"
    return str(value)


def point_name(values: dict) -> str:
    """Folder name of a point from its own parameters (sorted by key): 'fluid_temperature=80,impact_velocity=20';
    characters other than letters, digits and . _ + - become '_'; long names end in a hash of the parameters."""
    if not values:
        return "base"
    name = ",".join(f"{k}={re.sub(r'[^A-Za-z0-9._+-]', '_', _text(values[k]))}" for k in sorted(values))
    if len(name) > 120:
        digest = hashlib.sha1(json.dumps({k: _text(v) for k, v in sorted(values.items())}).encode()).hexdigest()
        name = f"{name[:100]}~{digest[:12]}"
    return name


def expand(case: str, grid: dict[str, list] | None = None, points: list[dict] | None = None,
           sets: dict | None = None) -> tuple[list[Point], list[tuple[Point, str]], object]:
    """The sweep's points: (valid points, [(refused point, message)], case module), validated before any work.
    grid: {key: [values]} (strings as from --grid, or typed values); points: rows of a points list; sets: the
    parameters every point shares. An unknown key, or a grid or ``sets`` value its parameter refuses on its own,
    raises ValueError naming the key; a point whose combination the case refuses is returned as refused."""
    from .registry import get_case

    from warpsph.scene import make_params

    mod = get_case(case)
    grid, points, sets = dict(grid or {}), list(points or [{}]), dict(sets or {})
    try:
        make_params(mod.Params, sets)
    except ValueError as err:
        raise ValueError(f"--set: {err}") from None
    swept = set(grid) | {k for row in points for k in row}
    both = swept & set(sets)
    if both:
        raise ValueError(f"{', '.join(sorted(both))} is both swept and set (--set); give it in one place")
    for key, values in grid.items():
        for value in values:
            try:
                make_params(mod.Params, {**sets, key: value})
            except ValueError as err:
                raise ValueError(f"--grid {key}={value}: {err}") from None
    valid, refused, seen = [], [], {}
    for row in points:
        for combo in itertools.product(*grid.values()):
            given = {**row, **dict(zip(grid, combo))}
            try:
                params = make_params(mod.Params, {**sets, **given})
            except ValueError as err:
                if any(k not in {f for f in mod.Params.__dataclass_fields__} for k in given):
                    raise ValueError(f"--points: {err}") from None  # an unknown key: every row would fail
                typed = {k: _typed(mod.Params, k, v) for k, v in given.items()}
                refused.append((Point(typed, point_name(typed)), str(err)))
                continue
            typed = {k: getattr(params, k) for k in given}
            point = Point(typed, point_name(typed))
            if point.name in seen:
                raise ValueError(f"two points have the parameters {point.name} (a repeated row in --points?)")
            seen[point.name] = point
            valid.append(point)
    return valid, refused, mod


def _typed(params_cls, key: str, value):
    """A refused point's value as its parameter's type where it converts (a table column keeps one type)."""
    from warpsph.scene import _convert, _field_types

    if not isinstance(value, str):
        return value
    try:
        return _convert(key, _field_types(params_cls)[key], value)
    except ValueError:
        return value


# ------------------------------------------------------------------------------------------------------------
# the cluster
# ------------------------------------------------------------------------------------------------------------
def worker_specs(gpus: list[int], cores: int, memory_bytes: int, workers: int | None = None) -> dict:
    """The local workers: {name: {'env', 'device', 'nthreads', 'memory_limit'}}. With GPUs, one worker per GPU
    (``workers`` of them at most), pinned to it by CUDA_VISIBLE_DEVICES (its tasks see it as cuda:0); without, one
    per core (``workers`` if given), each with cores // workers CPU threads (WARPSPH_CPU_THREADS). Memory is shared
    evenly."""
    if gpus:
        chosen = gpus[: workers or len(gpus)]
        devices = [({"CUDA_VISIBLE_DEVICES": str(g), DEVICE_ENV: "cuda:0"}, f"cuda:{g}") for g in chosen]
    else:  # the cores shared out: a worker's neighbour passes run on cores // workers threads (warpsph.threads)
        n = workers or max(cores, 1)
        env = {"CUDA_VISIBLE_DEVICES": "", DEVICE_ENV: "cpu", "WARPSPH_CPU_THREADS": str(max(1, cores // n))}
        devices = [(env, "cpu")] * n
    limit = int(memory_bytes // len(devices))
    return {f"warpsph-{i}": {"env": env, "device": physical, "nthreads": 1, "memory_limit": limit}
            for i, (env, physical) in enumerate(devices)}


def local_gpus() -> list[int]:
    """CUDA device ordinals of this host (none without a driver)."""
    import warp as wp

    wp.init()
    return list(range(wp.get_cuda_device_count())) if wp.is_cuda_available() else []


def local_cluster(workers: int | None = None, gpus: list[int] | None = None, memory_bytes: int | None = None):
    """A Dask cluster on this host from ``worker_specs``: worker processes (not threads), one thread each, each
    with its memory limit and its device in its environment (DEVICE_ENV, CUDA_VISIBLE_DEVICES). Without GPUs a
    ``LocalCluster``; with GPUs its base class ``SpecCluster``, which gives each worker its own environment."""
    import psutil
    from distributed import LocalCluster, Nanny, Scheduler, SpecCluster

    gpus = local_gpus() if gpus is None else gpus
    memory_bytes = memory_bytes or int(0.9 * psutil.virtual_memory().total)
    specs = worker_specs(gpus, os.cpu_count() or 1, memory_bytes, workers)
    first = next(iter(specs.values()))
    if not gpus:
        return LocalCluster(n_workers=len(specs), threads_per_worker=1, processes=True,
                            memory_limit=first["memory_limit"], env=first["env"], dashboard_address=None,
                            silence_logs=logging.CRITICAL, name="warpsph-sweep")
    return SpecCluster(
        scheduler={"cls": Scheduler, "options": {"dashboard_address": None}},
        workers={name: {"cls": Nanny, "options": {"nthreads": 1, "memory_limit": s["memory_limit"], "env": s["env"],
                                                  "dashboard_address": None, "silence_logs": logging.CRITICAL}}
                 for name, s in specs.items()},
        silence_logs=logging.CRITICAL, name="warpsph-sweep")


# ------------------------------------------------------------------------------------------------------------
# one point (runs in a Dask worker)
# ------------------------------------------------------------------------------------------------------------
def _same_params(folder: pathlib.Path, params) -> bool:
    """The finished run in ``folder`` has these parameters (the FE cache folder and worker mode aside)."""
    from warpsph.output import jsonable

    try:
        stored = json.loads((folder / "params.json").read_text())["params"]
    except (OSError, ValueError, KeyError):
        return False
    ignore = ("fe_cache", "fe_worker")
    now = {k: v for k, v in jsonable(params).items() if k not in ignore}
    return {k: v for k, v in stored.items() if k not in ignore} == now


def run_point(case: str, values: dict, sets: dict, folder: str, device: str | None = None) -> dict:
    """Run one point into ``folder`` (the sweep owns it: an unfinished run there is removed first) and return its
    outcome: {status, error, device, worker, point_wall_s}; point.json in the folder records it too. Any error is
    caught and recorded, so one point never stops the others."""
    import warp as wp

    from .registry import get_case

    from .cli import RunStopped, init_warp_quietly, run_in_folder
    from warpsph.precision import resolve_device
    from warpsph.scene import make_params

    wp.config.quiet = True
    if hasattr(wp, "LOG_WARNING"):
        wp.config.log_level = wp.LOG_WARNING
    init_warp_quietly(wp)  # a worker process's first Warp use: no "no CUDA driver" line per worker
    try:
        from distributed import get_worker

        worker = get_worker().name
    except (ImportError, ValueError):
        worker = f"pid {os.getpid()}"
    folder = pathlib.Path(folder)
    outcome = {"status": "ok", "error": "", "device": None, "worker": str(worker)}
    t0 = time.perf_counter()
    try:
        device = resolve_device(device or os.environ.get(DEVICE_ENV) or None, notice=None)
        outcome["device"] = device
        params = make_params(get_case(case).Params, {**sets, **values})
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        run_in_folder(case, params, folder, device, progress=False, say=lambda text: None)
    except RunStopped as err:
        outcome.update(status="failed", error=str(err))
    except Exception as err:  # recorded: the other points go on
        outcome.update(status="failed", error=f"{type(err).__name__}: {err}")
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "traceback.txt").write_text(traceback.format_exc())
    outcome["point_wall_s"] = time.perf_counter() - t0
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "point.json").write_text(json.dumps(outcome, indent=1) + "\n")
    return outcome


# ------------------------------------------------------------------------------------------------------------
# the table and the maps
# ------------------------------------------------------------------------------------------------------------
def table_row(point: Point, folder: pathlib.Path, outcome: dict, resumed: bool, keys: list[str],
              params=None) -> dict:
    """The results-table row of a point: the swept keys' values (the resolved parameters', so a key a points-list
    row leaves out shows the value it ran with), then COLUMNS (from its summary.json when it ran)."""
    row = {k: getattr(params, k) if params is not None else point.values.get(k) for k in keys}
    diameter = getattr(params, "diameter", None)
    row.update({name: None for name, _ in COLUMNS})
    row.update(status=outcome.get("status"), error=outcome.get("error") or "", resumed=resumed,
               device=outcome.get("device"), worker=outcome.get("worker"), point_wall_s=outcome.get("point_wall_s"))
    summary_file = folder / "summary.json"
    if outcome.get("status") != "ok" or not summary_file.is_file():
        return row
    s = json.loads(summary_file.read_text())
    peak = s.get("peak_over_run") or {}
    measures = s.get("measures") or {}
    checks = s.get("plausibility") or {}
    failure = s.get("failure") or {}
    temps = measures.get("peak_surface_temperature_c")
    position = list(failure.get("position_m") or [])
    if len(position) == 2:  # 2D: (x, height)
        position = [position[0], 0.0, position[1]]
    wetted = s.get("final_wetted_diameter_m")
    row.update({
        "peak_surface_temperature_c": max(temps) if temps else None,
        "peak_von_mises_pa": peak.get("peak_von_mises_pa"),
        "peak_max_principal_pa": peak.get("max_principal_pa"),
        "wetted_diameter_m": wetted,
        "spread_factor": wetted / diameter if wetted is not None and diameter else None,
        "fluid_lost_mass_fraction": s.get("fluid_lost_mass_fraction"),
        "plausibility_ok": sum(c.get("verdict") == "ok" for c in checks.values()) if checks else None,
        "plausibility_suspect": sum(c.get("verdict") != "ok" for c in checks.values()) if checks else None,
        "substrate": failure.get("substrate"),
        "failure_criterion": failure.get("criterion"),
        "strength_pa": failure.get("strength_pa"),
        "peak_stress_pa": failure.get("peak_stress_pa"),
        "safety_factor": failure.get("safety_factor"),
        "required_safety_factor": failure.get("required_safety_factor"),
        "verdict": failure.get("verdict"),
        "worst_x_m": position[0] if position else None,
        "worst_y_m": position[1] if position else None,
        "worst_z_m": position[2] if position else None,
        "worst_time_s": failure.get("time_s"),
        "build_s": s.get("build_s"),
        "fe_setup_s": s.get("fe_setup_s"),
        "fe_setup_method": s.get("fe_setup_method"),
        "steps": s.get("steps"),
        "run_wall_s": s.get("wall_time_s"),
        "device": s.get("device", row["device"]),
    })
    if not failure:  # a case without a substrate check (poiseuille, dam_break, ...): its own scalar results
        known = {name for name, _ in COLUMNS} | set(keys) | {"wall_time_s", "ms_per_step", "checkpoints_written"}
        for key, value in s.items():
            if key not in known and isinstance(value, (int, float)) and not isinstance(value, bool):
                row[f"result_{key}"] = value
    return row


def write_table(rows: list[dict], out: pathlib.Path, keys: list[str], say=None) -> list[pathlib.Path]:
    """results.csv and results.parquet (temporary names, then renamed). Without pyarrow (a machine that has
    dask but not the whole [sweep] group) only results.csv, and ``say`` is told why."""
    extra = sorted({c for r in rows for c in r if c.startswith("result_")})  # a case's own results (table_row)
    columns = list(keys) + [name for name, _ in COLUMNS] + extra
    paths = [out / "results.csv", out / "results.parquet"]
    tmp = out / "results.csv.tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow(["" if r.get(c) is None else r.get(c) for c in columns])
    os.replace(tmp, paths[0])
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        if say is not None:
            say("warpsph: results.parquet not written: pyarrow is not installed (pip install -e \".[sweep]\"); "
                "results.csv holds the same table")
        return paths[:1]
    records = [{c: r.get(c) for c in columns} for r in rows]
    for c in columns:  # a column of mixed types (e.g. a refused row's unparsable value) is written as text
        kinds = {type(rec[c]) for rec in records if rec[c] is not None}
        if len(kinds - {int, float}) and len(kinds) > 1:
            for rec in records:
                rec[c] = None if rec[c] is None else _text(rec[c])
    table = pa.Table.from_pylist(records)
    tmp = out / "results.parquet.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, paths[1])
    return paths


def _unit(params_cls, key: str) -> str:
    from warpsph.scene import describe_params

    for name, _, _, help_ in describe_params(params_cls):
        if name == key:
            match = re.search(r"\[([^\]]+)\]", help_)
            return f" [{match.group(1)}]" if match else ""
    return ""


def plot_maps(rows: list[dict], keys: list[str], out: pathlib.Path, params_cls) -> list[pathlib.Path]:
    """One PNG per pair of swept keys with two or more values (at most 6): each cell the smallest safety factor
    over the other keys' values (the worst case), coloured around the required factor; failing cells marked
    'fails', failed or refused points grey. One swept key: the safety factor against it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    from matplotlib.colors import TwoSlopeNorm

    multi = [k for k in keys if len({_text(r.get(k)) for r in rows if r.get(k) is not None}) >= 2]
    ok = [r for r in rows if r["status"] == "ok" and r.get("verdict") is not None]
    if not multi or not ok:
        return []
    required = ok[0]["required_safety_factor"]
    if len(multi) == 1:  # one swept key: the safety factor against it
        return [_plot_line(ok, multi[0], required, out, params_cls)]
    factors = [r["safety_factor"] for r in ok if r["safety_factor"] is not None]
    # colour: log10 of the safety factor, red below the required factor, green above (no tension: the top)
    low = math.log10(required) - 0.3  # red at half the required factor
    top = max([math.log10(required) + 1.0] + [math.log10(f) for f in factors])
    paths = []
    for kx, ky in list(itertools.combinations(multi, 2))[:6]:
        placed = [r for r in rows if r.get(kx) is not None and r.get(ky) is not None]  # refused rows may lack one
        xs = sorted({r[kx] for r in placed}, key=lambda v: (isinstance(v, str), v))
        ys = sorted({r[ky] for r in placed}, key=lambda v: (isinstance(v, str), v))
        grid = [[math.nan] * len(xs) for _ in ys]
        worst = [[None] * len(xs) for _ in ys]
        placed_ids = {id(r) for r in placed}
        for r in (r for r in ok if id(r) in placed_ids):
            i, j = ys.index(r[ky]), xs.index(r[kx])
            sf = r["safety_factor"] if r["safety_factor"] is not None else math.inf
            if math.isnan(grid[i][j]) or sf < grid[i][j]:
                grid[i][j], worst[i][j] = sf, r["verdict"]
        fig, ax = plt.subplots(figsize=(2.2 + 1.3 * len(xs), 1.4 + 1.0 * len(ys)), constrained_layout=True)
        shown = [[top if math.isinf(v) else (math.log10(v) if not math.isnan(v) else math.nan) for v in line]
                 for line in grid]
        cmap = matplotlib.colormaps["RdYlGn"].with_extremes(bad="0.8")
        image = ax.imshow(shown, origin="lower", cmap=cmap, aspect="auto",
                          norm=TwoSlopeNorm(vcenter=math.log10(required), vmin=low, vmax=top))
        for i in range(len(ys)):
            for j in range(len(xs)):
                v = grid[i][j]
                text = ("failed /\nrefused" if math.isnan(v) else
                        ("no tension" if math.isinf(v) else f"{v:.3g}") + ("\nfails" if worst[i][j] == "fails" else ""))
                ax.text(j, i, text, ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(xs)), [_text(v) for v in xs])
        ax.set_yticks(range(len(ys)), [_text(v) for v in ys])
        ax.set_xlabel(kx + _unit(params_cls, kx))
        ax.set_ylabel(ky + _unit(params_cls, ky))
        ax.set_title(f"substrate safety factor ({_criteria(ok)}), required {required:g}", fontsize=9)
        bar = fig.colorbar(image, ax=ax, label="safety factor: strength / peak stress [-]" +
                           (" (worst over the other keys)" if len(multi) > 2 else ""))
        bar.ax.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{10 ** v:.3g}"))
        path = out / f"map_{kx}_{ky}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths


def _criteria(rows: list[dict]) -> str:
    names = sorted({r.get("failure_criterion") for r in rows} - {None})
    return names[0] if len(names) == 1 else "each substrate's criterion: " + ", ".join(names)


def _plot_line(ok: list[dict], key: str, required: float, out: pathlib.Path, params_cls) -> pathlib.Path:
    """Safety factor against the one swept key (its smallest value where several points share a value)."""
    import matplotlib.pyplot as plt

    values = sorted({r[key] for r in ok if r["safety_factor"] is not None}, key=lambda v: (isinstance(v, str), v))
    worst = [min(r["safety_factor"] for r in ok if r[key] == v and r["safety_factor"] is not None) for v in values]
    fig, ax = plt.subplots(figsize=(5.5, 3.8), constrained_layout=True)
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
    ax.plot(values if numeric else [_text(v) for v in values], worst, "o-",
            label="safety factor: strength / peak stress")
    ax.axhline(required, color="tab:red", ls="--", label=f"required {required:g}")
    ax.set_yscale("log")
    ax.set_xlabel(key + _unit(params_cls, key))
    ax.set_ylabel("safety factor [-]")
    ax.set_title(f"substrate safety factor ({_criteria(ok)})", fontsize=9)
    ax.legend(fontsize=8)
    path = out / f"map_{key}.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# ------------------------------------------------------------------------------------------------------------
# the sweep
# ------------------------------------------------------------------------------------------------------------
def prepare_sweep_out(out: pathlib.Path, case: str) -> None:
    """OUT ready before any task: a new or empty folder, or an earlier sweep of this case (its sweep.json), which is
    resumed; anything else is refused (ValueError)."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file, not a folder")
    marker = out / "sweep.json"
    if out.is_dir() and any(out.iterdir()):
        if not marker.is_file():
            raise ValueError(f"--out {out} is a non-empty folder that holds no earlier warpsph sweep: choose a new "
                             "or empty folder")
        earlier = json.loads(marker.read_text()).get("case")
        if earlier != case:
            raise ValueError(f"--out {out} holds a sweep of case {earlier!r}, not {case!r}: choose another folder")
        return
    try:
        (out / "points").mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"--out {out} is not a writable folder ({err.strerror or err})") from None


@contextlib.contextmanager
def _workers_ignore_ctrl_c():
    """SIGINT ignored while the local workers start: the worker processes inherit that (and CPython then installs
    no KeyboardInterrupt handler in them), so a later Ctrl-C reaches this process alone, which closes the cluster,
    instead of printing a traceback from every worker. A Ctrl-C during the start itself (a few seconds) is
    ignored. (Blocking SIGINT instead, to deliver it after the start, did not reach the spawned workers.)"""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def run_sweep(case: str, grid: dict | None = None, points: list[dict] | None = None, sets: dict | None = None,
              out="runs/sweep", scheduler: str | None = None, workers: int | None = None, client=None,
              device: str | None = None, progress: bool = True, say=print) -> SweepResult:
    """Run a sweep (see the module docstring) and write OUT/results.csv, OUT/results.parquet and the maps.

    grid: {key: [values]} (the Cartesian product); points: a list of {key: value} (each combined with the grid);
    sets: the parameters every point shares; out: the sweep folder; scheduler: address of a running Dask
    scheduler (None: a local cluster of ``workers`` workers, see ``local_cluster``); client: an existing
    distributed.Client instead (the caller keeps it); device: the Warp device of every task (None: the worker's,
    see DEVICE_ENV, else CUDA when present). Raises ValueError before any task for bad input."""
    try:
        import dask
        from distributed import Client
    except ImportError as err:  # the optional group is not installed: one line, nothing written
        raise ValueError(f"warpsph sweep needs Dask ({err.name} is not installed): pip install -e \".[sweep]\"") \
            from None

    from warpsph.output import jsonable
    from warpsph.scene import make_params

    out = pathlib.Path(out)
    if workers is not None and workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    if device is not None:
        from warpsph.precision import resolve_device

        device = resolve_device(device)
    valid, refused, mod = expand(case, grid, points, sets)
    given = [(sets or {}).get("fe_worker")] + [p.values.get("fe_worker") for p in valid]  # unset: off, below
    if dask.config.get("distributed.worker.daemon", True) and "process" in given:
        raise ValueError("fe_worker=process cannot run in a sweep: Dask's worker processes are daemonic "
                         "(distributed.worker.daemon) and may not start the FE worker process; leave fe_worker out "
                         "(the sweep solves in line, fe_worker=off)")
    own = None  # a client this call opens, and closes
    if client is None and scheduler:
        try:
            client = own = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as err:
            raise ValueError(f"--scheduler {scheduler}: no Dask scheduler answers there ({err})") from None
    try:
        prepare_sweep_out(out, case)
        sets = dict(sets or {})
        swept = list(dict.fromkeys([k for row in (points or [{}]) for k in row] + list(grid or {})))
        fields = mod.Params.__dataclass_fields__
        if "fe_worker" not in sets and "fe_worker" not in swept and "fe_worker" in fields:
            sets["fe_worker"] = "off"  # daemonic Dask workers may not fork the FE worker
        if "fe_cache" not in sets and "fe_cache" not in swept and "fe_cache" in fields:
            sets["fe_cache"] = str((out / "fe_cache").resolve())
        (out / "sweep.json").write_text(json.dumps(jsonable({"case": case, "grid": grid or {},
                                                             "points": points or [], "sets": sets}), indent=1) + "\n")
        t0 = time.perf_counter()
        rows, todo, resumed = {}, [], 0
        for point in valid:
            folder = out / "points" / point.name
            params = make_params(mod.Params, {**sets, **point.values})
            record = folder / "point.json"
            if (folder / "summary.json").is_file() and record.is_file() and _same_params(folder, params):
                rows[point.name] = table_row(point, folder, json.loads(record.read_text()), True, swept, params)
                resumed += 1
            else:
                todo.append((point, params))
        for point, message in refused:
            rows[point.name] = table_row(point, out / "points" / point.name,
                                         {"status": "refused", "error": message}, False, swept)
        say(f"warpsph: sweep of {case}: {len(valid) + len(refused)} points, {len(todo)} to run, {resumed} done "
            "earlier" + (f", {len(refused)} refused" if refused else "") + f"; outputs in {out}")
        for point, message in refused:
            say(f"warpsph: refused {point.name}: {message}")
        if todo and client is None:
            with _workers_ignore_ctrl_c():
                cluster = local_cluster(workers, gpus=[] if device == "cpu" else None)  # cpu: one per core
            with cluster, Client(cluster) as local:
                _submit(local, case, todo, sets, out, device, progress, rows, swept)
        elif todo:
            _submit(client, case, todo, sets, out, device, progress, rows, swept)
        table = [rows[p.name] for p in valid] + [rows[p.name] for p, _ in refused]
        write_table(table, out, swept, say)
        maps = plot_maps(table, swept, out, mod.Params)
        return SweepResult(table, out, len(todo), resumed, maps, time.perf_counter() - t0)
    finally:
        if own is not None:
            own.close()


def _submit(client, case: str, todo: list, sets: dict, out: pathlib.Path, device, progress: bool, rows: dict,
            swept: list[str]):
    """Run the points ``todo`` [(Point, params)] as tasks on ``client``; their table rows go into ``rows``."""
    from distributed import as_completed

    futures = {client.submit(run_point, case, point.values, sets, str(out / "points" / point.name), device,
                             pure=False): (point, params) for point, params in todo}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(futures), desc="sweep", unit="point")
    for future in as_completed(futures):
        point, params = futures[future]
        try:
            outcome = future.result()
        except Exception as err:  # the worker died (e.g. killed for memory): recorded, the rest go on
            outcome = {"status": "failed", "error": f"{type(err).__name__}: {err}"}
        rows[point.name] = table_row(point, out / "points" / point.name, outcome, False, swept, params)
        if bar is not None:
            bar.update()
            bar.set_postfix_str(f"{point.name}: {outcome['status']}")
    if bar is not None:
        bar.close()
