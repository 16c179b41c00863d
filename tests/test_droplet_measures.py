"""Issue 10 items 2-3: footprint measures of the droplet impact against synthetic particle sets of known
footprint, the fast fringe, max-spread correlations, the auto-sized patch, and the printed summary."""

import math

import numpy as np
import pytest

from cases import droplet_impact
from cases.droplet_impact import measures as M
from warpsph.geometry import poisson_disk_ball
from warpsph.scene import format_summary, make_params

DX = 1e-5
HALF = 40 * DX  # patch half width


def _monolayer(radius, seed=3, height=DX):
    """A Poisson-disk monolayer (number density 1 / dx^2) filling a disk of the given radius, at a height in the
    near-wall band (the wall surface is at dx / 2)."""
    pts = poisson_disk_ball((0.0, 0.0, 0.0), radius, DX, 2, seed=seed)
    pts[:, 2] = height
    return pts


@pytest.mark.parametrize("radius_cells", [6.0, 12.0, 20.0])
def test_wetted_diameter_of_a_disk_monolayer(radius_cells):
    """A disordered monolayer over a disk of radius R: wetted diameter 2 R within 4 % (the cells without a
    particle over them inside the disk are closed; without the closing the area is ~25 % low)."""
    pts = _monolayer(radius_cells * DX)
    area, diameter, mask = M.wetted_footprint(pts, 3, DX, HALF)
    assert diameter == pytest.approx(2 * radius_cells * DX, rel=0.04)
    assert area == pytest.approx(math.pi * (radius_cells * DX) ** 2, rel=0.08)
    assert mask.shape == (81, 81)


def test_wetted_footprint_ignores_fluid_above_the_band_and_off_the_patch():
    low = _monolayer(10 * DX)
    high = _monolayer(15 * DX, seed=4, height=2.5 * DX)  # above the band (wall surface + 1.5 dx = 2 dx)
    off = _monolayer(5 * DX, seed=5) + np.array([60 * DX, 0.0, 0.0])  # beyond the patch edge
    d_low = M.wetted_footprint(low, 3, DX, HALF)[1]
    assert M.wetted_footprint(np.concatenate([low, high, off]), 3, DX, HALF)[1] == d_low


def test_fringe_particles_barely_move_the_wetted_diameter():
    """Ten isolated particles at 3 R around a disk of radius R: the outermost-particle measure triples, the
    wetted diameter grows by their ten cells only (area + 10 dx^2), and the fringe count finds exactly them."""
    R = 12 * DX
    disk = _monolayer(R)
    # a thick pad so that the bulk has neighbours in 3D
    pad = np.concatenate([disk + np.array([0, 0, k * DX]) for k in range(3)])
    angles = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    ring = np.stack([3 * R * np.cos(angles), 3 * R * np.sin(angles), np.full(10, DX)], axis=1)
    x = np.concatenate([pad, ring])
    v = np.zeros_like(x)
    v[-10:, 0] = 120.0  # 2.4 v0 at v0 = 50 m/s
    a0 = M.wetted_footprint(pad, 3, DX, HALF)[0]
    a1, d1, _ = M.wetted_footprint(x, 3, DX, HALF)
    assert a1 == pytest.approx(a0 + 10 * DX * DX, rel=1e-9)
    assert d1 == pytest.approx(2 * R, rel=0.05)
    fr = M.fringe(x, v, 3, DX, 3 * DX, 50.0)
    assert fr["count"] == 10
    assert fr["speed_max_over_v0"] == pytest.approx(2.4)
    assert fr["outermost_diameter_m"] == pytest.approx(6 * R + DX, rel=1e-6)


def test_wetted_width_in_2d():
    """2D: a jittered row of particles over [-a, a] covers a width 2 a (one cell per dx) within a cell."""
    rng = np.random.default_rng(0)
    a = 17.5 * DX
    xs = np.arange(-a + 0.5 * DX, a, DX) + rng.uniform(-0.3, 0.3, 35) * DX
    pts = np.stack([xs, np.full(35, DX), np.zeros(35)], axis=1)
    width, diameter, _ = M.wetted_footprint(pts, 2, DX, HALF)
    assert width == diameter
    assert abs(width - 2 * a) <= DX


def test_force_footprint_counts_push_and_pull_above_the_floor():
    """Top particles loaded over a disk of radius R (pressure and tension alike) with a kernel tail outside:
    the footprint is the disk, the tail (under 10 % of the mean load) is left out."""
    n = 81
    g = (np.arange(n) - 40) * DX
    X, Y = np.meshgrid(g, g, indexing="ij")
    r = np.hypot(X, Y).ravel()
    R = 20 * DX
    rng = np.random.default_rng(1)
    load = np.where(r <= R, rng.choice([-1.0, 1.0], r.size) * rng.uniform(0.5, 1.5, r.size), 0.0)
    load += np.where((r > R) & (r < R + 3 * DX), 0.02, 0.0)
    area, diameter, count = M.force_footprint(load, 3, DX)
    assert count == np.count_nonzero(r <= R)
    assert diameter == pytest.approx(2 * R, rel=0.03)
    assert M.force_footprint(np.zeros(10), 3, DX)[2] == 0


def test_max_spread_correlations_and_early_law():
    """The paper's impact (We 4,237, Re 16,667, 90 degrees): Pasandideh-Fard 5.6, Scheller & Bousfield 6.1,
    Roisman 5.8 (hand-evaluated formulas); the early law is sqrt(6 t / t_c) for a sphere, sqrt(8 t / t_c) for
    a cylinder."""
    c = M.max_spread_correlations(1000 * 50**2 * 1e-4 / 0.059, 1000 * 50 * 1e-4 / 3e-4)
    assert c["pasandideh_fard_1996"] == pytest.approx(5.62, abs=0.01)
    assert c["scheller_bousfield_1995"] == pytest.approx(6.13, abs=0.01)
    assert c["roisman_2009"] == pytest.approx(5.78, abs=0.01)
    assert M.early_spread_factor(1.5, 3) == pytest.approx(3.0)
    assert M.early_spread_factor(0.5, 2) == pytest.approx(2.0)


def test_format_summary_shows_every_verdict():
    checks = {"a": M.at_most(0.5, 1.0, "a thing", label="1"), "b": M.relative(2.0, 1.0, 0.1, "b thing", "why")}
    text = format_summary({"steps": 10, "wall_time_s": 1.23456, "series": list(range(20)),
                           "plausibility": checks, "warnings": ["lost 5 %"]})
    assert "plausibility (1 ok, 1 suspect)" in text
    assert "ok      a" in text and "suspect b" in text and "why" in text
    assert "WARNING: lost 5 %" in text and "1.235" in text and "(20 values)" in text


@pytest.mark.parametrize("change,match", [
    ({"fe_worker": "thread"}, "fe_worker"),
    ({"solve_every": -1}, "solve_every"),
    ({"solve_every_until": -0.1}, "solve_every_until"),
])
def test_droplet_params_refuse_bad_values(change, match):
    with pytest.raises(ValueError, match=match):
        make_params(droplet_impact.Params, change)


def test_auto_patch_width():
    """patch_width = 0 sizes the patch from the expected spread: the paper's case (3D, 1.75 t_c) is capped by the
    largest max-spread correlation (Scheller & Bousfield, 6.13 D) + h each side -> 6.3 D at dx = 2.5 um; a short
    run follows 2 x sqrt(6 t / t_c); a 2D run 2 x sqrt(8 t / t_c); always an even number of dx, within the
    substrate."""
    paper = make_params(droplet_impact.Params, {"dx": 2.5e-6})
    assert paper.patch_width == pytest.approx(252 * 2.5e-6)
    short = make_params(droplet_impact.Params, {"end_time": 0.25})
    expected = 2 * math.sqrt(6 * 0.25) * 1e-4 + 6 * 6.25e-6
    assert expected <= short.patch_width < expected + 2 * 6.25e-6
    flat = make_params(droplet_impact.Params, {"dim": 2, "dx": 1e-5})
    assert flat.patch_width == pytest.approx(82e-5)  # 2 sqrt(14) D + 6 dx = 80.8 dx -> 82
    capped = make_params(droplet_impact.Params, {"substrate_width": 5.05e-4})
    assert capped.patch_width == pytest.approx(80 * 6.25e-6)
    for p in (paper, short, flat, capped):
        assert round(p.patch_width / p.dx) % 2 == 0
    assert make_params(droplet_impact.Params, {"patch_width": 4e-4}).patch_width == 4e-4
    with pytest.raises(ValueError, match="patch_width"):
        make_params(droplet_impact.Params, {"patch_width": -4e-4})


def test_domain_holds_the_ejecta_in_2d_and_is_the_patch_in_3d():
    """The 2D fringe flies off the wall beyond the patch (2 particles at 5.06 D from the axis at 1.75 t_c, the
    default run): the domain reaches EJECTA_AHEAD x the early-law contact radius (+ 4 h); the 3D default's
    domain stays the patch + 4 h (its ejecta never left it)."""
    from cases.droplet_impact import geometry

    for dim, expected_half in ((2, None), (3, None)):
        p = make_params(droplet_impact.Params, {"dim": dim})
        h = 3 * p.dx
        dom = geometry.domain(p, np.zeros(3), h)
        half = dom.upper[0]
        assert dom.lower[0] == -half
        if dim == 2:
            assert half >= 5.06 * p.diameter + h
            assert half == pytest.approx(3.0 * 0.5 * math.sqrt(8 * 1.75) * p.diameter + 4 * h)
        else:
            assert half == pytest.approx(0.5 * p.patch_width + 4 * h)


def test_default_2d_droplet_loses_under_one_percent():
    """Issue 10 item 3 at the 2D default (D / dx = 16, 1.75 t_c; about 10 s here): < 1 % of the fluid lost (it
    was 1.24 %, 2 ejected particles out of the domain's side, before the domain held the ejecta)."""
    from warpsph.scene import run_scene

    p = make_params(droplet_impact.Params, {"dim": 2, "plots": False, "solve_substrate": False})
    _, summary, _, _ = run_scene(droplet_impact.build(p, "cpu"))
    lost = summary["measures"]["fluid_lost"]
    assert lost["mass_fraction"] < 0.01, lost
    assert summary["plausibility"]["fluid_lost"]["verdict"] == "ok"
    assert not any("removed by t_end" in w for w in summary["warnings"])


def test_axis_thermal_stress_check_against_the_half_space_limit():
    """E alpha (T_c - T_s0) / (1 - nu) for the paper's case (alumina under water at 100 C: T_c = 36.5 C): 50.8
    MPa; the check compares the last output's axis surface von Mises with it, and says n/a without a solve or
    a temperature difference."""
    from types import SimpleNamespace

    p = make_params(droplet_impact.Params, {})
    limit = M.thermal_stress_limit(p)
    assert limit == pytest.approx(p.young * p.expansion * (p.contact_temperature - 20.0) / (1 - p.poisson))
    assert limit == pytest.approx(50.75e6, rel=2e-3)
    sigma = np.diag([-0.9 * limit, 0.0, -0.9 * limit])[None]  # equibiaxial, 10 % short
    c = M.axis_thermal_stress_check(SimpleNamespace(p=p, frames=[{"depth_stress": sigma}]))
    assert c["verdict"] == "ok" and c["measured"] == pytest.approx(0.9 * limit) and c["deviation"] == pytest.approx(-0.1)
    c = M.axis_thermal_stress_check(SimpleNamespace(p=p, frames=[{"depth_stress": 0.5 * sigma}]))
    assert c["verdict"] == "suspect"
    assert M.axis_thermal_stress_check(SimpleNamespace(p=p, frames=[{}]))["verdict"] == "n/a"
    iso = make_params(droplet_impact.Params, {"fluid_temperature": 20.0})
    assert M.axis_thermal_stress_check(SimpleNamespace(p=iso, frames=[{"depth_stress": sigma}]))["verdict"] == "n/a"


def test_fe_heated_layer_check_against_the_runs_own_axis_temperature():
    """k (T_axis - T_s0) at the run's own axis surface temperature: ok within 10 %, suspect when the FE falls short
    (the lattice mesh at dx = 5 um: 0.55 of it), n/a without a solve or a warmed axis."""
    from types import SimpleNamespace

    p = make_params(droplet_impact.Params, {})
    k = p.young * p.expansion / (1 - p.poisson)
    t = 1.75 * p.contact_time

    def frame(ratio, axis_t=29.81):
        s = ratio * k * (axis_t - p.solid_temperature)
        return {"time": t, "axis_surface_temperature": axis_t, "depth_stress": np.diag([-s, 0.0, -s])[None]}

    c = M.fe_heated_layer_check(SimpleNamespace(p=p, frames=[frame(0.94)]))
    assert c["verdict"] == "ok" and c["reference"] == pytest.approx(k * 9.81) and "3.14 um" in c["note"]
    assert M.fe_heated_layer_check(SimpleNamespace(p=p, frames=[frame(0.55)]))["verdict"] == "suspect"
    assert M.fe_heated_layer_check(SimpleNamespace(p=p, frames=[frame(1.0, axis_t=20.2)]))["verdict"] == "n/a"
    assert M.fe_heated_layer_check(SimpleNamespace(p=p, frames=[{}]))["verdict"] == "n/a"


@pytest.mark.parametrize("dim", [2, 3])
def test_wetted_footprint_closes_the_same_cells_as_closing_the_whole_patch(dim):
    """The closing computed on the occupied cells' box is the closing of the whole padded patch (the brute-force
    reference), also where the footprint touches the patch edge."""
    from scipy import ndimage

    rng = np.random.default_rng(7)
    count = 150 if dim == 3 else 10  # about 0.6 particles per cell of the 16-cell box: holes to close
    for centre in (0.0, HALF - 3 * DX, -HALF):  # inside, near the edge, on the edge
        x = np.zeros((count, 3))
        x[:, : dim - 1] = centre + rng.uniform(-8 * DX, 8 * DX, (count, dim - 1))
        x[:, dim - 1] = DX  # in the near-wall band
        _, _, mask = M.wetted_footprint(x, dim, DX, HALF)
        idx, n = M._cells(x[:, : dim - 1], DX, HALF)
        full = np.zeros((n,) * (dim - 1), bool)
        full[tuple(idx.T)] = True
        ref = ndimage.binary_closing(np.pad(full, 2), structure=np.ones((3,) * (dim - 1), bool))
        ref = ref[(slice(2, -2),) * (dim - 1)]
        assert mask.shape == ref.shape and mask.sum() > full.sum() > 0
        assert np.array_equal(mask, ref)
