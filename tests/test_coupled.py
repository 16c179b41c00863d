"""Issue 5: surface tension (Eq. 10) and its calibration, Poisson-disk droplets, SPH-to-FEM force transfer,
the Poiseuille shear-transfer verification, the droplet impact case end to end and its rerun recording."""

import json

import numpy as np
import pytest
from conftest import DEVICE

from cases import droplet_impact, shear_transfer, static_drop
from warpsph import surface_tension as st
from warpsph.geometry import fluid_block, poisson_disk_ball, wall_shell
from warpsph.model import FLUID, Domain, Fluid, Model, Numerics, Particles
from warpsph.scene import make_params, run_scene
from warpsph.solver import Solver


def _surface_tension_reference(x, mass, h, s):
    """NumPy Eq. 10 (T&M profile, mass weighting 2 m_j / (m_i + m_j)): acceleration of every particle."""
    acc = np.zeros_like(x)
    for i in range(len(x)):
        r_ij = x[i] - x
        r = np.linalg.norm(r_ij, axis=1)
        nb = (r > 0) & (r < h)
        w = s * 2 * mass[nb] / (mass[i] + mass[nb]) * np.cos(1.5 * np.pi * r[nb] / h) / r[nb]
        acc[i] = (r_ij[nb] * w[:, None]).sum(0)
    return acc


def test_surface_tension_term_matches_numpy_and_conserves_momentum():
    """At rho = rho0 (p = 0), no viscosity and no gravity the acceleration is Eq. 10 alone: it matches NumPy
    per particle, and with unequal masses (Eq. 38) the total force sum m_i a_i vanishes (pairwise equal and
    opposite forces)."""
    dx = 1e-5
    pts = poisson_disk_ball((0, 0, 0), 8 * dx, dx, 2, seed=2)
    fluid = Fluid(density=1000.0, sound_speed=10.0, viscosity=0.0, surface_tension=2.0e5)
    model = Model(2, Particles(pts, np.zeros(len(pts), np.int32)), fluid,
                  Numerics(dx=dx, mass="number_density", precision="float64"),
                  Domain((-1e-3, -1e-3, 0), (1e-3, 1e-3, 0)), device=DEVICE)
    mass = model.mass.numpy()
    assert mass.std() / mass.mean() > 0.01  # the masses do differ
    state = model.initial_state()
    Solver(model).initialize(state)
    acc = state.acc.numpy()
    ref = _surface_tension_reference(pts, mass, model.h, 2.0e5)
    np.testing.assert_allclose(acc, ref, rtol=1e-6, atol=1e-7 * np.abs(ref).max())
    total = (mass[:, None] * acc).sum(0)
    assert np.linalg.norm(total) < 1e-12 * np.abs(mass[:, None] * acc).sum()


def test_wall_force_is_equal_and_opposite_to_the_force_on_the_fluid():
    """Moving, compressed fluid over a wall: the recorded force on the wall particles is minus the total force
    the fluid feels (fluid-fluid pairs cancel), to float32 round-off."""
    dx = 0.01
    rng = np.random.default_rng(4)
    water = fluid_block((0.0, 0.0), (0.2, 0.1), dx, 2)
    n = len(water.kind)
    walls = wall_shell((0.0, 0.0), (0.2, 0.3), dx, 2, 3, open_sides=("+y",), periodic=(0,))
    v = np.zeros((n, 3))
    v[:, :2] = rng.normal(0, 0.2, (n, 2))
    rho = 1000.0 * (1 + 0.01 * rng.random(n))
    parts = Particles.concatenate(Particles(water.positions, water.kind, v, rho), walls)
    model = Model(2, parts, Fluid(sound_speed=20.0, viscosity=1e-2, surface_tension=1.0), Numerics(dx=dx),
                  Domain((0.0, -0.04, 0.0), (0.2, 0.4, 0.0), (True, False, False)), device=DEVICE,
                  record_wall_forces=True)
    state = model.initial_state()
    solver = Solver(model)
    solver.initialize(state)
    fluid = model.kind.numpy() == FLUID
    on_fluid = (model.mass.numpy()[fluid, None] * state.acc.numpy()[fluid]).sum(0)
    on_walls = solver.wall_forces().sum(0)
    assert np.abs(on_walls).max() > 0
    np.testing.assert_allclose(on_walls, -on_fluid, rtol=2e-4, atol=2e-4 * np.abs(on_walls).max())
    rows = np.flatnonzero(~fluid)[::3]  # a few rows, gathered on the device: the same numbers
    np.testing.assert_array_equal(solver.wall_forces(rows), solver.wall_forces()[rows])
    np.testing.assert_array_equal(solver.wall_forces(rows[::-1]), solver.wall_forces()[rows[::-1]])


def test_poisson_disk_ball_spacing_and_determinism():
    for dim, radius in ((2, 10.0), (3, 6.0)):
        a = poisson_disk_ball((1.0, 2.0, 3.0 if dim == 3 else 0.0), radius, 1.0, dim, seed=7)
        b = poisson_disk_ball((1.0, 2.0, 3.0 if dim == 3 else 0.0), radius, 1.0, dim, seed=7)
        np.testing.assert_array_equal(a, b)
        volume = np.pi * radius**2 if dim == 2 else 4 / 3 * np.pi * radius**3
        assert len(a) == round(volume)
        centre = np.array([1.0, 2.0, 3.0 if dim == 3 else 0.0])
        assert np.linalg.norm(a - centre, axis=1).max() <= radius * (1 + 1e-9)
        from scipy.spatial import cKDTree

        d, _ = cKDTree(a).query(a, k=2)
        assert d[:, 1].min() > 0.7 and abs(d[:, 1].mean() - 0.87) < 0.05  # Bridson: no two closer than r_min
        if dim == 2:
            assert np.all(a[:, 2] == 0)


def test_packaged_poisson_disk_samples(monkeypatch):
    """The samples shipped in warpsph/data/poisson_disk (the droplet case's defaults) are what the sampler makes:
    the 2D one equal to a fresh sample from this scipy; every one a unit ball of the right count with Bridson's
    spacing; and poisson_disk_ball returns them scaled and shifted."""
    import os

    from scipy.spatial import cKDTree

    from warpsph.geometry import PACKAGED_SAMPLES

    monkeypatch.delenv("WARPSPH_CACHE", raising=False)
    names = sorted(os.listdir(PACKAGED_SAMPLES))
    assert "poisson_disk_d3_n2145_s1.npy" in names and "poisson_disk_d2_n201_s1.npy" in names
    for name in names:
        dim, n, seed = (int(part[1:]) for part in name[len("poisson_disk_"):-len(".npy")].split("_"))
        unit = np.load(os.path.join(PACKAGED_SAMPLES, name))
        assert unit.shape == (n, dim) and np.linalg.norm(unit, axis=1).max() <= 1 + 1e-12
        dx = (np.pi / n) ** 0.5 if dim == 2 else (4 / 3 * np.pi / n) ** (1 / 3)  # the spacing that gives n
        d, _ = cKDTree(unit).query(unit, k=2)
        assert d[:, 1].min() > 0.7 * dx, name
        ball = poisson_disk_ball((1e-4, 2e-4, 3e-4), 5e-5, 5e-5 * dx, dim, seed=seed)
        np.testing.assert_allclose(ball[:, :dim], unit * 5e-5 + np.array([1e-4, 2e-4, 3e-4])[:dim], rtol=0,
                                   atol=1e-18)
    # the 2D default is cheap to make again: the shipped file is the sampler's own output
    monkeypatch.setattr("warpsph.geometry.PACKAGED_SAMPLES", str(os.path.join(PACKAGED_SAMPLES, "none")))
    fresh = poisson_disk_ball((0.0, 0.0, 0.0), 1.0, 1 / 8, 2, seed=1)[:, :2]  # the case: R = 50 um, dx = 6.25 um
    np.testing.assert_allclose(fresh, np.load(os.path.join(PACKAGED_SAMPLES, "poisson_disk_d2_n201_s1.npy")),
                               rtol=0, atol=1e-12)


def test_calibration_scaling_and_errors():
    s = st.coefficient(0.059, 1000.0, 2.5e-6, 2)
    assert st.equivalent_surface_tension(s, 1000.0, 2.5e-6, 2) == pytest.approx(0.059)
    # K is dimensionless: s scales as 1 / (rho dx^2)
    assert st.coefficient(0.059, 500.0, 5e-6, 2) == pytest.approx(s * 2 / 4)
    with pytest.raises(ValueError, match="h/dx"):
        st.coefficient(0.059, 1000.0, 2.5e-6, 2, smoothing_ratio=2.0)
    with pytest.raises(ValueError, match="smallest calibrated drop"):
        st.coefficient(0.059, 1000.0, 2.5e-6, 2, radius=12 * 2.5e-6)
    with pytest.raises(ValueError, match="sigma"):
        st.coefficient(-1.0, 1000.0, 2.5e-6, 2)


def test_flat_interface_reproduces_asked_surface_tension():
    """A periodic lattice film at another dx and density than the calibration (dx = 10 um, rho = 800), with s
    from the flat-interface calibration for sigma = 0.05 N/m: the Irving-Kirkwood virial gives sigma within 10 %."""
    params = make_params(static_drop.Params, {"shape": "slab", "radius_cells": 10.0, "dx": 1e-5, "density": 800.0,
                                              "sigma": 0.05})
    _, summary, _, _ = run_scene(static_drop.build(params, DEVICE))
    assert abs(summary["sigma_rel_error"]) < 0.10, summary


def test_calibrated_drop_reproduces_asked_surface_tension():
    """Poisson-disk drops of radius 16 dx with seeds not used in the calibration (11-14), s calibrated for
    sigma = 0.059 N/m at that radius: the mean of their Laplace pressures p R gives sigma within 10 %. A single
    drop scatters by about 12 % (sd, residual stresses of its packing; docs/verification.md), so each one is
    only held to 30 %."""
    measured = []
    for seed in (11, 12, 13, 14):
        params = make_params(static_drop.Params, {"radius_cells": 16.0, "seed": seed, "sigma": 0.059})
        _, summary, _, _ = run_scene(static_drop.build(params, DEVICE))
        measured.append(summary["sigma_measured_n_m"])
    measured = np.array(measured)
    assert abs(measured.mean() / 0.059 - 1) < 0.10, measured
    assert np.all(np.abs(measured / 0.059 - 1) < 0.30), measured


def test_shear_transfer_into_fe_walls():
    """Poiseuille flow between FE walls (Section 5.2): at H/dx = 20 the walls' volume-averaged shear stress is
    within 2.5 % of mu du/dy (first-order in dx, measured 1.6 %), and the total force on each wall equals the
    analytic wall shear times its length to 0.5 %."""
    params = make_params(shear_transfer.Params, {"resolution": 20})
    _, summary, _, _ = run_scene(shear_transfer.build(params, DEVICE))
    assert summary["shear_rel_error"] < 0.025, summary
    tau = summary["wall_shear_analytic_pa"]
    for wall in ("bottom", "top"):
        assert summary[f"{wall}_total_force_per_length_pa"] == pytest.approx(tau, rel=5e-3)
        assert summary[f"{wall}_shear_rel_error"] < 0  # the force acts below the surface: the average is low


@pytest.mark.parametrize("change,match", [
    ({"patch_width": 4.1e-4}, "even number of dx"),
    ({"patch_layers": 2}, "patch_layers"),
    ({"diameter": 5e-5, "dx": 1e-5}, "at least 8 dx"),
    ({"operator": "exact"}, "operator"),
])
def test_droplet_impact_refuses_bad_parameters(change, match):
    with pytest.raises(ValueError, match=match):
        make_params(droplet_impact.Params, change)


def test_droplet_impact_end_to_end(tmp_path):
    """The CI-size impact (3D, D / dx = 10, a 0.2 mm patch) through the CLI with a rerun recording: every
    output is written, the
    momentum exchange between fluid and substrate balances, the impact pressure is of the water-hammer order,
    the substrate warms and stays below the two-body contact temperature, the thermal energy drift is small,
    and the .rrd file reads back with the logged entities."""
    from warpsph.app.cli import main

    out = tmp_path / "run"
    rrd = tmp_path / "impact.rrd"
    code = main(["run", "droplet_impact", "--set", "dx=1e-5", "--set", "patch_width=2e-4", "--set", "outputs=4",
                 "--device", DEVICE, "--out", str(out), "--no-progress", "--viz", str(rrd)])
    assert code == 0
    for name in ("fig09_droplet_shape.png", "fig10_surface_temperature.png", "fig11_surface_von_mises.png",
                 "fig12_stress_depth.png", "fig13_surface_temperature_time.png", "fig14_stress_components.png",
                 "time_series.csv", "stress_depth.csv", "figures_data.npz", "snapshots/substrate_00004.vtu",
                 "snapshots/particles_00004.vtu"):
        assert (out / name).exists(), name
    summary = json.loads((out / "droplet_impact.json").read_text())
    plaus, measured = summary["plausibility"], summary["measures"]
    assert all(c["verdict"] in ("ok", "suspect") and c["tolerance"] for c in plaus.values())
    assert max(measured["momentum_balance_residual"]) < 1e-4
    assert 0.1 < plaus["water_hammer"]["measured"] < 2.0
    peak_t = measured["peak_surface_temperature_c"]
    assert 20.0 < peak_t[-1] < measured["contact_temperature_analytic_c"]
    assert abs(measured["thermal_energy_drift_over_heat_into_solid"]) < 0.05
    assert summary["final_peak_von_mises_pa"] > 1e5  # the impact loads the substrate
    final = json.loads((out / "summary.json").read_text())
    assert final["viz_overhead_fraction"] < 0.5  # tiny run: fixed costs dominate; budgeted in long runs
    from rerun.chunk import RrdReader

    reader = RrdReader(str(rrd))
    assert [r.application_id for r in reader.recordings()] == ["warpsph"]
    schema = str(reader.store().schema())
    for entity in ("/particles/fluid", "/particles/solid", "/substrate/surface", "/substrate/surface_von_mises",
                   "/series/peak_von_mises_pa", "/series/peak_surface_temperature_c", "/series/spread_diameter_m"):
        assert f"Entity path: {entity}\n" in schema, entity


def test_saved_substrate_loads_solve_to_the_same_stresses(tmp_path):
    """A run that only saves the substrate loads (solve_substrate=false, as on a GPU machine) and a later host
    solve (tools/solve_saved_loads.py) give the stresses of a run that solves in place (2D, D / dx = 10)."""
    from tools import solve_saved_loads
    from warpsph.app import run_case

    common = {"dim": 2, "dx": 1e-5, "outputs": 2, "plots": False}
    solved, _ = run_case("droplet_impact", device=DEVICE, out=str(tmp_path / "solved"), **common)
    run_case("droplet_impact", device=DEVICE, out=str(tmp_path / "saved"), solve_substrate=False, **common)
    later = solve_saved_loads.solve_folder(tmp_path / "saved")
    peaks = [row["peak_von_mises_pa"] for row in later["times"]]
    assert len(peaks) == 2
    assert peaks[-1] == pytest.approx(solved.outputs["final_peak_von_mises_pa"], rel=1e-3)
    assert later["times"][-1]["peak_surface_temperature_c"] == pytest.approx(
        solved.outputs["final_peak_surface_temperature_c"], abs=1e-4)


# --- issue 9 items 5-6: the FE solves beside the stepping, and between the output times -----------------------
def _small_substrate(n=6):
    from solid import Elastic, Substrate, box_mesh, clamp

    ax = np.linspace(0.0, 1e-3, n)
    mesh = box_mesh(ax, ax)
    return Substrate(mesh, Elastic(300e9, 0.21, 8.1e-6), [clamp(mesh, "-x")], tol=1e-10)


def test_fe_worker_gives_the_numbers_of_the_inline_solves():
    """2D impact (D / dx = 10) with the FE solved every 40 steps and at 3 output times: the forked worker
    (fe_worker=process) and the in-line solves (off) give the same stresses, temperatures, iterations and peak
    over the run, bit for bit, and the output frames come back in time order."""
    from warpsph.app import run_case

    common = {"dim": 2, "dx": 1e-5, "outputs": 3, "plots": False, "solve_every": 40}
    runs = {}
    for mode in ("off", "process"):
        # both runs use the one cached substrate (two AMG set-ups differ at 1e-9: pyamg's spectral-radius estimate
        # starts from a random vector); CG warm-starts from the last answer, so both start from zero
        for sub in droplet_impact.physics.SUBSTRATES.values():
            sub._u.fill(0.0)
        runs[mode] = run_case("droplet_impact", device=DEVICE, fe_worker=mode, **common)
    (r_off, s_off), (r_proc, s_proc) = runs["off"], runs["process"]
    f_off, f_proc = s_off.extra["recorder"].frames, s_proc.extra["recorder"].frames
    assert len(f_off) == len(f_proc) == 4
    assert [f["time"] for f in f_proc] == sorted(f["time"] for f in f_proc)
    for a, b in zip(f_off, f_proc):
        assert a["time"] == b["time"] and a["fe_iterations"] == b["fe_iterations"]
        np.testing.assert_array_equal(a["surface_von_mises"], b["surface_von_mises"])
        np.testing.assert_array_equal(a["surface_temperature"], b["surface_temperature"])
        np.testing.assert_array_equal(a["depth_stress"], b["depth_stress"])
    solves_off, solves_proc = s_off.extra["recorder"].solves, s_proc.extra["recorder"].solves
    assert sum(s["kind"] == "every" for s in solves_proc) >= 10
    assert solves_off == [dict(s, solve_s=t["solve_s"]) for s, t in zip(solves_proc, solves_off)]
    peak = r_proc.outputs["peak_over_run"]
    assert peak == r_off.outputs["peak_over_run"]
    assert peak["peak_von_mises_pa"] >= max(f["peak_von_mises"] for f in f_proc)
    assert peak["solves"] == len(solves_proc)


def test_fe_worker_error_surfaces_and_the_worker_ends():
    """A job that fails in the worker (loads of the wrong shape) raises FEWorkerError in the caller naming the
    solve and the cause; the worker process is gone."""
    from warpsph.fe_worker import FEWorker, FEWorkerError

    sub = _small_substrate()
    worker = FEWorker(sub, lambda tag, result: None, "process")
    worker.submit(1e-6, np.zeros((5, 2)), None)
    proc = worker._proc
    with pytest.raises(FEWorkerError, match=r"FE solve 1 \(t = 1e-06 s\).*forces must have shape"):
        worker.wait(30.0)
    assert not proc.is_alive()


def test_fe_worker_is_ended_by_ctrl_c_and_by_its_parents_death(tmp_path):
    """Ctrl-C during a run (KeyboardInterrupt from the loop) cancels the background solve: no worker is left;
    and a worker whose parent is killed (SIGKILL) dies with it (PR_SET_PDEATHSIG)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from warpsph.fe_worker import FEWorker
    from warpsph.simulation import Simulation

    sub = _small_substrate()
    worker = FEWorker(sub, lambda tag, result: None, "process")
    scene_model = droplet_impact.build(make_params(droplet_impact.Params, {"dim": 2, "dx": 1e-5}), DEVICE).model

    def monitor(sim, state, diag):
        if sim.steps == 1:
            sim.add_background(worker)
            worker.submit(state.time, np.ones((sub.mesh.n_nodes, 2)), None)
        if sim.steps == 3:
            raise KeyboardInterrupt

    sim = Simulation(scene_model, 1e-6, monitors=(monitor,))
    with pytest.raises(KeyboardInterrupt):
        sim.run()
    assert worker._proc is None and not worker.pending
    script = tmp_path / "parent.py"
    script.write_text(
        "import sys, time\nsys.path.insert(0, %r)\nsys.path.insert(0, %r)\n" % (os.getcwd(), os.path.dirname(__file__))
        + "import numpy as np\nfrom test_coupled import _small_substrate\nfrom warpsph.fe_worker import FEWorker\n"
        "w = FEWorker(_small_substrate(), lambda t, r: None, 'process')\nw.submit(0.0, np.zeros((36, 2)), None)\n"
        "print(w._proc.pid, flush=True)\ntime.sleep(60)\n")
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    for _ in range(100):
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        pytest.fail(f"the FE worker {child} outlived its parent")
