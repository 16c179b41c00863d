"""Fluid-wall pressure term (kernels.wall_pressure_acceleration): a wall pushes fluid, never pulls it, and a
droplet's fast fringe no longer goes through the wall."""

import numpy as np
import pytest
from conftest import DEVICE

from sph_reference import pair_geometry, tait
from warpsph.geometry import lattice
from warpsph.model import FLUID, WALL, WALL_MODELS, Domain, Fluid, Model, Numerics, Particles
from warpsph.solver import Solver


def _lone_particle_over_wall(rho_over_rho0, height_dx, clamp=True, core=0.0, tension_limit=0.0, s=0.0):
    """One fluid particle at rest height_dx * dx above the top layer of a 2D wall lattice (3 layers), no
    viscosity, no adhesion, no gravity (surface tension s acts between fluid pairs only: none here): its
    acceleration is the wall pressure term alone."""
    dx = 1e-5
    wall = lattice((-10 * dx, -2 * dx, 0.0), (10 * dx, 0.0, 0.0), dx, 2)
    x = np.vstack([[[0.3 * dx, height_dx * dx, 0.0]], wall])
    kind = np.concatenate([[FLUID], np.full(len(wall), WALL)]).astype(np.int32)
    rho = np.full(len(x), 1000.0)
    rho[0] = 1000.0 * rho_over_rho0
    fluid = Fluid(density=1000.0, sound_speed=20.0, viscosity=0.0, delta=0.0, surface_tension=s)
    model = Model(2, Particles(x, kind, density=rho), fluid,
                  Numerics(dx=dx, precision="float64", clamp_wall_pressure=clamp, wall_core=core,
                           wall_tension_limit=tension_limit),
                  Domain((-1e-3, -3 * dx, 0), (1e-3, 1e-3, 0)), device=DEVICE)
    state = model.initial_state()
    Solver(model).initialize(state)
    return model, x, state.acc.numpy()[0]


def _reference(model, x, rho_i, clamp, floor=0.0):
    """NumPy: for a lone particle every wall particle in reach extrapolates p_w = p_i (Adami et al. 2012),
    clamped at the floor pressure with the clamp; rho_w from Eq. 5 inverted, m_w = rho_w dx^2; Eq. 17 per pair,
    the pair's pressure term kept >= its value at the floor with the clamp."""
    f = model.fluid
    h, dx = model.h, model.numerics.dx
    _, r, nb, grad = pair_geometry(x, (0, 0, 0), (1, 1, 0), (False, False, False), 2, h)
    p_i = tait(rho_i, f.density, f.sound_speed, f.gamma)
    p_w = max(p_i, floor) if clamp else p_i
    rho_w = f.density * (1 + f.gamma * p_w / (f.density * f.sound_speed**2)) ** (1 / f.gamma)
    term = p_i / rho_i**2 + p_w / rho_w**2
    if clamp:
        term = max(term, floor / rho_i**2 + floor / rho_w**2)
    w = np.flatnonzero(nb[0])
    return -(rho_w * dx * dx * term * grad[0, w]).sum(0)


@pytest.mark.parametrize("rho_over_rho0", [0.7, 0.95, 1.0, 1.02])
def test_wall_pushes_and_never_pulls(rho_over_rho0):
    model, x, acc = _lone_particle_over_wall(rho_over_rho0, 1.2)
    ref = _reference(model, x, 1000.0 * rho_over_rho0, clamp=True)
    np.testing.assert_allclose(acc, ref, rtol=1e-9, atol=1e-9 * (np.abs(ref).max() + 1.0))
    assert acc[1] >= 0.0  # never toward the wall
    if rho_over_rho0 > 1.0:
        assert acc[1] > 1e3  # compressed: pushed off


def test_tension_limited_wall_pulls_up_to_its_floor():
    """wall_tension_limit L: the clamp's floor is -L sigma / dx (sigma the surface tension s gives at this dx),
    so a slightly rarefied particle (p_i above the floor) is pulled as without the clamp and a strongly
    rarefied one only as hard as the floor allows."""
    from warpsph import surface_tension as st

    s, limit = 2.0e5, 10.0
    for ratio in (0.9995, 0.7):
        model, x, acc = _lone_particle_over_wall(ratio, 1.2, tension_limit=limit, s=s)
        sigma = st.equivalent_surface_tension(s, 1000.0, model.dx, 2, 3.0)
        floor = -limit * sigma / model.dx
        assert model.wall_tension_limit_pa() == pytest.approx(limit * sigma / model.dx, rel=1e-12)
        assert float(model.params.wall_pressure_floor) == pytest.approx(floor, rel=1e-12)
        p_i = tait(1000.0 * ratio, 1000.0, 20.0, 7.0)
        ref = _reference(model, x, 1000.0 * ratio, clamp=True, floor=floor)
        np.testing.assert_allclose(acc, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
        assert acc[1] < 0.0  # pulled toward the wall
        if ratio < 0.9:
            assert p_i < floor  # the floor acts: weaker than the unclamped pull
            assert abs(acc[1]) < 0.6 * abs(_reference(model, x, 1000.0 * ratio, clamp=False)[1])
        else:
            assert floor < p_i < 0.0
            np.testing.assert_allclose(acc, _reference(model, x, 1000.0 * ratio, clamp=False), rtol=1e-9)
    with pytest.raises(ValueError, match="Numerics.wall_tension_limit"):
        Numerics(dx=1e-5, wall_tension_limit=-1.0)
    model, _, _ = _lone_particle_over_wall(1.0, 1.2, tension_limit=limit, s=0.0)
    assert model.wall_tension_limit_pa() == 0.0  # no surface tension: the wall never pulls


def test_without_the_clamp_a_rarefied_particle_is_pulled_in():
    """The cause of the droplet's losses through the wall: p_i < 0 pulls a lone particle toward the wall
    particles when the pair term is not clamped (p_w alone clamped did not stop it)."""
    model, x, acc = _lone_particle_over_wall(0.7, 1.2, clamp=False)
    ref = _reference(model, x, 700.0, clamp=False)
    np.testing.assert_allclose(acc, ref, rtol=1e-9)
    assert acc[1] < -1e3


@pytest.mark.parametrize("height_dx", [0.2, 0.35, 1.2])
def test_wall_core_against_numpy(height_dx):
    """kernels.wall_core_acceleration (Monaghan 1994's 12-4 core, r0 = dx, D = 0.05 c0^2) on top of the
    unclamped pair term: a lone rarefied particle's acceleration is the NumPy sum of both; within the core's
    reach of the top layer (r < dx; heights are above the wall's surface, half a dx above the top layer) it is
    pushed off the wall although its pressure term pulls it in, beyond it the pull alone acts."""
    model, x, acc = _lone_particle_over_wall(0.7, height_dx, clamp=False, core=0.05)
    ref = _reference(model, x, 700.0, clamp=False)
    D, r0 = 0.05 * model.fluid.sound_speed**2, model.numerics.dx
    d = x[0] - x[1:]
    r = np.linalg.norm(d, axis=1)
    near = r < r0
    q = r0 / r[near]
    ref = ref + ((D * (q**12 - q**4) / r[near] ** 2)[:, None] * d[near]).sum(0)
    np.testing.assert_allclose(acc, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
    if near.any():
        assert acc[1] > 1e3
    else:  # beyond the core's reach: the unclamped pull alone
        assert acc[1] < -1e3


def test_droplet_fringe_stays_above_the_wall():
    """The 2D droplet case at its default resolution (D / dx = 16, to 1.75 t_c, SPH only): before the pair term
    was clamped 2 of its 201 particles went through the wall; now none does."""
    from cases import droplet_impact
    from warpsph.scene import make_params, run_scene

    params = make_params(droplet_impact.Params, {"dim": 2, "solve_substrate": False, "plots": False})
    _, summary, _, _ = run_scene(droplet_impact.build(params, DEVICE))
    assert summary["measures"]["fluid_lost"]["through_the_wall"] == 0


@pytest.mark.parametrize("background", [0.0, 250.0])
def test_host_eos_mirrors_the_device(background):
    """Fluid.pressure (the one host copy of Eq. 5) against kernels.tait_pressure through the eos_pressure kernel."""
    import warp as wp

    rho = np.linspace(600.0, 1400.0, 17)
    x = np.zeros((len(rho), 3))
    x[:, 0] = np.arange(len(rho)) * 1e-3
    fluid = Fluid(density=1000.0, sound_speed=30.0, gamma=7.0, background_pressure=background)
    model = Model(2, Particles(x, np.full(len(rho), FLUID, np.int32), density=rho), fluid,
                  Numerics(dx=1e-3, precision="float64"), Domain((-1.0, -1.0, 0), (1.0, 1.0, 0)), device=DEVICE)
    out = wp.zeros(len(rho), dtype=model.kernels.REAL, device=model.device)
    state = model.initial_state()
    wp.launch(model.kernels.eos_pressure, dim=len(rho), inputs=[state.rho, model.kind, model.params], outputs=[out],
              device=model.device)
    np.testing.assert_allclose(out.numpy(), fluid.pressure(rho), rtol=1e-12, atol=1e-9)


def test_spray_is_counted_and_left_out_of_the_density_stop():
    """A fluid block at rho0 and one particle far from it at 0.4 rho0: the monitor counts that particle as spray
    (fewer than Model.spray_neighbours fluid neighbours) and the density deviation it reports is the block's (0),
    while the same particle inside the block's reach would count."""
    dx = 1e-5
    block = lattice((0.0, 0.0, 0.0), (8 * dx, 8 * dx, 0.0), dx, 2)
    lone = np.array([[40 * dx, 4 * dx, 0.0]])
    x = np.vstack([block, lone])
    rho = np.full(len(x), 1000.0)
    rho[-1] = 400.0
    fluid = Fluid(density=1000.0, sound_speed=20.0, viscosity=0.0, delta=0.0)
    model = Model(2, Particles(x, np.full(len(x), FLUID, np.int32), density=rho), fluid,
                  Numerics(dx=dx, precision="float64"), Domain((-1e-3, -1e-3, 0), (1e-3, 1e-3, 0)), device=DEVICE)
    state = model.initial_state()
    solver = Solver(model)
    solver.initialize(state)
    diag = solver.diagnostics(state)
    assert diag.spray == 1
    assert diag.max_density_deviation < 1e-12
    counts = solver.fluid_neighbours.numpy()
    assert counts[-1] == 0 and counts[:-1].min() >= model.spray_neighbours  # the block's corners included


def test_wall_model_choices_are_checked():
    """The cases' `wall` parameter takes a WALL_MODELS key; Numerics refuses a negative core and a reach outside
    (0, 2] dx, each naming the field."""
    from cases import droplet_impact, sessile_drop
    from warpsph.scene import make_params

    for case in (droplet_impact, sessile_drop):
        with pytest.raises(ValueError, match="wall must be one of"):
            make_params(case.Params, {"wall": "sticky"})
    with pytest.raises(ValueError, match="Numerics.wall_core "):
        Numerics(dx=1e-5, wall_core=-1.0)
    with pytest.raises(ValueError, match="Numerics.wall_core_radius"):
        Numerics(dx=1e-5, wall_core_radius=3.0)
    numerics = Numerics(dx=1e-5, **WALL_MODELS["core"])
    assert not numerics.clamp_wall_pressure and numerics.wall_core > 0
