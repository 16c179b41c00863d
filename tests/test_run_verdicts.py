"""Every case's run summary carries a verdicts block (``plausibility``: cases.common entries) that
``warpsph run`` prints; the dam break's compares its front with Martin & Moyce with the report's tolerances."""

import time

import pytest

from cases import common, dam_break, heat_contact, heat_rod, hydrostatic, poiseuille, shear_transfer, static_drop
from warpsph.app import report
from warpsph.app.cli import main
from warpsph.app.registry import CASE_MODULES, get_case
from warpsph.scene import format_summary, make_params, run_scene

from conftest import DEVICE

TINY = {  # case: parameters of a run of a few seconds on 2 CPU cores
    "hydrostatic": {"resolution": 6, "acoustic_periods": 8},
    "poiseuille": {"resolution": 6, "viscous_times": 0.2},
    "dam_break": {"resolution": 6, "end_time": 1.5},
    "heat_rod": {"particles": 20},
    "heat_contact": {"dx": 1e-5, "end_time": 4e-5},
    "static_drop": {"radius_cells": 16, "capillary_times": 0.3},
    "sessile_drop": {"radius_cells": 5, "capillary_times": 0.3},
    "shear_transfer": {"resolution": 6, "viscous_times": 0.2},
    "spheric_dambreak": {"dp": 0.08, "end_time": 0.02},
    "droplet_impact": {"dim": 2, "dx": 1.25e-5, "end_time": 0.3, "outputs": 2, "plots": False,
                       "solve_substrate": False},
}


def test_every_case_with_a_run_is_listed():
    assert set(TINY) == set(CASE_MODULES) - {"heat_laplacian"}  # heat_laplacian has no run (an operator test)


@pytest.mark.parametrize("case", sorted(TINY))
def test_every_run_summary_has_verdicts(case):
    t0 = time.perf_counter()
    mod = get_case(case)
    _, summary, _, _ = run_scene(mod.build(make_params(mod.Params, TINY[case]), DEVICE))
    checks = summary["plausibility"]
    assert checks, case
    for name, c in checks.items():
        assert c["verdict"] in common.VERDICTS, (case, name)
        assert c["what"] and c["tolerance"], (case, name)
    text = format_summary(summary)
    assert "plausibility (" in text
    assert all(name in text for name in checks)
    assert time.perf_counter() - t0 < 120


def test_dam_break_summary_prints_the_martin_moyce_verdicts(tmp_path, capsys):
    code = main(["run", "dam_break", "--set", "resolution=6", "--device", DEVICE, "--out", str(tmp_path / "run"),
                 "--no-progress"])
    assert code == 0
    out = capsys.readouterr().out
    assert "plausibility (" in out and "Martin & Moyce" in out
    for name in ("front_tip_mean_rel", "front_bulk_mean_rel", "front_bulk_best_time_shift"):
        assert name in out
    assert "[|measured| <= 0.2]" in out and "[|measured| <= 0.1]" in out and "[|measured| <= 0.25]" in out


def test_dam_break_verdicts_follow_the_tolerances_and_say_na():
    p = make_params(dam_break.Params, {})
    good = {"front_tip_mean_rel_vs_experiment": 0.15, "front_bulk_mean_rel_vs_experiment": -0.12,
            "front_bulk_best_time_shift_vs_experiment": 0.1, "experiment_points": 4}
    v = dam_break.front_verdicts(good, p)
    assert [c["verdict"] for c in v.values()] == ["ok", "suspect", "ok"]
    short = dict.fromkeys(good, None) | {"final_T": 0.5}
    assert {c["verdict"] for c in dam_break.front_verdicts(short, p).values()} == {"n/a"}
    other = dam_break.front_verdicts(good, make_params(dam_break.Params, dam_break.MARRONE_2011))
    assert list(other) == ["martin_moyce"] and other["martin_moyce"]["verdict"] == "n/a"
    text = format_summary({"steps": 1, "plausibility": {**v, **other}})
    assert "plausibility (2 ok, 1 suspect, 1 n/a)" in text and "not compared" in text


def _bounds(case):
    spec = next(c for c in report.CASES if c.case == case)
    return [(t.key, t.bound, t.order, t.level_ref) for t in spec.tolerances]


def test_run_verdicts_use_the_reports_tolerances():
    """One set of numbers: each case's run-verdict bounds are those of warpsph report."""
    rep = _bounds("dam_break")
    assert [(k, b) for k, b, *_ in rep] == [(k, b) for k, (b, _) in dam_break.FRONT_TOLERANCES.items()]
    assert ("velocity_l2_rel", poiseuille.VELOCITY_L2_BOUND, 1.0, poiseuille.VELOCITY_L2_DX_REF) in _bounds(
        "poiseuille")
    assert ("shear_rel_error", shear_transfer.SHEAR_BOUND, shear_transfer.SHEAR_ORDER,
            shear_transfer.SHEAR_DX_REF) in _bounds("shear_transfer")
    hyd = _bounds("hydrostatic")
    assert ("pressure_time_averaged_l2_rel", hydrostatic.PRESSURE_BOUND_2D, 1.0, hydrostatic.PRESSURE_DX_REF_2D) in hyd
    assert ("pressure_time_averaged_l2_rel", hydrostatic.PRESSURE_BOUND_3D, 0.0, 1.0) in hyd
    assert ("max_drift_dx", hydrostatic.MAX_DRIFT_DX, 0.0, 1.0) in hyd
    rod = {(b, o) for _, b, o, _ in _bounds("heat_rod")}
    assert {(b, o) for b, o in heat_rod.L2_BOUNDS.values()} == rod
    hc = _bounds("heat_contact")
    assert ("fluid_l2_error", heat_contact.FLUID_L2_BOUND_K, heat_contact.FLUID_L2_ORDER,
            heat_contact.FLUID_L2_DX_REF) in hc
    assert ("heat_into_solid_over_analytic", heat_contact.HEAT_RATIO_TOLERANCE, 0.0, 1.0) in hc
    assert ("sigma_rel_error", static_drop.SIGMA_TOLERANCE, 0.0, 1.0) in _bounds("static_drop")


def test_heat_rod_float32_floor_note_states_the_numbers_and_cause():
    note = heat_rod.float32_note(320, "corrected", "float32")
    assert "0.80 in float32 against 1.27 in float64" in note and "round-off" in note and "17,000" in note
    assert "1.19e-05" in note and "8.73e-06" in note
    assert heat_rod.float32_note(160, "corrected", "float32") is None
    assert heat_rod.float32_note(320, "corrected", "float64") is None
    run = heat_rod.verdicts({"l2_error": 1.19e-5}, make_params(heat_rod.Params, {"particles": 320}))
    assert run["temperature_profile"]["verdict"] == "suspect" and "round-off" in run["temperature_profile"]["note"]


def test_a_failure_verdict_is_printed_in_the_summary():
    """A result with a verdict of its own (the droplet's substrate failure check) reaches the terminal summary,
    in capitals when not ok, with its scalar numbers."""
    summary = {"status": "finished", "steps": 1, "wall_time_s": 1.0, "particles": 1, "device": "cpu",
               "failure": {"criterion": "max_principal", "what": "largest principal stress", "strength_pa": 1e5,
                           "peak_stress_pa": 4.1e6, "safety_factor": 0.024, "verdict": "fails",
                           "position_m": [0.0, 0.0], "note": "peak over the FE solves"}}
    text = format_summary(summary)
    line = next(l for l in text.splitlines() if l.strip().startswith("failure:"))
    assert "FAILS" in line and "safety_factor 0.024" in line and "largest principal stress" in line
    summary["failure"]["verdict"] = "ok"
    assert "failure: ok" in format_summary(summary)
