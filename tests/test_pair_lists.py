"""The neighbours of one step found once (Solver.reuse_pairs, Neighbourhood.pair_list): the fluid step's moments
pass records each particle's neighbours at x(t + dt), the rates pass and the heat passes replay them instead of
querying the hash grid again. The result must be the bits of the query path, whatever the list holds."""

import numpy as np
import pytest
from conftest import stepped_solver

from warpsph import threads
from warpsph.neighbours import NeighbourGrid
from warpsph.solver import Solver


def _stepped(monkeypatch, reuse, case, steps, width=None, split=True, **params):
    """(arrays after ``steps`` fixed steps, the solver) with the pair lists on (reuse=True) or off."""
    monkeypatch.setattr(Solver, "reuse_pairs", reuse)
    monkeypatch.setattr(Solver, "pair_list_width", width)
    monkeypatch.setattr(NeighbourGrid, "split_static", split)
    threads.set_cpu_threads(1)
    solver, a = stepped_solver(case, steps, **params)
    fields = {"x": a.x.numpy(), "v": a.v.numpy(), "rho": a.rho.numpy(), "acc": a.acc.numpy()}
    if solver.model.heat is not None:
        fields["T"] = a.temperature.numpy()
    return fields, solver


def _assert_identical(off, on):
    for name in off:
        assert np.array_equal(off[name], on[name]), f"{name} differs with the pair lists"


@pytest.fixture(autouse=True)
def _threads_back():
    yield
    threads.set_cpu_threads(None)


@pytest.mark.parametrize("precision", ["float32", "float64"])
@pytest.mark.parametrize("split", [True, False])
def test_dam_break_with_pair_lists_is_bit_identical(monkeypatch, precision, split):
    off, solver_off = _stepped(monkeypatch, False, "dam_break", 25, split=split, dim=2, resolution=10,
                               precision=precision)
    on, solver = _stepped(monkeypatch, True, "dam_break", 25, split=split, dim=2, resolution=10, precision=precision)
    assert solver_off.pair_list is None and solver.pair_list is not None
    _assert_identical(off, on)
    count = solver.pair_count.numpy()
    fluid = solver.model.kind.numpy()[: count.size] == 0
    assert (count[fluid] > 5).all()  # every fluid particle was replayed from a real list
    assert np.abs(off["v"]).max() > 0.0


def test_rows_that_overflow_fall_back_to_the_grid(monkeypatch):
    """A row too short for the neighbours (width 6 for ~28 in 2D) is marked -1 and the rates pass queries."""
    off, _ = _stepped(monkeypatch, False, "dam_break", 10, dim=2, resolution=10)
    on, solver = _stepped(monkeypatch, True, "dam_break", 10, width=6, dim=2, resolution=10)
    _assert_identical(off, on)
    count = solver.pair_count.numpy()
    assert (count == -1).sum() > 0.5 * count.size


def test_unvisited_particles_have_no_list(monkeypatch):
    """One grid of all particles: wall particles no fluid particle saw get -1, not last step's row."""
    _, solver = _stepped(monkeypatch, True, "dam_break", 5, split=False, dim=2, resolution=10)
    count = solver.pair_count.numpy()
    kind = solver.model.kind.numpy()
    unseen = (kind != 0) & (solver.wall_seen.numpy() == 0)
    assert unseen.any() and (count[unseen] == -1).all()


def test_periodic_channel_with_pair_lists_is_bit_identical(monkeypatch):
    """Poiseuille: periodic images (neighbour codes s n + j) and walls."""
    off, _ = _stepped(monkeypatch, False, "poiseuille", 30)
    on, solver = _stepped(monkeypatch, True, "poiseuille", 30)
    assert solver.model.params.n_shift > 1
    assert (solver.pair_count.numpy() > 5).mean() > 0.5  # the rates pass did replay lists (not the fallback)
    _assert_identical(off, on)


@pytest.mark.parametrize("split", [True, False])
def test_droplet_heat_and_contact_passes_replay_bit_identically(monkeypatch, split):
    """2D droplet: fluid, corrected heat operator, contact model (the fused heat_contact_rates pass)."""
    params = dict(dim=2, dx=1e-5, plots=False, solve_substrate=False)
    off, _ = _stepped(monkeypatch, False, "droplet_impact", 30, split=split, **params)
    on, solver = _stepped(monkeypatch, True, "droplet_impact", 30, split=split, **params)
    assert "_pairs" in solver._heat_contact_rates.module.name
    count = solver.pair_count.numpy()
    fluid = solver.model.kind.numpy()[: count.size] == 0
    assert (count[fluid] > 5).mean() > 0.9  # the fluid particles' rows were replayed
    _assert_identical(off, on)
    assert on["T"].max() > on["T"].min()


def test_cli_refuses_a_bad_reuse_pairs_setting_before_any_work(tmp_path, capsys, monkeypatch):
    from warpsph.app.cli import main

    monkeypatch.setenv("WARPSPH_REUSE_PAIRS", "sometimes")
    out = tmp_path / "run"
    assert main(["run", "dam_break", "--out", str(out)]) == 2
    assert "WARPSPH_REUSE_PAIRS must be auto, on or off, got 'sometimes'" in capsys.readouterr().err
    assert not out.exists()
