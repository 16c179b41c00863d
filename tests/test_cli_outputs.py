"""The command line's --out handling, --params, exit codes and JSON outputs (issue 12): refused before any work
with one line, never a mixed folder."""

import json

import numpy as np
import pytest

from warpsph.app.cli import main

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
    capsys.readouterr()
    for target in ("/proc/x.rrd", str(tmp_path / "missing" / "x.rrd")):  # a .rrd path that cannot be written
        assert main(RUN + ["--viz", target, "--out", str(tmp_path / "v")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"--viz {target}: cannot write the recording" in err
        assert not (tmp_path / "v").exists() and not (tmp_path / "missing").exists()


def test_a_rerun_is_refused_unless_overwrite_then_replaces_the_earlier_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(RUN + ["--out", str(out)]) == 0
    finished = sorted(str(f.relative_to(out)) for f in out.rglob("*"))
    snapshots = [f for f in finished if f.startswith("snapshots/")]
    assert finished == sorted(["params.json", "poiseuille.json", "profile.csv", "run.log", "series.pvd",
                               "summary.json", "snapshots"] + snapshots)  # exactly its files
    assert all(f.startswith("snapshots/particles_") and f.endswith(".vtu") for f in snapshots[1:])
    capsys.readouterr()
    stale = out / "snapshots" / "particles_99999.vtu"
    stale.write_text("from an earlier run")
    assert main(RUN + ["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds an earlier run: add --overwrite" in err
    assert stale.exists()  # nothing was touched
    assert main(RUN + ["--out", str(out), "--overwrite"]) == 0
    assert "--overwrite: emptied" in capsys.readouterr().out
    assert not stale.exists()
    assert json.loads((out / "summary.json").read_text())["status"] == "finished"


def test_params_file_reruns_a_run_and_set_overrides_it(tmp_path, capsys):
    first = tmp_path / "first"
    assert main(RUN + ["--set", "viscous_times=0.05", "--out", str(first)]) == 0
    again = tmp_path / "again"
    assert main(["run", "poiseuille", "--device", "cpu", "--no-progress", "--params", str(first / "params.json"),
                 "--set", "viscous_times=0.1", "--out", str(again)]) == 0
    params = json.loads((again / "params.json").read_text())["params"]
    assert params["resolution"] == 10 and params["viscous_times"] == 0.1
    capsys.readouterr()
    bad = tmp_path / "bad.json"
    for text, word in (("{not json", "not valid JSON"), ("[1, 2]", "JSON object"), ('{"resolutio": 8}', "resolution"),
                       ('{"case": "dam_break", "params": {}}', "dam_break"), ('{"resolution": "8"}', "expects int"),
                       ('{"resolution": 8.5}', "expects int"), ('{"viscous_times": "0.1"}', "expects float")):
        bad.write_text(text)
        assert main(["run", "poiseuille", "--params", str(bad), "--out", str(tmp_path / "never")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and word in err and "Traceback" not in err, err
    assert main(["run", "poiseuille", "--params", str(tmp_path / "missing.json")]) == 2
    assert "cannot read" in capsys.readouterr().err
    assert not (tmp_path / "never").exists()


def test_exit_codes_and_summary_json_of_an_unstable_run(tmp_path, capsys):
    """Bad input 2 before any work (bad device, bad --checkpoint-every), unstable 3 with status 'unstable' in a
    valid summary.json (no NaN: strict JSON)."""
    assert main(RUN + ["--device", "cuda:7", "--out", str(tmp_path / "dev")]) == 2
    assert "device" in capsys.readouterr().err and not (tmp_path / "dev").exists()
    assert main(RUN + ["--set", "precision=float16", "--out", str(tmp_path / "p16")]) == 2
    err = capsys.readouterr().err  # one line, before the device is probed (no CUDA notice first)
    assert err.count("\n") == 1 and "precision must be one of float32, float64" in err
    assert main(RUN + ["--checkpoint-every", "-1", "--out", str(tmp_path / "ck")]) == 2
    assert "--checkpoint-every" in capsys.readouterr().err and not (tmp_path / "ck").exists()
    out = tmp_path / "unstable"
    code = main(["run", "droplet_impact", "--device", "cpu", "--no-progress", "--out", str(out), "--set", "dim=2",
                 "--set", "dx=2.5e-5", "--set", "diameter=2e-4", "--set", "patch_width=4e-4", "--set",
                 "solve_substrate=false", "--set", "plots=false", "--set", "dt=1e-7"])
    assert code == 3
    err = capsys.readouterr().err
    assert "Courant" in err and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(c))
    assert summary["status"] == "unstable" and "Courant" in summary["error"]
    assert not (out / "checkpoint.npz").exists()


def test_json_outputs_have_no_nan_or_infinity(tmp_path):
    from warpsph.output import OutputWriter

    writer = OutputWriter(tmp_path, {"a": float("nan")})
    writer.json("x.json", {"b": [1.0, float("inf")], "c": np.float32("nan"), "d": np.array([np.nan, 2.0])})
    writer.close()
    strict = {"parse_constant": lambda c: pytest.fail(c)}
    assert json.loads((tmp_path / "params.json").read_text(), **strict) == {"a": None}
    assert json.loads((tmp_path / "x.json").read_text(), **strict) == {"b": [1.0, None], "c": None, "d": [None, 2.0]}


def test_non_finite_or_mistyped_values_are_refused_naming_the_key(capsys):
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
    from warpsph.app import build_case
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


def test_verify_console_line_is_words_not_a_dict():
    from warpsph.app.cli import verify_row_line

    line = verify_row_line({"case": "poiseuille", "dx": 1e-4, "velocity_l2_rel": 0.0281234, "steps": 12,
                            "series": [1, 2], "checks": [{"ok": True}]})
    assert line == "case poiseuille, dx 0.0001, velocity_l2_rel 0.02812, steps 12"


def test_verify_lists_the_cases_that_have_one_and_keeps_the_case_precision(capsys):
    assert main(["verify", "nonsense"]) == 2
    err = capsys.readouterr().err
    assert "cases with a verification" in err and "fem" in err and "droplet_impact" not in err
    assert main(["verify", "droplet_impact"]) == 2
    assert "has no verification" in capsys.readouterr().err
    # heat_laplacian verifies in float64 (exact to round-off): the CLI keeps it unless --precision is given
    assert main(["verify", "heat_laplacian", "--device", "cpu"]) == 0
    out = capsys.readouterr().out
    assert "precision float64" in out and "precision float32" not in out
    assert "max_error_interior 1." in out  # the errors are shown (nested records flattened one level)


def test_a_clean_run_lists_no_warnings_and_bad_report_input_is_one_line(tmp_path, capsys):
    assert main(RUN + ["--out", str(tmp_path / "p")]) == 0
    assert json.loads((tmp_path / "p" / "summary.json").read_text())["run_warnings"] == []
    capsys.readouterr()
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert main(["report", "--quick", "--out", str(afile)]) == 2  # no device notice before the error line
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"warpsph: error: --out {afile} is a file, not a folder"]
    assert main(["verify", "heat_laplacian", "--levels", "10"]) == 2
    assert "--levels does not apply" in capsys.readouterr().err


def test_params_file_derives_again_what_the_case_filled_in(tmp_path):
    """A run's params.json lists the values the case filled in itself (derived_params: here the hydrostatic
    tank's diffusion coefficient, chosen from the run's length, and its smoothing ratio); --params drops them so
    that a changed parameter re-derives them, while the same parameters give the same values."""
    from cases import hydrostatic
    from warpsph.app.cli import params_file
    from warpsph.scene import make_params

    out = tmp_path / "short"
    assert main(["run", "hydrostatic", "--device", "cpu", "--set", "resolution=6", "--set", "acoustic_periods=2",
                 "--no-progress", "--out", str(out)]) == 0
    recorded = json.loads((out / "params.json").read_text())
    assert {"density_diffusion", "smoothing_ratio"} <= set(recorded["derived_params"])
    assert "resolution" not in recorded["derived_params"] and "acoustic_periods" not in recorded["derived_params"]
    loaded = params_file(str(out / "params.json"), "hydrostatic")
    assert "density_diffusion" not in loaded and loaded["resolution"] == 6
    assert make_params(hydrostatic.Params, loaded) == make_params(hydrostatic.Params, recorded["params"])
    longer = make_params(hydrostatic.Params, loaded, strings=["acoustic_periods=400"])
    assert longer.density_diffusion == pytest.approx(0.03125)  # not the short run's 0.1
    legacy = tmp_path / "legacy.json"  # a params.json without the list keeps every value
    legacy.write_text(json.dumps({"case": "hydrostatic", "params": recorded["params"]}))
    assert params_file(str(legacy), "hydrostatic")["density_diffusion"] == 0.1


def test_verbose_flag_is_accepted_before_the_command(capsys):
    assert main(["--verbose", "cases"]) == 0
    assert "droplet_impact" in capsys.readouterr().out


def test_ctrl_c_while_writing_the_final_outputs_keeps_a_checkpoint_and_resumes(tmp_path, monkeypatch, capsys):
    """Ctrl-C after the last step, while the case writes its summary and figures: exit 130, summary.json says
    interrupted with the resume command, a checkpoint at t_end is kept; `warpsph resume` writes the final outputs."""
    from cases import poiseuille

    real_build = poiseuille.build
    calls = []

    def build(params, device=None):
        scene = real_build(params, device)
        real_finish = scene.finish

        def finish(result, writer):
            calls.append(1)
            if len(calls) == 1:
                raise KeyboardInterrupt
            return real_finish(result, writer)

        scene.finish = finish
        return scene

    monkeypatch.setattr(poiseuille, "build", build)
    out = tmp_path / "run"
    assert main(RUN + ["--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "while writing the final outputs" in err and f"warpsph resume {out}" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["resume_command"] == f"warpsph resume {out}"
    assert (out / "checkpoint.npz").is_file()
    assert main(["resume", str(out), "--no-progress"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "finished" and (out / "profile.csv").is_file()
    assert not (out / "checkpoint.npz").exists()


def test_ctrl_c_while_building_leaves_no_folder_and_an_earlier_one_as_it_was(tmp_path, monkeypatch, capsys):
    """Ctrl-C before the first step (the scene or the FE is being built): exit 130 and one line; a folder the run
    made is removed, an empty folder given is left empty, and an interrupted resume leaves the checkpoint alone."""
    from cases import poiseuille

    real_build = poiseuille.build
    stop = [True]

    def build(params, device=None):
        if stop[0]:
            raise KeyboardInterrupt
        return real_build(params, device)

    monkeypatch.setattr(poiseuille, "build", build)
    fresh = tmp_path / "fresh"
    assert main(RUN + ["--out", str(fresh)]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "while building" in err and "Traceback" not in err, err
    assert not fresh.exists()
    given = tmp_path / "given"
    given.mkdir()
    assert main(RUN + ["--out", str(given)]) == 130
    assert given.is_dir() and not any(given.iterdir())
    capsys.readouterr()
    stop[0] = False  # a run with a checkpoint (Ctrl-C while it writes its final outputs), then a resume cut short
    real_finish_build = build

    def build_unfinished(params, device=None):
        scene = real_finish_build(params, device)

        def finish(result, writer):
            raise KeyboardInterrupt

        scene.finish = finish
        return scene

    monkeypatch.setattr(poiseuille, "build", build_unfinished)
    run = tmp_path / "run"
    assert main(RUN + ["--out", str(run)]) == 130
    before = sorted((p.name, p.stat().st_size) for p in run.iterdir())
    stop[0] = True
    capsys.readouterr()
    assert main(["resume", str(run), "--no-progress"]) == 130
    err = capsys.readouterr().err
    assert "while building" in err and f"warpsph resume {run}" in err, err
    assert sorted((p.name, p.stat().st_size) for p in run.iterdir()) == before


def test_overwrite_never_empties_a_folder_that_is_not_a_run(tmp_path, capsys):
    """A params.json alone does not make a folder a warpsph run: --overwrite refuses a folder whose params.json is
    not one a run wrote (a case and its parameters, beside run.log), and leaves its files alone."""
    other = tmp_path / "thesis"
    (other / "src").mkdir(parents=True)
    (other / "params.json").write_text('{"learning_rate": 0.1}')
    (other / "src" / "thesis.tex").write_text("keep me")
    assert main(RUN + ["--out", str(other), "--overwrite"]) == 2
    assert "holds no earlier warpsph run" in capsys.readouterr().err
    assert (other / "src" / "thesis.tex").read_text() == "keep me"
    run = tmp_path / "run"
    assert main(RUN + ["--out", str(run)]) == 0
    assert main(RUN + ["--out", str(run), "--overwrite"]) == 0  # a run's folder: emptied and rerun


def test_a_closed_stdout_does_not_end_a_run(tmp_path):
    """`warpsph run ... | head -1`: once the reader is gone the run goes on with stdout dropped and finishes (its
    results are files), exit 0, a finished summary.json."""
    import os
    import pathlib
    import subprocess
    import sys

    root = pathlib.Path(__file__).resolve().parents[1]
    out = tmp_path / "piped"
    proc = subprocess.Popen([sys.executable, "-m", "warpsph", *RUN, "--out", str(out)], cwd=root,
                            env=dict(os.environ, PYTHONPATH=str(root)), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # the reader leaves before the first line
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert json.loads((out / "summary.json").read_text())["status"] == "finished"
    assert b"Traceback" not in err and b"BrokenPipe" not in err


def test_sigterm_while_building_leaves_no_folder(tmp_path, monkeypatch, capsys):
    """SIGTERM (a batch system's stop) before the first step: exit 143, one line, the folder the run made removed."""
    import os
    import signal

    from cases import poiseuille

    real_build = poiseuille.build

    def build(params, device=None):
        os.kill(os.getpid(), signal.SIGTERM)
        return real_build(params, device)

    monkeypatch.setattr(poiseuille, "build", build)
    out = tmp_path / "termed"
    before = signal.getsignal(signal.SIGTERM)
    assert main(RUN + ["--out", str(out)]) == 143
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "interrupted (SIGTERM) while building" in err, err
    assert not out.exists()
    assert signal.getsignal(signal.SIGTERM) is before  # the build's handler is gone again


def test_viz_spawn_without_a_display_is_refused_before_work(tmp_path, monkeypatch, capsys):
    import sys

    if not sys.platform.startswith("linux"):
        pytest.skip("the display check is for Linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(RUN + ["--viz", "spawn", "--out", str(tmp_path / "v")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no display" in err and "--viz FILE.rrd" in err
    assert not (tmp_path / "v").exists()


def test_resume_refuses_missing_empty_and_torn_inputs_in_one_line(tmp_path, capsys):
    """resume of a path that does not exist, an empty path, or a run whose checkpoint is not one: one line each,
    exit 2, and the run folder untouched (no snapshots/ made by a failed resume)."""
    assert main(["resume", str(tmp_path / "nowhere")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["resume", ""]) == 2
    assert "empty string" in capsys.readouterr().err
    run = tmp_path / "run"
    assert main(RUN + ["--out", str(run)]) == 0
    (run / "checkpoint.npz").write_text("garbage")
    before = sorted(p.name for p in run.rglob("*"))
    capsys.readouterr()
    assert main(["resume", str(run), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a readable warpsph checkpoint" in err and "pickle" not in err, err
    assert sorted(p.name for p in run.rglob("*")) == before


def test_overwrite_keeps_the_earlier_run_until_the_new_one_is_built(tmp_path, monkeypatch, capsys):
    """--overwrite empties the earlier run only once the new scene is built: a run interrupted or refused while
    building leaves the earlier one whole."""
    from cases import poiseuille

    run = tmp_path / "run"
    assert main(RUN + ["--out", str(run)]) == 0
    before = sorted(p.name for p in run.rglob("*"))

    def build(params, device=None):
        raise KeyboardInterrupt

    monkeypatch.setattr(poiseuille, "build", build)
    capsys.readouterr()
    assert main(RUN + ["--out", str(run), "--overwrite"]) == 130
    assert "left as it was" in capsys.readouterr().err
    assert sorted(p.name for p in run.rglob("*")) == before


def test_verify_and_report_refuse_empty_or_repeated_selections(capsys):
    assert main(["verify", "poiseuille", "--levels", "8,8"]) == 2
    assert "repeats a level" in capsys.readouterr().err
    assert main(["report", "--cases", ","]) == 2
    assert "names no case" in capsys.readouterr().err
