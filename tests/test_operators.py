"""SPH terms against NumPy: one full step against a brute-force reference, the renormalized gradient
exact for linear fields on disordered particles, momentum conservation, float32 against float64."""

import numpy as np
from conftest import DEVICE
import pytest

from sph_reference import pair_geometry, step as reference_step
from warpsph.model import FLUID, Domain, Fluid, Model, Numerics, Particles
from warpsph.solver import Solver


def disordered_box(dim, n_side, dx, jitter, seed):
    rng = np.random.default_rng(seed)
    axes = [(np.arange(n_side) + 0.5) * dx] * dim
    g = np.meshgrid(*axes, indexing="ij")
    x = np.zeros((g[0].size, 3))
    for a in range(dim):
        x[:, a] = g[a].ravel()
    x[:, :dim] += rng.uniform(-jitter, jitter, (len(x), dim)) * dx
    return x, rng


def make_model(x, dim, dx, periodic, precision="float64", rho=None, v=None, fluid=None, gravity=(0, 0, 0)):
    L = dx * round(len(x) ** (1 / dim))
    lower, upper = (0.0, 0.0, 0.0), (L, L, L if dim == 3 else 0.0)
    fluid = fluid or Fluid(density=1000.0, sound_speed=10.0, viscosity=0.05, delta=0.1)
    model = Model(dim, Particles(x, np.full(len(x), FLUID), v, rho), fluid, Numerics(dx=dx, precision=precision),
                  Domain(lower, upper, periodic), gravity=gravity, device=DEVICE)
    return model, lower, upper


@pytest.mark.parametrize("dim", [2, 3])
def test_step_matches_numpy_reference(dim):
    dx = 0.01
    n_side = 14 if dim == 2 else 8
    x, rng = disordered_box(dim, n_side, dx, 0.2, seed=dim)
    n = len(x)
    v = np.zeros((n, 3))
    v[:, :dim] = rng.normal(0, 0.05, (n, dim))
    rho = 1000.0 * (1 + rng.uniform(-0.01, 0.01, n))
    periodic = (True, True, dim == 3)
    model, lower, upper = make_model(x, dim, dx, periodic, rho=rho, v=v, gravity=(0.0, -9.81, 0.0))
    solver = Solver(model)
    s0, s1 = model.initial_state(), model.empty_state()
    dt = 1e-4
    solver.step(s0, s1, dt)  # s0.acc = 0, so v+ = v
    xr, vr, rr, ar = reference_step(x.copy(), v, rho, model.mass.numpy(), dt, model.fluid, model.h, dim,
                                     lower, upper, periodic, model.gravity)
    np.testing.assert_allclose(s1.x.numpy(), xr, rtol=0, atol=1e-14)
    scale = np.abs(ar).max()
    np.testing.assert_allclose(s1.acc.numpy(), ar, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(s1.v.numpy(), vr, rtol=0, atol=1e-9 * np.abs(vr).max())
    np.testing.assert_allclose(s1.rho.numpy(), rr, rtol=1e-12, atol=0)


@pytest.mark.parametrize("dim", [2, 3])
def test_renormalized_gradient_exact_for_linear_field(dim):
    """<grad_1 rho> (Eqs. 22-23) of a linear density on randomly displaced particles, also next to a free
    surface (non-periodic box: the particles along the sides have one-sided neighbourhoods)."""
    dx = 0.01
    x, rng = disordered_box(dim, 12 if dim == 2 else 7, dx, 0.25, seed=10 + dim)
    slope = np.zeros(3)
    slope[:dim] = rng.normal(0, 50.0, dim)  # kg/m^4
    rho = 1000.0 + (x - x.mean(0)) @ slope
    model, *_ = make_model(x, dim, dx, (False, False, False), rho=rho)
    solver = Solver(model)
    solver.initialize(model.initial_state())
    grad = solver.grad_rho.numpy()
    # independent check of which particles have an invertible renormalization matrix (det C_i >= 0.05)
    d, _, _, g = pair_geometry(x, np.zeros(3), np.ones(3), (False,) * 3, dim, model.h)
    C = -np.einsum("ija,ijb,j->iab", g, d, model.mass.numpy() / rho)[:, :dim, :dim]
    invertible = np.linalg.det(C) >= model.numerics.min_renorm_det
    err = np.linalg.norm(grad - slope, axis=1) / np.linalg.norm(slope)
    assert invertible.mean() > 0.9
    assert err[invertible].max() < 1e-9
    # elsewhere the raw (unrenormalized) gradient is used: finite, but not exact
    assert np.isfinite(grad).all()
    if dim == 3:  # the box corners have one-octant neighbourhoods
        assert (~invertible).any() and err[~invertible].min() > 1e-6


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_momentum_conserved(precision):
    """Pressure (Eq. 17) and viscous (Eq. 18) forces are pairwise antisymmetric: sum m a = 0 without gravity."""
    dx = 0.01
    x, rng = disordered_box(2, 16, dx, 0.2, seed=5)
    n = len(x)
    v = np.zeros((n, 3))
    v[:, :2] = rng.normal(0, 0.1, (n, 2))
    rho = 1000.0 * (1 + rng.uniform(-0.02, 0.02, n))
    model, *_ = make_model(x, 2, dx, (True, True, False), precision=precision, rho=rho, v=v)
    solver = Solver(model)
    s0 = model.initial_state()
    solver.initialize(s0)
    a = s0.acc.numpy().astype(np.float64)
    m = model.mass.numpy().astype(np.float64)
    total = np.abs((m[:, None] * a).sum(0)).max()
    scale = (m[:, None] * np.abs(a)).sum(0).max()
    assert total <= (1e-12 if precision == "float64" else 2e-6) * scale


def test_float32_agrees_with_float64():
    dx = 0.01
    x, rng = disordered_box(2, 16, dx, 0.2, seed=6)
    n = len(x)
    v = np.zeros((n, 3))
    v[:, :2] = rng.normal(0, 0.1, (n, 2))
    out = {}
    for precision in ("float32", "float64"):
        model, *_ = make_model(x, 2, dx, (True, True, False), precision=precision, v=v)
        solver = Solver(model)
        s0, s1 = model.initial_state(), model.empty_state()
        solver.initialize(s0)
        for _ in range(50):
            solver.step(s0, s1, 2e-4)
            s0, s1 = s1, s0
        out[precision] = s0.v.numpy().astype(np.float64)
    rel = np.linalg.norm(out["float32"] - out["float64"]) / np.linalg.norm(out["float64"])
    assert rel < 1e-4


def test_number_density_mass_eq38():
    """Eq. 38, m_i = rho0 / sum_j W_ij (j = i included), against NumPy on a periodic lattice and a free block."""
    from warpsph.model import kernel_normalization

    dx = 0.01
    for periodic in ((True, True, False), (False, False, False)):
        x, _ = disordered_box(2, 12, dx, 0.0, seed=0)
        model, lower, upper = make_model(x, 2, dx, periodic)
        model = Model(2, model.particles, model.fluid, Numerics(dx=dx, mass="number_density", precision="float64"),
                      model.domain, device=DEVICE)
        d, r, nb, _ = pair_geometry(x, np.array(lower), np.array(upper), periodic, 2, model.h)
        q = np.where(nb, r / model.h, 1.0)
        w = np.where(nb, kernel_normalization(model.h, 2) * (1 - q) ** 4 * (1 + 4 * q), 0.0).sum(1)
        w += kernel_normalization(model.h, 2)  # self contribution W(0)
        np.testing.assert_allclose(model.mass.numpy(), 1000.0 / w, rtol=1e-12)
        if periodic[0]:  # on a full lattice Eq. 38 is within 1 % of rho0 dx^2
            assert np.allclose(model.mass.numpy(), 1000.0 * dx * dx, rtol=0.01)


def test_periodic_box_stays_bounded():
    """Randomly moving fluid in a periodic box at the default adaptive dt: the acoustic modes must not grow
    (the kick-both-together variant of the step blew up here within 0.25 s)."""
    from warpsph.simulation import Simulation

    dx = 0.05
    x, rng = disordered_box(2, 10, dx, 0.0, seed=0)
    v = np.zeros_like(x)
    v[:, :2] = rng.normal(0, 0.1, (len(x), 2))
    model, *_ = make_model(x, 2, dx, (True, True, False), precision="float32", v=v,
                           fluid=Fluid(density=1000.0, sound_speed=25.0, viscosity=1e-3))
    result = Simulation(model, 0.4).run()
    assert result.diagnostics.max_speed < np.linalg.norm(v, axis=1).max()
    assert result.diagnostics.max_density_deviation < 0.01


def test_time_integration_second_order_without_diffusion():
    """A periodic box with a standing acoustic/shear perturbation at fixed dt, dt/2, dt/4 against dt/8:
    positions, velocities and densities converge at second order in dt with delta = 0 (the delta-SPH
    diffusion term is integrated by forward Euler and lowers the observed order to ~1.6-1.8)."""
    from warpsph.geometry import fluid_block

    dx, L, T = 0.02, 0.4, 0.2
    block = fluid_block((0, 0), (L, L), dx, 2)
    x = block.positions
    v = np.zeros_like(x)
    v[:, 0] = 0.05 * np.sin(2 * np.pi * x[:, 1] / L)
    v[:, 1] = 0.05 * np.sin(2 * np.pi * x[:, 0] / L)
    rho = 1000 * (1 + 0.002 * np.cos(2 * np.pi * x[:, 0] / L))
    model = Model(2, Particles(x, block.kind, v, rho), Fluid(sound_speed=5.0, viscosity=1e-3, delta=0.0),
                  Numerics(dx=dx, precision="float64"), Domain((0, 0, 0), (L, L, 0), (True, True, False)),
                  device=DEVICE)

    def run(n):
        solver = Solver(model)
        a, b = model.initial_state(), model.empty_state()
        solver.initialize(a)
        for _ in range(n):
            solver.step(a, b, T / n)
            a, b = b, a
        return np.concatenate([a.x.numpy(), a.v.numpy(), a.rho.numpy()[:, None]], axis=1)

    ref = run(800)
    errors = [np.abs(run(n) - ref).max(axis=0) for n in (100, 200)]
    with np.errstate(divide="ignore", invalid="ignore"):  # z components are zero in 2D
        rates = np.log2(errors[0] / errors[1])
    assert np.all(rates[[0, 1, 3, 4, 6]] > 1.8), rates
