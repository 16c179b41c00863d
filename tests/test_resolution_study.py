"""tools.resolution_study: the observed order, Richardson extrapolate and GCI against manufactured series, and
the grouping of run folders into variants (no simulation: folders written by the test)."""

import json
import math

import pytest

from tools import resolution_study as rs


@pytest.mark.parametrize("order", [1.0, 2.0, 0.5])
def test_convergence_recovers_a_manufactured_order_and_limit(order):
    dx = [4e-6, 1e-6, 2e-6]  # any order
    values = [3.0 + 5e10**order * h**order for h in dx]  # f = f0 + C h^p
    c = rs.convergence(dx, values)
    assert c["behaviour"] == "monotone"
    assert c["order"] == pytest.approx(order, rel=1e-9)
    assert c["extrapolated"] == pytest.approx(3.0, rel=1e-9)
    f1, f2 = 3.0 + (5e10 * 1e-6) ** order, 3.0 + (5e10 * 2e-6) ** order
    assert c["gci_fine"] == pytest.approx(1.25 * abs((f1 - f2) / f1) / (2**order - 1), rel=1e-9)
    assert c["relative_change_finest"] == pytest.approx((f1 - f2) / f2)


def test_convergence_names_oscillating_diverging_and_short_series():
    osc = rs.convergence([1.0, 2.0, 4.0], [10.0, 12.0, 11.0])
    assert osc["behaviour"] == "oscillatory" and osc["order"] is None
    assert osc["uncertainty"] == pytest.approx(2.0) and osc["uncertainty_relative"] == pytest.approx(0.2)
    div = rs.convergence([1.0, 2.0, 4.0], [4.7, 2.0, 1.5])  # the finest step the largest
    assert div["behaviour"] == "diverging" and div["order"] is None and div["uncertainty"] == pytest.approx(3.2)
    two = rs.convergence([1.0, 2.0], [1.1, 1.0])
    assert "order" not in two and two["relative_change_finest"] == pytest.approx(0.1)
    ratios = rs.convergence([1.0, 2.0, 3.0], [1.0, 2.0, 3.5])
    assert "order" not in ratios and "ratios differ" in ratios["note"]
    skipped = rs.convergence([1.0, 2.0, 4.0], [None, 2.0, 3.0])
    assert skipped["levels"] == 2


def _fake_run(folder, dx, layers, contact_heat, peak_t, vm_axis):
    folder.mkdir()
    params = {"dim": 2, "dx": dx, "patch_layers": layers, "contact_heat": contact_heat, "device": "cpu"}
    (folder / "params.json").write_text(json.dumps({"case": "droplet_impact", "params": params}))
    summary = {"status": "finished", "particles": int(1e-9 / dx**2), "steps": int(1e-2 / dx), "wall_time_s": 1.0,
               "substrate_solved": True, "peak_von_mises_pa": 2 * vm_axis, "final_peak_von_mises_pa": 1.5 * vm_axis,
               "final_peak_surface_von_mises_pa": 1.5 * vm_axis, "fluid_lost_mass_fraction": 0.0,
               "measures": {"peak_surface_temperature_c": [20.0, peak_t], "heat_into_solid_j": 1e-3,
                            "wetted_factor": [0.3, None, 2.0]}}
    (folder / "summary.json").write_text(json.dumps(summary))
    (folder / "stress_depth.csv").write_text("depth_m,von_mises\n0.0,%r\n1e-05,%r\n" % (vm_axis, 0.5 * vm_axis))


def test_runs_group_by_variant_and_give_the_order_of_each_quantity(tmp_path):
    runs = []
    for heat in ("semi_infinite", "none"):
        for dx, layers in ((5e-6, 3), (2.5e-6, 6), (1.25e-6, 12)):
            # peak T converging at first order towards 40 C (semi_infinite) / 30 C (none)
            limit = 40.0 if heat == "semi_infinite" else 30.0
            d = tmp_path / f"{heat}_{dx}"
            _fake_run(d, dx, layers, heat, limit - 2e6 * dx, 1e7 + 1e18 * dx**2)
            runs.append(str(d))
    out = tmp_path / "out"
    assert rs.main(runs + ["--out", str(out), "--name", "s"]) == 0
    result = json.loads((out / "s.json").read_text())
    assert set(result) == {"contact_heat=semi_infinite", "contact_heat=none"}  # patch_layers scales with 1 / dx
    for name, limit in (("contact_heat=semi_infinite", 40.0), ("contact_heat=none", 30.0)):
        c = result[name]["convergence"]
        assert c["peak_surface_temperature_c"]["order"] == pytest.approx(1.0, rel=1e-6)
        assert c["peak_surface_temperature_c"]["extrapolated"] == pytest.approx(limit, rel=1e-9)
        assert c["axis_surface_von_mises_pa"]["order"] == pytest.approx(2.0, rel=1e-6)
        assert c["max_wetted_factor"]["behaviour"] == "constant"
        assert [lv["dx_m"] for lv in result[name]["levels"]] == [1.25e-6, 2.5e-6, 5e-6]
    assert "contact_heat=none" in (out / "s.md").read_text()
    assert (out / "s.png").stat().st_size > 10_000
    assert rs.main([str(tmp_path / "missing"), "--out", str(out)]) == 2
    assert not math.isnan(result["contact_heat=none"]["levels"][0]["peak_surface_temperature_c"])
