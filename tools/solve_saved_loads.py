"""Solve the substrate for nodal loads saved by a droplet impact run with ``solve_substrate=false`` (e.g. on a
GPU machine whose time is better spent on the particles), here on the host.

    python3 -m tools.solve_saved_loads RUN_FOLDER [RUN_FOLDER ...] --out result.json [--set fe_mesh=graded ...]

Reads RUN_FOLDER/params.json (the case parameters) and RUN_FOLDER/substrate_loads.npz, rebuilds the same mesh
and clamped substrate (assembled once for all folders of the same geometry), solves every saved time and
reports per time: peak von Mises stress (whole substrate and surface) [Pa], peak surface temperature [C], the
surface temperature [C] and von Mises [Pa] on the impact axis,
CG iterations and seconds; the stress along the depth below the impact point at the last time.

``--set`` changes FE mesh parameters (fe_mesh, fe_lateral_spacing, fe_lateral_growth, fe_depth_growth,
fe_max_aspect, fe_surface_spacing, mesh_growth) or the solver's (fe_method, fe_tolerance, fe_device, fe_cache): the loads of a
lattice-tied run (fe_mesh=lattice: the saved nodes are the particles) are then moved onto the other mesh by
``solid.transfer.particle_transfer``, so two FE meshes can be compared on the same particle loads.
"""

import argparse
import json
import pathlib
import time

import numpy as np


MESH_KEYS = {"fe_mesh", "fe_lateral_spacing", "fe_lateral_growth", "fe_depth_growth", "fe_max_aspect", "mesh_growth",
             "fe_surface_spacing", "fe_method", "fe_tolerance", "fe_device", "fe_cache"}


def solve_folder(folder: pathlib.Path, sets: list[str] = (), last: int = 0) -> dict:
    from cases import droplet_impact
    from solid import stress_fields, von_mises
    from solid.transfer import particle_transfer, tied_transfer
    from warpsph.scene import make_params

    saved = json.loads((folder / "params.json").read_text())["params"]
    fields = {f for f in droplet_impact.Params.__dataclass_fields__}
    run_params = make_params(droplet_impact.Params, {k: v for k, v in saved.items() if k in fields})
    changed = {s.split("=", 1)[0].strip() for s in sets}
    if changed - MESH_KEYS:
        raise ValueError(f"--set may change only {sorted(MESH_KEYS)}, got {sorted(changed - MESH_KEYS)}")
    params = make_params(droplet_impact.Params, {k: v for k, v in saved.items() if k in fields}, strings=list(sets))
    mesh = droplet_impact.substrate_mesh(params)
    t0 = time.perf_counter()
    substrate = droplet_impact.physics.substrate(params, mesh)
    setup_s = time.perf_counter() - t0
    loads = np.load(folder / "substrate_loads.npz")
    nodes = loads["nodes"]
    run_mesh = droplet_impact.substrate_mesh(run_params)
    if run_mesh.shape == mesh.shape and np.array_equal(run_mesh.nodes, mesh.nodes):
        transfer = tied_transfer(mesh.n_nodes, nodes)  # the run's own mesh: loads back onto their nodes
    elif run_params.fe_mesh == "lattice":
        transfer = particle_transfer(mesh, run_mesh.nodes[nodes], params.dx)  # saved nodes = the particles
    else:
        raise ValueError("loads saved on a graded FE mesh can be solved only on that mesh (the particle loads are "
                         "not saved): run with fe_mesh=lattice to compare meshes")
    up = params.dim - 1
    top = np.abs(mesh.nodes[:, up]) < 1e-15 + 1e-12 * params.dx
    lateral = np.all(np.abs(mesh.nodes[:, : params.dim - 1]) <= 0.5 * params.patch_width * (1 + 1e-9), axis=1)
    surface = np.flatnonzero(top & lateral)
    axis_line = np.flatnonzero(np.all(np.abs(mesh.nodes[:, : params.dim - 1]) < 1e-12, axis=1))
    axis_line = axis_line[np.argsort(-mesh.nodes[axis_line, up])]
    rows = []
    for k, t in list(enumerate(loads["t"]))[-last:]:
        forces = transfer.nodal_forces(loads["forces"][k])
        rise = transfer.nodal_temperature_rise(loads["temperature_rise"][k])
        u, info = substrate.solve(substrate.load_vector(forces=forces, temperature_rise=rise))
        stress = substrate.nodal_stress(u, rise)
        vm = von_mises(stress)
        rows.append({"t_s": float(t), "t_over_tc": float(t / params.contact_time),
                     "peak_von_mises_pa": float(vm.max()), "peak_surface_von_mises_pa": float(vm[surface].max()),
                     "peak_surface_temperature_c": float(rise[surface].max() + params.solid_temperature),
                     "axis_surface_temperature_c": float(rise[axis_line[0]] + params.solid_temperature),
                     "axis_surface_von_mises_pa": float(vm[axis_line[0]]),
                     "cg_iterations": info.iterations, "solve_s": info.seconds})
    depth = {"depth_m": (-mesh.nodes[axis_line, up]).tolist()}
    depth.update({k: v.tolist() for k, v in stress_fields(stress[axis_line]).items()})
    return {"folder": str(folder), "fe_mesh_set": list(sets), "fe_dofs": substrate.ndof,
            "assembly_s": substrate.timings.assembly_s,
            "setup_and_assembly_s": setup_s, "times": rows, "depth_profile_last": depth}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--out", default=None)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="an FE mesh or solver parameter of the case (solve on another mesh)")
    ap.add_argument("--last", type=int, default=0, help="solve only the last N saved times (0: all)")
    args = ap.parse_args(argv)
    if args.last < 0:
        raise ValueError(f"--last must be >= 0, got {args.last}")
    results = [solve_folder(pathlib.Path(f), args.set, args.last) for f in args.folders]
    text = json.dumps(results, indent=1)
    if args.out:
        pathlib.Path(args.out).write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
