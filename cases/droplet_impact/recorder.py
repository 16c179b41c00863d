"""The droplet impact's run-time recorder: the observer at the output times and the monitor of every step
(footprints, impact force, FE solves through the worker, conservation), and its checkpointed state."""

from __future__ import annotations

import collections
import dataclasses

import numpy as np

from solid import von_mises
from solid.substrate import principal_stresses
from warpsph import materials
from warpsph.coupling import CouplingResult
from warpsph.fe_worker import FEWorker

from . import measures, outputs
from .params import Params


class Recorder:
    """Measures the impact (footprint every step of the impact phase, everything at the output times), hands the
    substrate its loads at the output times and every ``solve_every`` steps to an FE worker (``fe_worker``:
    a forked process that solves beside the stepping, or in line), and keeps what Figs. 9-14, the peak stress
    over the run and the plausibility checks need. Output frames enter ``frames`` in order once solved."""

    def __init__(self, p: Params, model, mesh, coupling, n_fluid, s_value, s_source):
        self.p, self.model, self.mesh, self.coupling = p, model, mesh, coupling
        self.n_fluid, self.s_value, self.s_source = n_fluid, s_value, s_source
        dim = p.dim
        self.up = dim - 1
        nodes = mesh.nodes
        top = np.abs(nodes[:, self.up]) < 1e-12 * p.dx + 1e-15
        lateral = np.all(np.abs(nodes[:, : dim - 1]) <= 0.5 * p.patch_width * (1 + 1e-9), axis=1)
        self.surface = np.flatnonzero(top & lateral)  # top nodes of the fine zone
        axis_line = np.all(np.abs(nodes[:, : dim - 1]) < 1e-12, axis=1)
        self.depth_line = np.flatnonzero(axis_line)[np.argsort(-nodes[axis_line, self.up])]
        self.frames: list[dict] = []  # output times whose FE solve is done, in time order
        self._waiting: collections.deque[dict] = collections.deque()  # output frames whose solve is under way
        self.solves: list[dict] = []  # every FE solve (output times and solve_every): time and peak stresses
        self.series: list[tuple] = []  # per step: t, max density deviation, max speed
        # per step while t <= t_c / 2: t, total normal force [N], contact area (top particles carrying > 5 % of the
        # largest normal force) [m^2], wetted area [m^2], wetted diameter [m], wall-force footprint diameter [m]
        self.impact: list[tuple] = []
        self.saved_loads: list[tuple] = []  # (t, forces, temperature rise) on the patch nodes (solve_substrate off)
        self.warnings: list[str] = []
        solid_pos = np.asarray(model.particles.positions, float)[n_fluid:]
        self.top_solid = n_fluid + np.flatnonzero(np.abs(solid_pos[:, self.up]) < 1e-12 * p.dx + 1e-15)
        self.mass = model.mass.numpy().astype(np.float64)
        self.c = model.specific_heat.numpy().astype(np.float64)
        self.fluid = np.arange(model.n) < n_fluid
        self.t_end = p.end_time * p.contact_time
        self.substrate_reused = False  # set by build: the substrate came from an earlier run in this process
        self.fe = FEWorker(coupling.substrate, self._solved, "off" if p.fe_device else p.fe_worker,
                           expected=p.outputs) if p.solve_substrate else None  # no fork of a device context
        if p.solve_substrate:  # the substrate may be reused from an earlier run in this process: start from zero
            coupling.substrate.warm_start = None
        self._writer = None  # the run's OutputWriter (set at the first output): substrate VTUs go into series.pvd

    # ------------------------------------------------------------------------------------------------------
    def _footprints(self, sim, state, x=None):
        """(wetted area, wetted diameter, wall-force footprint diameter, normal push on the top solid particles)."""
        p = self.p
        if x is None:
            n_f = self.n_fluid  # only the fluid's part leaves the device
            x = state.x[:n_f].numpy().astype(np.float64)[state.active[:n_f].numpy() != 0]
        area, diameter, _ = measures.wetted_footprint(x, p.dim, p.dx, 0.5 * p.patch_width)
        push = -sim.solver.wall_forces(self.top_solid)[:, self.up]
        _, force_diameter, _ = measures.force_footprint(push, p.dim, p.dx)
        return area, diameter, force_diameter, push

    def monitor(self, sim, state, diag):
        p = self.p
        self.series.append((state.time, diag.max_density_deviation, diag.max_speed))
        if state.time <= 0.5 * p.contact_time:
            # impact phase: normal force of the fluid on the top solid layer over the contact area (top particles
            # carrying more than 5 % of the largest normal force) -> mean contact pressure; the footprints
            area, diameter, force_diameter, push = self._footprints(sim, state)
            contact = np.count_nonzero(push > 0.05 * push.max()) if push.max() > 0 else 0
            self.impact.append((state.time, float(push.sum()), contact * p.dx ** (p.dim - 1), area, diameter,
                                force_diameter))
        if (self.fe is not None and p.solve_every and sim.steps % p.solve_every == 0 and not sim.output_due(state)
                and (p.solve_every_until <= 0 or state.time <= p.solve_every_until * p.contact_time * (1 + 1e-9))):
            forces, rise = self.coupling.nodal_loads(sim.solver, state)
            sim.add_background(self.fe)
            self.fe.submit(state.time, forces, rise, tag="every")

    def observe(self, sim, state):
        p, dim, up = self.p, self.p.dim, self.up
        n = self.mesh.n_nodes
        if self.fe is not None:
            sim.add_background(self.fe)
        self._writer = sim.writer
        x = state.x.numpy().astype(np.float64)
        v = state.v.numpy().astype(np.float64)
        T = state.temperature.numpy().astype(np.float64)
        active = state.active.numpy() != 0
        fluid = self.fluid & active
        xf = x[fluid]
        area, diameter, force_diameter, _ = self._footprints(sim, state, xf)
        acc = state.acc.numpy().astype(np.float64)
        gone = x[~active & self.fluid]
        beyond = np.any(np.abs(gone[:, : dim - 1]) > 0.5 * p.patch_width, axis=1)
        frame = {
            "time": state.time,
            "t_over_tc": state.time / p.contact_time,
            "wetted_area": area,
            "wetted_diameter": diameter,
            "spread_diameter": diameter,  # the name the rerun viewer logs
            "force_footprint_diameter": force_diameter,
            "fringe": measures.fringe(xf, v[fluid], dim, p.dx, self.model.h, p.impact_velocity),
            "fluid_mass": float(self.mass[fluid].sum()),
            "fluid_momentum": (self.mass[fluid, None] * v[fluid]).sum(axis=0)[:dim],
            "fluid_force": (self.mass[fluid, None] * acc[fluid]).sum(axis=0)[:dim],
            "wall_force": np.zeros(dim),
            "thermal_energy": float(np.sum(self.mass * self.c * T)),
            "heat_into_solid": float(np.sum((self.mass * self.c * (T - p.solid_temperature))[~self.fluid])),
            "removed": int((~active & self.fluid).sum()),
            # removed particles keep their last position: beyond the patch edge, or through the wall inside it
            "removed_over_edge": int(np.count_nonzero(beyond)),
            # of those, the ones that left the domain's side in flight (above the near-wall band): ejecta
            "removed_in_flight": int(np.count_nonzero(beyond & (gone[:, dim - 1] > (0.5 + measures.BAND_DX) * p.dx))),
            "particles": (xf, T[fluid]),
        }
        if state.time > 0.0:  # before the impact the substrate is unloaded (no FE solve)
            forces, rise = self.coupling.nodal_loads(sim.solver, state)
            frame["wall_force"] = forces.sum(axis=0)
        if state.time <= 0.0 or not p.solve_substrate:
            rise = np.zeros(n) if state.time <= 0.0 else rise
            if state.time > 0.0:  # keep the nodal loads of the patch for a later solve
                nodes = self.coupling.node_index
                self.saved_loads.append((state.time, forces[nodes], rise[nodes]))
            self._complete(frame, CouplingResult(state.time, np.zeros((n, dim)), np.zeros((n, 3, 3)), rise,
                                                 np.zeros((n, dim)), 0, 0.0, 0.0, 0.0))
            return
        k = len(self.frames) + len(self._waiting)
        path = None
        if sim.writer is not None and (p.substrate_snapshots or state.time >= self.t_end * (1 - 1e-9)):
            path = sim.writer.folder / "snapshots" / f"substrate_{k:05d}.vtu"
        frame["substrate_vtu"] = None if path is None else f"snapshots/{path.name}"
        self._waiting.append(frame)
        self.fe.submit(state.time, forces, rise, tag="output", vtu_path=path)

    def _solved(self, tag, result):
        """An FE solve finished (in order): its peaks; an output frame is completed."""
        self.coupling.results.append(result)
        vm = von_mises(result.stress)
        principal = principal_stresses(result.stress)[:, 0]
        surface_vm, surface_principal = int(np.argmax(vm[self.surface])), int(np.argmax(principal[self.surface]))
        self.solves.append({"time": result.time, "kind": tag, "peak_von_mises": float(vm.max()),
                            "max_strain": self.max_strain(result),
                            "peak_surface_von_mises": float(vm[self.surface].max()),
                            "max_principal": float(principal.max()),
                            "max_principal_surface": float(principal[self.surface].max()),
                            "iterations": result.iterations, "solve_s": result.solve_s,
                            # FE node of each peak, for where it occurs
                            "nodes": {"peak_von_mises": int(np.argmax(vm)), "max_principal": int(np.argmax(principal)),
                                      "peak_surface_von_mises": int(self.surface[surface_vm]),
                                      "max_principal_surface": int(self.surface[surface_principal])}})
        if tag == "output":
            self._complete(self._waiting.popleft(), result, vm)

    def _complete(self, frame, result, vm=None):
        p = self.p
        vm = von_mises(result.stress) if vm is None else vm
        frame.update({
            "surface_temperature": result.temperature_rise[self.surface] + p.solid_temperature,
            "surface_von_mises": vm[self.surface],
            "depth_stress": result.stress[self.depth_line],
            "axis_surface_temperature": float(result.temperature_rise[self.depth_line[0]] + p.solid_temperature),
            "peak_von_mises": float(vm.max()),
            "peak_surface_von_mises": float(vm[self.surface].max()),
            "peak_surface_temperature": float(result.temperature_rise[self.surface].max() + p.solid_temperature),
            "fe_iterations": result.iterations,
            "fe_solve_s": result.solve_s,
            "fe_stress_s": result.stress_s,
        })
        self.frames.append(frame)
        self.latest = (result, frame)
        if frame.get("substrate_vtu") and self._writer is not None:
            self._writer.add_to_series(frame["time"], frame["substrate_vtu"], "substrate")

    # ------------------------------------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """What a checkpoint keeps (Scene.checkpointed): every frame, FE solve summary and series so far, the last
        FE result (its displacement is the next CG solve's warm start) and that of the last output frame (the
        stress-line figure reads it), and the FE worker's counters. The full fields of earlier solves are not kept
        (in 3D about 20 MB each, and solve_every makes hundreds): after a resume ``coupling.results`` starts at the
        checkpoint's last solve; the frames hold everything the outputs need. Taken between steps with no FE solve
        in flight (Simulation.save_checkpoint waits for them)."""
        if self._waiting:
            raise RuntimeError("Recorder.state_dict with FE solves in flight")

        def result_dict(r):
            return {f.name: getattr(r, f.name) for f in dataclasses.fields(r)}

        last = self.coupling.results[-1] if self.coupling.results else None
        latest = self.latest[0] if self.frames else None
        return {
            "frames": self.frames, "solves": self.solves, "series": self.series, "impact": self.impact,
            "saved_loads": self.saved_loads, "warnings": self.warnings,
            "last_result": None if last is None else result_dict(last),
            "latest_result": None if latest is None or latest is last else result_dict(latest),
            "fe": None if self.fe is None else {"submitted": self.fe.submitted, "done": self.fe.done,
                                                 "busy_s": self.fe.busy_s},
        }

    def load_state_dict(self, state: dict):
        self.frames = list(state["frames"])
        self.solves, self.series, self.impact = list(state["solves"]), list(state["series"]), list(state["impact"])
        self.saved_loads, self.warnings = list(state["saved_loads"]), list(state["warnings"])
        last = None if state["last_result"] is None else CouplingResult(**state["last_result"])
        self.coupling.results[:] = [] if last is None else [last]
        if self.frames:
            self.latest = (last if state["latest_result"] is None else CouplingResult(**state["latest_result"]),
                           self.frames[-1])
        if self.fe is not None:
            self.fe.submitted, self.fe.done, self.fe.busy_s = (state["fe"]["submitted"], state["fe"]["done"],
                                                               state["fe"]["busy_s"])
            self.coupling.substrate.warm_start = None if last is None else last.displacement

    def max_strain(self, result) -> float:
        """Largest |principal strain| over the nodes: Hooke's law inverted, eps = ((1 + nu) sigma - nu tr(sigma) I)
        / E + alpha dT I (plane strain included: sigma is the full 3 x 3 tensor)."""
        p = self.p
        sigma = np.asarray(result.stress, float)
        trace = np.trace(sigma, axis1=1, axis2=2)
        eye = np.eye(3)
        eps = ((1 + p.poisson) * sigma - p.poisson * trace[:, None, None] * eye) / p.young \
            + p.expansion * np.asarray(result.temperature_rise, float)[:, None, None] * eye
        return float(np.abs(np.linalg.eigvalsh(eps)).max()) if len(eps) else 0.0

    # ------------------------------------------------------------------------------------------------------
    def peak_over_run(self) -> dict | None:
        """Largest von Mises and largest principal stress over every FE solve of the run, when and where (the FE
        node's position [m], the case's axes: vertical last, top surface at 0)."""
        if not self.solves:
            return None
        tc = self.p.contact_time
        out = {"solves": len(self.solves), "solves_between_outputs": sum(s["kind"] == "every" for s in self.solves)}
        for key in ("peak_von_mises", "peak_surface_von_mises", "max_principal", "max_principal_surface"):
            best = max(self.solves, key=lambda s: s[key])
            out[f"{key}_pa"] = best[key]
            out[f"{key}_time_s"] = best["time"]
            out[f"{key}_t_over_tc"] = best["time"] / tc
            out[f"{key}_position_m"] = self.mesh.nodes[best["nodes"][key]].tolist()
        return out

    def failure(self, peak: dict | None) -> dict | None:
        """The failure check: the peak stress over the run of the criterion (largest principal stress against the
        tensile strength, or von Mises against the yield strength) and the safety factor strength / peak; verdict
        'fails' below required_safety_factor. None when the substrate was not solved."""
        if peak is None:
            return None
        p = self.p
        key = "max_principal" if p.failure_criterion == "max_principal" else "peak_von_mises"
        stress = peak[f"{key}_pa"]
        factor = p.strength / stress if stress > 0 else None  # None: no tensile stress anywhere
        return {"criterion": p.failure_criterion, "what": materials.CRITERIA[p.failure_criterion],
                "substrate": p.substrate, "strength_pa": p.strength, "peak_stress_pa": stress,
                "safety_factor": factor, "required_safety_factor": p.required_safety_factor,
                "verdict": "ok" if factor is None or factor >= p.required_safety_factor else "fails",
                "position_m": peak[f"{key}_position_m"], "time_s": peak[f"{key}_time_s"],
                "t_over_tc": peak[f"{key}_t_over_tc"],
                "note": "peak over the FE solves of the run (the output times, and every solve_every steps)"}

    def finish(self, result, writer) -> dict:
        """Scene.finish: the summary, its warnings and files (``outputs.finish``)."""
        return outputs.finish(self, result, writer)

    def fluid_lost(self) -> dict:
        """Fluid removed (through the wall or over the patch edge) by the end, by count and by mass."""
        final, initial = self.frames[-1], self.frames[0]
        return {"particles": final["removed"], "particle_fraction": final["removed"] / self.n_fluid,
                "mass_fraction": 1.0 - final["fluid_mass"] / initial["fluid_mass"],
                "over_the_patch_edge": final["removed_over_edge"],
                "in_flight_out_of_the_domain": final.get("removed_in_flight", 0),
                "through_the_wall": final["removed"] - final["removed_over_edge"]}

