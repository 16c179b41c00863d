"""Measure the static contact angle of the fluid-wall adhesion against s_fs / s_ff (the calibration table
cases/data/adhesion_calibration.csv that ``warpsph.surface_tension.adhesion_ratio`` interpolates).

For each ratio the sessile_drop case starts a cap at the Young-Dupre angle of that ratio,
cos(theta) = 2 s_fs / s_ff - 1, lets it relax and records the fitted and cap-relation angles.

    python -m tools.calibrate_adhesion --dim 2 --angles 20,30,45,60,90,120,150,160 [--radius-cells 12]
        [--capillary-times 4] [--device cpu] [--out cases/data/adhesion_calibration.csv]

Rows already in the output file are kept, except those of this dimension, radius and ratio (replaced).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import pathlib

from cases import sessile_drop
from warpsph import surface_tension as st
from warpsph.scene import make_params, run_scene

FIELDS = ["dim", "radius_cells", "capillary_times", "adhesion_ratio", "young_dupre_angle_deg", "measured_angle_deg",
          "angle_fit_sd_deg", "angle_cap_deg", "centroid_speed_over_capillary", "particles", "steps", "wall_s"]


def measure(dim: int, ratio: float, radius_cells: float, device=None, **overrides) -> dict:
    """One sessile drop with s_fs / s_ff = ratio, started at its Young-Dupre angle."""
    start = math.degrees(math.acos(2.0 * ratio - 1.0))
    params = make_params(sessile_drop.Params, {"dim": dim, "adhesion_ratio": ratio, "contact_angle": start,
                                               "radius_cells": radius_cells, **overrides})
    scene = sessile_drop.build(params, device)
    result, summary, wall, _ = run_scene(scene)
    return {"dim": dim, "radius_cells": radius_cells, "capillary_times": params.capillary_times,
            "adhesion_ratio": ratio, "young_dupre_angle_deg": start,
            "measured_angle_deg": summary["angle_fit_deg"], "angle_fit_sd_deg": summary["angle_fit_sd_deg"],
            "angle_cap_deg": summary["angle_cap_deg"],
            "centroid_speed_over_capillary": summary["centroid_speed_over_capillary"],
            "particles": scene.model.n, "steps": result.steps, "wall_s": wall}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--angles", default="20,30,45,60,90,120,150,160",
                    help="Young-Dupre angles [degrees] whose ratios (1 + cos) / 2 are measured")
    ap.add_argument("--radius-cells", type=float, default=12.0)
    ap.add_argument("--capillary-times", type=float, default=4.0)
    ap.add_argument("--device", default=None)
    ap.add_argument("--out", default=str(st.ADHESION_TABLE))
    args = ap.parse_args(argv)
    rows = []
    for angle in (float(a) for a in args.angles.split(",")):
        row = measure(args.dim, round(st.young_dupre_ratio(angle), 6), args.radius_cells, args.device,
                      capillary_times=args.capillary_times)
        print(json.dumps(row), flush=True)
        rows.append(row)
    out = pathlib.Path(args.out)
    kept = []
    if out.exists():
        with open(out) as fh:
            new = {(r["dim"], r["radius_cells"], r["adhesion_ratio"]) for r in rows}
            kept = [r for r in csv.DictReader(fh)
                    if (int(r["dim"]), float(r["radius_cells"]), float(r["adhesion_ratio"])) not in new]
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for r in sorted(kept + rows, key=lambda r: (int(r["dim"]), float(r["radius_cells"]),
                                                    float(r["adhesion_ratio"]))):
            w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in FIELDS})
    st.adhesion_table.cache_clear()
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
