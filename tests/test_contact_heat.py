"""Contact heat below the thermal-layer resolution (Heat.contact_model = 'semi_infinite', issue 10 item 5):
one heat step against a NumPy reference of the model's pair terms, the two-body heat on the heat_contact case at
dx >> sqrt(alpha t) with exact energy conservation, the hand-over to the SPH operator, and nothing allocated
when it is off."""

import numpy as np
import pytest
from conftest import DEVICE
from sph_reference import pair_geometry

from cases import droplet_impact, heat_contact
from warpsph.model import FLUID, WALL, Domain, Fluid, Heat, Model, Numerics, Particles, kernel_normalization
from warpsph.scene import make_params, run_scene
from warpsph.simulation import Simulation
from warpsph.solver import Solver


def contact_reference(x, kind, T, m, rho, c, k, since, delta_t, t_ref, t0, dt, h, dx, dim, heat):
    """NumPy: T after one heat step of Eq. 29 with the contact model (kernels.contact_state and
    contact_heat_rates written out from their docstrings), and the first-contact times after the step."""
    d, r, nb, grad = pair_geometry(x, (-1, -1, 0), (1, 1, 0), (False, False, False), dim, h)
    q = np.where(nb, r / h, 1.0)
    w = np.where(nb, kernel_normalization(h, dim) * (1 - q) ** 4 * (1 + 4 * q), 0.0)
    kij = k[:, None] * k[None, :] / (k[:, None] + k[None, :])
    sph = np.where(nb, 4 * m[None, :] / (rho[:, None] * rho[None, :]) * kij * (T[:, None] - T[None, :])
                   * np.sum(d * grad, axis=-1) / (r**2 + 1e-6 * h * h), 0.0)  # Eq. 29 pair shares of c_i DT_i/Dt
    cross = nb & (kind[:, None] != kind[None, :])
    fluid_row = kind == FLUID
    nearest = np.min(np.where(cross & fluid_row[:, None], r, np.inf), axis=1)  # fluid: distance to the nearest wall
    nearest_pair = np.where(fluid_row[:, None], nearest[:, None], nearest[None, :])
    touch = cross & (r < heat.contact_radius * dx) & (r < nearest_pair + 0.5 * dx)
    wsum = np.sum(w * touch, axis=1)
    t_ref = np.where((kind == FLUID) & (since < 0), T, t_ref)  # the fluid's temperature until its first contact
    first = (wsum > 0) & (since < 0)
    since = np.where(first, t0, since)
    wall = kind == WALL
    dT = np.where(first & wall, np.sum(w * touch * t_ref[None, :], axis=1) / np.where(wsum > 0, wsum, 1) - T, delta_t)
    alpha, e = k / (rho * c), np.sqrt(k * rho * c)
    amin = np.minimum(alpha[:, None], alpha[None, :])
    tau = np.where(since < 0, -1.0, t0 - since)

    def blend(t):
        u = np.clip(2 * np.sqrt(amin * np.maximum(t, 0)) / (heat.resolved_layer * dx) - 1, 0, 1)
        return np.where(t < 0, 0.0, 1 - u * u * (3 - 2 * u))

    b = np.where(cross, np.maximum(blend(tau[:, None]), blend(tau[None, :])), 0.0)
    wi = np.where(wall[:, None], np.arange(len(x))[:, None], np.arange(len(x))[None, :])  # the wall of each pair
    fi = np.where(wall[:, None], np.arange(len(x))[None, :], np.arange(len(x))[:, None])
    tw = np.maximum(tau[wi], 0)  # pairs in contact: the wall particle's contact age
    g = e[:, None] * e[None, :] / (e[:, None] + e[None, :]) * 2 / np.sqrt(np.pi) / (np.sqrt(tw + dt) + np.sqrt(tw))
    heat_ = np.where(touch & ((T[fi] - T[wi]) * dT[wi] > 0),
                     g * dx ** (dim - 1) * dT[wi] * w / np.where(touch, wsum[wi], 1), 0.0)  # fluid -> wall [W]
    model = np.where(wall[:, None], heat_, -heat_) / m[:, None]
    rate = (np.sum(sph, axis=1) + np.sum(b * (model - sph), axis=1)) / c
    return T + dt * rate, since


def test_contact_term_matches_numpy():
    """One heat step with the model on jittered fluid over a 3-layer wall, where the pairs' contact ages cover
    the full model, the smoothstep hand-over and plain Eq. 29, some pairs meet the sign guard and some fluid
    comes within contact_radius of the second wall layer (in contact with the outermost layer only)."""
    rng = np.random.default_rng(3)
    dx, dim = 1.0e-6, 2
    wall = np.array([(i * dx, -j * dx, 0.0) for i in range(12) for j in range(3)])
    fluid = np.array([((i + 0.5) * dx, (j + 1) * dx, 0.0) for i in range(11) for j in range(3)])
    fluid[:, :2] += rng.uniform(-0.3, 0.3, (len(fluid), 2)) * dx
    fluid[:11, 1] = rng.uniform(0.35, 1.0, 11) * dx  # pressed towards the wall: the second wall layer (y = -dx)
    assert np.min(np.hypot(*(fluid[:11, None, :2] - wall[None, 1::3, :2]).transpose(2, 0, 1))) < 1.75 * dx  # is near
    x = np.concatenate([fluid, wall])
    kind = np.r_[np.full(len(fluid), FLUID), np.full(len(wall), WALL)]
    n = len(x)
    props = {"density": np.where(kind == FLUID, 1000.0, 3950.0),
             "specific_heat": np.where(kind == FLUID, 4000.0, 900.0),
             "conductivity": np.where(kind == FLUID, 0.6, 10.0),
             "temperature": np.where(kind == FLUID, 100.0, 20.0) + rng.uniform(-5, 5, n)}
    heat = Heat(operator="conventional", contact_model="semi_infinite")
    model = Model(dim, Particles(x, kind, **props), Fluid(), Numerics(dx=dx, precision="float64"),
                  Domain((-1, -1, 0), (1, 1, 0)), device=DEVICE, heat=heat, momentum=False)
    solver = Solver(model)
    state, out = model.initial_state(), model.empty_state()
    t0, dt = 1.0e-5, 2.0e-8
    # contact ages 0 ... 1e-5 s: sqrt(alpha_f tau) / dx = 0 ... 1.22, across the hand-over (0.5 ... 1); -1 never
    since = np.where(rng.uniform(size=n) < 0.25, -1.0, t0 - rng.uniform(0, 1e-5, n))
    delta_t = np.where(kind == WALL, rng.uniform(-20, 80, n), 0.0)  # some < 0: the sign guard stops those pairs
    solver.contact_since.assign(since)
    solver.contact_delta_t.assign(delta_t)
    t_ref = rng.uniform(90, 110, n)  # kept by the fluid particles already in contact before t0
    solver.contact_t_ref.assign(t_ref)
    state.time = t0
    solver.step(state, out, dt)
    m = model.mass.numpy()
    ref, since_ref = contact_reference(x, kind, props["temperature"], m, props["density"], props["specific_heat"],
                                       props["conductivity"], since, delta_t, t_ref, t0, dt, model.h, dx, dim, heat)
    T = out.temperature.numpy()
    change = ref - props["temperature"]
    assert np.abs(change).max() > 1e-3  # the step moves T
    np.testing.assert_allclose(T - props["temperature"], change, rtol=0, atol=1e-10 * np.abs(change).max())
    np.testing.assert_array_equal(solver.first_contact_times(), np.where(since_ref < 0, np.nan, since_ref))
    mc = m * props["specific_heat"]
    assert abs(np.sum(mc * (T - props["temperature"]))) < 1e-12 * np.sum(mc * np.abs(change))


def contact_case(dx, contact_model, end_time=heat_contact.CONTACT_CHECK_TIME, precision="float64"):
    return heat_contact.build(heat_contact.contact_check_params(dx, contact_model, precision, end_time), DEVICE)


@pytest.mark.parametrize("dx", [2.5e-6, 6.25e-6])
def test_two_body_heat_when_the_layer_is_below_dx(dx):
    """Water on alumina at t = 3.5 us: sqrt(alpha t) = 0.72 um (water), 3.1 um (alumina)."""
    plain = run_scene(contact_case(dx, "none"))[1]
    model = run_scene(contact_case(dx, "semi_infinite"))[1]
    assert plain["heat_into_solid_over_analytic"] < 0.6  # measured 0.47 (2.5 um), 0.20 (6.25 um)
    assert abs(model["heat_into_solid_over_analytic"] - 1) < 0.1
    assert abs(model["energy_drift_rel_to_transferred"]) < 1e-9  # float64


def test_hand_over_to_the_sph_operator():
    """Through the hand-over (sqrt(alpha_f t) = dx / 2 ... dx at 10 ... 42 us for dx = 2.5 um) the heat into the
    solid stays within 2 % of the two-body value, and ends closer to it than the plain operator's."""
    ratios = {}
    for contact_model in ("none", "semi_infinite"):
        scene = contact_case(2.5e-6, contact_model, end_time=8.0e-5, precision="float32")
        m = scene.model
        x = m.particles.positions[:, 0]
        mc = m.mass.numpy().astype(np.float64) * m.specific_heat.numpy()
        p = scene.params
        e_f, e_s = p.effusivity("fluid"), p.effusivity("solid")
        width = len(np.unique(np.round(m.particles.positions[:, 1] / p.dx, 6))) * p.dx
        ratio = []

        def record(sim, state):
            if state.time > 0:
                q = np.sum((mc * (state.temperature.numpy() - p.solid_temperature))[x > 0]) / width
                ratio.append(q / (2 * e_f * e_s / (e_f + e_s) * 80.0 * np.sqrt(state.time / np.pi)))

        Simulation(m, scene.t_end, scene.time_stepping, scene.t_end / 20, observers=(record,)).run()
        ratios[contact_model] = np.array(ratio)
    assert np.all(np.abs(ratios["semi_infinite"] - 1) < 0.02)  # measured >= 0.983
    assert abs(ratios["semi_infinite"][-1] - 1) < abs(ratios["none"][-1] - 1)


def test_contact_model_off_allocates_and_launches_nothing():
    scene = contact_case(6.25e-6, "none")
    solver = Solver(scene.model)
    assert not hasattr(solver, "contact_since")
    with pytest.raises(ValueError, match="contact_model"):
        solver.first_contact_times()
    with pytest.raises(ValueError, match="Heat.contact_model"):
        Heat(contact_model="film")
    with pytest.raises(ValueError, match="contact_heat"):
        make_params(droplet_impact.Params, {"contact_heat": "film"})
    with pytest.raises(ValueError, match="contact_model"):
        make_params(heat_contact.Params, {"contact_model": "film"})


def test_heat_contact_slabs_follow_the_run_time():
    """The droplet's dx = 6.25 um fits the default slabs (7 sqrt(alpha t) at 160 us: 34 / 148 um), and a slab
    too short for the run is refused by name."""
    make_params(heat_contact.Params, {"dx": 6.25e-6})
    with pytest.raises(ValueError, match="solid_length"):
        make_params(heat_contact.Params, {"solid_length": 1.0e-4})
