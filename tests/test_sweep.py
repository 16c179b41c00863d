"""Process-window sweeps on Dask (issue 14, issue 15's CPU part): a 2 x 2 sweep of a tiny 2D impact on two local
workers, resumed after one point's folder is removed; failed and refused points recorded without stopping the
others; bad input refused before any work; the workers of a (fake) 2-GPU host pinned one per card."""

import csv
import json
import os

import pytest

pytest.importorskip("distributed")

from warpsph.app import sweep  # noqa: E402
from warpsph.app.cli import main  # noqa: E402

# patch_width and fe_surface_spacing given: by default both follow t_end = end_time D / v0, so the points of an
# impact_velocity sweep would each get their own substrate (and FE cache)
TINY = {"dim": "2", "dx": "2.5e-5", "diameter": "2e-4", "patch_width": "4e-4", "fe_surface_spacing": "3.125e-6",
        "end_time": "0.5", "outputs": "2", "plots": "false"}
GRID = {"impact_velocity": ["20", "40"], "fluid_temperature": ["60", "90"]}


def test_worker_specs_pin_one_worker_per_gpu_else_one_per_core():
    specs = sweep.worker_specs([0, 1], cores=16, memory_bytes=8_000_000_000)
    assert [s["env"]["CUDA_VISIBLE_DEVICES"] for s in specs.values()] == ["0", "1"]
    assert [s["device"] for s in specs.values()] == ["cuda:0", "cuda:1"]
    assert all(s["env"][sweep.DEVICE_ENV] == "cuda:0" for s in specs.values())  # each sees its card as cuda:0
    assert all(s["nthreads"] == 1 and s["memory_limit"] == 4_000_000_000 for s in specs.values())
    assert len(sweep.worker_specs([0, 1, 2, 3], 16, 8e9, workers=3)) == 3
    cpu = sweep.worker_specs([], cores=2, memory_bytes=8e9)
    assert len(cpu) == 2 and all(s["env"][sweep.DEVICE_ENV] == "cpu" for s in cpu.values())
    assert all(s["env"]["WARPSPH_CPU_THREADS"] == "1" for s in cpu.values())  # one core each, no oversubscription
    one = sweep.worker_specs([], cores=2, memory_bytes=8e9, workers=1)
    assert len(one) == 1 and one["warpsph-0"]["env"]["WARPSPH_CPU_THREADS"] == "2"  # the worker gets both cores


def test_a_fake_two_gpu_host_starts_two_pinned_worker_processes():
    from distributed import Client

    with sweep.local_cluster(gpus=[0, 1], memory_bytes=2_000_000_000) as cluster, Client(cluster) as client:
        envs = client.run(lambda: (os.environ["CUDA_VISIBLE_DEVICES"], os.environ[sweep.DEVICE_ENV], os.getpid()))
        info = client.scheduler_info()["workers"]
    assert sorted(e[0] for e in envs.values()) == ["0", "1"] and {e[1] for e in envs.values()} == {"cuda:0"}
    assert len({e[2] for e in envs.values()}) == 2 and os.getpid() not in {e[2] for e in envs.values()}
    assert all(w["nthreads"] == 1 and w["memory_limit"] == 1_000_000_000 for w in info.values())


def test_bad_grid_input_is_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "sweep"
    base = ["sweep", "droplet_impact", "--out", str(out), "--set", "dim=2"]
    for args, words in ((["--grid", "impact_speed=10,20"], ("'impact_speed'", "impact_velocity")),
                        (["--grid", "impact_velocity=10,fast"], ("impact_velocity", "float")),
                        (["--grid", "impact_velocity=10,-5"], ("impact_velocity", "positive")),
                        (["--grid", "impact_velocity"], ("--grid expects key=v1,v2",)),
                        (["--grid", "dim=2,3"], ("dim is both swept and set",)),
                        (["--grid", "impact_velocity=10", "--set", "dx=abc"], ("--set", "'dx'", "float")),
                        (["--grid", "impact_velocity=10", "--set", "fe_worker=process"], ("fe_worker=process", "daemonic")),
                        ([], ("--grid",))):
        assert main(base + args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and all(w in err for w in words), err
    assert not out.exists()
    foreign = tmp_path / "notes"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("mine")
    assert main(["sweep", "droplet_impact", "--grid", "impact_velocity=10", "--out", str(foreign)]) == 2
    assert "holds no earlier warpsph sweep" in capsys.readouterr().err
    assert [f.name for f in foreign.iterdir()] == ["keep.txt"]


def test_cli_records_refused_points_of_a_csv_list_without_a_cluster(tmp_path, capsys):
    """A points list whose every row the case refuses: no task, no cluster; the table holds the refusals (exit 4);
    an unknown column stops the sweep before any work (exit 2)."""
    points = tmp_path / "points.csv"
    points.write_text("impact_velocity,fluid\n-5,water\n20,tin\n")  # negative speed; tin at 100 C is solid
    out = tmp_path / "sweep"
    sets = [f"--set={k}={v}" for k, v in TINY.items()] + ["--set=fluid_temperature=100"]
    assert main(["sweep", "droplet_impact", "--points", str(points), "--out", str(out), "--no-progress"] + sets) == 4
    captured = capsys.readouterr()
    assert "2 points (0 ok, 0 failed, 2 refused; 0 run now, 0 earlier)" in captured.out
    rows = list(csv.DictReader(open(out / "results.csv")))
    assert [(r["status"], r["impact_velocity"], r["fluid"]) for r in rows] == [
        ("refused", "-5.0", "water"), ("refused", "20.0", "tin")]
    assert "impact_velocity must be positive" in rows[0]["error"] and "liquid range" in rows[1]["error"]
    bad = tmp_path / "bad.csv"
    bad.write_text("impact_velocity,colour\n20,red\n")
    assert main(["sweep", "droplet_impact", "--points", str(bad), "--out", str(tmp_path / "b")] + sets) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown parameter 'colour'" in err and not (tmp_path / "b").exists()


def test_two_by_two_sweep_resumes_and_records_failed_and_refused_points(tmp_path):
    import pyarrow.parquet as pq
    from distributed import Client

    out = tmp_path / "sweep"
    with sweep.local_cluster(workers=2, gpus=[]) as cluster, Client(cluster) as client:
        assert all(w["nthreads"] == 1 and w["memory_limit"] > 0 for w in client.scheduler_info()["workers"].values())
        first = sweep.run_sweep("droplet_impact", GRID, sets=TINY, out=out, client=client, progress=False,
                                say=lambda text: None)
        assert first.ran == 4 and [r["status"] for r in first.rows] == ["ok"] * 4
        assert len({r["worker"] for r in first.rows}) == 2  # both workers took points
        names = sorted(p.name for p in (out / "points").iterdir())
        assert names == ["fluid_temperature=60,impact_velocity=20", "fluid_temperature=60,impact_velocity=40",
                         "fluid_temperature=90,impact_velocity=20", "fluid_temperature=90,impact_velocity=40"]
        for r in first.rows:
            summary = json.loads((out / "points" / sweep.point_name(
                {k: r[k] for k in GRID}) / "droplet_impact.json").read_text())
            assert r["safety_factor"] == pytest.approx(267e6 / summary["peak_over_run"]["max_principal_pa"])
            assert r["peak_max_principal_pa"] == summary["peak_over_run"]["max_principal_pa"]
            assert r["worst_y_m"] == 0.0 and r["worst_z_m"] <= 0.0 and r["verdict"] == "ok"
        # every point used the one FE cache of the sweep; a worker's second point reused its substrate
        assert len(list((out / "fe_cache").glob("substrate_*.npz"))) == 1
        assert sorted(r["fe_setup_s"] == 0.0 for r in first.rows) == [False, False, True, True]
        table = list(csv.DictReader(open(out / "results.csv")))
        assert len(table) == 4 and {"impact_velocity", "safety_factor", "worker"} <= set(table[0])
        assert pq.read_table(out / "results.parquet").num_rows == 4
        assert (out / "map_impact_velocity_fluid_temperature.png").stat().st_size > 10_000

        # resume: only the removed point runs again
        import shutil

        removed = out / "points" / names[1]
        kept = out / "points" / names[0] / "summary.json"
        kept_mtime = kept.stat().st_mtime_ns
        shutil.rmtree(removed)
        second = sweep.run_sweep("droplet_impact", GRID, sets=TINY, out=out, client=client, progress=False,
                                 say=lambda text: None)
        assert second.ran == 1 and second.resumed == 3
        assert {sweep.point_name({k: r[k] for k in GRID}): r["resumed"] for r in second.rows} == {
            name: name != names[1] for name in names}
        assert (removed / "summary.json").is_file() and kept.stat().st_mtime_ns == kept_mtime

        # a point that stops (density limit), a refused one (negative speed) and a good one, in one points list
        points = [{"impact_velocity": 30.0, "fluid_temperature": 60.0},
                  {"impact_velocity": 30.0, "max_density_deviation": 1e-6},
                  {"impact_velocity": -5.0}]
        third = sweep.run_sweep("droplet_impact", points=points, sets=TINY, out=out,  # by address, as --scheduler
                                scheduler=cluster.scheduler_address, progress=False, say=lambda text: None)
        status = {r["impact_velocity"]: (r["status"], r["error"]) for r in third.rows}
    assert [r["status"] for r in third.rows] == ["ok", "failed", "refused"]
    assert "max_density_deviation" in third.rows[1]["error"] or "density" in third.rows[1]["error"]
    assert "impact_velocity must be positive" in status[-5.0][1]
    failed = json.loads((out / "points" / "impact_velocity=30,max_density_deviation=1e-06" / "point.json").read_text())
    assert failed["status"] == "failed" and failed["error"] == third.rows[1]["error"]
    assert [r["status"] for r in csv.DictReader(open(out / "results.csv"))] == ["ok", "failed", "refused"]


def test_sweep_without_dask_is_one_line(monkeypatch, tmp_path, capsys):
    """Without the optional [sweep] group: exit 2, one line naming the install command, no folder."""
    import sys

    from warpsph.app.cli import main

    monkeypatch.setitem(sys.modules, "dask", None)  # import dask -> ImportError
    out = tmp_path / "sw"
    assert main(["sweep", "droplet_impact", "--grid", "impact_velocity=20,40", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and '.[sweep]' in err[0]
    assert not out.exists()


def test_table_without_pyarrow_is_csv_only_and_says_so(monkeypatch, tmp_path):
    import sys

    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow raises ImportError
    said = []
    rows = [{"speed": 1.0, "status": "done"}, {"speed": 2.0, "status": "failed"}]
    paths = sweep.write_table(rows, tmp_path, ["speed"], said.append)
    assert [p.name for p in paths] == ["results.csv"]
    assert not (tmp_path / "results.parquet").exists()
    assert len(said) == 1 and "pyarrow" in said[0]
    with open(tmp_path / "results.csv") as f:
        table = list(csv.DictReader(f))
    assert [r["speed"] for r in table] == ["1.0", "2.0"]


def test_a_case_without_a_substrate_keeps_its_own_results_in_the_table(tmp_path):
    """table_row of a poiseuille point: its summary's numeric scalars as result_<key> columns (the droplet's
    columns empty), and write_table adds them after the common columns."""
    import json

    folder = tmp_path / "p"
    folder.mkdir()
    (folder / "summary.json").write_text(json.dumps({"status": "finished", "velocity_l2_rel": 0.041, "steps": 98,
                                                     "plausibility": {"x": {"verdict": "ok"}}, "flag": True}))
    point = sweep.Point({"resolution": 8}, "resolution=8")
    row = sweep.table_row(point, folder, {"status": "ok"}, False, ["resolution"])
    assert row["result_velocity_l2_rel"] == 0.041 and "result_flag" not in row and "result_steps" not in row
    assert row["verdict"] is None and row["steps"] == 98
    sweep.write_table([row], tmp_path, ["resolution"])
    with open(tmp_path / "results.csv") as f:
        table = list(csv.DictReader(f))
    assert table[0]["result_velocity_l2_rel"] == "0.041"
