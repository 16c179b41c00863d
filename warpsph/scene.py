"""What a case module provides, and the keyword-parameter machinery shared by the Python API and the CLI.

A case is a module in ``cases/`` with
  * ``Params``: a frozen dataclass of its parameters (SI units, documented defaults: the one place they live),
  * ``build(params, device=None) -> Scene``,
  * ``verify(device=None, precision="float32", levels=None) -> list[dict]`` (optional),
  * ``DESCRIPTION``: one line for ``warpsph cases``.
Observers and monitors that keep a history the case's ``finish`` needs list their owners in
``Scene.checkpointed`` so that a resumed run has it too (``warpsph resume``).
"""

from __future__ import annotations

import dataclasses
import difflib
import typing
from dataclasses import dataclass, field
from typing import Callable

from .model import Model
from .precision import PRECISIONS
from .solver import TimeStepping


@dataclass
class Scene:
    name: str
    model: Model
    t_end: float
    time_stepping: TimeStepping
    output_interval: float
    observers: tuple[Callable, ...] = ()
    finish: Callable | None = None  # finish(result, writer) -> dict of case outputs (CSV, plots, summary)
    monitors: tuple[Callable, ...] = ()  # f(sim, state, diagnostics) after every step
    params: object = None
    extra: dict = field(default_factory=dict)
    # objects with state_dict() / load_state_dict(d) (numbers, strings, numpy arrays, nested dicts, lists, tuples)
    # that observers or monitors fill during a run: their state goes into checkpoints (warpsph.checkpoint)
    checkpointed: dict = field(default_factory=dict)


class ListHistory:
    """Named lists that a case's observers append to, for ``Scene.checkpointed``: ``state_dict`` copies them,
    ``load_state_dict`` refills the same list objects in place (the observers keep their references)."""

    def __init__(self, **lists: list):
        self.lists = lists

    def state_dict(self) -> dict:
        return {name: list(values) for name, values in self.lists.items()}

    def load_state_dict(self, state: dict):
        for name, values in self.lists.items():
            values[:] = state[name]


def _field_types(cls) -> dict[str, type]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


def _convert(name: str, kind, text: str):
    origin = typing.get_origin(kind)
    args = typing.get_args(kind)
    if origin is typing.Union or str(origin) == "<class 'types.UnionType'>":
        non_none = [a for a in args if a is not type(None)]
        if type(None) in args and text.lower() in ("none", "null", ""):
            return None
        kind = non_none[0]
    try:
        if kind is bool:
            low = text.lower()
            if low in ("1", "true", "yes", "on"):
                return True
            if low in ("0", "false", "no", "off"):
                return False
            raise ValueError
        if kind is int:
            return int(text)
        if kind is float:
            return float(text)
        if kind is str:
            return text
    except ValueError:
        pass
    else:
        raise ValueError(f"parameter {name!r} has unsupported type {kind}")
    raise ValueError(f"parameter {name!r} expects {kind.__name__}, got {text!r}")


def make_params(cls, overrides: dict | None = None, strings: list[str] | None = None, parse_text: bool = True):
    """Params instance from keyword overrides (typed values) and/or 'key=value' strings (as from --set).
    Unknown keys are refused with the closest valid names; values are type-checked. ``parse_text``: a string
    override of a non-string field is parsed as --set text would be (the sweep's grid and points lists); the
    Python API and ``run --params`` pass False, so that a JSON "8" for an integer field is refused (ints are ints)."""
    types = _field_types(cls)
    values = {}
    items = list((overrides or {}).items())
    for s in strings or []:
        if "=" not in s:
            raise ValueError(f"--set expects key=value, got {s!r}")
        key, text = s.split("=", 1)
        items.append((key.strip(), _convert(key.strip(), types.get(key.strip(), str), text.strip())
                      if key.strip() in types else text))
    for key, value in items:
        if key not in types:
            close = difflib.get_close_matches(key, types, n=3, cutoff=0.5)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            parts = cls.__module__.split(".")
            owner = f"case {parts[1]}" if parts[0] == "cases" and len(parts) > 1 else cls.__qualname__
            raise ValueError(f"unknown parameter {key!r} for {owner}{hint} (valid: {', '.join(types)})")
        kind = types[key]
        textual = kind is str or (typing.get_origin(kind) and str in typing.get_args(kind))
        if isinstance(value, str) and not textual and parse_text:
            value = _convert(key, kind, value)
        values[key] = _checked(key, kind, value)
    if values.get("precision") is not None and values["precision"] not in PRECISIONS:
        # every case's precision field: refused here, before the device is probed (one line, not two)
        raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}, got {values['precision']!r}")
    return cls(**values)


def derived_fields(params, overrides: dict | None = None, strings: list[str] | None = None) -> list[str]:
    """The fields of ``params`` (made by make_params from these overrides / --set strings) that the case filled in
    itself: not given, and no longer at their declared default (a preset's material values, a coefficient chosen
    from the run's length, a ratio resolved by dimension). A run's params.json lists them (``derived_params``) so
    that ``--params`` re-derives them from the parameters given then instead of freezing them."""
    given = set(overrides or {}) | {s.split("=", 1)[0].strip() for s in strings or [] if "=" in s}
    out = []
    for f in dataclasses.fields(params):
        if f.name in given or f.default is dataclasses.MISSING:
            continue
        if getattr(params, f.name) != f.default:
            out.append(f.name)
    return out


FLOAT_RANGE = (1e-30, 1e30)  # |value| of a float parameter (SI): beyond it powers of dx or h under/overflow


def _checked(name: str, kind, value):
    """The value as the field's type, or ValueError naming the parameter: floats finite (no nan/inf), ints whole,
    bools and strings as such; None only where the field is Optional."""
    args = typing.get_args(kind)
    if typing.get_origin(kind) is typing.Union or str(typing.get_origin(kind)) == "<class 'types.UnionType'>":
        if value is None and type(None) in args:
            return None
        kind = [a for a in args if a is not type(None)][0]
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind is float and number:
        value = float(value)
        if value != value or value in (float("inf"), float("-inf")):
            raise ValueError(f"parameter {name!r} must be a finite number, got {value}")
        if value != 0.0 and not FLOAT_RANGE[0] <= abs(value) <= FLOAT_RANGE[1]:
            raise ValueError(f"parameter {name!r} = {value:g} is outside what the engine takes: 0 or a magnitude in "
                             f"[{FLOAT_RANGE[0]:g}, {FLOAT_RANGE[1]:g}] (SI units)")
        return value
    if kind is int and number and float(value).is_integer():
        return int(value)
    if kind in (bool, str) and isinstance(value, kind):
        return value
    if kind not in (float, int, bool, str):
        return value
    raise ValueError(f"parameter {name!r} expects {kind.__name__}, got {value!r}")


def describe_params(cls) -> list[tuple[str, str, object, str]]:
    """(name, type, default, help) for each parameter; help comes from field metadata['help']."""
    out = []
    for f in dataclasses.fields(cls):
        hint = _field_types(cls)[f.name]
        tname = getattr(hint, "__name__", str(hint))
        out.append((f.name, tname, f.default, f.metadata.get("help", "")))
    return out


def param(default, help: str):
    """A Params field with its documentation."""
    return field(default=default, metadata={"help": help})


def run_scene(scene: Scene):
    """Run a scene without writing files (verification): (RunResult, case summary, wall seconds, simulation)."""
    import time

    from .simulation import Simulation

    sim = Simulation.from_scene(scene)
    t0 = time.perf_counter()
    result = sim.run()
    wall = time.perf_counter() - t0
    return result, (scene.finish(result, None) if scene.finish else {}), wall, sim


def verification_row(case: str, scene: Scene, result, errors: dict, wall: float, precision: str, **extra) -> dict:
    """One level of a `warpsph verify` table. The summary's ``plausibility`` block (the run's verdicts) is left
    out of ``errors``: the report checks each row against its own tolerances (warpsph.app.report)."""
    errors = {k: v for k, v in errors.items() if k != "plausibility"}
    return {"case": case, **extra, "dx": scene.model.dx, "particles": scene.model.n, "errors": errors,
            "steps": result.steps, "wall_time_s": wall, "device": scene.model.device, "precision": precision}


def _short(value) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        items = [_short(v) for v in value[:8]]
        return "[" + ", ".join(items) + (f", ... ({len(value)} values)" if len(value) > 8 else "") + "]"
    return str(value)


RUN_KEYS = ("status", "steps", "wall_time_s", "ms_per_step", "particles", "device", "removed", "checkpoints_written",
            "resumed_at_s", "wall_time_before_resume_s", "steps_before_resume", "viz_overhead_fraction")


def _run_line(summary: dict) -> str:
    s = summary
    text = f"run: {s.get('status', 'finished')}, {s.get('steps')} steps in {_short(s.get('wall_time_s'))} s wall"
    if s.get("wall_time_before_resume_s") is not None:  # a resumed run: the totals, then this segment's share
        this_wall = s["wall_time_s"] - s["wall_time_before_resume_s"]
        this_steps = s["steps"] - s.get("steps_before_resume", 0)
        text = (f"run: {s.get('status', 'finished')}, {s.get('steps')} steps in {_short(s.get('wall_time_s'))} s "
                f"wall in all segments (this one, from the resume at t = {_short(s.get('resumed_at_s'))} s: "
                f"{this_steps} steps in {_short(this_wall)} s)")
    if s.get("ms_per_step") is not None:
        text += f" ({_short(s['ms_per_step'])} ms/step)"
    text += f", {s.get('particles')} particles on {s.get('device')}"
    if s.get("removed"):
        text += f", {s['removed']} removed"
    if s.get("resumed_at_s") is not None and s.get("wall_time_before_resume_s") is None:
        text += f", resumed at t = {_short(s['resumed_at_s'])} s"
    if s.get("checkpoints_written"):
        text += f", {s['checkpoints_written']} checkpoint(s) written"
    if s.get("viz_overhead_fraction") is not None:
        text += f", viz overhead {100 * s['viz_overhead_fraction']:.1f} %"
    return text


def format_summary(summary: dict) -> str:
    """A run's summary for people: one line about the run (status, steps, wall time, particles, device), the
    case's scalars and short lists, small groups of numbers on one line each, the plausibility checks as a table
    with their verdicts, and the warnings. Long groups (raw series) stay in summary.json."""
    lines, groups, checks = [], [], {}
    for key, value in summary.items():
        if key in RUN_KEYS:
            continue
        if isinstance(value, dict) and isinstance(value.get("verdict"), str):  # one verdict of its own (failure)
            scalars = ", ".join(f"{k} {_short(v)}" for k, v in value.items()
                                if k not in ("verdict", "what", "note") and not isinstance(v, (dict, list)))
            verdict = value["verdict"] if value["verdict"] == "ok" else value["verdict"].upper()
            lines.append(f"  {key}: {verdict}" + (f" ({value['what']})" if value.get("what") else "")
                         + (f": {scalars}" if scalars else ""))
        elif isinstance(value, dict):
            entries = {k: v for k, v in value.items()}
            if entries and all(isinstance(v, dict) and "verdict" in v for v in entries.values()):
                checks = entries
            elif len(entries) <= 16 and not any(isinstance(v, (dict, list)) for v in entries.values()):
                groups.append(f"  {key}: " + ", ".join(f"{k} {_short(v)}" for k, v in entries.items()))
        elif isinstance(value, list) and value and isinstance(value[0], (list, tuple, dict)):
            lines.append(f"  {key}: {len(value)} rows (in summary.json)")  # a raw table, not for the terminal
        elif key not in ("warnings", "run_warnings"):  # the warnings close the summary (run_warnings: in them)
            lines.append(f"  {key}: {_short(value)}")
    out = [_run_line(summary), "results (every number in summary.json):"] + lines + groups
    if checks:
        width = max(len(k) for k in checks)
        ok = sum(c["verdict"] == "ok" for c in checks.values())
        na = sum(c["verdict"] == "n/a" for c in checks.values())
        out.append(f"plausibility ({ok} ok, {len(checks) - ok - na} suspect" + (f", {na} n/a" if na else "") + "):")
        for name, c in checks.items():
            numbers = ("not compared" if c["verdict"] == "n/a" else
                       f"{_short(c['measured'])} vs {_short(c['reference'])}")
            out.append(f"  {c['verdict']:<7} {name:<{width}}  {numbers}  [{c['tolerance']}]")
            out.append(f"          {'':<{width}}  {c['what']}" + (f"; {c['note']}" if c.get("note") else ""))
    for w in summary.get("warnings") or []:
        out.append(f"WARNING: {w}")
    return "\n".join(out)
