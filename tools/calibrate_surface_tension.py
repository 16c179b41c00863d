"""Measure the surface tension calibration K = sigma / (s rho dx^2) (``warpsph.surface_tension``): a periodic
slab (flat interface) and Poisson-disk drops of several radii and seeds (``cases.static_drop.calibrate``).

    python3 -m tools.calibrate_surface_tension --dim 3 --radii 16,20 --seeds 3,4 --device cuda > k3d.json
"""

import argparse
import json
import sys


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--radii", default="16,22")
    ap.add_argument("--seeds", default="3,4")
    ap.add_argument("--device", default=None)
    args = ap.parse_args(argv)
    import contextlib

    from cases.static_drop import calibrate

    with contextlib.redirect_stdout(sys.stderr):
        out = calibrate(args.dim, radii=tuple(float(r) for r in args.radii.split(",")),
                        seeds=tuple(int(s) for s in args.seeds.split(",")), device=args.device)
    print(json.dumps(out, indent=1, default=float))


if __name__ == "__main__":
    main()
