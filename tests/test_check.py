"""The stiff/extreme suite (warpsph check --quick, issue 12) and the droplet figures (issue 12 item 8)."""

import numpy as np
import pytest
from conftest import DEVICE

from warpsph.app import check


def test_quick_suite_every_probe_meets_its_expectation():
    """Every probe of the quick set: stable within its physical check, refused naming the key, stopped naming the
    quantity, or finished with a named validity warning; no traceback."""
    results = check.run_suite(full=False, device=DEVICE)
    failed = [check.format_row(r) for r in results if not r.passed]
    assert not failed, "\n".join(failed)
    c = check.counts(results)
    assert min(c["stable"], c["refused"], c["stopped"], c["warned"]) >= 4  # every kind of outcome is exercised


def test_a_probe_that_misses_its_expectation_fails():
    """The judge can fail: a stable run declared 'stopped', a refusal with the wrong key, a physical check that
    cannot hold."""
    wrong_outcome = check.Probe("x", "hydrostatic", ("acoustic_periods=1",), "stopped", "Courant")
    wrong_key = check.Probe("y", "hydrostatic", ("width=inf",), "refused", "'depth'")
    impossible = check.Probe("z", "hydrostatic", ("acoustic_periods=1",),
                             physics=("drift < 0", lambda s: (s["max_drift_dx"], s["max_drift_dx"] < 0)))
    import pathlib
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        for probe in (wrong_outcome, wrong_key, impossible):
            assert not check.run_probe(probe, DEVICE, pathlib.Path(tmp)).passed


def test_temperature_outside_the_initial_range_stops_before_the_output(tmp_path):
    """Heat conduction has a maximum principle. A fixed dt 10 x the thermal limit (the fixed-dt stop moved out of
    the way by a larger max_courant) makes the explicit heat step overshoot at its first step: the run stops naming
    the temperature, the particle and the time, before that state reaches a snapshot."""
    import meshio

    from warpsph.app import build_case
    from warpsph.output import OutputWriter
    from warpsph.simulation import Simulation, SimulationError
    from warpsph.solver import TimeStepping

    scene = build_case("heat_rod", device=DEVICE, particles=20)
    probe = Simulation(scene.model, scene.t_end, TimeStepping())
    thermal = probe.solver.dt_limits(probe.solver.diagnostics(probe.state), TimeStepping())["thermal"]
    writer = OutputWriter(tmp_path, {})
    sim = Simulation(scene.model, 100 * thermal, TimeStepping(dt=10 * thermal, max_courant=3.0),
                     output_interval=10 * thermal, writer=writer)
    with pytest.raises(SimulationError, match=r"temperature .* at particle \d+.* at t = .* outside the initial range"):
        sim.run()
    writer.close()
    low, high = sim._temperature_range
    snaps = sorted(tmp_path.glob("snapshots/*.vtu"))
    assert snaps  # t = 0
    for snap in snaps:
        T = meshio.read(snap).point_data["temperature"]
        assert np.all(T >= low - 0.02 * (high - low)) and np.all(T <= high + 0.02 * (high - low))


def test_droplet_figures_are_labelled_and_non_trivial(tmp_path):
    """Every figure of a tiny 2D impact: written, not blank (size, distinct colours), every visible axis labelled
    with a unit, geometry at equal aspect, one colour scale across the panels of a figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt

    from cases.droplet_impact import plots as droplet_plots
    from warpsph.app import run_case

    _, scene = run_case("droplet_impact", device=DEVICE, out=str(tmp_path), dim=2, dx=1.25e-5, end_time=0.2,
                        outputs=2, fe_worker="off", substrate_snapshots=False)
    rec = scene.extra["recorder"]
    for name, make in droplet_plots.figures():
        image = mpimg.imread(tmp_path / name)
        assert image.shape[0] >= 200 and image.shape[1] >= 300, name  # fig09: one row of flat panels ~220 px
        colours = np.unique((image[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)
        assert len(colours) >= 32, f"{name}: {len(colours)} colours"
        fig = make(rec)
        for ax in fig.axes:
            if not ax.axison:
                continue
            if ax.get_label() == "<colorbar>":
                assert "[" in ax.get_ylabel() + ax.get_xlabel(), f"{name}: colourbar without a unit"
                continue
            assert "[" in ax.get_xlabel() and "[" in ax.get_ylabel(), \
                f"{name}: axis labels {ax.get_xlabel()!r}, {ax.get_ylabel()!r} lack a unit"
        if name.startswith("fig09"):  # geometry: equal aspect, one temperature scale in every panel
            panels = [ax for ax in fig.axes if ax.axison and ax.get_label() != "<colorbar>"]
            assert all(ax.get_aspect() == 1.0 for ax in panels)
            clims = {c.get_clim() for ax in panels for c in ax.collections if c.get_array() is not None}
            assert len(clims) == 1
        plt.close(fig)
    # a flat, spread droplet (x stretched 3 x): its panels still fill the figure's height, no blank bands
    import copy

    spread = copy.copy(rec)
    spread.frames = [dict(f, particles=(f["particles"][0] * np.array([3.0, 1.0, 1.0]), f["particles"][1]))
                     for f in rec.frames]
    fig = droplet_plots.droplet_shape(spread)
    fig.canvas.draw()
    panels = [ax for ax in fig.axes if ax.axison and ax.get_label() != "<colorbar>"]
    rows = {round(ax.get_position().y0, 3): ax.get_position().height for ax in panels}  # one panel per row
    assert sum(rows.values()) > 0.4, f"fig09: the panels fill {sum(rows.values()):.0%} of the figure's height"
    plt.close(fig)
    # a droplet colder than its substrate: the same figure, its colour range the other way round
    import dataclasses

    rec.p = dataclasses.replace(rec.p, fluid_temperature=rec.p.solid_temperature - 10.0)
    fig = droplet_plots.droplet_shape(rec)
    clims = {c.get_clim() for ax in fig.axes for c in ax.collections if c.get_array() is not None}
    assert clims == {(rec.p.fluid_temperature, rec.p.solid_temperature)}
    plt.close(fig)


def test_check_lists_its_probes_without_running_them(capsys):
    """`warpsph check --list`: one line per probe (name, set, expected outcome, command), the count last; with
    --quick only the quick set."""
    from warpsph.app.cli import main

    assert main(["check", "--list"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    everything = check.probes()
    assert len(lines) == len(everything) + 1 and lines[-1].startswith(f"{len(everything)} probes")
    assert lines[0].split()[:2] == everything[0].name.split()[:2] and "refused" in lines[0]
    assert main(["check", "--list", "--quick"]) == 0
    quick = [p for p in everything if not p.full_only]
    assert len(capsys.readouterr().out.strip().splitlines()) == len(quick) + 1 < len(lines)
