"""The float64 checks that failed on CUDA with warp 1.5.1 (issue 11 item 3): the pivoted 6 x 6 solve against
NumPy and the corrected Laplacian of a quadratic on the paper's Fig. 3 grid (2D and 3D), on any Warp device,
without pytest (the GPU machine has none). Prints one line per check with its error and bound; exit 1 on a failure.

    python3 -m tools.check_float64_device --device cuda
"""

import argparse
import sys

import numpy as np
import warp as wp

wp.config.quiet = True

from cases import heat_laplacian
from warpsph.precision import load_kernels
from warpsph.scene import make_params

k64 = load_kernels("float64")


@wp.kernel
def _solve(a: wp.array(dtype=k64.MAT66), b: wp.array(dtype=k64.VEC6), x: wp.array(dtype=k64.VEC6)):
    i = wp.tid()
    x[i] = k64.solve6(a[i], b[i], wp.float64(1.0e-10))


def solve6_error(device: str) -> float:
    rng = np.random.default_rng(0)
    a = rng.normal(size=(64, 6, 6))
    a[:8, 0, 0] = 0.0  # forces pivoting
    b = rng.normal(size=(64, 6))
    x = wp.zeros(64, dtype=k64.VEC6, device=device)
    wp.launch(_solve, dim=64, inputs=[wp.array(a, dtype=k64.MAT66, device=device),
                                      wp.array(b, dtype=k64.VEC6, device=device)], outputs=[x], device=device)
    ref = np.linalg.solve(a, b[..., None])[..., 0]
    return float(np.max(np.abs(x.numpy() - ref) / np.maximum(np.abs(ref), 1.0)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--device", default="cuda")
    args = ap.parse_args(argv)
    wp.init()
    print(f"warp {wp.config.version} on {wp.get_device(args.device).name}")
    rows = [("solve6 vs numpy, relative", solve6_error(args.device), 1e-9)]
    for dim in (2, 3):
        r = heat_laplacian.evaluate(make_params(heat_laplacian.Params, {
            "dim": dim, "displacement": 0.2, "operator": "corrected", "precision": "float64"}), args.device)
        rows.append((f"corrected Laplacian {dim}D interior, |lap f - dim|", r["max_error_interior"], 1e-9))
    failed = 0
    for name, err, bound in rows:
        ok = err < bound
        failed += not ok
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {err:.3e} (bound {bound:g})")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
