"""The droplet impact's summary (``droplet_impact.json``), its warnings and files: CSV series, NPZ figure data,
saved substrate loads and the PNG figures (``plots``)."""

from __future__ import annotations

import numpy as np

from solid import stress_fields

from . import measures

MAX_LINEAR_STRAIN = 0.01  # above it the summary warns: a linear (small-strain) FE model no longer holds
MAX_THERMAL_ENERGY_DRIFT = 0.01  # |drift| / heat into the solid above which the summary warns (as the plausibility check)


def finish(rec, result, writer):
    p = rec.p
    if rec.fe is not None:
        rec.fe.close()
    final = rec.frames[-1]
    m = measures.summary(rec)
    lost = m["fluid_lost"]
    if lost["mass_fraction"] > 0.01:
        rec.warnings.append(f"{100 * lost['mass_fraction']:.1f} % of the fluid mass ({lost['particles']} of "
                             f"{rec.n_fluid} particles, above 1 %) was removed by t_end: {lost['over_the_patch_edge']} over "
                             f"the patch edge ({lost['in_flight_out_of_the_domain']} of them ejecta that left the "
                             f"domain's side in flight; patch_width = {p.patch_width:.4g} m: widen it), "
                             f"{lost['through_the_wall']} through the wall")
    strain = max((s["max_strain"] for s in rec.solves), default=0.0)
    if strain > MAX_LINEAR_STRAIN:
        rec.warnings.append(f"max |strain| in the substrate = {100 * strain:.3g} % above {100 * MAX_LINEAR_STRAIN:g} "
                             f"%: the linear (small-strain) FE model does not hold (young = {p.young:.3g} Pa)")
    drift = m["thermal_energy_drift_over_heat_into_solid"]
    if drift is not None and abs(drift) > MAX_THERMAL_ENERGY_DRIFT:
        rec.warnings.append(f"thermal energy drift = {100 * abs(drift):.3g} % of the heat into the solid, above "
                             f"{100 * MAX_THERMAL_ENERGY_DRIFT:g} %: the energy bookkeeping (precision "
                             f"{p.precision}) does not resolve the heat exchanged; use precision=float64")
    for w in rec.warnings:
        if writer is not None:
            writer.log.warning(w)
    peak = rec.peak_over_run()
    summary = {
        "particles_fluid": rec.n_fluid, "particles_solid": rec.model.n - rec.n_fluid,
        "patch_width_m": p.patch_width,
        "fe_nodes": rec.mesh.n_nodes, "fe_dofs": rec.mesh.n_nodes * p.dim,
        "surface_tension_s_m_s2": rec.s_value, "surface_tension_source": rec.s_source,
        "steps": result.steps, "dt_min_s": result.dt_min, "dt_max_s": result.dt_max,
        "peak_von_mises_pa": peak["peak_von_mises_pa"] if peak else 0.0,
        "peak_over_run": peak,
        "failure": rec.failure(peak),
        "final_peak_von_mises_pa": final["peak_von_mises"],
        "final_peak_surface_von_mises_pa": final["peak_surface_von_mises"],
        "final_peak_surface_temperature_c": final["peak_surface_temperature"],
        "final_wetted_diameter_m": final["wetted_diameter"],
        "fluid_lost_mass_fraction": lost["mass_fraction"],
        "max_substrate_strain": strain,
        "fe_iterations": [f["fe_iterations"] for f in rec.frames],
        "fe_solve_s": [f["fe_solve_s"] for f in rec.frames],
        "fe_stress_s": [f["fe_stress_s"] for f in rec.frames],
        # this run's set-up time: 0 where it reused the substrate assembled by an earlier run in this process
        "fe_setup_s": (0.0 if rec.substrate_reused else rec.coupling.substrate.timings.setup_s)
        if p.solve_substrate else None,
        "fe_assembly_s": (0.0 if rec.substrate_reused else rec.coupling.substrate.timings.assembly_s)
        if p.solve_substrate else None,
        "fe_setup_method": rec.coupling.substrate.timings.setup_method if p.solve_substrate else None,
        "fe_substrate_reused": rec.substrate_reused,
        "fe_worker": rec.fe.mode if rec.fe is not None else None,  # "off" with fe_device (no fork)
        "fe_worker_busy_s": rec.fe.busy_s if rec.fe is not None else None,
        "substrate_solved": p.solve_substrate,
        "warnings": rec.warnings,
        "plausibility": measures.plausibility(rec, m),
        "measures": m,
    }
    if writer is not None:
        write(rec, writer, summary)
    return summary



def write(rec, writer, summary):
    p = rec.p
    writer.json("droplet_impact.json", summary)
    writer.table("time_series.csv",
                 ["t_s", "t_over_tc", "peak_von_mises_pa", "peak_surface_von_mises_pa",
                  "peak_surface_temperature_c", "wetted_diameter_m", "force_footprint_diameter_m",
                  "outermost_diameter_m", "fringe_particles", "removed_particles", "thermal_energy_j",
                  "heat_into_solid_j"],
                 [(f["time"], f["t_over_tc"], f["peak_von_mises"], f["peak_surface_von_mises"],
                   f["peak_surface_temperature"], f["wetted_diameter"], f["force_footprint_diameter"],
                   f["fringe"]["outermost_diameter_m"], f["fringe"]["count"], f["removed"], f["thermal_energy"],
                   f["heat_into_solid"]) for f in rec.frames])
    writer.table("fe_solves.csv", ["t_s", "kind", "peak_von_mises_pa", "peak_surface_von_mises_pa",
                                   "max_principal_pa", "max_principal_surface_pa", "cg_iterations", "solve_s"],
                 [(s["time"], s["kind"], s["peak_von_mises"], s["peak_surface_von_mises"], s["max_principal"],
                   s["max_principal_surface"], s["iterations"], s["solve_s"]) for s in rec.solves])
    writer.table("max_density_speed.csv", ["t_s", "max_density_deviation", "max_speed_m_s"], rec.series)
    writer.table("impact_force.csv", ["t_s", "normal_force_n", "contact_area_m2", "wetted_area_m2",
                                      "wetted_diameter_m", "force_footprint_diameter_m"], rec.impact)
    surf = rec.mesh.nodes[rec.surface]
    depth = rec.mesh.nodes[rec.depth_line, rec.up]
    final = rec.frames[-1]
    comps = stress_fields(final["depth_stress"])
    writer.table("stress_depth.csv", ["depth_m"] + list(comps),
                 zip(-depth, *[comps[k] for k in comps]))
    tmp = writer.folder / "figures_data.tmp.npz"
    np.savez_compressed(
        tmp,
        t=np.array([f["time"] for f in rec.frames]),
        surface_points=surf,
        surface_temperature=np.array([f["surface_temperature"] for f in rec.frames]),
        surface_von_mises=np.array([f["surface_von_mises"] for f in rec.frames]),
        depth=-depth, depth_stress=np.array([f["depth_stress"] for f in rec.frames]),
    )
    tmp.replace(writer.folder / "figures_data.npz")
    if rec.saved_loads:
        tmp = writer.folder / "substrate_loads.tmp.npz"
        np.savez_compressed(tmp, nodes=rec.coupling.node_index, t=np.array([t for t, _, _ in rec.saved_loads]),
                            forces=np.array([f for _, f, _ in rec.saved_loads], np.float32),
                            temperature_rise=np.array([r for _, _, r in rec.saved_loads], np.float32))
        tmp.replace(writer.folder / "substrate_loads.npz")
    if p.plots and p.solve_substrate:
        from . import plots

        plots.plot_all(rec, writer.folder)
