"""The command line's --out handling (issue 12): refused before any work with one line, never a mixed folder."""

from warpsph.cli import main

RUN = ["run", "poiseuille", "--device", "cpu", "--set", "resolution=10", "--no-progress"]


def test_out_on_a_file_or_a_foreign_folder_is_refused_before_work(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert main(RUN + ["--out", str(afile)]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    assert main(RUN + ["--out", str(foreign)]) == 2
    assert "holds no earlier warpsph run" in capsys.readouterr().err
    assert (foreign / "notes.txt").read_text() == "keep me"
    assert main(RUN + ["--viz", "bogus", "--out", str(tmp_path / "v")]) == 2
    assert not (tmp_path / "v").exists()


def test_a_rerun_replaces_the_earlier_run_instead_of_mixing(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(RUN + ["--out", str(out)]) == 0
    stale = out / "snapshots" / "particles_99999.vtu"
    stale.write_text("from an earlier run")
    assert main(RUN + ["--out", str(out)]) == 0
    assert "replaced the earlier run" in capsys.readouterr().out
    assert not stale.exists()
    assert (out / "summary.json").is_file()


def test_non_finite_or_mistyped_values_are_refused_naming_the_key(capsys):
    import pytest

    from cases.hydrostatic import Params
    from warpsph.scene import make_params

    for bad, word in (("dt=nan", "finite"), ("dt=inf", "finite")):
        assert main(["run", "droplet_impact", "--set", bad, "--out", "/nonexistent/never"]) == 2
        err = capsys.readouterr().err
        assert "'dt'" in err and word in err
    for kwargs in ({"depth": [0.5]}, {"depth": None}, {"depth": float("inf")}, {"resolution": 8.7}):
        with pytest.raises(ValueError, match=next(iter(kwargs))):
            make_params(Params, kwargs)
    assert make_params(Params, {"resolution": 20.0}).resolution == 20


def test_a_fixed_dt_above_a_non_acoustic_limit_warns_or_stops():
    """The fixed step is checked against every limit of the adaptive one (issue 12), not only the acoustic."""
    import pytest

    from warpsph import build_case
    from warpsph.simulation import Simulation, SimulationError
    from warpsph.solver import TimeStepping

    scene = build_case("droplet_impact", device="cpu", dim=2, dx=2.5e-5, diameter=2e-4, patch_width=4e-4,
                       fluid_conductivity=1e5, solve_substrate=False, plots=False)
    probe = Simulation(scene.model, scene.t_end, TimeStepping())
    limits = probe.solver.dt_limits(probe.solver.diagnostics(probe.state), TimeStepping())
    thermal = limits["thermal"]
    assert thermal < limits["acoustic"]  # the acoustic check alone would let these through
    sim = Simulation(scene.model, 5 * thermal, TimeStepping(dt=4.0 * thermal))
    with pytest.raises(SimulationError, match="thermal time-step limit"):
        sim.run()
    ok = Simulation(scene.model, 20 * thermal, TimeStepping(dt=1.5 * thermal))
    ok.run()
    assert any("thermal limit" in w for w in ok.warnings)
