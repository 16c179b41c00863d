"""Re-sorting the moving particles into cell order during a run (Numerics.reorder_interval, Solver.reorder): the
physics is that of the unsorted run (every per-particle array permuted alike; the sums change only in their order),
the slots end up spatially coherent, snapshots carry each slot's build index, and a resumed run repeats the
uninterrupted one bit for bit."""

import numpy as np
import pytest
from conftest import DEVICE
from test_checkpoint import assert_same_run, run_in_process

from warpsph.app import build_case
from warpsph.model import Numerics
from warpsph.solver import Solver, TimeStepping

DAM = {"dim": 2, "resolution": 10, "precision": "float64"}


def _run(reorder_every, steps=36, **params):
    """(solver, state, reorders done) after ``steps`` fixed steps of the 2D dam break, re-sorted every
    ``reorder_every`` steps as Simulation.run does (0: never)."""
    m = build_case("dam_break", DEVICE, reorder_interval=reorder_every, **dict(DAM, **params)).model
    solver = Solver(m)
    a, b = m.initial_state(), m.empty_state()
    solver.initialize(a)
    dt = solver.stable_dt(solver.diagnostics(a), TimeStepping())
    done = 0
    for step in range(1, steps + 1):
        solver.step(a, b, dt)
        a, b = b, a
        if reorder_every and step % reorder_every == 0:
            solver.reorder(a, b)
            done += 1
    return solver, a, done


def test_reordered_run_is_the_same_physics_in_other_slots():
    plain, s0, _ = _run(0)
    sorted_, s1, done = _run(3)
    assert done == 12
    order = sorted_.order.numpy()
    n_m = sorted_.grid.n_moving
    assert np.array_equal(np.sort(order), np.arange(order.size))  # a permutation ...
    assert not np.array_equal(order[:n_m], np.arange(n_m))  # ... that moved the fluid ...
    assert np.array_equal(order[n_m:], np.arange(n_m, order.size))  # ... and kept the walls in their slots
    back = np.argsort(order)  # build index -> slot
    for name in ("x", "v", "rho", "acc", "active"):
        a, b = getattr(s0, name).numpy(), getattr(s1, name).numpy()[back]
        scale = max(np.abs(a).max(), 1e-30)
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-9 * scale, err_msg=name)  # summation order only
    assert np.abs(s0.v.numpy()).max() > 0.0
    # the model's per-particle data went along: the masses of the slots are those of their build particles
    np.testing.assert_array_equal(sorted_.model.mass.numpy(), plain.model.mass.numpy()[order])


def test_reorder_makes_shuffled_fluid_coherent(monkeypatch):
    """Water stored in a random order: one reorder puts consecutive slots next to each other."""
    from cases import dam_break
    from warpsph.model import Particles

    concatenate = Particles.concatenate
    rng = np.random.default_rng(3)

    def shuffled_water_first(*parts):
        water = parts[0]
        return concatenate(water.take(rng.permutation(len(water.kind))), *parts[1:])

    monkeypatch.setattr(dam_break.Particles, "concatenate", staticmethod(shuffled_water_first))

    def gaps(reorder_every):
        solver, state, _ = _run(reorder_every, steps=1, resolution=20)
        x = state.x.numpy()[: solver.grid.n_moving]
        return np.linalg.norm(np.diff(x, axis=0), axis=1) / solver.model.dx, solver.model.h / solver.model.dx

    shuffled, h = gaps(0)
    coherent, _ = gaps(1)
    assert np.median(shuffled) > 10.0  # consecutive slots lie far apart ...
    # ... and after the reorder within one cell of each other (cells of side h = 3 dx, 9 particles in 2D)
    assert np.median(coherent) < 1.5 and np.mean(coherent < h) > 0.9


def test_reorder_needs_a_split_neighbourhood():
    """The Poiseuille channel (periodic in x: one grid of all particles) refuses reorder_interval."""
    import dataclasses

    model = build_case("poiseuille", DEVICE, resolution=8).model
    periodic = dataclasses.replace(model, numerics=dataclasses.replace(model.numerics, reorder_interval=5))
    with pytest.raises(ValueError, match="reorder_interval"):
        Solver(periodic)


def test_numerics_refuses_a_bad_interval():
    with pytest.raises(ValueError, match="reorder_interval"):
        Numerics(dx=1e-3, reorder_interval=-1)
    with pytest.raises(ValueError, match="reorder_interval"):
        Numerics(dx=1e-3, reorder_interval=2.5)


def test_resumed_reordered_run_is_bit_identical_and_snapshots_carry_ids(tmp_path):
    """The 2D dam break re-sorted every 4 steps, stopped after step 30 and resumed (the model's masses put back
    into the checkpoint's slots): the same final state as the uninterrupted run; each snapshot has an id field."""
    values = dict(DAM, reorder_interval=4, end_time=0.3)
    whole = run_in_process("dam_break", values, tmp_path / "whole")
    assert whole[0].steps > 40
    assert run_in_process("dam_break", values, tmp_path / "split", stop_at_step=30) is None
    resumed = run_in_process("dam_break", values, tmp_path / "split", resume=True)
    assert_same_run(whole, resumed, tmp_path / "whole", tmp_path / "split")
    import meshio

    last = sorted((tmp_path / "whole" / "snapshots").glob("particles_*.vtu"))[-1]
    ids = meshio.read(last).point_data["id"]
    assert sorted(ids.tolist()) == list(range(len(ids))) and not np.array_equal(ids, np.arange(len(ids)))



def test_a_second_solver_on_a_re_sorted_model_starts_from_build_order():
    """Re-sorting permutes the model's masses in place; a new Solver (a second run of the same scene) puts them
    back into build order, the order of the model's initial state."""
    sorted_, _, _ = _run(3)
    model = sorted_.model
    assert not np.array_equal(model.slot_order.numpy(), np.arange(model.n))
    fresh = build_case("dam_break", DEVICE, reorder_interval=3, **DAM).model
    Solver(model)
    np.testing.assert_array_equal(model.mass.numpy(), fresh.mass.numpy())
    np.testing.assert_array_equal(model.slot_order.numpy(), np.arange(model.n))


def test_re_sorting_a_heat_scene_keeps_its_physics():
    """The 2D droplet (fluid, corrected heat operator, contact-heat model, heat skip) re-sorted every 4 steps: its
    temperatures, positions and densities are those of the unsorted run, slot for slot by the order."""
    import dataclasses

    def run(every, steps=24):
        model = build_case("droplet_impact", DEVICE, dim=2, dx=1e-5, plots=False, solve_substrate=False,
                           precision="float64").model
        model = dataclasses.replace(model, numerics=dataclasses.replace(model.numerics, reorder_interval=every))
        solver = Solver(model)
        a, b = model.initial_state(), model.empty_state()
        solver.initialize(a)
        dt = solver.stable_dt(solver.diagnostics(a), TimeStepping())
        for step in range(1, steps + 1):
            solver.step(a, b, dt)
            a, b = b, a
            if every and step % every == 0:
                solver.reorder(a, b)
        return solver, a

    _, s0 = run(0)
    solver, s1 = run(4)
    back = np.argsort(solver.order.numpy())
    assert not np.array_equal(back, np.arange(back.size))
    for name in ("x", "rho", "temperature"):
        a, b = getattr(s0, name).numpy(), getattr(s1, name).numpy()[back]
        np.testing.assert_allclose(b, a, rtol=1e-10, atol=1e-12 * np.abs(a).max(), err_msg=name)
    assert s1.temperature.numpy().max() > s1.temperature.numpy().min()


def test_a_second_reorder_without_a_step_is_refused():
    solver, state, _ = _run(3, steps=3)
    with pytest.raises(ValueError, match="stale"):
        solver.reorder(state)


def test_a_checkpoint_of_particles_built_in_another_order_is_refused(tmp_path):
    values = {"dp": 0.08, "end_time": 0.05}
    assert run_in_process("spheric_dambreak", values, tmp_path, stop_at_step=5) is None
    with pytest.raises(ValueError, match="other places or another order"):
        run_in_process("spheric_dambreak", dict(values, cell_order=False), tmp_path, resume=True)
