"""Long hydrostatic-tank run with a time series: where and when the tank leaves rest (issue 12 item 3).

Every ``--every`` steps it records t, the relative L2 pressure error against rho0 g (H - y), the largest drift
[dx] and where it started (in dx), the largest speed, the kinetic energy by region (top corners, side walls, free
surface, bottom, interior), the share of it in the flow averaged over 4 dx blocks (``coarse_kinetic_fraction``:
near 1 a large-scale flow, near 0 particle-scale noise) and the potential and internal energy; at the end the
pressure averaged over the last quarter of the steps; the same errors against rho0 g (H - y(t)) (``*_current_y``)
and rho0 g (H_s(t) - y(t)) (``*_current_surface``, H_s the current free surface). JSON on stdout (or --json FILE). Experiments: --set (case
parameters), --numerics / --fluid / --stepping (fields of the tank's Numerics, Fluid, TimeStepping), --periodic-x
(no side walls), --damp-until (extra velocity damping). Example (2D, default resolution, 1e5 steps; docs/robustness.md):

    nice timeout 1500 python -m tools.hydrostatic_long --steps 100000 --every 2500 --json out.json"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time

import numpy as np

from cases import hydrostatic
from warpsph.mirror import tait_internal_energy
from warpsph.model import FLUID, Fluid, Numerics
from warpsph.scene import make_params
from warpsph.simulation import Simulation
from warpsph.solver import TimeStepping


class _Done(Exception):
    pass


def _overrides(cls, items):
    return dict(_typed(cls, item) for item in items)


def _typed(cls, item):
    key, text = item.split("=", 1)
    kind = type(getattr(cls(dx=1.0) if cls is Numerics else cls(), key))
    return key, (text.lower() in ("1", "true") if kind is bool else kind(text))


def _build(params, args):
    """hydrostatic.build with the experiment's Numerics / Fluid / TimeStepping overrides."""
    num_kw, fluid_kw = _overrides(Numerics, args.numerics), _overrides(Fluid, args.fluid)
    orig_num, orig_fluid = hydrostatic.Numerics, hydrostatic.Fluid
    hydrostatic.Numerics = lambda **kw: orig_num(**{**kw, **num_kw})
    hydrostatic.Fluid = lambda **kw: orig_fluid(**{**kw, **fluid_kw})
    orig_tank = hydrostatic._tank
    if args.periodic_x:
        hydrostatic._tank = _periodic_tank
    if args.stagger_top:
        inner = hydrostatic._tank
        hydrostatic._tank = lambda *a: _staggered_top(inner(*a), params)
    if args.hex:
        inner_hex = hydrostatic._tank
        hydrostatic._tank = lambda p_, f_, n_: _hex_fluid(inner_hex(p_, f_, n_), params, f_, args.periodic_x)
    try:
        scene = hydrostatic.build(params, args.device)
    finally:
        hydrostatic.Numerics, hydrostatic.Fluid, hydrostatic._tank = orig_num, orig_fluid, orig_tank
    if args.stagger_top:  # the top row's 19 particles carry the 20 lattice particles' mass
        m = scene.model
        top = (m.kind.numpy() == FLUID) & (m.particles.positions[:, 1] > params.depth - params.dx)
        mass = m.mass.numpy()
        n_top = int(top.sum())
        mass[top] *= round(params.width / params.dx) / n_top
        m.mass.assign(mass)
    if args.hex:  # m_i = rho_i dx^dim on the lattice: the packing's area per particle is a dy
        m = scene.model
        fl = m.kind.numpy() == FLUID
        mass = m.mass.numpy()
        mass[fl] *= _hex_area(params) / params.dx ** 2
        m.mass.assign(mass)
    if args.stepping:
        scene.time_stepping = dataclasses.replace(scene.time_stepping, **_overrides(TimeStepping, args.stepping))
    return scene


def _coarse_fraction(x0, v, mass, block):
    """Share of the kinetic energy in the flow averaged over square blocks of side ``block`` (by initial position):
    near 1 for a large-scale flow (sloshing, rolls), near 0 for particle-scale noise."""
    keys = np.floor(x0[:, :2] / block).astype(int)
    _, cell = np.unique(keys, axis=0, return_inverse=True)
    cell = cell.ravel()
    n = cell.max() + 1
    mom = np.stack([np.bincount(cell, mass * v[:, a], n) for a in range(v.shape[1])], 1)
    mass_c = np.bincount(cell, mass, n)
    coarse = 0.5 * np.sum(np.sum(mom ** 2, 1) / mass_c)
    total = 0.5 * np.sum(mass * np.sum(v ** 2, 1))
    return float(coarse / total) if total > 0 else 0.0


def _staggered_top(tank, params):
    """Experiment (a relaxed start): the top row moved over the gaps of the row below, x = (i + 1) dx, i = 0 ..
    W / dx - 2 (one particle fewer; build scales the row's masses to keep the total)."""
    from warpsph.model import Particles

    particles, domain = tank
    pos = particles.positions
    top = (particles.kind == FLUID) & (pos[:, 1] > params.depth - params.dx)
    keep = ~top
    row_y = pos[top, 1][0]
    n = int(round(params.width / params.dx)) - 1
    new = np.zeros((n, 3))
    new[:, 0] = (np.arange(n) + 1.0) * params.dx
    new[:, 1] = row_y
    rho = particles.density[top][0]
    fl = keep & (particles.kind == FLUID)
    wall = particles.kind != FLUID
    fields = dict(positions=np.vstack([pos[fl], new, pos[wall]]),
                  kind=np.concatenate([particles.kind[fl], np.full(n, FLUID, np.int32), particles.kind[wall]]))
    for name in ("velocity", "density"):
        v = getattr(particles, name)
        if v is not None:
            extra = np.zeros((n,) + v.shape[1:]) if name == "velocity" else np.full(n, rho)
            fields[name] = np.concatenate([v[fl], extra, v[wall]])
    return Particles(**fields), domain


def _hex_area(params):
    n, k = _hex_counts(params)
    return (params.width / n) * (params.depth / k)


def _hex_counts(params):
    """(particles per row, rows) of the near-hexagonal packing: rows / columns ~ 2 / sqrt(3), n k ~ the lattice's."""
    cols, rows = round(params.width / params.dx), round(params.depth / params.dx)
    n = max(2, int(round(cols * (3 ** 0.5 / 2) ** 0.5)))
    k = int(round(cols * rows / n))
    return n, k


def _hex_fluid(tank, params, fluid, periodic):
    """Experiment (a start from a stable packing): the 2D fluid on a near-hexagonal packing, rows at y = (k + 1/2)
    dy, n particles per row at x = (i + 1/2) a in the even rows and, in the odd rows, i a (periodic in x: a
    hexagonal packing) or (i + 1/2 +- 1/4) a (side walls: alternately a quarter right and left, no particle on a
    wall); a = W / n, dy = H / rows; hydrostatic density; build scales the masses to a dy."""
    from warpsph.geometry import hydrostatic_density
    from warpsph.model import Particles

    particles, domain = tank
    n, k = _hex_counts(params)
    a, dy = params.width / n, params.depth / k
    pts = []
    for row in range(k):
        if row % 2 == 0:
            xs = (np.arange(n) + 0.5) * a
        elif periodic:
            xs = np.arange(n) * a
        else:
            xs = (np.arange(n) + (0.75 if row % 4 == 1 else 0.25)) * a
        pts += [(x, (row + 0.5) * dy, 0.0) for x in xs]
    pts = np.array(pts)
    rho = hydrostatic_density(pts, fluid, hydrostatic.GRAVITY, params.depth)
    wall = particles.kind != FLUID
    new = Particles(pts, np.full(len(pts), FLUID, np.int32), np.zeros((len(pts), 3)), rho)
    walls = Particles(particles.positions[wall], particles.kind[wall],
                      None if particles.velocity is None else particles.velocity[wall],
                      None if particles.density is None else particles.density[wall])
    return Particles.concatenate(new, walls), domain


def _periodic_tank(params, fluid, numerics):
    """The 2D tank without side walls: periodic in x, a bottom wall, the free surface on top."""
    from warpsph.geometry import fluid_block, hydrostatic_density, wall_shell
    from warpsph.model import Domain, Particles, wall_layers

    dx, H, W = params.dx, params.depth, params.width
    layers = wall_layers(dx, numerics.h)
    water = fluid_block([0.0, 0.0], [W, H], dx, 2,
                        density=lambda pts: hydrostatic_density(pts, fluid, hydrostatic.GRAVITY, H))
    walls = wall_shell([0.0, 0.0], [W, 1.5 * H], dx, 2, layers, open_sides=("+y",), periodic=(0,))
    return Particles.concatenate(water, walls), Domain((0.0, -layers * dx, 0.0), (W, 2.0 * H, 0.0),
                                                       (True, False, False))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=100000)
    ap.add_argument("--every", type=int, default=2000)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--json", default=None)
    ap.add_argument("--numerics", action="append", default=[], metavar="KEY=VALUE",
                    help="override a Numerics field of the tank (experiments), e.g. clamp_wall_pressure=1")
    ap.add_argument("--fluid", action="append", default=[], metavar="KEY=VALUE",
                    help="override a Fluid field of the tank (experiments), e.g. delta=0")
    ap.add_argument("--stepping", action="append", default=[], metavar="KEY=VALUE",
                    help="override a TimeStepping field (experiments), e.g. acoustic_cfl=0.05")
    ap.add_argument("--periodic-x", action="store_true",
                    help="experiment: no side walls, periodic in x (only the bottom wall and the free surface)")
    ap.add_argument("--damp-until", type=float, default=0.0,
                    help="experiment: multiply the velocities by --damp-factor after every step until this time [s]")
    ap.add_argument("--damp-factor", type=float, default=0.9)
    ap.add_argument("--stagger-top", action="store_true",
                    help="experiment (relaxed start): the top row over the gaps of the row below, one particle fewer")
    ap.add_argument("--hex", action="store_true",
                    help="experiment (a stable packing): the fluid on a near-hexagonal packing instead of the lattice")
    args = ap.parse_args(argv)
    params = make_params(hydrostatic.Params, strings=args.set)
    scene = _build(params, args)
    m = scene.model
    fluid = m.kind.numpy() == FLUID
    x0 = m.particles.positions[fluid].copy()
    H, W, dx = params.depth, params.width, params.dx
    p_ref = 1000.0 * hydrostatic.GRAVITY * (H - x0[:, 1])
    rows = []
    late = []  # pressures recorded over the last quarter of the steps
    late_refs = {"current_y": [], "current_surface": []}  # the references of the other two measures, same samples
    mass_f = m.mass.numpy().astype(np.float64)[fluid]
    near = 3.0 * dx  # one kernel support
    side = (x0[:, 0] < near) | (x0[:, 0] > W - near)
    top = x0[:, 1] > H - near
    bottom = x0[:, 1] < near
    regions = {"side_wall_and_surface": side & top, "side_wall": side & ~top & ~bottom, "surface": top & ~side,
               "bottom": bottom, "interior": ~side & ~top & ~bottom}

    def monitor(sim, state, diag):
        if sim.steps % args.every:
            return
        x = state.x.numpy().astype(np.float64)[fluid]
        v = state.v.numpy().astype(np.float64)[fluid]
        p = sim.solver.pressure_of(state)[fluid]
        drift = np.linalg.norm(x - x0, axis=1) / dx
        i = int(np.argmax(drift))
        # the free surface now: the mean height of the W / dx highest particles plus half a spacing (the top
        # row starts at H - dx / 2)
        surface = float(np.mean(np.sort(x[:, 1])[-int(round(W / dx)):])) + 0.5 * dx
        refs = {"current_y": 1000.0 * hydrostatic.GRAVITY * (H - x[:, 1]),
                "current_surface": 1000.0 * hydrostatic.GRAVITY * (surface - x[:, 1])}
        if sim.steps >= 0.75 * args.steps:
            late.append(p)
            for name, ref in refs.items():
                late_refs[name].append(ref)
        err = np.abs(p - p_ref)
        j = int(np.argmax(err))
        rows.append({
            "step": sim.steps, "t": state.time,
            "pressure_l2_rel": float(np.sqrt(np.mean((p - p_ref) ** 2) / np.mean(p_ref ** 2))),
            "pressure_max_err_over_rho_g_H": float(err[j] / (1000.0 * hydrostatic.GRAVITY * H)),
            # the same error against rho0 g (H - y(t)) (the particle's current height) and against rho0 g (H_s(t) -
            # y(t)) (the depth below the current free surface H_s): see docs/robustness.md
            **{f"pressure_l2_rel_{name}": float(np.sqrt(np.mean((p - ref) ** 2) / np.mean(ref ** 2)))
               for name, ref in refs.items()},
            "surface_over_H": surface / H,
            "pressure_max_err_at_dx": [float(x0[j, 0] / dx), float(x0[j, 1] / dx)],
            "max_drift_dx": float(drift[i]),
            "max_drift_at_dx": [float(x0[i, 0] / dx), float(x0[i, 1] / dx)],
            "mean_drift_dx": float(drift.mean()),
            "max_speed": diag.max_speed, "max_density_deviation": diag.max_density_deviation,
            "kinetic_energy_j": float(0.5 * np.sum(m.mass.numpy()[fluid] * np.sum(v ** 2, 1))),
            "potential_energy_j": float(np.sum(mass_f * hydrostatic.GRAVITY * x[:, 1])),
            "internal_energy_j": float(np.sum(mass_f * tait_internal_energy(
                m.fluid, state.rho.numpy().astype(np.float64)[fluid]))),
            "kinetic_energy_by_region_j": {name: float(0.5 * np.sum((m.mass.numpy()[fluid] * np.sum(v ** 2, 1))[sel]))
                                           for name, sel in regions.items()},
            "coarse_kinetic_fraction": _coarse_fraction(x0, v, m.mass.numpy()[fluid], 4 * dx),
            "surface_mean_y_over_H": float(np.mean(np.sort(x[:, 1])[-int(round(W / dx)):]) / H),
        })
        r = rows[-1]
        print(f"step {r['step']:7d} t {r['t']:.4g} p_l2 {r['pressure_l2_rel']:.4f} "
              f"(y(t) {r['pressure_l2_rel_current_y']:.4f}, surface(t) {r['pressure_l2_rel_current_surface']:.4f}) drift {r['max_drift_dx']:.3f} "
              f"at {r['max_drift_at_dx']} coarse {r['coarse_kinetic_fraction']:.2f} vmax {r['max_speed']:.3g} Ek {r['kinetic_energy_j']:.3g} "
              + f"Ep {r['potential_energy_j']:.6f} Ei {r['internal_energy_j']:.6f} "
              + f"E {r['kinetic_energy_j'] + r['potential_energy_j'] + r['internal_energy_j']:.6f}",
              file=sys.stderr, flush=True)

    def stop(sim_, state, diag):  # the step count ends the run
        if sim_.steps >= args.steps:
            raise _Done

    def damp(sim_, state, diag):
        if state.time < args.damp_until:
            state.v.assign(state.v.numpy() * args.damp_factor)

    sim = Simulation(m, 1e9, scene.time_stepping, None, monitors=scene.monitors + (damp, monitor, stop))
    wall0 = time.perf_counter()
    try:
        sim.run()
    except _Done:
        pass
    mean = np.mean(late, axis=0) if late else None
    out = {"params": vars(params), "steps": sim.steps, "t_end_s": sim.state.time,
           "wall_s": time.perf_counter() - wall0,
           "pressure_time_averaged_l2_rel": float(np.sqrt(np.mean((mean - p_ref) ** 2) / np.mean(p_ref ** 2)))
           if mean is not None else None,
           **{f"pressure_time_averaged_l2_rel_{name}": float(np.sqrt(np.mean((mean - np.mean(refs, axis=0)) ** 2)
                                                                     / np.mean(np.mean(refs, axis=0) ** 2)))
              if mean is not None else None for name, refs in late_refs.items()},
           "max_drift_dx_over_run": max(r["max_drift_dx"] for r in rows) if rows else None,
           "max_pressure_l2_rel_over_run": max(r["pressure_l2_rel"] for r in rows) if rows else None,
           "series": rows}
    text = json.dumps(out, indent=1, default=float)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(text)
    else:
        print(text)


if __name__ == "__main__":
    main()
