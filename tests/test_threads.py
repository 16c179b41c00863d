"""Neighbour passes split over CPU threads (warpsph.threads): the same bits as one launch, and the thread count.

The passes' slices are made small (MIN_SLICE) so that these small scenes do run split."""

import numpy as np
import pytest
from conftest import stepped_solver

from warpsph import threads


@pytest.fixture
def small_slices(monkeypatch):
    monkeypatch.setattr(threads, "MIN_SLICE", 8)
    monkeypatch.setattr(threads, "BLOCK", 8)  # several blocks per thread, the last one partly beyond n
    yield
    threads.set_cpu_threads(None)


def _stepped(case, n_threads, steps, **params):
    """(x, v, rho, T or None) after ``steps`` fixed steps of ``case`` with the passes on ``n_threads`` threads."""
    threads.set_cpu_threads(n_threads)
    solver, a = stepped_solver(case, steps, **params)
    temperature = a.temperature.numpy() if solver.model.heat is not None else None
    return a.x.numpy(), a.v.numpy(), a.rho.numpy(), temperature


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_dam_break_on_threads_is_bit_identical_to_one_launch(small_slices, monkeypatch, precision):
    """The two fluid passes (walls, split neighbourhood) on 2 and 3 threads against 1."""
    made = []
    real_slice = threads._slice
    monkeypatch.setattr(threads, "_slice", lambda nb, first, stride: made.append(stride) or real_slice(nb, first,
                                                                                                     stride))
    one = _stepped("dam_break", 1, 25, dim=2, resolution=10, precision=precision)
    assert not made
    for n in (2, 3):
        split = _stepped("dam_break", n, 25, dim=2, resolution=10, precision=precision)
        for name, x1, xn in zip(("x", "v", "rho"), one, split):
            assert np.array_equal(x1, xn), f"{name} differs on {n} threads"
    assert made.count(2) >= 2 * 2 * 24 and made.count(3) >= 3 * 2 * 24  # both passes ran split every step
    assert np.abs(one[1]).max() > 0.0  # the fluid moved: the passes did something


def test_droplet_heat_and_contact_passes_on_threads_are_bit_identical(small_slices):
    """Fluid, heat (corrected operator, skip of the idle substrate) and contact-heat passes of the 2D droplet."""
    params = dict(dim=2, dx=1e-5, plots=False, solve_substrate=False)
    one = _stepped("droplet_impact", 1, 30, **params)
    two = _stepped("droplet_impact", 2, 30, **params)
    for name, a, b in zip(("x", "v", "rho", "T"), one, two):
        assert np.array_equal(a, b), f"{name} differs on 2 threads"
    assert one[3].max() > one[3].min()  # hot drop, cold substrate: the heat passes ran on a real gradient


def test_a_pass_that_scatter_adds_runs_whole(small_slices):
    """The recorded wall force (a scatter-add into the wall particles) is the same on 1 and 2 threads."""
    forces = []
    for n in (1, 2):
        threads.set_cpu_threads(n)
        solver, _ = stepped_solver("shear_transfer", 10)
        forces.append(solver.wall_force.numpy().copy())
    assert np.abs(forces[0]).max() > 0.0
    assert np.array_equal(forces[0], forces[1])


def test_thread_count_from_the_caller_the_environment_and_the_cores(monkeypatch):
    monkeypatch.delenv("WARPSPH_CPU_THREADS", raising=False)
    threads.set_cpu_threads(None)
    assert threads.cpu_threads() == threads.usable_cores()
    threads.reserve_core()
    try:
        assert threads.cpu_threads() == max(1, threads.usable_cores() - 1)
    finally:
        threads.release_core()
    monkeypatch.setenv("WARPSPH_CPU_THREADS", "3")
    assert threads.cpu_threads() == 3
    threads.set_cpu_threads(2)
    assert threads.cpu_threads() == 2
    threads.set_cpu_threads(None)
    monkeypatch.setenv("WARPSPH_CPU_THREADS", "0")
    with pytest.raises(ValueError, match="WARPSPH_CPU_THREADS must be a positive integer"):
        threads.cpu_threads()
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError, match="threads must be a positive integer"):
            threads.set_cpu_threads(bad)


def test_cli_refuses_a_bad_thread_count_before_any_work(tmp_path, capsys):
    from warpsph.app.cli import main

    out = tmp_path / "run"
    assert main(["run", "hydrostatic", "--threads", "0", "--out", str(out)]) == 2
    assert "--threads must be a positive integer, got '0'" in capsys.readouterr().err
    assert not out.exists()
