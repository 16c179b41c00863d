"""Solve the substrate for nodal loads saved by a droplet impact run with ``solve_substrate=false`` (e.g. on a
GPU machine whose time is better spent on the particles), here on the host.

    python3 -m tools.solve_saved_loads RUN_FOLDER [RUN_FOLDER ...] --out result.json

Reads RUN_FOLDER/params.json (the case parameters) and RUN_FOLDER/substrate_loads.npz, rebuilds the same mesh
and clamped substrate (assembled once for all folders of the same geometry), solves every saved time and
reports per time: peak von Mises stress (whole substrate and surface) [Pa], peak surface temperature [C],
CG iterations and seconds; the stress along the depth below the impact point at the last time.
"""

import argparse
import json
import pathlib
import time

import numpy as np


def solve_folder(folder: pathlib.Path) -> dict:
    from cases import droplet_impact
    from solid import stress_fields, von_mises
    from warpsph.scene import make_params

    saved = json.loads((folder / "params.json").read_text())["params"]
    fields = {f for f in droplet_impact.Params.__dataclass_fields__}
    params = make_params(droplet_impact.Params, {k: v for k, v in saved.items() if k in fields})
    mesh = droplet_impact.substrate_mesh(params)
    t0 = time.perf_counter()
    substrate = droplet_impact._substrate(params, mesh)
    setup_s = time.perf_counter() - t0
    loads = np.load(folder / "substrate_loads.npz")
    nodes = loads["nodes"]
    up = params.dim - 1
    top = np.abs(mesh.nodes[:, up]) < 1e-15 + 1e-12 * params.dx
    lateral = np.all(np.abs(mesh.nodes[:, : params.dim - 1]) <= 0.5 * params.patch_width * (1 + 1e-9), axis=1)
    surface = np.flatnonzero(top & lateral)
    axis_line = np.flatnonzero(np.all(np.abs(mesh.nodes[:, : params.dim - 1]) < 1e-12, axis=1))
    axis_line = axis_line[np.argsort(-mesh.nodes[axis_line, up])]
    rows = []
    for k, t in enumerate(loads["t"]):
        forces = np.zeros((mesh.n_nodes, params.dim))
        rise = np.zeros(mesh.n_nodes)
        forces[nodes] = loads["forces"][k]
        rise[nodes] = loads["temperature_rise"][k]
        u, info = substrate.solve(substrate.load_vector(forces=forces, temperature_rise=rise))
        stress = substrate.nodal_stress(u, rise)
        vm = von_mises(stress)
        rows.append({"t_s": float(t), "t_over_tc": float(t / params.contact_time),
                     "peak_von_mises_pa": float(vm.max()), "peak_surface_von_mises_pa": float(vm[surface].max()),
                     "peak_surface_temperature_c": float(rise[surface].max() + params.solid_temperature),
                     "cg_iterations": info.iterations, "solve_s": info.seconds})
    depth = {"depth_m": (-mesh.nodes[axis_line, up]).tolist()}
    depth.update({k: v.tolist() for k, v in stress_fields(stress[axis_line]).items()})
    return {"folder": str(folder), "fe_dofs": substrate.ndof, "assembly_s": substrate.timings.assembly_s,
            "setup_and_assembly_s": setup_s, "times": rows, "depth_profile_last": depth}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    results = [solve_folder(pathlib.Path(f)) for f in args.folders]
    text = json.dumps(results, indent=1)
    if args.out:
        pathlib.Path(args.out).write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
