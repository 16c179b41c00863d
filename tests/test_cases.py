"""Small end-to-end runs that assert a physical property against an analytic or experimental reference."""

import pytest
from conftest import DEVICE

from cases import dam_break, hydrostatic, poiseuille


@pytest.mark.parametrize("dim,resolution", [(2, 16), (3, 8)])
def test_hydrostatic_pressure_and_drift(dim, resolution):
    from warpsph.scene import make_params
    from warpsph.simulation import Simulation

    periods = 40.0 if dim == 2 else 15.0
    params = make_params(hydrostatic.Params, {"dim": dim, "resolution": resolution, "acoustic_periods": periods})
    scene = hydrostatic.build(params, DEVICE)
    result = Simulation(scene.model, scene.t_end, scene.time_stepping, scene.output_interval,
                        observers=scene.observers, monitors=scene.monitors).run()
    errors = scene.finish(result, None)
    assert errors["pressure_time_averaged_l2_rel"] < 0.02
    assert errors["pressure_l2_rel"] < 0.06
    assert errors["max_drift_dx"] < 0.3
    assert errors["removed"] == 0


def test_hydrostatic_density_diffusion_reaches_the_fluid_and_is_checked():
    from warpsph.scene import make_params

    scene = hydrostatic.build(make_params(hydrostatic.Params, {"resolution": 6, "density_diffusion": 0.0125}), DEVICE)
    assert scene.model.fluid.delta == 0.0125
    with pytest.raises(ValueError, match="density_diffusion"):
        make_params(hydrostatic.Params, {"density_diffusion": 1.5})


def test_hydrostatic_density_diffusion_follows_the_run_length_unless_given():
    """delta = DIFFUSION_BUDGET / acoustic_periods within [DIFFUSION_FLOOR, 0.1] (docs/robustness.md, issue 12
    item 3): the default run keeps 0.1, a 1e5-step run (2,000 periods) gets the floor, a given value is kept."""
    from warpsph.scene import make_params

    def delta(**kw):
        return make_params(hydrostatic.Params, kw).density_diffusion

    assert delta() == 0.1 and delta(acoustic_periods=125.0) == 0.1
    assert delta(acoustic_periods=400.0) == pytest.approx(0.03125, rel=1e-12)
    assert delta(acoustic_periods=2000.0) == hydrostatic.DIFFUSION_FLOOR == 0.00625
    assert delta(acoustic_periods=1e4) == hydrostatic.DIFFUSION_FLOOR
    assert delta(acoustic_periods=2000.0, density_diffusion=0.1) == 0.1
    assert delta(acoustic_periods=40.0, density_diffusion=0.0) == 0.0


def test_poiseuille_converges_to_analytic_profile():
    rows = poiseuille.verify(DEVICE, "float32", levels=(10, 20))
    e = [r["errors"]["velocity_l2_rel"] for r in rows]
    assert e[1] < 0.015 and e[1] < 0.6 * e[0], e


def test_dam_break_front_follows_experiment():
    rows = dam_break.verify(DEVICE, "float32", levels=(16,))
    err = rows[0]["errors"]
    # SPH fronts run ahead of Martin & Moyce by ~10-15 % (gate opening, no wall friction in 2D)
    assert 0.0 < err["front_mean_rel_vs_experiment"] < 0.25
    assert 3.5 < err["final_Z"] < 4.5  # at T = 3
    # the bulk front (0.5 % of the fluid ahead) leads less than the tip, which follows the thin leading film
    assert 0.0 < err["front_bulk_mean_rel_vs_experiment"] < err["front_tip_mean_rel_vs_experiment"]
    assert 0.05 < err["front_bulk_best_time_shift_vs_experiment"] < 0.3  # the lead is a time shift (docs/report.md)


def test_trixiparticles_reference_data():
    """The stored TrixiParticles.jl fronts of the Marrone et al. (2011) column (cases/data) and the comparison."""
    import numpy as np

    T, refs = dam_break.trixi_reference()
    assert set(refs) == {f"{m}_{n}" for m in ("wcsph", "edac") for n in (40, 80, 400)}
    assert T[0] == 0.0 and np.allclose(np.diff(T), 0.01) and T[-1] >= 2.5
    for name, x in refs.items():
        assert abs(x[0] - 2.0) < 0.02, name  # the column's front, x = W = 2 H (particle centres)
        assert np.all(np.diff(x[T < 2.3]) > -1e-3), name  # the front only moves forward before the wall
        assert 5.3 < x[-1] < 5.37, name  # at the far wall, 5.366 H
    assert 2.1 < dam_break.reference_window(T, refs["wcsph_400"]) < 2.25
    # a curve compared with itself differs by nothing and needs no time shift
    curve = np.column_stack([T, *([refs["wcsph_400"] / 2.0] * len(dam_break.FRONT_MEASURES))])
    e = dam_break.marrone_comparison(curve)["wcsph_400"]
    assert abs(e["mean_rel"]) < 1e-12 and abs(e["max_rel"]) < 1e-12 and e["best_time_shift"] == 0.0
    # TrixiParticles' finest WCSPH front against the experiment as TrixiParticles plots it: within 10 %
    exp = dam_break.marrone_comparison(curve)["trixi_experiment"]
    assert exp["points"] == 8 and abs(exp["mean_rel"]) < 0.02 and abs(exp["max_rel"]) < 0.10


def test_dam_break_marrone_front_against_trixiparticles():
    """H / dx = 10 of the Marrone et al. (2011) column (3 s on a CPU): the max front (TrixiParticles' definition)
    lags TrixiParticles' WCSPH H / 400 by 6.6 % mean, 7.8 % at most (H / 40: 1.3 % / 1.8 %, docs/report.md)."""
    row = dam_break.verify_marrone(DEVICE, "float32", levels=(10,), measures=("max",))[0]
    e = row["errors"]["max"]["wcsph_400"]
    assert e["points"] >= 40
    assert -0.10 < e["mean_rel"] < 0.0 and abs(e["max_rel"]) < 0.10
    assert -0.25 < e["best_time_shift"] < 0.0 and abs(e["mean_rel_after_shift"]) < 0.01
