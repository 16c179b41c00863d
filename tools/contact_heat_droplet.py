"""The droplet impact case with and without the contact-heat model (issue 10 item 5), against the two-body value.

    python3 -m tools.contact_heat_droplet --out runs/contact_heat --set dim=2 --set dx=1e-5

Runs the case once per ``--modes`` entry (contact_heat = none, semi_infinite) and writes the case's outputs under
OUT/MODE and OUT/comparison.json. The two-body reference: every top-layer solid particle, from the step in which
a fluid particle first touches it (the contact rule of kernels.in_contact, tracked on the host, the same for both
modes: heat does not act on the flow), takes in 2 e_f e_s / (e_f + e_s) (T_f - T_s) sqrt((t - t_w) / pi) per
unit area (Carslaw & Jaeger 1959); their sum over the wetted particles times dx^(dim-1) is the analytic heat
into the solid. The same flux summed over the steps in which each particle is actually in contact (the fluid
lifts off and comes back) is the in-contact reference. Reported per output time: heat into the solid (SPH) over
both, peak surface temperature against the contact temperature T_c and against the two-body profile's mean over
the top particle's layer (what a particle of thickness dx should read, from the earliest wetting), and, with the
model, how its device wetting times compare with the host's.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np
from scipy.spatial import cKDTree
from scipy.special import erfc


class WettingTimes:
    """Contact history of the top-layer solid particles, with the contact rule of kernels.in_contact (a fluid
    particle touches the wall particles closer than radius and than its nearest wall particle + dx / 2): the
    first contact time t_w (NaN: not yet) and the two-body heat of the steps actually in contact."""

    def __init__(self, positions, top, fluid, wall, radius, dx, conductance_factor, area):
        self.fluid, self.radius, self.dx = fluid, radius, dx
        self.wall = np.flatnonzero(wall)
        self.tree = cKDTree(positions[self.wall])
        self.top_of_wall = np.full(len(self.wall), -1)  # wall row -> index among the top particles
        self.top_of_wall[np.searchsorted(self.wall, top)] = np.arange(len(top))
        self.t_w = np.full(len(top), np.nan)
        self.in_contact_heat = np.zeros(len(top))  # J (per metre in 2D): two-body heat over the steps in contact
        self.factor, self.area = conductance_factor, area
        self.previous = 0.0

    def monitor(self, sim, state, diag):
        x = state.x.numpy().astype(np.float64)
        xf = x[self.fluid & (state.active.numpy() != 0)]
        nearest, _ = self.tree.query(xf, distance_upper_bound=self.radius)
        touching = set()
        for point, d in zip(xf, nearest):
            if np.isfinite(d):
                for w in self.tree.query_ball_point(point, min(self.radius, d + 0.5 * self.dx) * (1 - 1e-12)):
                    if self.top_of_wall[w] >= 0:
                        touching.add(self.top_of_wall[w])
        hit = np.array(sorted(touching), int)
        t0, t1 = self.previous, state.time
        new = hit[np.isnan(self.t_w[hit])]
        self.t_w[new] = t0  # the step's start, as kernels.contact_state records it
        self.in_contact_heat[hit] += self.area * self.factor * (np.sqrt(t1 - self.t_w[hit]) -
                                                                np.sqrt(t0 - self.t_w[hit])) / np.sqrt(np.pi)
        self.previous = t1

    def two_body_heat(self, t: float) -> float:
        """sum over the particles wetted before t of area * 2 e_eff dT sqrt((t - t_w) / pi): contact since the
        first wetting."""
        wet = self.t_w[~np.isnan(self.t_w) & (self.t_w < t)]
        return float(np.sum(self.area * self.factor * np.sqrt((t - wet) / np.pi)))


def layer_mean_rise(depth: float, alpha: float, t: float) -> float:
    """Mean over the surface layer [0, depth] of erfc(x / (2 sqrt(alpha t))), the two-body temperature rise of a
    semi-infinite solid in units of T_c - T_s0: (2 a / d) (1 / sqrt(pi) - ierfc(d / 2a)), a = sqrt(alpha t),
    ierfc(z) = exp(-z^2) / sqrt(pi) - z erfc(z). What a surface particle of thickness dx should read."""
    if t <= 0:
        return 0.0
    a = np.sqrt(alpha * t)
    z = depth / (2 * a)
    return float(2 * a / depth * (1 / np.sqrt(np.pi) - (np.exp(-z * z) / np.sqrt(np.pi) - z * erfc(z))))


def run_mode(mode: str, strings: list[str], device, out: pathlib.Path) -> dict:
    from cases import droplet_impact
    from warpsph.output import OutputWriter
    from warpsph.scene import make_params
    from warpsph.simulation import Simulation

    params = make_params(droplet_impact.Params, strings=strings + [f"contact_heat={mode}"])
    scene = droplet_impact.build(params, device)
    model, recorder = scene.model, scene.extra["recorder"]
    kind = np.asarray(model.particles.kind)
    p = params
    e_f, e_s = p.effusivity("fluid"), p.effusivity("solid")
    wetting = WettingTimes(np.asarray(model.particles.positions, float), recorder.top_solid, kind == 0, kind == 1,
                           model.heat.contact_radius * model.dx, model.dx,
                           2 * e_f * e_s / (e_f + e_s) * (p.fluid_temperature - p.solid_temperature),
                           p.dx ** (p.dim - 1))
    history = [(0.0, 0.0)]  # (t, two-body heat of the steps in contact so far)

    def record(sim, state, diag):
        history.append((state.time, float(wetting.in_contact_heat.sum())))

    writer = OutputWriter(out / mode, {"case": "droplet_impact", "contact_heat": mode, "params": params,
                                       "device": device})
    sim = Simulation(model, scene.t_end, scene.time_stepping, scene.output_interval, writer, scene.observers,
                     monitors=tuple(scene.monitors) + (wetting.monitor, record))
    energy0 = sim.solver.thermal_energy(sim.state)
    t0 = time.perf_counter()
    try:
        result = sim.run()
        summary = scene.finish(result, writer)
    finally:
        writer.close()
    wall = time.perf_counter() - t0
    frames = []
    times = np.array([t for t, _ in history])
    alpha_s = p.solid_conductivity / (p.solid_density * p.solid_specific_heat)
    rise = p.contact_temperature - p.solid_temperature
    for f in recorder.frames:
        reference = wetting.two_body_heat(f["time"])
        k = np.searchsorted(times, f["time"] * (1 - 1e-12))
        in_contact = history[k][1] if k < len(history) else 0.0
        frames.append({"t_over_tc": f["t_over_tc"], "heat_into_solid_j": f["heat_into_solid"],
                       "heat_into_solid_two_body_j": reference,
                       "heat_into_solid_over_two_body": f["heat_into_solid"] / reference if reference > 0 else None,
                       "heat_into_solid_two_body_in_contact_j": in_contact,
                       "heat_into_solid_over_two_body_in_contact": f["heat_into_solid"] / in_contact
                       if in_contact > 0 else None,
                       "peak_surface_temperature_c": f["peak_surface_temperature"],
                       "surface_layer_mean_two_body_c": p.solid_temperature + rise * layer_mean_rise(
                           p.dx, alpha_s, f["time"] - np.nanmin(wetting.t_w) if np.any(wetting.t_w < f["time"]) else 0),
                       "wetted_top_particles": int(np.sum(wetting.t_w < f["time"]))})
    heat = recorder.frames[-1]["heat_into_solid"]
    row = {"contact_heat": mode, "dim": p.dim, "dx": p.dx, "particles": model.n, "steps": result.steps,
           "wall_s": wall, "contact_temperature_c": p.contact_temperature, "frames": frames,
           "final_peak_surface_temperature_c": summary["final_peak_surface_temperature_c"],
           "final_peak_von_mises_pa": summary["final_peak_von_mises_pa"],
           "peak_von_mises_pa": summary["peak_von_mises_pa"],
           "thermal_energy_drift_over_heat_into_solid": (sim.solver.thermal_energy(result.state) - energy0) / heat}
    if mode != "none":  # the device's wetting times of the top layer against the host's
        device_t = sim.solver.first_contact_times()[recorder.top_solid]
        both = ~np.isnan(device_t) & ~np.isnan(wetting.t_w)
        row["wetting_time_device_vs_host"] = {
            "wetted_device": int(np.sum(~np.isnan(device_t))), "wetted_host": int(np.sum(~np.isnan(wetting.t_w))),
            "max_abs_difference_s": float(np.max(np.abs(device_t[both] - wetting.t_w[both]))) if both.any() else None}
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--modes", default="none,semi_infinite")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for mode in args.modes.split(","):
        rows.append(run_mode(mode, args.set, args.device, out))
        (out / "comparison.json").write_text(json.dumps(rows, indent=1))
        last = rows[-1]["frames"][-1]
        print(f"{mode}: heat into the solid / two-body {last['heat_into_solid_over_two_body']:.3f} (in contact: "
              f"{last['heat_into_solid_over_two_body_in_contact']:.3f}) at t/t_c = {last['t_over_tc']:.2f}; peak "
              f"surface T {last['peak_surface_temperature_c']:.2f} C (T_c {rows[-1]['contact_temperature_c']:.2f} C, "
              f"two-body layer mean {last['surface_layer_mean_two_body_c']:.2f} C); {rows[-1]['wall_s']:.0f} s",
              flush=True)


if __name__ == "__main__":
    main()
