"""Checkpoint and resume (issue 12 item 6): a resumed run repeats the uninterrupted one bit for bit, in process
(stopped at a chosen step), after SIGKILL and after Ctrl-C (subprocesses through the command line)."""

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import DEVICE

from warpsph.app import get_case
from warpsph.checkpoint import Schedule
from warpsph.app.cli import main
from warpsph.output import OutputWriter, jsonable
from warpsph.scene import make_params
from warpsph.simulation import RunInterrupted, Simulation

ROOT = pathlib.Path(__file__).resolve().parents[1]
WALL_CLOCK = {"fe_solve_s", "fe_stress_s", "fe_setup_s", "fe_assembly_s", "fe_worker_busy_s", "solve_s", "wall_time_s",
              "ms_per_step", "checkpoints_written", "resumed_at_s", "wall_time_before_resume_s", "steps_before_resume",
              "fe_substrate_reused", "fe_setup_method"}  # how the substrate was set up (reused in-process, cached)
STATE = ("x", "v", "rho", "acc", "drho", "active", "temperature")
DROPLET_2D = {"dim": 2, "dx": 1e-5, "outputs": 3, "plots": False, "precision": "float64", "solve_every": 40}


def physics(tree):
    """The summary without its wall-clock timings (which differ between any two runs)."""
    if isinstance(tree, dict):
        return {k: physics(v) for k, v in tree.items() if k not in WALL_CLOCK}
    if isinstance(tree, list):
        return [physics(v) for v in tree]
    return tree


def run_in_process(case, values, out, stop_at_step=None, resume=False):
    """Run a case as the command line does, optionally stopping after step ``stop_at_step`` (the path Ctrl-C
    takes: checkpoint, RunInterrupted) or continuing from the folder's checkpoint. (result, summary) or None."""
    mod = get_case(case)
    scene = mod.build(make_params(mod.Params, values), DEVICE)
    writer = OutputWriter(out, {"case": case}, resume=resume)
    schedule = Schedule(out / "checkpoint.npz", every_s=0.0)
    monitors = scene.monitors
    if stop_at_step is not None:
        monitors += (lambda sim, state, diag: sim.request_stop() if sim.steps == stop_at_step else None,)
    sim = Simulation(scene.model, scene.t_end, scene.time_stepping, scene.output_interval, writer, scene.observers,
                     monitors=monitors, checkpointed=scene.checkpointed, checkpoints=schedule)
    if resume:
        sim.restore(schedule.path)
    try:
        result = sim.run()
    except RunInterrupted as stop:
        writer.close()
        assert stop.checkpoint == schedule.path and schedule.path.is_file()
        return None
    summary = scene.finish(result, writer) if scene.finish else {}
    writer.close()
    schedule.path.unlink(missing_ok=True)  # as the command line does once a run is complete
    return result, summary


def assert_same_run(a, b, out_a, out_b, tables=()):
    (result_a, summary_a), (result_b, summary_b) = a, b
    assert result_a.steps == result_b.steps and result_a.time == result_b.time
    assert (result_a.dt_min, result_a.dt_max) == (result_b.dt_min, result_b.dt_max)
    for name in STATE:
        if getattr(result_a.state, name) is not None:
            np.testing.assert_array_equal(getattr(result_a.state, name).numpy(), getattr(result_b.state, name).numpy(),
                                          err_msg=name)
    assert physics(jsonable(summary_a)) == physics(jsonable(summary_b))
    for table in tables:
        assert (out_a / table).read_text() == (out_b / table).read_text(), table
    assert (out_a / "series.pvd").read_text() == (out_b / "series.pvd").read_text()


def test_resumed_plain_run_is_bit_identical(tmp_path):
    """Poiseuille, float64 on the CPU, stopped after step 40 of 100 and resumed: same final state, same numbers."""
    values = {"resolution": 8, "viscous_times": 0.2, "precision": "float64"}
    whole = run_in_process("poiseuille", values, tmp_path / "whole")
    assert run_in_process("poiseuille", values, tmp_path / "split", stop_at_step=40) is None
    resumed = run_in_process("poiseuille", values, tmp_path / "split", resume=True)
    assert whole[0].steps > 60
    assert_same_run(whole, resumed, tmp_path / "whole", tmp_path / "split", ("profile.csv",))


def test_a_checkpoint_of_another_run_or_a_torn_file_is_refused(tmp_path):
    values = {"resolution": 8, "viscous_times": 0.2, "precision": "float64"}
    assert run_in_process("poiseuille", values, tmp_path, stop_at_step=5) is None
    with pytest.raises(ValueError, match="particles"):
        run_in_process("poiseuille", dict(values, resolution=10), tmp_path, resume=True)
    with pytest.raises(ValueError, match="precision"):
        run_in_process("poiseuille", dict(values, precision="float32"), tmp_path, resume=True)
    path = tmp_path / "checkpoint.npz"
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(ValueError, match="not a readable warpsph checkpoint"):
        run_in_process("poiseuille", values, tmp_path, resume=True)


def test_resumed_droplet_with_substrate_is_bit_identical(tmp_path):
    """2D droplet impact with its FE substrate (float64, FE solves every 40 steps in the forked worker), stopped
    between output times after FE solves have warm-started each other, resumed: the same particle state, the same
    FE results (stresses, CG iterations: the warm start and the AMG hierarchy are the same) and the same tables."""
    whole = run_in_process("droplet_impact", DROPLET_2D, tmp_path / "whole")
    steps = whole[0].steps
    stop = int(0.6 * steps)
    assert run_in_process("droplet_impact", DROPLET_2D, tmp_path / "split", stop_at_step=stop) is None
    resumed = run_in_process("droplet_impact", DROPLET_2D, tmp_path / "split", resume=True)
    assert_same_run(whole, resumed, tmp_path / "whole", tmp_path / "split",
                    ("time_series.csv", "impact_force.csv", "max_density_speed.csv", "stress_depth.csv"))
    assert whole[1]["peak_over_run"]["solves_between_outputs"] >= 3
    assert (tmp_path / "split" / "series.pvd").read_text().count('part="1"') == DROPLET_2D["outputs"]
    files = [sorted(str(f.relative_to(tmp_path / run)) for f in (tmp_path / run).rglob("*"))
             for run in ("whole", "split")]
    assert files[0] == files[1]  # the resumed folder holds exactly the run's files (nothing left from the stop)


# --- through the command line, in subprocesses ----------------------------------------------------------------
CLI_RUN = ["run", "poiseuille", "--device", DEVICE, "--set", "resolution=8", "--set", "viscous_times=6",
           "--set", "precision=float64", "--no-progress"]


def _cli(*args):
    return [sys.executable, "-m", "warpsph", *args]


def _start_and_signal(out, sig, every):
    """Start a run in a subprocess, send ``sig`` once its first checkpoint exists; (exit code, stderr)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(_cli(*CLI_RUN, "--out", str(out), "--checkpoint-every", str(every)), cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (out / "checkpoint.npz").is_file():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.02)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "whole"
    assert main(CLI_RUN + ["--out", str(out), "--checkpoint-every", "0"]) == 0
    assert not (out / "checkpoint.npz").exists()  # a finished run keeps no checkpoint
    return out


def _same_outputs(a, b):
    summary_a, summary_b = (json.loads((f / "summary.json").read_text()) for f in (a, b))
    assert summary_b["status"] == "finished" and summary_b["resumed_at_s"] > 0
    assert physics(summary_a) == physics(summary_b)
    for name in ("poiseuille.json", "profile.csv", "series.pvd"):
        assert (a / name).read_text() == (b / name).read_text(), name
    assert sorted(p.name for p in b.rglob("*")) == sorted(p.name for p in a.rglob("*"))  # exactly its files


def test_sigkill_after_a_checkpoint_then_resume_finishes_the_same_run(tmp_path, uninterrupted):
    out = tmp_path / "killed"
    code, _ = _start_and_signal(out, signal.SIGKILL, every=0.3)
    assert code == -signal.SIGKILL
    assert not (out / "summary.json").exists()
    assert main(["resume", str(out), "--no-progress", "--checkpoint-every", "0"]) == 0
    _same_outputs(uninterrupted, out)
    assert "resumed" in (out / "run.log").read_text()


def test_ctrl_c_writes_checkpoint_and_summary_then_resume_completes(tmp_path, uninterrupted, capsys):
    out = tmp_path / "stopped"
    code, err = _start_and_signal(out, signal.SIGINT, every=0.3)
    assert code == 130, err
    assert f"warpsph resume {out}" in err and "Traceback" not in err
    so_far = json.loads((out / "summary.json").read_text())
    assert so_far["status"] == "interrupted" and 0 < so_far["time_s"] < so_far["t_end_s"]
    assert so_far["checkpoint"] == str(out / "checkpoint.npz")
    assert main(CLI_RUN + ["--out", str(out)]) == 2  # a rerun into it is refused without --overwrite
    assert "warpsph resume" in capsys.readouterr().err
    capsys.readouterr()
    assert main(["resume", str(out), "--no-progress", "--checkpoint-every", "0"]) == 0
    _same_outputs(uninterrupted, out)
    summary = json.loads((out / "summary.json").read_text())
    assert 0 < summary["steps_before_resume"] < summary["steps"]
    assert 0 < summary["wall_time_before_resume_s"] < summary["wall_time_s"]
    run_line = capsys.readouterr().out.splitlines()[1]  # after the "resuming ..." line: the totals, labelled
    assert "in all segments" in run_line and f"{summary['steps'] - summary['steps_before_resume']} steps" in run_line
    assert main(["resume", str(out)]) == 2  # finished: nothing to resume
    assert "the run finished" in capsys.readouterr().err


def test_sigterm_stops_after_the_step_with_a_checkpoint(tmp_path):
    """What `timeout` or a batch system sends: the same clean stop as Ctrl-C, exit 143."""
    out = tmp_path / "terminated"
    code, err = _start_and_signal(out, signal.SIGTERM, every=0.3)
    assert code == 143, err
    assert "interrupted (SIGTERM)" in err and f"warpsph resume {out}" in err and "Traceback" not in err
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    assert (out / "checkpoint.npz").is_file() and "interrupted (SIGTERM)" in (out / "run.log").read_text()


def test_sigterm_to_the_process_group_while_the_fe_worker_solves(tmp_path):
    """What `timeout` and batch systems do: SIGTERM to the whole process group, the FE worker process included,
    while it solves. The worker ignores it and the run stops as for Ctrl-C: exit 143, a checkpoint, status
    interrupted (not 'unstable' because the worker died); `warpsph resume` then finishes the run."""
    out = tmp_path / "group"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(_cli("run", "droplet_impact", "--device", DEVICE, "--set", "dim=2", "--set", "dx=5e-6",
                                 "--set", "end_time=0.4", "--set", "solve_every=1", "--set", "plots=false",
                                 "--set", "fe_worker=process", "--no-progress", "--checkpoint-every", "0.2",
                                 "--out", str(out)),
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while not (out / "checkpoint.npz").is_file():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.02)
    time.sleep(1.0)  # a solve every step: the worker has a queue by now
    os.killpg(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "interrupted (SIGTERM)" in err and "Traceback" not in err and "FE worker" not in err, err
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    assert main(["resume", str(out), "--no-progress", "--checkpoint-every", "0"]) == 0
    assert json.loads((out / "summary.json").read_text())["status"] == "finished"
