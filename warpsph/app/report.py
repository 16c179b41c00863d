"""``warpsph report``: every case's verification over its levels and variants, in one folder.

App layer (like ``warpsph.app.cli``): it imports ``cases`` inside functions; the engine never imports this module.

What runs and what each row is checked against is the table ``CASES`` below (one :class:`CaseReport` per case,
its :class:`Tolerance` list next to it). Each verification row gets ``checks``: for every tolerance that applies
to it, the measured value, the limit at that row's level, the reference it is measured against and whether it
is inside. The folder holds

* ``report.md``: one table per case (level, dx, particles or dofs, the error norms, the observed rate between
  consecutive levels of a variant, steps, wall time, device, card, precision, commit, check) and the plots,
* ``wp_<case>.png``: work-precision plots (error against wall time, log-log, one line per variant and device),
* ``report.json``: the metadata and every row as the cases returned it, with the checks.

``--merge DIR`` adds the rows of another report (e.g. one made with ``--device cuda`` on a GPU machine) or of a
``warpsph verify --json`` list, so CPU and GPU share the axes. Units: dx and h in m, wall time in s, errors as
each case documents them (relative unless stated; K for heat_contact, degrees for sessile_drop).
"""

from __future__ import annotations

import json
import math
import pathlib
import platform
import subprocess
import time
from dataclasses import dataclass

ROOT = pathlib.Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Tolerance:
    """|value - target| <= bound * (level / level_ref) ** order for the rows matching ``where``.

    key: the error norm, looked up in row["errors"] then in the row; level: the row key that scales the bound
    (dx, h); order 0 gives a constant bound. where: (row key, allowed values) pairs; a row matches when each of
    its values is among the allowed ones."""

    key: str
    bound: float
    reference: str
    order: float = 0.0
    level_ref: float = 1.0
    target: float = 0.0
    level: str = "dx"
    where: tuple[tuple[str, tuple], ...] = ()

    def applies(self, row: dict) -> bool:
        return value_of(row, self.key) is not None and all(value_of(row, k) in allowed for k, allowed in self.where)

    def limit(self, row: dict) -> float:
        if self.order == 0.0:
            return self.bound
        return self.bound * (value_of(row, self.level) / self.level_ref) ** self.order

    def describe(self) -> str:
        measured = f"|{self.key} - {self.target:g}|" if self.target else f"|{self.key}|"
        scale = f" * ({self.level} / {self.level_ref:g})^{self.order:g}" if self.order else ""
        only = "".join(f", {k} in {list(v)}" for k, v in self.where)
        return f"{measured} <= {self.bound:g}{scale}{only}"


@dataclass(frozen=True)
class CaseReport:
    """One case in the report. case: the name for ``warpsph verify`` ('fem' for the substrate FEM); full and
    quick: the verify() keyword sets of a full and a quick report (one verify call each; 'precision' among
    them); variant: the row keys that tell the variants apart (one plot line and one rate sequence each);
    columns: (header, row or error key[, format spec]) of the table; plot: the error keys on the
    work-precision axes (the first one gives the observed rate); level: the key of the spacing (m)."""

    case: str
    title: str
    full: tuple[dict, ...]
    quick: tuple[dict, ...]
    variant: tuple[str, ...]
    columns: tuple[tuple[str, ...], ...]
    plot: tuple[str, ...]
    tolerances: tuple[Tolerance, ...]
    level: str = "dx"
    notes: str = ""
    ci: bool = True  # in the CI test's subset of the quick report (tests/test_report.py)


MM = "experiment: Martin & Moyce (1952), n^2 = 2, T <= 3"
CASES: tuple[CaseReport, ...] = (
    CaseReport(
        "hydrostatic", "Hydrostatic tank",
        full=({"dims": (2,), "levels": (10, 20, 40)}, {"dims": (3,), "levels": (8, 12, 16)}),
        quick=({"dims": (2,), "levels": (10, 20)},),
        variant=("dim", "precision"),
        columns=(("dim", "dim"), ("p L2 rel (end)", "pressure_l2_rel"),
                 ("p L2 rel (last-quarter mean)", "pressure_time_averaged_l2_rel"), ("max drift [dx]", "max_drift_dx")),
        plot=("pressure_time_averaged_l2_rel", "pressure_l2_rel"),
        tolerances=(Tolerance("pressure_time_averaged_l2_rel", 0.03, "analytic: p = rho0 g (H - y), first order",
                              order=1.0, level_ref=0.05, where=(("dim", (2,)),)),  # 2D, h = 4 dx: 2.5 / 0.96 / 0.48 %
                    Tolerance("pressure_time_averaged_l2_rel", 0.02, "analytic: p = rho0 g (H - y)",
                              where=(("dim", (3,)),)),
                    Tolerance("max_drift_dx", 0.5, "analytic: fluid at rest (drift in dx)")),
        notes="The end value includes the residual acoustic sloshing of that instant; the mean over the last "
              "quarter of the run removes it (docs/report.md, floors)."),
    CaseReport(
        "poiseuille", "Poiseuille flow (2D, periodic)",
        full=({"levels": (10, 20, 40)}, {"levels": (10, 20, 40), "precision": "float64"}),
        quick=({"levels": (10, 20)},),
        variant=("precision",),
        columns=(("u L2 rel", "velocity_l2_rel"), ("u max rel", "velocity_max_rel"),
                 ("best scale u/u_ref", "velocity_best_scale", ".5f"), ("L2 rel after scale", "velocity_shape_l2_rel")),
        plot=("velocity_l2_rel",),
        tolerances=(Tolerance("velocity_l2_rel", 0.03, "analytic: u = F y (H - y) / (2 nu)", order=1.0,
                              level_ref=1e-4),),
        notes="The error is mostly a uniform factor (best scale): the SPH profile is too fast by "
              "0.9 / 0.5 / 0.44 / 0.37 % at H/dx = 20 / 40 / 50 / 80, unchanged by float64, dt / 2, c0 x 2, a longer run or delta-SPH off; it "
              "follows the viscous operator's lattice quadrature at h = 3 dx (0.9974 of the Laplacian; s - 1 = "
              "0.10 % at h = 4 dx; docs/report.md, floors)."),
    CaseReport(
        "dam_break", "Dam break (2D), surge front",
        full=({"levels": (10, 20, 40)},),
        quick=({"levels": (10, 20)},),
        variant=("dim", "precision"),
        columns=(("a/dx", "resolution"), ("tip: mean rel", "front_tip_mean_rel_vs_experiment"),
                 ("tip: max rel", "front_tip_max_rel_vs_experiment"),
                 ("tip: best dT", "front_tip_best_time_shift_vs_experiment"),
                 ("bulk: mean rel", "front_bulk_mean_rel_vs_experiment"),
                 ("bulk: max rel", "front_bulk_max_rel_vs_experiment"),
                 ("bulk: best dT", "front_bulk_best_time_shift_vs_experiment"), ("Z tip (T=3)", "final_Z"),
                 ("Z bulk (T=3)", "final_Z_bulk")),
        plot=("front_bulk_mean_rel_vs_experiment", "front_tip_mean_rel_vs_experiment"),
        tolerances=(Tolerance("front_tip_mean_rel_vs_experiment", 0.20, MM + ", tip front (known SPH lead)"),
                    Tolerance("front_bulk_mean_rel_vs_experiment", 0.10, MM + ", bulk front"),
                    Tolerance("front_bulk_best_time_shift_vs_experiment", 0.25,
                              MM + ": time shift of the bulk front (gate opening)")),
        notes="mean rel: mean of (Z - Z_exp) / Z_exp over the experiment's points with T <= 3 (4 points); best dT: "
              "the shift of the time origin that best fits Z(T - dT) to them (docs/report.md, dam break)."),
    CaseReport(
        "heat_laplacian", "Laplacian of (x^2+y^2)/2, paper Fig. 3 (float64)",
        full=({"precision": "float64"},), quick=({"precision": "float64"},),
        variant=("dim", "operator", "displacement_dx"),
        columns=(("dim", "dim"), ("operator", "operator"), ("displacement [dx]", "displacement_dx"),
                 ("max err interior", "max_error_interior"), ("max err boundary", "max_error_boundary"),
                 ("fallback", "fallback_particles")),
        plot=("max_error_interior",),
        tolerances=(Tolerance("max_error_interior", 1e-9, "analytic: Laplacian = dim (corrected operator exact)",
                              where=(("operator", ("corrected",)),)),
                    Tolerance("max_error_boundary", 1e-9, "analytic: Laplacian = 2 (corrected, 2D: no fallback)",
                              where=(("operator", ("corrected",)), ("dim", (2,)))),
                    Tolerance("max_error_interior", 0.01, "analytic: Laplacian = dim (Eq. 29, regular lattice)",
                              where=(("operator", ("conventional",)), ("displacement_dx", (0.0,))))),
        notes="One particle set per row (no levels): the corrected operator must be exact to round-off."),
    CaseReport(
        "heat_rod", "1D transient conduction, paper Fig. 6",
        full=({"levels": (40, 80, 160)}, {"levels": (40, 80, 160), "precision": "float64"}),
        quick=({"levels": (40, 80)},),
        variant=("boundary", "operator", "precision"),
        columns=(("boundary", "boundary"), ("operator", "operator"), ("N", "particles_along"), ("L2", "l2_error"),
                 ("max", "max_error")),
        plot=("l2_error",),
        tolerances=(Tolerance("l2_error", 4e-4, "analytic: 1 - erf(x / 2 sqrt t), 2nd order", order=2.0,
                              level_ref=1 / 40, where=(("boundary", ("end_particles",)),
                                                       ("operator", ("corrected",)))),
                    Tolerance("l2_error", 8e-3, "analytic: 1 - erf(x / 2 sqrt t), order 0.85 (measured 0.88-0.91)",
                              order=0.85,
                              level_ref=1 / 40, where=(("boundary", ("end_particles",)),
                                                       ("operator", ("conventional",)))),
                    Tolerance("l2_error", 2.4e-2, "analytic: 1 - erf(x / 2 sqrt t), 1st order (held ghost layers)",
                              order=1.0, level_ref=1 / 40, where=(("boundary", ("ghost_layers",)),))),
        notes="Not run here: N = 320, where the float32 default floors the corrected operator's observed order: "
              "0.80 in float32 against 1.27 in float64 from N = 160 to 320 (L2 2.09e-5 -> 1.19e-5 against "
              "2.10e-5 -> 8.73e-6), the round-off of about 17,000 explicit steps; float64 itself falls below "
              "second order there (the truncated support at the held ends; docs/report.md, floors). `warpsph "
              "verify heat_rod` marks its float32 rows at N >= 320 with this in a `note`; the float64 variant "
              "above runs the same levels."),
    CaseReport(
        "heat_contact", "Two materials in contact (K)",
        full=({"levels": (1, 2, 4)},), quick=({"levels": (1, 2)},),
        variant=("operator", "contact_model", "time_s"),
        columns=(("operator", "operator"), ("contact model", "contact_model"), ("t [s]", "time_s"),
                 ("interface err [K]", "interface_error"), ("fluid L2 [K]", "fluid_l2_error"),
                 ("solid L2 [K]", "solid_l2_error"), ("heat in / two-body", "heat_into_solid_over_analytic")),
        plot=("fluid_l2_error",),
        tolerances=(Tolerance("fluid_l2_error", 0.25, "analytic: two semi-infinite bodies (erf profiles)", order=0.5,
                              level_ref=2.5e-6, where=(("contact_model", (None,)),)),
                    Tolerance("heat_into_solid_over_analytic", 1e-3, "analytic: two-body heat (Carslaw & Jaeger)",
                              target=1.0, where=(("contact_model", ("semi_infinite",)),)))),
    CaseReport(
        "fem", "Substrate FEM (host, float64)",
        full=({},), quick=({"levels": (4, 8)},),
        variant=("case", "nu"),
        columns=(("case", "case"), ("n", "elements_per_side"), ("nu", "nu"),
                 ("u L2 rel", "displacement_l2_rel"), ("sigma L2 rel", "stress_l2_rel"),
                 ("u_r max rel, B-bar", "ur_max_rel_bbar")),
        plot=("displacement_l2_rel", "stress_l2_rel"), level="h",
        tolerances=(Tolerance("displacement_l2_rel", 0.0095, "analytic: manufactured solution, 2nd order", order=2.0,
                              level_ref=1 / 8, level="h", where=(("case", ("fem_manufactured_2d",)),)),
                    Tolerance("displacement_l2_rel", 0.030, "analytic: manufactured solution, 2nd order", order=2.0,
                              level_ref=1 / 4, level="h", where=(("case", ("fem_manufactured_3d",)),)),
                    Tolerance("ur_max_rel_bbar", 0.005, "analytic: Lame thick cylinder (B-bar)"))),
    CaseReport(
        "shear_transfer", "Shear transfer into FE walls, paper Figs. 7-8",
        full=({"levels": (10, 20, 40, 80)},), quick=({"levels": (10, 20)},),
        variant=("precision",),
        columns=(("wall shear rel err", "shear_rel_error"), ("flow u L2 rel", "flow_velocity_l2_rel")),
        plot=("shear_rel_error",),
        tolerances=(Tolerance("shear_rel_error", 0.035, "analytic: tau = rho F H / 2", order=0.9, level_ref=1e-4),)),
    CaseReport(
        "static_drop", "Static drop: calibrated surface tension",
        full=({},), quick=({"seeds": (11,)},),
        variant=("shape", "seed"),
        columns=(("shape", "shape"), ("R/dx", "radius_cells"), ("seed", "seed"), ("sigma [N/m]", "sigma_measured_n_m"),
                 ("asked [N/m]", "sigma_asked_n_m"), ("rel err", "sigma_rel_error")),
        plot=("sigma_rel_error",),
        tolerances=(Tolerance("sigma_rel_error", 0.30, "analytic: Laplace pressure / asked sigma (one drop)"),),
        ci=False),
    CaseReport(
        "sessile_drop", "Sessile drop: asked against measured contact angle (degrees)",
        full=({"levels": (30, 60, 90, 120, 150), "levels_3d": (30, 90, 150)},),
        quick=({"levels": (60,), "hysteresis": False},),
        variant=("dim", "contact_angle_deg", "initial_angle_deg"),
        columns=(("dim", "dim"), ("asked [deg]", "contact_angle_deg"), ("started [deg]", "initial_angle_deg"),
                 ("fit [deg]", "angle_fit_deg"), ("fit err [deg]", "angle_fit_error_deg")),
        plot=("angle_fit_error_deg",),
        tolerances=(Tolerance("angle_fit_error_deg", 5.0, "asked angle (drop started as a cap of that angle; "
                              "issue 10 item 1: +-5 deg over 30-150 deg, cases.sessile_drop.TOLERANCE_DEG)",
                              where=(("started_at_asked", (True,)),)),),
        notes="Rows started from another angle show the hysteresis (docs/verification.md); they carry no tolerance.",
        ci=False),
)
CASE_NAMES = tuple(c.case for c in CASES)


def value_of(row: dict, key: str):
    errors = row.get("errors") or {}
    if key in errors:
        return errors[key]
    if key == "started_at_asked" and "contact_angle_deg" in row:
        return row.get("initial_angle_deg") == row["contact_angle_deg"]
    return row.get(key)


def case_of(row_case: str) -> str:
    """The report case of a verification row ('fem_manufactured_2d' and 'fem_lame_...' are 'fem')."""
    return "fem" if row_case.startswith("fem_") else row_case


def check_rows(spec: CaseReport, rows: list[dict]) -> None:
    """Add ``checks`` (one per applying tolerance) and the observed rate of ``spec.plot[0]`` to each row."""
    for row in rows:
        row["checks"] = []
        for tol in spec.tolerances:
            if tol.applies(row):
                v = float(value_of(row, tol.key))
                limit = tol.limit(row)
                row["checks"].append({"key": tol.key, "value": v, "limit": limit, "reference": tol.reference,
                                      "tolerance": tol.describe(), "ok": bool(abs(v - tol.target) <= limit)})
    key = spec.plot[0]
    by_variant: dict = {}
    for row in rows:
        by_variant.setdefault((variant_label(spec, row), row.get("device")), []).append(row)
    for group in by_variant.values():
        group = [r for r in group if isinstance(value_of(r, key), (int, float)) and value_of(r, spec.level)]
        group.sort(key=lambda r: -value_of(r, spec.level))
        for a, b in zip(group, group[1:]):
            ea, eb = abs(value_of(a, key)), abs(value_of(b, key))
            ha, hb = value_of(a, spec.level), value_of(b, spec.level)
            if ea > 0 and eb > 0 and ha != hb:
                b["observed_rate"] = math.log(ea / eb) / math.log(ha / hb)


def variant_label(spec: CaseReport, row: dict) -> str:
    return ", ".join(f"{k} {value_of(row, k)}" for k in spec.variant if value_of(row, k) is not None) or "default"


def git_commit() -> str:
    try:
        sha = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return sha + ("+dirty" if dirty else "")


def card_name(device: str) -> str:
    """The GPU's name from Warp for a CUDA device; the host processor for the CPU."""
    import warp as wp

    if device.startswith("cuda"):
        return wp.get_device(device).name
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "cpu"


def select_cases(names: str | None) -> tuple[CaseReport, ...]:
    if not names:
        return CASES
    wanted = [n.strip() for n in names.split(",") if n.strip()]
    if not wanted:
        raise ValueError(f"--cases names no case (got {names!r}); cases with a report: {', '.join(CASE_NAMES)}")
    unknown = [n for n in wanted if n not in CASE_NAMES]
    if unknown:
        raise ValueError(f"--cases: unknown case(s) {', '.join(unknown)}; cases with a report: {', '.join(CASE_NAMES)}")
    return tuple(c for c in CASES if c.case in wanted)


def load_merge(path: pathlib.Path) -> list[dict]:
    """Rows of a report folder or report.json, or of a ``warpsph verify --json`` file (one or more lists)."""
    if path.is_dir():
        path = path / "report.json"
    if not path.is_file():
        raise ValueError(f"--merge {path}: no such report.json or JSON file")
    text = path.read_text().strip()
    try:
        rows, decoder, i = [], json.JSONDecoder(), 0
        while i < len(text):  # a verify file may hold several concatenated JSON lists
            obj, i = decoder.raw_decode(text, i)
            while i < len(text) and text[i].isspace():
                i += 1
            if isinstance(obj, dict) and "cases" in obj:
                for case in obj["cases"].values():
                    rows.extend(case["rows"])
            else:
                rows.extend(obj if isinstance(obj, list) else [obj])
    except (json.JSONDecodeError, TypeError, KeyError) as err:
        raise ValueError(f"--merge {path}: not a report.json or a warpsph verify --json list ({err})") from None
    for r in rows:
        if not isinstance(r, dict) or "case" not in r:
            raise ValueError(f"--merge {path}: a row without a 'case' key")
        r.setdefault("source", str(path))
        r.setdefault("card", f"{r.get('device', '?')} (from {path.name})")
    return rows


def run_case(spec: CaseReport, device: str, quick: bool, progress=None) -> list[dict]:
    """Every verify() call of the case (quick or full); each row gets card and commit."""
    if spec.case == "fem":
        import solid.verification as mod
    else:
        from .registry import get_case

        mod = get_case(spec.case)
    rows, card, commit = [], card_name(device), git_commit()
    for kwargs in spec.quick if quick else spec.full:
        kwargs = dict(kwargs)
        precision = kwargs.pop("precision", None)
        args = {"device": device, **({"precision": precision} if precision else {})}
        t0 = time.perf_counter()
        got = mod.verify(**args, **kwargs)
        if progress:
            progress(f"{spec.case}: ran {describe_call(kwargs, precision)}: {len(got)} rows in "
                     f"{time.perf_counter() - t0:.1f} s")
        for r in got:
            r.setdefault("device", device)
            r["card"], r["commit"] = card, commit
        rows.extend(got)
    return rows


def describe_call(kwargs: dict, precision: str | None) -> str:
    """One verify() call in words: 'levels 10, 20, dims 2, float64' (the defaults: 'default levels')."""
    parts = []
    for k, v in kwargs.items():
        if isinstance(v, (tuple, list)):
            v = ", ".join(str(x) for x in v)
        parts.append(f"{k} {v}")
    return "; ".join(parts + [precision or "float32"]) if parts else f"default levels, {precision or 'float32'}"


def row_line(spec: CaseReport, row: dict) -> str:
    """One verification row for the console and the log: case, variant, level, the error, the observed rate,
    wall time and the verdict of its checks."""
    key = spec.plot[0]
    err = value_of(row, key)
    if err is None:  # a row checked on another norm (e.g. the Lame cylinder): show that one
        key = next((c["key"] for c in row.get("checks", [])), key)
        err = value_of(row, key)
    level = value_of(row, spec.level)
    rate = row.get("observed_rate")
    checks = row.get("checks", [])
    if not checks:
        verdict = "no tolerance"
    elif all(c["ok"] for c in checks):
        verdict = "ok"
    else:
        verdict = "OUTSIDE (" + "; ".join(f"{c['key']} {c['value']:.3g} > {c['limit']:.3g}"
                                          for c in checks if not c["ok"]) + ")"
    wall = row.get("wall_time_s")
    where = f" {spec.level} {_fmt(level)} m" if level is not None else ""
    return (f"{spec.case} [{variant_label(spec, row)}]{where}: {key} {_fmt(err) or '-'}, rate "
            f"{'-' if rate is None else f'{rate:.2f}'}, wall {'-' if wall is None else f'{wall:.1f} s'}, "
            f"{row.get('device', '?')}: {verdict}")


def row_lines(report: dict, cases: tuple[CaseReport, ...] = CASES) -> list[str]:
    """row_line of every row of the report, case by case."""
    return [row_line(spec, r) for spec in cases for r in report["cases"].get(spec.case, {}).get("rows", [])]


def build_report(device: str = "cpu", quick: bool = False, cases: tuple[CaseReport, ...] = CASES,
                 merged: list[dict] | None = None, progress=None, run: bool = True) -> dict:
    """Run the cases (none with run=False: the merged rows alone) and return the report (what report.json
    holds)."""
    import warp as wp

    t0 = time.perf_counter()
    report = {"meta": {"commit": git_commit(), "device": device, "card": card_name(device), "quick": quick,
                       "warp": wp.config.version, "started_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
                       "host": platform.node()},
              "cases": {}}
    for spec in cases if run else ():
        t = time.perf_counter()
        rows = run_case(spec, device, quick, progress)
        report["cases"][spec.case] = {"title": spec.title, "rows": rows, "wall_time_s": time.perf_counter() - t}
    for row in merged or []:
        name = case_of(row["case"])
        spec = next((c for c in cases if c.case == name), None)
        if spec is not None:
            report["cases"].setdefault(name, {"title": spec.title, "rows": [], "wall_time_s": 0.0})
            report["cases"][name]["rows"].append(row)
    for spec in cases:
        if spec.case in report["cases"]:
            check_rows(spec, report["cases"][spec.case]["rows"])
    report["meta"]["total_wall_time_s"] = time.perf_counter() - t0
    if not run:
        report["meta"].update(device="merged", card="see each row", quick=None)
    return report


def outside(report: dict) -> list[str]:
    """One line per check outside its tolerance."""
    bad = []
    for name, case in report["cases"].items():
        for row in case["rows"]:
            for c in row.get("checks", []):
                if not c["ok"]:
                    bad.append(f"{name} ({row.get('device')}, dx {row.get('dx', row.get('h'))}): {c['key']} = "
                               f"{c['value']:.4g}, limit {c['limit']:.4g} ({c['reference']})")
    return bad


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _fmt_column(v, fmt: list) -> str:
    return format(v, fmt[0]) if fmt and isinstance(v, float) else _fmt(v)


def case_table(spec: CaseReport, rows: list[dict]) -> str:
    heads = ["level", spec.level + " [m]", "particles / dofs", *(h for h, *_ in spec.columns),
             f"rate ({spec.plot[0]})", "steps", "wall [s]", "device", "card", "precision", "commit", "check"]
    out = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for i, r in enumerate(rows):
        checks = r.get("checks", [])
        verdict = "; ".join(("ok" if c["ok"] else "**OUTSIDE**") + f" {c['key']} <= {c['limit']:.3g}"
                            for c in checks) or "no tolerance"
        cells = [str(i + 1), _fmt(value_of(r, spec.level)), _fmt(r.get("particles", r.get("dofs"))),
                 *(_fmt_column(value_of(r, key), fmt) for _, key, *fmt in spec.columns), _fmt(r.get("observed_rate")),
                 _fmt(r.get("steps")),
                 _fmt(r.get("wall_time_s")), _fmt(r.get("device")), _fmt(r.get("card")), _fmt(r.get("precision")),
                 _fmt(r.get("commit", "")), verdict]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def work_precision_plot(spec: CaseReport, rows: list[dict], path: pathlib.Path) -> bool:
    """|error| against wall time, log-log, one line per (variant, error key, device). False if nothing to plot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lines: dict = {}
    for r in rows:
        wall = r.get("wall_time_s")
        for key in spec.plot:
            v = value_of(r, key)
            if isinstance(v, (int, float)) and wall and wall > 0 and v != 0:
                label = f"{key}: {variant_label(spec, r)} [{r.get('device')}]"
                lines.setdefault(label, []).append((wall, abs(v), r.get("device", "cpu")))
    if not lines:
        return False
    fig, ax = plt.subplots(figsize=(7.5, 5))
    for label, pts in lines.items():
        pts.sort()
        w, e, dev = zip(*pts)
        style = "--s" if str(dev[0]).startswith("cuda") else "-o"
        ax.loglog(w, e, style, label=label, ms=4)
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("|error| (" + ", ".join(spec.plot) + ")")
    ax.set_title(f"{spec.title}: work-precision")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=6, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def dam_break_front_plot(rows: list[dict], path: pathlib.Path) -> bool:
    """Z(T) of every level and front measure against Martin & Moyce."""
    curves = [r for r in rows if r.get("front_curve")]
    if not curves:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from cases.dam_break import EXPERIMENT_LABELS, FRONT_MEASURES, experiment, other_experiments

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for r in curves:
        data = np.array(r["front_curve"])
        for j, (name, style) in enumerate(zip(FRONT_MEASURES, ("-", ":", "--"))):
            if name != "connected":  # equal to the tip wherever the floor layer has no gap (docs/report.md)
                ax.plot(data[:, 0], data[:, j + 1], style,
                        label=f"a/dx = {r.get('resolution')}, {name} [{r['device']}]")
    T, Z = experiment()
    keep = T <= 3.4
    ax.plot(T[keep], Z[keep], "ko", label="Martin & Moyce (1952), n$^2$ = 2, a = 2.25 in")
    for (name, (T, Z)), marker in zip(other_experiments().items(), ("k^", "kx")):
        keep = T <= 3.4
        ax.plot(T[keep], Z[keep], marker, label=EXPERIMENT_LABELS.get(name, name.replace("_", " ")))
    ax.set_xlabel("T = t sqrt(2 g / a)  [-]")
    ax.set_ylabel("Z = z / a  [-]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def write_report(report: dict, out: pathlib.Path, cases: tuple[CaseReport, ...] = CASES) -> None:
    """report.md, the plots and report.json into ``out`` (written last, so a folder with report.json is whole)."""
    meta = report["meta"]
    md = ["# warpsph verification report", "",
          f"commit {meta['commit']}, device {meta['device']} ({meta['card']}), warp {meta['warp']}, "
          f"{ {True: 'quick', False: 'full', None: 'merged'}[meta['quick']]} report, started "
          f"{meta['started_utc']} UTC, {meta['total_wall_time_s']:.0f} s in all.", "",
          "Each row's check: the error against its limit at that level (the tolerance and what it is measured "
          "against are listed under each table). **OUTSIDE** marks a row outside its tolerance.", ""]
    sources = sorted({r["source"] for case in report["cases"].values() for r in case["rows"] if r.get("source")})
    if sources:
        md += ["Rows merged from (their card column names the file): " + ", ".join(f"`{x}`" for x in sources), ""]
    bad = outside(report)
    md += ([f"**{len(bad)} check(s) outside tolerance:**", ""] + [f"* {b}" for b in bad] if bad
           else ["Every check is inside its tolerance."]) + [""]
    for spec in cases:
        case = report["cases"].get(spec.case)
        if not case:
            continue
        rows = case["rows"]
        md += [f"## {spec.title} (`{spec.case}`)", "", case_table(spec, rows), "",
               "Tolerances (reference: rule):", ""]
        md += [f"* {t.reference}: {t.describe()}" for t in spec.tolerances]
        if spec.notes:
            md += ["", spec.notes]
        walls = [r["wall_time_s"] for r in rows if isinstance(r.get("wall_time_s"), (int, float))]
        md += ["", f"Sum of the rows' wall times: {sum(walls):.1f} s (this report ran the case for "
                   f"{case['wall_time_s']:.1f} s; merged rows count 0).", ""]
        if work_precision_plot(spec, rows, out / f"wp_{spec.case}.png"):
            md += [f"![work-precision {spec.case}](wp_{spec.case}.png)", ""]
        if spec.case == "dam_break" and dam_break_front_plot(rows, out / "dam_break_front.png"):
            md += ["![dam break front](dam_break_front.png)", ""]
    (out / "report.md").write_text("\n".join(md) + "\n")
    tmp = out / "report.json.tmp"
    tmp.write_text(json.dumps(report, indent=1, default=float))
    tmp.replace(out / "report.json")


def prepare_report_out(folder: pathlib.Path) -> None:
    """A writable folder that is empty or holds an earlier report (whose files are replaced); else ValueError."""
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"--out {folder} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        (folder / ".write_test").write_text("")
        (folder / ".write_test").unlink()
    except OSError as err:
        raise ValueError(f"--out {folder} is not a writable folder ({err.strerror or err})") from None
    entries = [e for e in folder.iterdir()]
    if entries and not (folder / "report.json").is_file():
        raise ValueError(f"--out {folder} is a non-empty folder that holds no earlier report: choose a new or "
                         "empty folder")
    for e in entries:
        if e.is_file() and (e.suffix in (".png", ".md", ".json", ".tmp")):
            e.unlink()

