"""Benchmark of the heat update (two neighbour passes: heat_moments, heat_rates) on a 3D block of static
particles, for each operator.

    python3 -m tools.bench_heat --device cuda --side 100     # 1e6 particles
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import json
import time

import numpy as np
import warp as wp

from warpsph.model import FLUID, Domain, Fluid, Heat, Model, Numerics, Particles
from warpsph.precision import resolve_device
from warpsph.solver import Solver


def run(side: int, operator: str, device: str, steps: int, precision: str) -> dict:
    dx = 1.0 / side
    ax = (np.arange(side) + 0.5) * dx
    g = np.meshgrid(ax, ax, ax, indexing="ij")
    x = np.stack([a.ravel() for a in g], axis=1)
    n = len(x)
    ones = np.ones(n)
    T = np.sin(np.pi * x[:, 0]) * np.sin(np.pi * x[:, 1]) * np.sin(np.pi * x[:, 2])
    model = Model(3, Particles(x, np.full(n, FLUID), density=ones, temperature=T, specific_heat=ones,
                               conductivity=ones), Fluid(density=1.0), Numerics(dx=dx, precision=precision),
                  Domain((0, 0, 0), (1, 1, 1)), device=device, heat=Heat(operator=operator), momentum=False)
    solver = Solver(model)
    a, b = model.initial_state(), model.empty_state()
    solver.initialize(a)
    dt = 0.02 * model.h**2
    for _ in range(5):
        solver.step(a, b, dt)
        a, b = b, a
    wp.synchronize_device(device)
    t0 = time.perf_counter()
    for _ in range(steps):
        solver.step(a, b, dt)
        a, b = b, a
    wp.synchronize_device(device)
    ms = 1e3 * (time.perf_counter() - t0) / steps
    return {"operator": operator, "particles": n, "ms_per_heat_step": ms, "fallback": solver.heat_fallback_count(),
            "device": device, "device_name": wp.get_device(device).name, "warp": wp.__version__,
            "precision": precision}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--device", default=None)
    ap.add_argument("--side", type=int, default=100)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--precision", default="float32")
    args = ap.parse_args(argv)
    with contextlib.redirect_stdout(sys.stderr):  # Warp's banners stay off the JSON
        device = resolve_device(args.device)
        rows = [run(args.side, op, device, args.steps, args.precision) for op in ("conventional", "corrected")]
    rows[1]["corrected_over_conventional"] = rows[1]["ms_per_heat_step"] / rows[0]["ms_per_heat_step"]
    print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
