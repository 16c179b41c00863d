"""Resolution study of the droplet-impact case from finished run folders (issue 10 item 6).

    python3 -m tools.resolution_study RUN [RUN ...] --out OUT [--name NAME] [--ignore patch_layers]

Each RUN is the folder of one ``warpsph run droplet_impact`` (summary.json, params.json, stress_depth.csv,
fe_solves.csv). The runs are grouped by everything in params.json but ``dx`` (and the keys that only say how a
run was done: device, threads, outputs folder, plots, ...; and those named by ``--ignore``, default
``patch_layers``, which a study scales with 1 / dx so that the particle patch keeps its depth, and
``patch_width``, which the case sizes from dx unless given), so one call can
take the levels of several variants (e.g. ``contact_heat=semi_infinite`` and ``none``). Per level: dx, particles, steps, wall time, peak substrate
surface temperature, heat into the solid, peak von Mises over the run (all solves) and of the last output (the
case's end time, 1.75 t_c for the paper's case), the surface von Mises on the impact axis (the top row of the
depth curve at x = 0), the largest wetted diameter, the fluid lost.

Per quantity and variant, with three levels at a constant refinement ratio r (finest f1, then f2, f3): the
observed order p = ln((f3 - f2) / (f2 - f1)) / ln r, the Richardson extrapolate f1 + (f1 - f2) / (r^p - 1) and
the fine-grid convergence index GCI = 1.25 |(f1 - f2) / f1| / (r^p - 1) (Roache 1998; Celik et al. 2008, J. Fluids
Eng. 130, 078001) as the uncertainty of f1. Oscillatory (the two differences of opposite sign) or diverging
(|f1 - f2| > |f2 - f3|) series get no order: the uncertainty is then the spread of the levels. With two levels:
the relative change only. Writes OUT/NAME.json, OUT/NAME.md (the tables) and OUT/NAME.png (each quantity against
dx, and the von Mises depth curves at x = 0).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import pathlib
import sys

# params.json keys that do not change the physics of a level
NOT_PHYSICS = {"dx", "device", "threads", "plots", "substrate_snapshots", "fe_worker", "fe_device", "fe_cache",
               "checkpoint_every", "outputs", "progress", "seed"}

DEPTH_SHOWN_M = 30e-6  # the depth curves' plot: the heated layer of the paper's case is ~3 um deep
DX_TIED = ("patch_layers", "patch_width")  # sized by dx in a study (the patch's depth) or by the case (auto width)

QUANTITIES = (  # key, label, unit
    ("peak_surface_temperature_c", "peak substrate surface temperature", "C"),
    ("heat_into_solid_j", "heat into the solid", "J (2D: J/m)"),
    ("peak_von_mises_pa", "peak von Mises over the run", "Pa"),
    ("final_peak_von_mises_pa", "peak von Mises at the end time", "Pa"),
    ("final_peak_surface_von_mises_pa", "peak surface von Mises at the end time", "Pa"),
    ("axis_surface_von_mises_pa", "surface von Mises on the impact axis at the end time", "Pa"),
    ("max_wetted_factor", "largest wetted diameter / D", "-"),
    ("fluid_lost_mass_fraction", "fluid lost (mass fraction)", "-"),
)


def _params(run: pathlib.Path) -> dict:
    p = json.loads((run / "params.json").read_text())
    return p.get("params", p)


def read_run(run: pathlib.Path) -> dict:
    """One level's numbers (module docstring) from a finished droplet-impact run folder."""
    run = pathlib.Path(run)
    if not (run / "summary.json").exists():
        raise ValueError(f"{run}: no summary.json (not a finished run folder)")
    s = json.loads((run / "summary.json").read_text())
    params = _params(run)
    m = s.get("measures", {})
    depth, von_mises = [], []
    if (run / "stress_depth.csv").exists():
        with open(run / "stress_depth.csv") as fh:
            for row in csv.DictReader(fh):
                depth.append(float(row["depth_m"]))
                von_mises.append(float(row["von_mises"]))
    wetted = [w for w in m.get("wetted_factor", []) if w is not None]
    peak_t = m.get("peak_surface_temperature_c") or [s.get("final_peak_surface_temperature_c")]
    return {
        "run": str(run), "dx_m": float(params["dx"]), "params": params,
        "particles": s.get("particles"), "steps": s.get("steps"), "wall_time_s": s.get("wall_time_s"),
        "fe_dofs": s.get("fe_dofs"), "status": s.get("status"),
        "peak_surface_temperature_c": max(v for v in peak_t if v is not None),
        "heat_into_solid_j": m.get("heat_into_solid_j"),
        "peak_von_mises_pa": s.get("peak_von_mises_pa") if s.get("substrate_solved", True) else None,
        "final_peak_von_mises_pa": s.get("final_peak_von_mises_pa") if s.get("substrate_solved", True) else None,
        "final_peak_surface_von_mises_pa": s.get("final_peak_surface_von_mises_pa")
        if s.get("substrate_solved", True) else None,
        "axis_surface_von_mises_pa": von_mises[0] if von_mises and s.get("substrate_solved", True) else None,
        "max_wetted_factor": max(wetted) if wetted else None,
        "fluid_lost_mass_fraction": s.get("fluid_lost_mass_fraction"),
        "depth_m": depth, "depth_von_mises_pa": von_mises,
    }


def convergence(dx: list[float], values: list[float]) -> dict:
    """Observed order, Richardson extrapolate and GCI of a quantity over levels (any order of dx; module
    docstring). None values are skipped."""
    pairs = sorted((h, f) for h, f in zip(dx, values) if f is not None)
    out = {"levels": len(pairs), "dx_m": [h for h, _ in pairs], "values": [f for _, f in pairs]}
    if len(pairs) < 2:
        return out
    (h1, f1), (h2, f2) = pairs[0], pairs[1]
    out["relative_change_finest"] = (f1 - f2) / f2 if f2 != 0 else None
    if len(pairs) < 3:
        return out
    h3, f3 = pairs[2]
    r21, r32 = h2 / h1, h3 / h2
    if abs(r21 - r32) > 1e-3 * r21:
        out["note"] = f"refinement ratios differ ({r21:.4g}, {r32:.4g}): no order"
        return out
    e21, e32 = f1 - f2, f2 - f3
    spread = max(f for _, f in pairs[:3]) - min(f for _, f in pairs[:3])
    if e21 == 0 and e32 == 0:
        out.update(order=None, extrapolated=f1, gci_fine=0.0, behaviour="constant")
        return out
    if e21 * e32 < 0:
        out.update(order=None, behaviour="oscillatory",
                   uncertainty=spread, uncertainty_relative=abs(spread / f1) if f1 else None)
        return out
    if abs(e21) >= abs(e32):
        out.update(order=None, behaviour="diverging" if abs(e21) > abs(e32) else "linear in dx at ratio 1",
                   uncertainty=spread, uncertainty_relative=abs(spread / f1) if f1 else None)
        return out
    p = math.log(e32 / e21) / math.log(r21)
    denom = r21**p - 1.0
    out.update(order=p, behaviour="monotone", extrapolated=f1 + e21 / denom,
               gci_fine=1.25 * abs(e21 / f1) / denom if f1 else None)
    return out


def study(levels: list[dict], ignore=None) -> dict:
    """Group levels by variant and compute every quantity's convergence. A variant is labelled by the params
    (dx and ``ignore`` aside) whose values differ between the groups, with its own values; one group: ''."""
    skip = NOT_PHYSICS | set(DX_TIED if ignore is None else ignore)
    groups: dict[tuple, list[dict]] = {}
    for lv in levels:
        key = tuple(sorted((k, json.dumps(v)) for k, v in lv["params"].items() if k not in skip))
        groups.setdefault(key, []).append(lv)
    differing = sorted({k for key in groups for k, v in key if any(dict(other).get(k) != v for other in groups)})
    out = {}
    for key, lvs in groups.items():
        name = ", ".join(f"{k}={json.loads(dict(key)[k])}" for k in differing if k in dict(key))
        lvs.sort(key=lambda lv: lv["dx_m"])
        dx = [lv["dx_m"] for lv in lvs]
        out[name] = {"levels": [{k: v for k, v in lv.items() if k != "params"} for lv in lvs],
                     "convergence": {q: convergence(dx, [lv[q] for lv in lvs]) for q, *_ in QUANTITIES}}
    return out


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def markdown(result: dict) -> str:
    lines = []
    for name, g in result.items():
        lines.append(f"### {name or 'all runs'}\n")
        lines.append("| dx [um] | particles | steps | wall [s] | " + " | ".join(f"{lab} [{u}]" for _, lab, u in QUANTITIES)
                     + " |")
        lines.append("|" + "---|" * (4 + len(QUANTITIES)))
        for lv in g["levels"]:
            lines.append(f"| {lv['dx_m'] * 1e6:.4g} | {_fmt(lv['particles'])} | {_fmt(lv['steps'])} | "
                         f"{_fmt(lv['wall_time_s'])} | " + " | ".join(_fmt(lv[k]) for k, *_ in QUANTITIES) + " |")
        lines.append("\n| quantity | finest | change to finest | behaviour | observed order | extrapolated | "
                     "uncertainty of the finest (GCI or spread) |")
        lines.append("|---|---|---|---|---|---|---|")
        for key, lab, unit in QUANTITIES:
            c = g["convergence"][key]
            if not c.get("values"):
                continue
            unc = c.get("gci_fine", c.get("uncertainty_relative"))
            lines.append(f"| {lab} [{unit}] | {_fmt(c['values'][0])} | {_fmt(c.get('relative_change_finest'))} | "
                         f"{c.get('behaviour', c.get('note', '-'))} | {_fmt(c.get('order'))} | "
                         f"{_fmt(c.get('extrapolated'))} | {_fmt(unc)} |")
        lines.append("")
    return "\n".join(lines)


def plot(result: dict, path: pathlib.Path) -> bool:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    shown = [q for q in QUANTITIES if any(len(g["convergence"][q[0]].get("values", [])) > 0 for g in result.values())]
    n = len(shown) + 1
    cols = 3
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.3 * rows), constrained_layout=True)
    axes = list(getattr(axes, "flat", [axes]))
    for ax, (key, lab, unit) in zip(axes, shown):
        scale, shown_unit = (1e-6, "MPa") if unit == "Pa" else (1.0, unit)
        for name, g in result.items():
            c = g["convergence"][key]
            if c.get("values"):
                ax.plot([h * 1e6 for h in c["dx_m"]], [v * scale for v in c["values"]], "o-", label=name or "runs")
        ax.set_xlim(left=0)
        ax.set_xlabel("dx [um]")
        ax.set_ylabel(f"[{shown_unit}]")
        ax.set_title(lab, fontsize=9)
    ax = axes[len(shown)]
    for name, g in result.items():
        for lv in g["levels"]:
            if lv["depth_m"]:
                ax.plot([v / 1e6 for v in lv["depth_von_mises_pa"]], [d * 1e6 for d in lv["depth_m"]],
                        label=f"{name + ', ' if name else ''}dx {lv['dx_m'] * 1e6:.3g} um")
    deepest = max((d for g in result.values() for lv in g["levels"] for d in lv["depth_m"]), default=0.0)
    top = min(deepest, DEPTH_SHOWN_M)
    if top > 0:
        ax.set_ylim(0, top * 1e6)
    ax.invert_yaxis()
    ax.set_xlabel("von Mises at x = 0, end time [MPa]")
    ax.set_ylabel("depth [um]")
    ax.set_title(f"stress-depth curves (top {top * 1e6:.3g} um)", fontsize=9)
    for extra in axes[len(shown) + 1:]:
        extra.set_visible(False)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:
        axes[0].legend(fontsize=7)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=6)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="finished droplet_impact run folders")
    ap.add_argument("--out", required=True, help="folder for NAME.json, NAME.md, NAME.png")
    ap.add_argument("--name", default="resolution_study")
    ap.add_argument("--ignore", action="append", default=None, metavar="KEY",
                    help="a params.json key that may change with dx within one variant (default: patch_layers and patch_width, which the case sizes by dx)")
    args = ap.parse_args(argv)
    try:
        levels = [read_run(pathlib.Path(r)) for r in args.runs]
    except (ValueError, OSError, KeyError, json.JSONDecodeError) as err:
        print(f"resolution_study: {err}", file=sys.stderr)
        return 2
    result = study(levels, tuple(args.ignore) if args.ignore else DX_TIED)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{args.name}.json").write_text(json.dumps(result, indent=1))
    text = markdown(result)
    (out / f"{args.name}.md").write_text(text)
    plot(result, out / f"{args.name}.png")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
