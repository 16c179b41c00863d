"""SPHERIC Test 2 case (cases/spheric_dambreak.py): geometry on the lattice, probes, validation, neighbour count,
a few steps. Coarse (dp = 0.08 m, about 15k particles, mostly walls); the runs use the engine's own physics
options (artificial_viscosity = 0, diffusion = renormalized) except the one that runs the DualSPHysics ones."""

from __future__ import annotations

import numpy as np
import pytest

from cases import spheric_dambreak as sd
from warpsph.model import FLUID, WALL
from warpsph.scene import make_params

DP = 0.08
ENGINE_OWN = {"artificial_viscosity": 0.0, "diffusion": "renormalized"}


def coarse(**over):
    return make_params(sd.Params, {"dp": DP, "end_time": 0.004, **ENGINE_OWN, **over})


@pytest.fixture(scope="module")
def scene():
    return sd.build(coarse(), "cpu")


def test_geometry_on_the_lattice():
    parts, geo = sd.particles(coarse())
    x, kind = parts.positions, parts.kind
    water = x[kind == FLUID]
    # the column: 1.228 x 0.55 x 1.0 m against the end wall, each extent within dp / 2 (one layer in volume)
    lo, hi = water.min(0) - DP / 2, water.max(0) + DP / 2
    L, H, W = geo["tank"]
    assert hi[0] == pytest.approx(L, abs=1e-9)
    for got, want in zip(hi - lo, (1.228, 0.55, 1.0)):
        assert abs(got - want) <= DP / 2 + 1e-9
    volume = len(water) * DP**3
    assert abs(volume - 1.228 * 0.55 * 1.0) <= DP * (1.228 * 0.55 + 1.228 + 0.55)
    for got, want in zip((L, H, W), sd.TANK):
        assert abs(got - want) <= DP / 2 + 1e-9
    # the obstacle: wall particles filling the box on the floor, its front face near x = 0.8245
    box = (x[:, 0] > geo["box_lower"][0]) & (x[:, 0] < geo["box_upper"][0]) & (x[:, 1] > 0) \
        & (x[:, 1] < geo["box_upper"][1]) & (x[:, 2] > geo["box_lower"][2]) & (x[:, 2] < geo["box_upper"][2])
    assert box.sum() == geo["counts"]["obstacle"] > 0 and (kind[box] == WALL).all()
    assert abs(geo["box_upper"][0] - 0.8245) <= DP / 2 and abs(geo["box_upper"][1] - 0.161) <= DP / 2
    assert geo["box_lower"][2] + geo["box_upper"][2] == pytest.approx(W)  # centred across
    # probes inside the tank, none inside the box; sensors on the box's faces
    for name, (px, pz) in geo["probes"].items():
        assert 0 < px < L and 0 < pz < W
        assert not (geo["box_lower"][0] <= px <= geo["box_upper"][0])
    assert geo["probes"]["H4"][0] > geo["column"][0]  # H4 is in the column
    for name, (pt, normal) in geo["sensors"].items():
        assert np.all(pt >= geo["box_lower"] - 1e-9) and np.all(pt <= geo["box_upper"] + 1e-9)
    assert len(geo["sensors"]) == 8


def test_validation_names_the_key():
    for key, value in (("dp", 0.0), ("dp", 0.1), ("end_time", -1.0), ("smoothing_ratio", 8.0),
                       ("viscosity", -1.0), ("artificial_viscosity", -0.1), ("diffusion", "fickian"),
                       ("delta", 2.0), ("cfl", 0.0), ("probe_interval", 0.0), ("precision", "float16")):
        with pytest.raises(ValueError, match=key):
            make_params(sd.Params, {key: value})


def test_dualsphysics_coefficients_reach_the_engine_at_its_length_scale():
    """alpha and delta are given as DualSPHysics writes them (with its smoothing length, half the support); the
    engine, which writes them with the support radius, gets half of each."""
    params = make_params(sd.Params, {"dp": DP})
    numerics = sd.make_numerics(params)
    assert numerics.artificial_viscosity == pytest.approx(0.5 * 0.02)
    assert numerics.diffusion == "molteni_colagrossi"
    assert sd.make_fluid(params).delta == pytest.approx(0.5 * 0.1)
    assert numerics.smoothing_ratio == 4.0
    own = sd.make_numerics(coarse())
    assert own.artificial_viscosity == 0.0 and own.diffusion == "renormalized"


def test_time_stepping_matches_dualsphysics_cfl():
    p = coarse()
    ts = sd.time_stepping(p)
    # DualSPHysics: dt = CFL h_D / c and CFL sqrt(h_D / a), h_D = half the support (2 dp here)
    assert ts.acoustic_cfl * p.h == pytest.approx(0.2 * 2 * DP)
    assert ts.force_number * np.sqrt(p.h) == pytest.approx(0.2 * np.sqrt(2 * DP))


def test_probes_at_rest(scene):
    model = scene.model
    state = model.initial_state()
    geo = scene.extra["geometry"]
    t, h1, h2, h3, h4, *ps = sd.read_probes(model, state, scene.params, geo)
    assert t == 0.0
    assert h4 == pytest.approx(0.55, abs=DP / 2 + 1e-9)  # H4 stands in the column
    assert h1 == h2 == h3 == 0.0  # dry floor downstream
    assert ps == [0.0] * 8  # nothing at the obstacle yet
    # the pressure interpolation reads hydrostatics inside the column (a point 0.2 m below the surface)
    fluid = model.kind.numpy() == FLUID
    x = state.x.numpy().astype(np.float64)[fluid]
    rho = state.rho.numpy().astype(np.float64)[fluid]
    vol = model.mass.numpy().astype(np.float64)[fluid] / rho
    p = sd.sensor_pressure(x, model.fluid.pressure(rho), vol, (2.6, geo["column"][2] - 0.2, 0.48), scene.params.h)
    assert p == pytest.approx(1000 * 9.81 * 0.2, rel=0.1)


def test_neighbour_count_with_support_4dp(scene):
    """A bulk particle of a 3D lattice with support radius 4 dp has about 4/3 pi 4^3 = 268 neighbours."""
    from warpsph.solver import Solver

    model = scene.model
    state = model.initial_state()
    count, _ = Solver(model).neighbour_lists(state, max_neighbours=1)
    x = state.x.numpy()
    fluid = model.kind.numpy() == FLUID
    geo = scene.extra["geometry"]
    h = scene.params.h
    # fluid particles at least h from the free surfaces (top and the column's downstream face): their support
    # is full (fluid and wall particles); the lattice count of r < 4 dp is 250
    bulk = fluid & (x[:, 1] < geo["column"][2] - h) & (x[:, 0] > geo["column"][0] + h)
    assert bulk.sum() > 50
    mean = count[bulk].mean()
    assert mean == pytest.approx(4.0 / 3.0 * np.pi * 4.0**3, rel=0.10)


def test_a_few_steps_and_outputs_in_the_dualsphysics_configuration(tmp_path):
    from warpsph.output import OutputWriter
    from warpsph.simulation import Simulation

    params = make_params(sd.Params, {"dp": DP, "end_time": 0.01, "probe_interval": 0.004, "output_interval": 0.01})
    assert params.artificial_viscosity > 0 and params.diffusion == "molteni_colagrossi"  # the case's defaults
    scene = sd.build(params, "cpu")
    writer = OutputWriter(str(tmp_path), {"case": "spheric_dambreak", "params": scene.params})
    try:
        result = Simulation.from_scene(scene, writer).run()
        summary = scene.finish(result, writer)
    finally:
        writer.close()
    assert result.time == pytest.approx(0.01)
    assert summary["probe_readings"] >= 3
    assert summary["H4_initial"] == pytest.approx(0.55, abs=DP / 2 + 1e-9)
    rows = np.loadtxt(tmp_path / "spheric_probes.csv", delimiter=",", skiprows=1)
    assert rows.shape[1] == 13 and np.all(np.isfinite(rows))
    assert (tmp_path / "spheric_probes.png").exists()


def test_experimental_series():
    exp = sd.experiment()
    assert set(exp) == {*(f"H{k}" for k in range(1, 5)), *(f"P{k}" for k in range(1, 9))}
    t, h4 = exp["H4"]
    assert h4[0] == pytest.approx(0.55, abs=0.01) and t[-1] > 6.0
    # the flow reaches H3 (nearest the gate), then H2, then the obstacle's face P1, then H1 behind it
    first = {k: t[np.argmax(exp[k][1] > (0.02 if k.startswith("H") else 1000.0))] for k in ("H3", "H2", "P1", "H1")}
    assert first["H3"] < first["H2"] < first["P1"] < first["H1"]


def test_probe_readings_equal_the_sums_over_every_particle(scene):
    """read_probes leaves out the particles farther than h from the probes' plane: the readings equal those of
    the sums over every active fluid particle (the brute-force reference), here with the water column moved over
    the obstacle so that every sensor and probe is wet."""
    import warp as wp

    model = scene.model
    geo, params = scene.extra["geometry"], scene.params
    state = model.initial_state()
    fluid = model.kind.numpy() == FLUID
    x = state.x.numpy()
    x[fluid, 0] -= geo["column"][0] - 0.45  # the column's upstream face to x = 0.45 m: it covers the box
    state.x = wp.array(x, dtype=state.x.dtype, device=state.x.device)
    readings = sd.read_probes(model, state, params, geo)
    xf = x[fluid].astype(np.float64)
    rho = state.rho.numpy().astype(np.float64)[fluid]
    vol = model.mass.numpy().astype(np.float64)[fluid] / rho
    p = model.fluid.pressure(rho)
    heights = [sd.water_height(xf, xz, params.dp, 0.5 * params.h) for xz in geo["probes"].values()]
    pressures = [sd.sensor_pressure(xf, p, vol, pt + 0.5 * params.dp * n, params.h) for pt, n in geo["sensors"].values()]
    assert readings == (0.0, *heights, *pressures)
    assert sum(v > 0 for v in pressures) >= 4 and sum(v > 0 for v in heights) >= 2  # the sums are not all empty
