"""Maximum wetted spread of low-speed impacts against published correlations (issue 10 item 4).

    python3 -m tools.low_speed_spread --out runs/low_speed [--points 4:70,4:30,2:70,8:70] [--set dx=6.25e-6]
        [--set wall=limited]   # the wall that holds a wetting lamella (docs/verification.md, session 10)

Each point SPEED:ANGLE runs ``warpsph run droplet_impact`` (a subprocess: one run folder per point, kept) with
the water preset (100 C), impact speed SPEED [m/s], static contact angle ANGLE [deg], c0 = max(40, 15 v0) m/s,
to ``--end`` t_c with ``--outputs`` output times, the substrate not solved (the spread is the fluid's), plus any
``--set``. The maximum of the wetted diameter (the near-wall coverage measure, docs/verification.md "Footprint
measures") over the output times is compared with Pasandideh-Fard et al. (1996), Scheller & Bousfield (1995)
and Roisman (2009) (``cases.droplet_impact.measures.max_spread_correlations``, at the run's We and Re).
Writes OUT/low_speed_spread.json and prints a markdown table; a point whose folder already holds a
summary.json of the same command (OUT/POINT/point.json) is read, not rerun.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import subprocess
import sys
import time

TOLERANCE = 0.15  # the issue's: within 15 % of at least two correlations


def run_point(out: pathlib.Path, speed: float, angle: float, end: float, outputs: int, extra: list[str]) -> dict:
    folder = out / f"v{speed:g}_a{angle:g}"
    cmd = [sys.executable, "-m", "warpsph", "run", "droplet_impact", "--no-progress", "--overwrite",
           "--out", str(folder), "--set", "fluid=water", "--set", f"impact_velocity={speed}",
           "--set", f"contact_angle={angle}", "--set", f"sound_speed={max(40.0, 15.0 * speed)}",
           "--set", f"end_time={end}", "--set", f"outputs={outputs}", "--set", "solve_substrate=false",
           "--set", "plots=false"]
    for item in extra:
        cmd += ["--set", item]
    stamp = folder / "point.json"
    done_before = (folder / "summary.json").exists() and stamp.exists() and json.loads(stamp.read_text()) == cmd[1:]
    if not done_before:
        t0 = time.perf_counter()
        done = subprocess.run(cmd, stdout=subprocess.DEVNULL)
        if done.returncode != 0:  # the run said why on stderr (a refused parameter, an unstable run)
            print(f"{folder.name}: the run ended with exit code {done.returncode}", file=sys.stderr, flush=True)
            return {"speed_m_s": speed, "contact_angle_deg": angle, "error": f"exit code {done.returncode}",
                    "folder": str(folder)}
        stamp.write_text(json.dumps(cmd[1:]))
        print(f"{folder.name}: {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    summary = json.loads((folder / "summary.json").read_text())
    m = summary["measures"]
    wetted = m["wetted_factor"]
    k = max((i for i, w in enumerate(wetted) if w is not None), key=wetted.__getitem__)
    corr = m["max_spread_factor_correlations"]
    measured = wetted[k]
    ratio = {name: measured / value for name, value in corr.items()}
    return {"speed_m_s": speed, "contact_angle_deg": angle, "weber": m["weber"], "reynolds": m["reynolds"],
            "max_wetted_factor": measured, "at_t_over_tc": m["t_over_tc"][k],
            "wetted_factor": wetted, "t_over_tc": m["t_over_tc"], "correlations": corr,
            "measured_over_correlation": ratio,
            "within_tolerance": sorted(n for n, r in ratio.items() if abs(r - 1) <= TOLERANCE),
            "fluid_lost_mass_fraction": summary["fluid_lost_mass_fraction"], "steps": summary["steps"],
            "wall_time_s": summary["wall_time_s"], "particles": summary["particles"], "folder": str(folder)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--points", default="4:70,4:30,2:70,8:70", help="SPEED:ANGLE,... [m/s]:[deg]")
    ap.add_argument("--end", type=float, default=3.0, help="run time [t_c]")
    ap.add_argument("--outputs", type=int, default=12)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    try:
        points = [tuple(float(v) for v in item.split(":", 1)) for item in args.points.split(",")]
    except ValueError:
        points = []
    if not points or any(len(p) != 2 or not (p[0] > 0 and 0 <= p[1] < 180) for p in points):
        ap.error(f"--points must be SPEED:ANGLE,... with SPEED > 0 [m/s] and 0 <= ANGLE < 180 [deg], got "
                 f"{args.points!r}")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for speed, angle in points:
        rows.append(run_point(out, speed, angle, args.end, args.outputs, args.set))
        (out / "low_speed_spread.json").write_text(json.dumps({"tolerance": TOLERANCE, "set": args.set,
                                                              "points": rows}, indent=1))
    print("| v0 [m/s] | angle [deg] | We | Re | max wetted / D (at t / t_c) | Pasandideh-Fard | Scheller-Bousfield "
          "| Roisman | within 15 % | lost | steps | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if "error" in r:
            print(f"| {r['speed_m_s']:g} | {r['contact_angle_deg']:g} | {r['error']} |")
            continue
        c, q = r["correlations"], r["measured_over_correlation"]
        cells = [f"{c[n]:.2f} ({q[n] - 1:+.0%})" for n in ("pasandideh_fard_1996", "scheller_bousfield_1995",
                                                          "roisman_2009")]
        print(f"| {r['speed_m_s']:g} | {r['contact_angle_deg']:g} | {r['weber']:.1f} | {r['reynolds']:.0f} | "
              f"{r['max_wetted_factor']:.2f} ({r['at_t_over_tc']:.2f}) | " + " | ".join(cells) +
              f" | {len(r['within_tolerance'])} of 3 | {r['fluid_lost_mass_fraction']:.2%} | {r['steps']} | "
              f"{r['wall_time_s']:.0f} |")


if __name__ == "__main__":
    main()
