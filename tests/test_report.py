"""`warpsph report` (issue 13): the quick report builds and every case's finest level is inside its stated
tolerance; the tolerance machinery, the merge and the bad-input paths.

The CI subset is every case with CaseReport.ci (all but static_drop and sessile_drop, about 2 minutes more
on 2 cores); WARPSPH_REPORT_ALL=1 runs those two as well."""

import json
import os

import pytest
from conftest import DEVICE

from warpsph.app import report
from warpsph.app.cli import main


def _rows():
    """Synthetic Poiseuille rows: first order down to dx = 2.5e-5, then a floor."""
    rows = []
    for dx, e in ((1e-4, 0.028), (5e-5, 0.0096), (2.5e-5, 0.005), (1.25e-5, 0.0049)):
        rows.append({"case": "poiseuille", "dx": dx, "particles": 100, "errors": {"velocity_l2_rel": e},
                     "steps": 10, "wall_time_s": 1e-4 / dx, "device": "cpu", "precision": "float32"})
    return rows


def _spec(name):
    return next(c for c in report.CASES if c.case == name)


def test_tolerance_scales_with_level_and_marks_rows_outside():
    rows = _rows()
    report.check_rows(_spec("poiseuille"), rows)
    limits = [r["checks"][0]["limit"] for r in rows]
    assert limits == pytest.approx([0.03, 0.015, 0.0075, 0.00375])
    assert [r["checks"][0]["ok"] for r in rows] == [True, True, True, False]  # the floor is caught
    assert rows[1]["observed_rate"] == pytest.approx(1.544, abs=1e-3)
    assert rows[3]["observed_rate"] == pytest.approx(0.029, abs=1e-3)
    assert "velocity_l2_rel" in report.outside({"cases": {"poiseuille": {"rows": rows}}})[0]


def test_where_and_target_select_rows():
    spec = _spec("heat_contact")
    rows = [{"case": "heat_contact", "operator": "conventional", "contact_model": "semi_infinite", "dx": 2.5e-6,
             "errors": {"heat_into_solid_over_analytic": 1.002, "fluid_l2_error": 3.0}},
            {"case": "heat_contact", "operator": "conventional", "dx": 2.5e-6,
             "errors": {"heat_into_solid_over_analytic": 0.99, "fluid_l2_error": 0.2}}]
    report.check_rows(spec, rows)
    assert [(c["key"], c["ok"]) for c in rows[0]["checks"]] == [("heat_into_solid_over_analytic", False)]
    assert [(c["key"], c["ok"]) for c in rows[1]["checks"]] == [("fluid_l2_error", True)]


def test_written_report_has_tables_plots_json_and_merges_a_verify_list(tmp_path):
    gpu = [dict(r, device="cuda:0", wall_time_s=r["wall_time_s"] / 10) for r in _rows()]
    verify_json = tmp_path / "gpu.json"
    verify_json.write_text(json.dumps(gpu))
    merged = report.load_merge(verify_json)
    built = report.build_report("cpu", True, (_spec("poiseuille"),), merged, run=False)
    out = tmp_path / "rep"
    report.prepare_report_out(out)
    report.write_report(built, out, (_spec("poiseuille"),))
    md = (out / "report.md").read_text()
    assert "| 4 | 1.25e-05 |" in md and "**OUTSIDE**" in md and "cuda:0 (from gpu.json)" in md
    assert (out / "wp_poiseuille.png").stat().st_size > 1000
    again = report.load_merge(out)  # a report folder merges like a verify list
    assert len(again) == 4 and all(r["device"] == "cuda:0" for r in again)


def test_report_console_lines_are_human_one_per_row(tmp_path, capsys):
    """`warpsph report` prints one line per case and level (case, variant, level, error, rate, wall time,
    verdict), never a Python dict."""
    verify_json = tmp_path / "cpu.json"
    verify_json.write_text(json.dumps(_rows()))
    code = main(["report", "--merge", str(verify_json), "--merge-only", "--cases", "poiseuille",
                 "--out", str(tmp_path / "rep")])
    captured = capsys.readouterr()
    assert code == 1  # the synthetic floor row is outside its tolerance
    lines = [ln for ln in captured.out.splitlines() if ln.startswith("warpsph: poiseuille [")]
    assert len(lines) == 4
    assert lines[0] == ("warpsph: poiseuille [precision float32] dx 0.0001 m: velocity_l2_rel 0.028, rate -, "
                        "wall 1.0 s, cpu: ok")
    assert "rate 1.54," in lines[1] and lines[1].endswith(": ok")
    assert "OUTSIDE (velocity_l2_rel 0.0049 > 0.00375)" in lines[3]
    assert "{" not in captured.out + captured.err
    assert report.describe_call({"dims": (2,), "levels": (10, 20)}, None) == "dims 2; levels 10, 20; float32"
    assert report.describe_call({}, "float64") == "default levels, float64"


@pytest.mark.parametrize("argv, message", [
    (["report", "--cases", "poiseuile"], "unknown case(s) poiseuile"),
    (["report", "--merge", "no/such/folder"], "no such report.json"),
    (["report", "--merge-only"], "--merge-only needs"),
    (["report", "--device", "tpu"], "device must be"),
])
def test_bad_input_is_one_line_before_any_work(argv, message, tmp_path, capsys):
    out = tmp_path / "never"
    assert main(argv + ["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and err[0].startswith("warpsph: error:")
    assert not out.exists()


def test_foreign_folder_is_refused(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    assert main(["report", "--cases", "fem", "--quick", "--out", str(tmp_path), "--device", "cpu"]) == 2
    assert "holds no earlier report" in capsys.readouterr().err
    assert (tmp_path / "notes.txt").read_text() == "mine"


def _quick_report(cases, tmp_path):
    built = report.build_report(DEVICE, quick=True, cases=cases)
    report.write_report(built, tmp_path, cases)
    assert (tmp_path / "report.md").is_file() and (tmp_path / "report.json").is_file()
    for spec in cases:
        rows = built["cases"][spec.case]["rows"]
        finest = min((r[spec.level] for r in rows if r.get(spec.level)), default=None)
        last = [r for r in rows if r.get(spec.level) == finest] if finest else rows
        assert any(r["checks"] for r in last), f"{spec.case}: no tolerance on its finest level"
    assert report.outside(built) == []


def test_quick_report_ci_subset_is_inside_every_tolerance(tmp_path):
    _quick_report(tuple(c for c in report.CASES if c.ci), tmp_path)


@pytest.mark.skipif(not os.environ.get("WARPSPH_REPORT_ALL"), reason="static_drop and sessile_drop: ~2 min more; "
                    "WARPSPH_REPORT_ALL=1 runs them")
def test_quick_report_rest_is_inside_every_tolerance(tmp_path):
    _quick_report(tuple(c for c in report.CASES if not c.ci), tmp_path)


def test_every_other_dam_break_experiment_has_a_legend_label():
    from cases.dam_break import EXPERIMENT_LABELS, other_experiments

    assert set(other_experiments()) == set(EXPERIMENT_LABELS)
