"""Benchmark of the FE element geometry computed once per element shape (solid.fem.ElementShapes) against once
per element (solid.fem.ElementGeometry over every element), on the droplet case's substrate mesh: element
stiffness, Gauss-point stress and thermal load of every element, each timed both ways, with the largest relative
difference of the results.

    python3 -m tools.bench_fe_shapes                                  # the README's main job (dx = 6.25 um)
    python3 -m tools.bench_fe_shapes --set dx=2.5e-6 --set patch_layers=6   # the paper's resolution (~6.6 GB)

The temperature rise is tools.bench_solid's hot spot; the displacement for the stresses is a
smooth field of 1e-7 m, so the stresses are of the order of the case's (MPa).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def _chunks(n: int, size: int = 20000):
    for start in range(0, n, size):
        yield np.arange(start, min(start + size, n))


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def main(argv=None) -> dict:
    from cases.droplet_impact import Params, substrate_mesh
    from tools.bench_solid import _loads
    from solid.fem import (Elastic, ElementGeometry, ElementShapes, element_stiffness, element_thermal_load,
                           gauss_stress)

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="droplet_impact parameter (float values), e.g. dx=2.5e-6")
    args = ap.parse_args(argv)
    overrides = {}
    for kv in args.set:
        key, value = kv.split("=", 1)
        overrides[key] = int(value) if key == "patch_layers" else float(value)
    p = Params(**overrides)
    mesh = substrate_mesh(p)
    material = Elastic(p.young, p.poisson, p.expansion)
    x = mesh.nodes
    _, dT = _loads(mesh)
    u = 1e-7 * np.stack([np.sin(x[:, 0] / 1e-4), np.cos(x[:, 1] / 1e-4), np.exp(x[:, 2] / 2e-5)], axis=1)
    E = len(mesh.elements)

    t0 = time.perf_counter()
    shapes = ElementShapes(mesh)
    shape_Ke = element_stiffness(shapes.geometry, material)
    t_shapes = time.perf_counter() - t0
    out = {"nodes": int(mesh.n_nodes), "elements": E, "shapes": shapes.count, "shapes_and_their_stiffness_s": t_shapes}
    timing = {"stiffness": [0.0, 0.0], "stress": [0.0, 0.0], "thermal_load": [0.0, 0.0]}
    worst = {k: 0.0 for k in timing}
    for chunk in _chunks(E):
        conn = mesh.elements[chunk]
        t0 = time.perf_counter()
        per_element = ElementGeometry(mesh, chunk)
        t_geo = time.perf_counter() - t0
        t0 = time.perf_counter()
        gathered = shapes.of(chunk)
        t_of = time.perf_counter() - t0
        for name, fn in (("stiffness", lambda g: element_stiffness(g, material)),
                         ("stress", lambda g: gauss_stress(g, material, u[conn], dT[conn])),
                         ("thermal_load", lambda g: element_thermal_load(g, material, dT[conn]))):
            t0 = time.perf_counter()
            ref = fn(per_element)
            timing[name][0] += t_geo + time.perf_counter() - t0
            t0 = time.perf_counter()
            new = shape_Ke[shapes.shape[chunk]] if name == "stiffness" else fn(gathered)
            timing[name][1] += (0.0 if name == "stiffness" else t_of) + time.perf_counter() - t0
            worst[name] = max(worst[name], _rel(new, ref))
    timing["stiffness"][1] += t_shapes
    for name in timing:
        out[name] = {"per_element_s": round(timing[name][0], 3), "per_shape_s": round(timing[name][1], 3),
                     "max_rel_diff": worst[name]}
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
