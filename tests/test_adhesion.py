"""Issue 10 item 1: fluid-wall adhesion (pairwise, Eq. 10's form), the bulk-free cohesion, the contact-angle
calibration and the sessile_drop case."""

import math

import numpy as np
import pytest
from conftest import DEVICE
from scipy.integrate import quad

from cases import sessile_drop
from warpsph import surface_tension as st
from warpsph.geometry import lattice, poisson_disk_ball
from warpsph.model import FLUID, WALL, Domain, Fluid, Model, Numerics, Particles
from warpsph.scene import make_params, run_scene
from warpsph.solver import Solver


def _profile(q, offset):
    return np.cos(1.5 * np.pi * q) + offset * 20.0 * q * (1 - q) ** 3


def _pair_reference(x, mass, kind, h, s_ff, s_fs, offset, volume_w, rho0):
    """NumPy cohesion (fluid pairs, strength s_ff) and adhesion (fluid-wall pairs, s_fs, wall mass rho0 V_w):
    acceleration of every fluid particle."""
    acc = np.zeros_like(x)
    m_eff = np.where(kind == WALL, rho0 * volume_w, mass)
    for i in np.flatnonzero(kind == FLUID):
        r_ij = x[i] - x
        r = np.linalg.norm(r_ij, axis=1)
        nb = (r > 0) & (r < h)
        s = np.where(kind[nb] == FLUID, s_ff, s_fs)
        w = s * 2 * m_eff[nb] / (mass[i] + m_eff[nb]) * _profile(r[nb] / h, offset) / r[nb]
        acc[i] = (r_ij[nb] * w[:, None]).sum(0)
    return acc


def test_adhesion_term_matches_numpy_and_is_equal_and_opposite():
    """A Poisson-disk drop of unequal masses (Eq. 38) touching a wall of another density (alumina), at rho0
    (p = 0), no viscosity: the acceleration is the bulk-free cohesion plus the adhesion alone and matches NumPy
    per particle; the force recorded on the wall is minus the adhesion on the fluid, and the total force on
    fluid and wall vanishes."""
    dx = 1e-5
    drop = poisson_disk_ball((0.0, 8.4 * dx, 0.0), 8 * dx, dx, 2, seed=2)
    wall = lattice((-12 * dx, -3 * dx, 0.0), (12 * dx, 0.0, 0.0), dx, 2)
    kind = np.concatenate([np.full(len(drop), FLUID, np.int32), np.full(len(wall), WALL, np.int32)])
    density = np.concatenate([np.full(len(drop), 1000.0), np.full(len(wall), 3950.0)])
    fluid = Fluid(density=1000.0, sound_speed=10.0, viscosity=0.0, surface_tension=2.0e5, bulk_free_cohesion=True,
                  adhesion_ratio=0.7)
    model = Model(2, Particles(np.vstack([drop, wall]), kind, density=density), fluid,
                  Numerics(dx=dx, mass="number_density", precision="float64"),
                  Domain((-1e-3, -3 * dx, 0), (1e-3, 1e-3, 0)), device=DEVICE, record_wall_forces=True)
    mass = model.mass.numpy()
    assert mass[kind == FLUID].std() / mass[kind == FLUID].mean() > 0.01
    assert model.params.adhesion == pytest.approx(0.7 * 2.0e5)
    state = model.initial_state()
    solver = Solver(model)
    solver.initialize(state)
    acc = state.acc.numpy()[kind == FLUID]
    ref = _pair_reference(np.vstack([drop, wall]), mass, kind, model.h, 2.0e5, 0.7 * 2.0e5, st.bulk_offset(2),
                          dx * dx, 1000.0)[kind == FLUID]
    np.testing.assert_allclose(acc, ref, rtol=1e-6, atol=1e-7 * np.abs(ref).max())
    adhesion_only = ref - _pair_reference(np.vstack([drop, wall]), mass, kind, model.h, 2.0e5, 0.0,
                                          st.bulk_offset(2), dx * dx, 1000.0)[kind == FLUID]
    assert np.abs(adhesion_only).max() > 0.05 * np.abs(ref).max()  # the wall does pull
    on_fluid = (mass[kind == FLUID, None] * acc).sum(0)  # fluid pairs cancel: the wall's adhesion remains
    np.testing.assert_allclose(on_fluid, (mass[kind == FLUID, None] * adhesion_only).sum(0), rtol=1e-6)
    on_wall = solver.wall_forces().sum(0)
    np.testing.assert_allclose(on_wall, -on_fluid, rtol=1e-9, atol=1e-9 * np.abs(on_fluid).max())
    assert on_fluid[1] < 0  # toward the wall


def test_no_adhesion_by_default_and_bad_input():
    pts = lattice((0, 0, 0), (1e-4, 1e-4, 0), 1e-5, 2)
    walls = lattice((0, -3e-5, 0), (1e-4, 0, 0), 1e-5, 2)
    kind = np.concatenate([np.zeros(len(pts), np.int32), np.ones(len(walls), np.int32)])
    model = Model(2, Particles(np.vstack([pts, walls]), kind), Fluid(surface_tension=1e5), Numerics(dx=1e-5),
                  Domain((0, -3e-5, 0), (1e-4, 2e-4, 0)), device=DEVICE)
    assert model.params.adhesion == 0.0 and model.params.cohesion_offset == 0.0
    with pytest.raises(ValueError, match="contact_angle"):
        Fluid(surface_tension=1e5, bulk_free_cohesion=True, contact_angle=180.0)
    with pytest.raises(ValueError, match="surface_tension > 0"):
        Fluid(bulk_free_cohesion=True, contact_angle=90.0)
    with pytest.raises(ValueError, match="bulk_free_cohesion"):
        Fluid(surface_tension=1e5, contact_angle=90.0)
    Fluid(surface_tension=1e5, adhesion_ratio=0.5)  # the raw ratio also with the plain profile (comparisons)
    with pytest.raises(ValueError, match="not both"):
        Fluid(surface_tension=1e5, bulk_free_cohesion=True, contact_angle=90.0, adhesion_ratio=0.5)
    with pytest.raises(ValueError, match="adhesion_ratio"):
        Fluid(surface_tension=1e5, bulk_free_cohesion=True, adhesion_ratio=-0.1)
    lo, hi = st.adhesion_table(2)[0][[0, -1]]
    with pytest.raises(ValueError, match="calibrated range"):
        st.adhesion_ratio(lo - 1.0, 2)
    with pytest.raises(ValueError, match="contact_angle"):
        make_params(sessile_drop.Params, {"contact_angle": 0.0})
    assert st.adhesion_ratio(hi, 2) < st.adhesion_ratio(lo, 2)  # more adhesion, smaller angle


@pytest.mark.parametrize("dim", [2, 3])
def test_bulk_offset_cancels_the_mean_field_bulk_virial(dim):
    """c_d makes int_0^1 q^d F(q) dq = 0 (the bulk virial of a uniform fluid), and on a Poisson-disk packing the
    measured cohesive bulk virial drops from -8.2 (2D) / -25.8 (3D) s rho dx to < 3 % of it."""
    c = st.bulk_offset(dim)
    assert quad(lambda q: q**dim * _profile(q, c), 0, 1)[0] == pytest.approx(0.0, abs=1e-12)
    radius = 20.0 if dim == 2 else 9.0
    pts = poisson_disk_ball((0, 0, 0), radius, 1.0, dim, seed=3)[:, :dim]
    from scipy.spatial import cKDTree

    pairs = cKDTree(pts).query_pairs(3.0, output_type="ndarray")
    mid = 0.5 * (pts[pairs[:, 0]] + pts[pairs[:, 1]])
    r = np.linalg.norm(pts[pairs[:, 0]] - pts[pairs[:, 1]], axis=1)
    inner = np.linalg.norm(mid, axis=1) < radius - 6.0
    volume = math.pi * (radius - 6) ** 2 if dim == 2 else 4 / 3 * math.pi * (radius - 6) ** 3
    plain = np.sum((_profile(r / 3.0, 0.0) * r)[inner]) / (dim * volume)
    free = np.sum((_profile(r / 3.0, c) * r)[inner]) / (dim * volume)
    assert plain == pytest.approx(-8.2 if dim == 2 else -25.8, rel=0.03)
    assert abs(free) < 0.03 * abs(plain)


@pytest.mark.parametrize("dim,cells", [(2, 12.0), (3, 8.0)])
def test_measured_angle_of_ideal_caps(dim, cells):
    """The two angle measures on lattice-filled caps of known angle (their discreteness included): the fit within
    2 degrees, the height-volume relation within 5."""
    dx = 1.0
    wall = lattice((-40, -3, -40 if dim == 3 else 0), (40, 0, 40 if dim == 3 else 0), dx, dim)
    for angle in (45, 60, 90, 120, 150):
        pts = sessile_drop.cap_points(cells, angle, dx, dim)
        m = sessile_drop.measure_angle(pts, wall, len(pts) * dx**dim, dim, dx, 3.0)
        assert abs(m["angle_fit_deg"] - angle) < 2.0, (angle, m)
        assert abs(m["angle_cap_deg"] - angle) < 5.0, (angle, m)


@pytest.mark.parametrize("ratio,angle", [(0.067, 146.0), (0.01, 170.0)])
def test_drop_set_on_a_wall_stays_on_it(ratio, angle):
    """2D drops of R0 = 8 dx set at rest on the wall as caps of their angle, with s_fs / s_ff = 0.067 (measured
    146 degrees) and 0.01 (about 170 degrees, weakest adhesion): after two capillary times the centroid is at
    rest up to a residual oscillation (< 3 % of the capillary speed; with the plain cohesion and no adhesion the
    drop leaves the wall at 38 %), the lowest particle stays within a spacing of the wall, nothing is lost, and
    the SPH pressure inside is of the order of the Laplace pressure (with the plain cohesion about 100 x)."""
    params = make_params(sessile_drop.Params, {"adhesion_ratio": ratio, "contact_angle": angle,
                                               "radius_cells": 8.0, "capillary_times": 2.0})
    _, summary, _, _ = run_scene(sessile_drop.build(params, DEVICE))
    assert summary["centroid_speed_over_capillary"] < 0.03, summary
    assert summary["lowest_particle_over_dx"] < 1.0, summary
    assert summary["removed"] == 0
    assert abs(summary["sph_pressure_inside_over_laplace"]) < 3.0, summary
