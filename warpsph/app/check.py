"""The stiff/extreme suite behind ``warpsph check`` (issue 12): small runs at the edges of the parameter space, each
with the outcome it must have.

App layer (like ``warpsph.app.cli``: it runs cases, so it imports ``cases``; the engine never imports this
module). A probe is a case, its ``--set`` overrides (or keyword values for the Python API) and one expected outcome:

* ``stable``: the run finishes with no validity warning and its physical check (a named quantity against a
  bound) holds;
* ``refused``: bad input is refused before any work starts: exit code 2, one line on stderr naming the key, no
  output folder left behind;
* ``stopped``: the run stops (exit code 3) with a message naming the quantity (and particle and time);
* ``warned``: the run finishes with a validity warning (in the log and in summary.json's ``warnings``) that names
  the quantity and the threshold.

Every probe runs through the command line (``warpsph.app.cli.main``) in this process, so what is checked is what a user
gets; the ``api`` probes pass keyword values to the Python API's ``make_params`` instead. The probes run in 2D at
coarse resolution (the droplet at D / dx = 8, to t = 0.2 t_c) so that the quick set takes a minute or two on 2 CPU
cores; ``full`` adds the long runs (the 1e5-step hydrostatic tank at the default and at a small delta-SPH coefficient).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import pathlib
import re
import tempfile
import time
from dataclasses import dataclass
from typing import Callable

OUTCOMES = ("stable", "refused", "stopped", "warned")

# the droplet probes: 2D, D / dx = 8 (the coarsest allowed), to 0.2 t_c, one output time, no figures, FE in line
DROPLET = ("dim=2", "dx=1.25e-5", "end_time=0.2", "outputs=1", "plots=false", "substrate_snapshots=false",
           "fe_worker=off")


@dataclass(frozen=True)
class Probe:
    """case + overrides -> the expected outcome. ``match``: a regular expression the refusal / stop message or one of
    the warnings must match (case-insensitive; it names the key or the quantity). ``physics``: for stable probes,
    (description, f(summary) -> (measured, passed)). ``api``: keyword values for make_params instead of --set
    strings. ``out``: a special --out ('FILE': an existing file, or a path). ``full_only``: only in the full suite."""

    name: str
    case: str
    sets: tuple[str, ...] = ()
    expect: str = "stable"
    match: str = ""
    physics: tuple[str, Callable[[dict], tuple[object, bool]]] | None = None
    api: dict | None = None
    out: str | None = None
    full_only: bool = False

    def __post_init__(self):
        if self.expect not in OUTCOMES:
            raise ValueError(f"Probe.expect must be one of {OUTCOMES}, got {self.expect!r}")

    def command(self) -> str:
        """The probe as a user would type it."""
        if self.api is not None:
            return f"make_params({self.case}.Params, {self.api!r})"
        sets = " ".join(f"--set {s}" for s in self.sets)
        out = f" --out {self.out}" if self.out else ""
        return f"warpsph run {self.case} {sets}{out}".strip()


def _temperature_bounds(summary: dict) -> tuple[object, bool]:
    """Peak substrate surface temperature [C] within [T_solid, T_fluid] (maximum principle), the momentum balance
    of fluid and walls closed to 1e-4, the thermal energy drift within 1 % of the heat into the solid."""
    m = summary["measures"]
    peak = max(m["peak_surface_temperature_c"])
    residual = max(m["momentum_balance_residual"] or [0.0])
    drift = m["thermal_energy_drift_over_heat_into_solid"] or 0.0
    return {"peak_surface_temperature_c": peak, "momentum_balance_residual": residual,
            "thermal_energy_drift_over_heat_into_solid": drift, "peak_von_mises_pa": summary["peak_von_mises_pa"],
            "max_substrate_strain": summary["max_substrate_strain"]}, \
        bool(19.999 <= peak <= 100.001 and residual <= 1e-4 and abs(drift) <= 0.01
             and math.isfinite(summary["peak_von_mises_pa"]))


DROPLET_CHECK = ("peak surface T in [20, 100] C, momentum balance <= 1e-4, |thermal energy drift| <= 1 % of the "
                 "heat into the solid, finite stress", _temperature_bounds)


def _tank(limit_pressure: float, limit_drift: float):
    def check(summary):
        p, d = summary["pressure_time_averaged_l2_rel"], summary["max_drift_dx"]
        return {"pressure_time_averaged_l2_rel": p, "max_drift_dx": d}, bool(p <= limit_pressure and d <= limit_drift)

    return (f"time-averaged pressure L2 error <= {100 * limit_pressure:g} %, drift <= {limit_drift:g} dx", check)


def probes() -> list[Probe]:
    """The suite (docs/robustness.md prints it as a table)."""
    d = DROPLET
    return [
        # --- bad input: refused before work starts, naming the key ------------------------------------------
        Probe("dt nan", "droplet_impact", d + ("dt=nan",), "refused", r"'dt'.*finite"),
        Probe("width inf", "hydrostatic", ("width=inf",), "refused", r"'width'.*finite"),
        Probe("resolution 8.7 (API)", "hydrostatic", expect="refused", match=r"'resolution'.*int",
              api={"resolution": 8.7}),
        Probe("resolution \"8\" (API)", "hydrostatic", expect="refused", match=r"'resolution'.*int",
              api={"resolution": "8"}),
        Probe("depth [0.5] (API)", "hydrostatic", expect="refused", match=r"'depth'", api={"depth": [0.5]}),
        Probe("sound_speed None (API)", "hydrostatic", expect="refused", match=r"'sound_speed'",
              api={"sound_speed": None}),
        Probe("--out on a file", "hydrostatic", ("acoustic_periods=1",), "refused", r"--out .* is a file", out="FILE"),
        Probe("--out /proc/x", "hydrostatic", ("acoustic_periods=1",), "refused", r"--out /proc/x", out="/proc/x"),
        Probe("--out empty", "hydrostatic", ("acoustic_periods=1",), "refused", r"--out must name", out=" "),
        Probe("height 1e-300 (underflow)", "poiseuille", ("height=1e-300",), "refused", r"'height'.*magnitude"),
        Probe("height 1e300 (overflow)", "poiseuille", ("height=1e300",), "refused", r"'height'.*magnitude"),
        Probe("tank narrower than 4 dx", "hydrostatic", ("width=1e-9",), "refused", r"width must be at least"),
        Probe("tank c0 = 1 m/s (weight compresses it)", "hydrostatic", ("sound_speed=1",), "refused",
              r"sound_speed must be at least"),
        Probe("dam break c0 factor 0.5", "dam_break", ("sound_speed_factor=0.5",), "refused",
              r"sound_speed_factor must be at least"),
        Probe("seed -1", "droplet_impact", d + ("seed=-1",), "refused", r"seed"),
        Probe("fe_cache not writable", "droplet_impact", d + ("fe_cache=/proc/nope",), "refused", r"fe_cache"),
        Probe("heat_contact below absolute zero", "heat_contact", ("solid_temperature=-280",), "refused",
              r"solid_temperature.*absolute zero"),
        Probe("coarse droplet D/dx = 5", "droplet_impact", d + ("dx=2e-5",), "refused", r"diameter .*8 dx"),
        Probe("E = 0", "droplet_impact", d + ("young=0",), "refused", r"young"),
        Probe("nu = 0.5", "droplet_impact", d + ("poisson=0.5",), "refused", r"poisson"),
        Probe("no surface tension (sigma = 0, s = 0)", "droplet_impact", d + ("sigma=0",), "refused", r"sigma"),
        Probe("viscosity < 0", "droplet_impact", d + ("viscosity=-1",), "refused", r"viscosity"),
        # --- stiff but valid: stable with a physical check ------------------------------------------------------
        Probe("droplet D/dx = 8 (reference)", "droplet_impact", d, physics=DROPLET_CHECK),
        Probe("droplet at the substrate's temperature", "droplet_impact", d + ("fluid_temperature=20",),
              physics=("contact_temperature n/a (nothing to compare), finite stress",
                       lambda s: (s["plausibility"]["contact_temperature"]["verdict"],
                                  s["plausibility"]["contact_temperature"]["verdict"] == "n/a"
                                  and math.isfinite(s["peak_von_mises_pa"])))),
        Probe("E = 1e12 Pa", "droplet_impact", d + ("young=1e12",), physics=DROPLET_CHECK),
        Probe("nu = 0.4999", "droplet_impact", d + ("poisson=0.4999",), physics=DROPLET_CHECK),
        Probe("impact 1 m/s", "droplet_impact", d + ("impact_velocity=1", "end_time=0.01"), physics=DROPLET_CHECK),
        Probe("viscosity 1e-5 Pa s", "droplet_impact", d + ("viscosity=1e-5",), physics=DROPLET_CHECK),
        Probe("viscosity 10 Pa s", "droplet_impact", d + ("viscosity=10",), physics=DROPLET_CHECK),
        Probe("conductivity ratio k_f/k_s = 1e4", "droplet_impact", d + ("fluid_conductivity=1e5",),
              physics=DROPLET_CHECK),
        Probe("conductivity ratio k_f/k_s = 1e-4 (float32)", "droplet_impact", d + ("fluid_conductivity=1e-3",),
              physics=DROPLET_CHECK),
        Probe("surface tension 10x (0.59 N/m)", "droplet_impact", d + ("sigma=0.59",), physics=DROPLET_CHECK),
        Probe("hydrostatic tank (default)", "hydrostatic", (), physics=_tank(0.01, 0.5)),
        # --- outside the model's validity: finished with a named warning ------------------------------------------
        Probe("impact 200 m/s", "droplet_impact", d + ("impact_velocity=200", "end_time=0.5"), "warned", r"Mach"),
        Probe("low c0 = 150 m/s (Mach > 0.5)", "droplet_impact", d + ("sound_speed=150", "end_time=0.5"), "warned",
              r"Mach"),
        Probe("E = 1e6 Pa (linear FE)", "droplet_impact", d + ("young=1e6",), "warned", r"strain.*1 %"),
        Probe("E = 1e9 Pa (linear FE)", "droplet_impact", d + ("young=1e9",), "warned", r"strain.*1 %"),
        Probe("fixed dt 2.5x acoustic limit", "droplet_impact", d + ("dt=1.7e-8",), "warned", r"acoustic limit"),
        # --- fixed dt above a limit: stopped naming the limit ---------------------------------------------------
        Probe("fixed dt 4.5x acoustic limit", "droplet_impact", d + ("dt=3e-8",), "stopped", r"acoustic Courant"),
        Probe("fixed dt above the viscous limit", "droplet_impact", d + ("viscosity=10", "dt=1.5e-8"), "stopped",
              r"viscous time-step limit"),
        Probe("fixed dt above the thermal limit (k = 1e5)", "droplet_impact", d + ("fluid_conductivity=1e5", "dt=5e-9"),
              "stopped", r"thermal time-step limit"),
        Probe("fixed dt above the force limit (s = 1e13)", "droplet_impact", d + ("s=1e13", "dt=5e-9"), "stopped",
              r"force time-step limit"),
        Probe("fixed dt above the capillary limit (sigma = 5e4)", "droplet_impact",
              d + ("sigma=5e4", "dt=1.2e-8"), "stopped", r"capillary limit"),
        Probe("low c0 = 80 m/s: compressed 50 %", "droplet_impact", d + ("sound_speed=80",), "stopped",
              r"density .* from rho0"),
        # --- long runs -----------------------------------------------------------------------------------------------
        Probe("hydrostatic tank, 1e5 steps", "hydrostatic", ("acoustic_periods=2000",), physics=_tank(0.01, 0.5),
              full_only=True),
        Probe("hydrostatic tank, 2.5e5 steps", "hydrostatic", ("acoustic_periods=5000",), physics=_tank(0.01, 0.5),
              full_only=True),
    ]


@dataclass
class ProbeResult:
    probe: Probe
    outcome: str  # stable / refused / stopped / warned / traceback / wrong
    message: str
    passed: bool
    why: str
    wall_s: float
    measured: object = None
    steps: int | None = None

    def row(self) -> dict:
        p = self.probe
        return {"name": p.name, "command": p.command(), "expected": p.expect, "match": p.match,
                "physics": p.physics[0] if p.physics else None, "outcome": self.outcome, "passed": self.passed,
                "why": self.why, "message": self.message, "measured": self.measured, "steps": self.steps,
                "wall_s": round(self.wall_s, 2)}


def _run_api(probe: Probe) -> tuple[str, str]:
    from .registry import get_case

    from warpsph.scene import make_params

    try:
        make_params(get_case(probe.case).Params, probe.api, parse_text=False)  # as warpsph.app.build_case
    except ValueError as err:
        return "refused", str(err)
    return "accepted", ""


def run_probe(probe: Probe, device: str, folder: pathlib.Path) -> ProbeResult:
    """Run one probe through the CLI (or the API) and judge it against its expectation."""
    from .cli import main

    t0 = time.perf_counter()
    if probe.api is not None:
        outcome, message = _run_api(probe)
        return _judge(probe, outcome, message, [], None, time.perf_counter() - t0, True)
    out = folder / re.sub(r"[^A-Za-z0-9]+", "_", probe.name)
    if probe.out == "FILE":
        out = folder / "a_file"
        out.write_text("not a folder\n")
    elif probe.out:
        out = pathlib.Path(probe.out)
    argv = ["run", probe.case, *[a for s in probe.sets for a in ("--set", s)], "--device", device, "--out",
            str(out), "--no-progress"]
    stdout, stderr = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            rc = main(argv)
    except Exception as err:  # a traceback is a defect: the row fails
        return ProbeResult(probe, "traceback", f"{type(err).__name__}: {err}", False, "an exception escaped the CLI",
                           time.perf_counter() - t0)
    wall = time.perf_counter() - t0
    err_lines = [line for line in stderr.getvalue().splitlines()  # the warnings echoed as they came: in summary
                 if line.startswith("warpsph:") and not line.startswith("warpsph: warning:")]
    summary, warnings = None, []
    if rc == 0 and (out / "summary.json").is_file():
        summary = json.loads((out / "summary.json").read_text())
        warnings = summary.get("warnings") or []
    outcome = {0: "warned" if warnings else "stable", 2: "refused", 3: "stopped"}.get(rc, f"exit {rc}")
    message = " | ".join(err_lines) if rc else ""
    clean = "Traceback" not in stderr.getvalue()
    if rc == 2:  # refused: one line, and no output folder of this run left behind
        leftover = probe.out is None and out.exists()
        clean = clean and len(err_lines) == 1 and not leftover
    return _judge(probe, outcome, message, warnings, summary, wall, clean)


def _judge(probe, outcome, message, warnings, summary, wall, clean) -> ProbeResult:
    steps = summary.get("steps") if summary else None
    if outcome != probe.expect:
        why = f"expected {probe.expect}, got {outcome}" + (f": {'; '.join(warnings)}" if warnings else "")
        return ProbeResult(probe, outcome, message, False, why, wall, steps=steps)
    texts = warnings if outcome == "warned" else [message]
    if probe.match and not any(re.search(probe.match, t, re.IGNORECASE | re.DOTALL) for t in texts):
        return ProbeResult(probe, outcome, message or "; ".join(warnings), False,
                           f"no message matches {probe.match!r}", wall, steps=steps)
    if not clean:
        return ProbeResult(probe, outcome, message, False, "a traceback, a refusal of more than one line, or an "
                           "output folder left behind", wall)
    measured = None
    if probe.physics is not None and summary is not None:
        measured, ok = probe.physics[1](summary)
        if not ok:
            return ProbeResult(probe, outcome, "", False, f"physical check failed: {probe.physics[0]}", wall,
                               measured, steps)
    text = message if outcome in ("refused", "stopped") else "; ".join(warnings)
    return ProbeResult(probe, outcome, text, True, "as expected", wall, measured, steps)


def run_suite(full: bool = False, device: str = "cpu", names: tuple[str, ...] = (), progress=None) -> list[ProbeResult]:
    """Run the quick set (or everything with ``full``; or only the probes named in ``names``)."""
    chosen = [p for p in probes() if (full or not p.full_only) and (not names or p.name in names)]
    results = []
    with tempfile.TemporaryDirectory(prefix="warpsph_check_") as tmp:
        for probe in chosen:
            result = run_probe(probe, device, pathlib.Path(tmp))
            results.append(result)
            if progress is not None:
                progress(result)
    return results


def listing(quick: bool = False) -> str:
    """The probes as ``warpsph check --list`` prints them: name, set (quick or full only), expected outcome and the
    command, one per line, in the order they run."""
    chosen = [p for p in probes() if not (quick and p.full_only)]
    width = max(len(p.name) for p in chosen)
    lines = [f"{p.name:<{width}}  {'full ' if p.full_only else 'quick'}  {p.expect:<8} {p.command()}" for p in chosen]
    full = sum(p.full_only for p in chosen)
    lines.append(f"{len(chosen)} probes: {len(chosen) - full} in the quick set (--quick)"
                 + (f", {full} more in the full set" if full else ""))
    return "\n".join(lines)


def counts(results: list[ProbeResult]) -> dict:
    c = {k: sum(r.outcome == k for r in results) for k in OUTCOMES}
    c.update({"probes": len(results), "passed": sum(r.passed for r in results),
              "failed": sum(not r.passed for r in results)})
    return c


def format_row(r: ProbeResult) -> str:
    mark = "ok  " if r.passed else "FAIL"
    text = r.message if len(r.message) < 160 else r.message[:157] + "..."
    return f"{mark} {r.probe.name:<48} expected {r.probe.expect:<8} got {r.outcome:<9} {r.wall_s:6.1f} s  " \
           f"{'' if r.passed else r.why + ' | '}{text}"


def markdown_table(results: list[ProbeResult]) -> str:
    """The rows as the table of docs/robustness.md."""
    lines = ["| probe | command | expected | check / message pattern | outcome | measured or message | wall [s] |",
             "|---|---|---|---|---|---|---|"]
    for r in results:
        p = r.probe
        check = p.physics[0] if p.physics else f"`{p.match}`"
        if p.physics is not None and p.physics[1] is _temperature_bounds:
            check = "droplet check"
        if isinstance(r.measured, dict):
            shown = ", ".join(f"{k} {v:.3g}" for k, v in r.measured.items())
        else:
            shown = str(r.message).replace("warpsph: ", "")
            shown = shown if len(shown) <= 150 else shown[:147] + "..."
        shown = shown.replace("|", "/")
        sets = " ".join(s for s in p.sets if s not in DROPLET)
        command = (f"API {p.api}" if p.api is not None else
                   f"{p.case} {'(droplet probe) ' if set(DROPLET) <= set(p.sets) else ''}{sets}"
                   + (f" --out {p.out}" if p.out else "")).strip()
        lines.append(f"| {p.name} | `{command}` | {p.expect} | {check} | "
                     f"{'ok' if r.passed else 'FAIL: ' + r.outcome} | {shown} | {r.wall_s:.1f} |")
    return "\n".join(lines)
