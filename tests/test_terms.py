"""Pluggable pair terms of the neighbour-pass factory, each alone against NumPy: Monaghan's (1992) artificial
viscosity (Numerics.artificial_viscosity) and Molteni & Colagrossi's (2009) density diffusion
(Numerics.diffusion); their validation; a scene without them compiles none of their code."""

import re
import pathlib

import numpy as np
from conftest import DEVICE
import pytest
import warp as wp

from sph_reference import pair_geometry
from warpsph.model import FLUID, Domain, Fluid, Model, Numerics, Particles
from warpsph.precision import load_kernels
from warpsph.solver import Solver

k = load_kernels("float64")


@wp.kernel
def eval_terms(ri: wp.array(dtype=wp.vec3d), ui: wp.array(dtype=wp.vec3d), rho: wp.array(dtype=wp.vec2d),
               m_j: wp.array(dtype=wp.float64), alpha: wp.float64, c0: wp.float64, h: wp.float64, norm: wp.float64,
               av: wp.array(dtype=wp.vec3d), mc: wp.array(dtype=wp.float64)):
    i = wp.tid()
    r_ij = ri[i]
    g = k.kernel_gradient(r_ij, wp.length(r_ij), h, norm)
    av[i] = k.monaghan_viscosity(alpha, c0, h, m_j[i], rho[i][0], rho[i][1], r_ij, ui[i], g)
    mc[i] = k.molteni_colagrossi_diffusion(rho[i][0], rho[i][1], r_ij, g, m_j[i] / rho[i][1])


def numpy_grad(d, h, norm):
    r = np.linalg.norm(d, axis=-1)
    q = r / h
    return d * (np.where(q < 1, -20 * norm * q * (1 - q) ** 3 / h, 0.0) / r)[..., None]


def numpy_av(alpha, c0, h, m_j, rho_i, rho_j, d, u, g):
    """Monaghan 1992: a_i = -m_j Pi_ij grad_i W, Pi = -alpha c mu / rho_ij, mu = h u.r / (r^2 + 0.01 h^2) if u.r < 0."""
    ur = np.einsum("...a,...a->...", u, d)
    mu = np.where(ur < 0, h * ur / (np.einsum("...a,...a->...", d, d) + 0.01 * h * h), 0.0)
    pi = -alpha * c0 * mu / (0.5 * (rho_i + rho_j))
    return -(m_j * pi)[..., None] * g


def numpy_mc(rho_i, rho_j, d, g, vol_j):
    """Molteni & Colagrossi 2009: psi_ij = 2 (rho_j - rho_i) r_ji / r^2, D share = psi . grad_i W V_j."""
    r2 = np.einsum("...a,...a->...", d, d)
    psi = 2 * (rho_j - rho_i)[..., None] * (-d) / r2[..., None]
    return np.einsum("...a,...a->...", psi, g) * vol_j


def test_pair_terms_match_numpy():
    rng = np.random.default_rng(4)
    n, h, c0, alpha = 400, 0.03, 20.0, 0.07
    norm = 21.0 / (2 * np.pi * h**3)
    d = rng.uniform(-h, h, (n, 3)) * 0.6
    u = rng.normal(0, 0.5, (n, 3))
    rho = 1000 * (1 + rng.uniform(-0.02, 0.02, (n, 2)))
    m_j = rng.uniform(0.9, 1.1, n) * 1e-3
    av = wp.zeros(n, dtype=wp.vec3d, device=DEVICE)
    mc = wp.zeros(n, dtype=wp.float64, device=DEVICE)
    wp.launch(eval_terms, dim=n, inputs=[wp.array(d, dtype=wp.vec3d, device=DEVICE),
                                         wp.array(u, dtype=wp.vec3d, device=DEVICE),
                                         wp.array(rho, dtype=wp.vec2d, device=DEVICE),
                                         wp.array(m_j, dtype=wp.float64, device=DEVICE), alpha, c0, h, norm],
              outputs=[av, mc], device=DEVICE)
    g = numpy_grad(d, h, norm)
    ref_av = numpy_av(alpha, c0, h, m_j, rho[:, 0], rho[:, 1], d, u, g)
    ref_mc = numpy_mc(rho[:, 0], rho[:, 1], d, g, m_j / rho[:, 1])
    approaching = np.einsum("ia,ia->i", u, d) < 0
    assert 0.3 < approaching.mean() < 0.7
    np.testing.assert_allclose(av.numpy(), ref_av, rtol=1e-12, atol=1e-12 * np.abs(ref_av).max())
    assert np.all(av.numpy()[~approaching] == 0)
    np.testing.assert_allclose(mc.numpy(), ref_mc, rtol=1e-12, atol=1e-12 * np.abs(ref_mc).max())


def periodic_box(numerics, fluid, seed=7, n_side=12, dx=0.01):
    rng = np.random.default_rng(seed)
    g = np.meshgrid(*([(np.arange(n_side) + 0.5) * dx] * 2), indexing="ij")
    x = np.zeros((n_side * n_side, 3))
    x[:, 0], x[:, 1] = g[0].ravel(), g[1].ravel()
    x[:, :2] += rng.uniform(-0.2, 0.2, (len(x), 2)) * dx
    v = np.zeros_like(x)
    v[:, :2] = rng.normal(0, 0.3, (len(x), 2))
    rho = 1000.0 * (1 + rng.uniform(-0.01, 0.01, len(x)))
    L = n_side * dx
    lower, upper, periodic = (0.0, 0.0, 0.0), (L, L, 0.0), (True, True, False)
    model = Model(2, Particles(x, np.full(len(x), FLUID), v, rho), fluid, Numerics(dx=dx, precision="float64",
                                                                                  **numerics),
                  Domain(lower, upper, periodic), device=DEVICE)
    return model, x, v, rho, (lower, upper, periodic)


def test_artificial_viscosity_in_the_rates_pass():
    """a(alpha) - a(0) at the initial state (rho* = rho, v+ = v) is the NumPy sum of the Monaghan term."""
    fluid = Fluid(density=1000.0, sound_speed=10.0, viscosity=0.0, delta=0.1)
    alpha = 0.1
    acc = {}
    for a in (0.0, alpha):
        model, x, v, rho, box = periodic_box({"artificial_viscosity": a}, fluid)
        state = model.initial_state()
        Solver(model).initialize(state)
        acc[a] = state.acc.numpy()
    d, r, nb, g = pair_geometry(x, *box[:2], box[2], 2, model.h)
    m = model.mass.numpy()
    pair = numpy_av(alpha, fluid.sound_speed, model.h, m[None, :], rho[:, None], rho[None, :], d,
                    v[:, None, :] - v[None, :, :], g)
    ref = np.where(nb[..., None], pair, 0.0).sum(1)
    diff = acc[alpha] - acc[0.0]
    assert np.abs(ref).max() > 1e-3 * np.abs(acc[0.0]).max()
    np.testing.assert_allclose(diff, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    total = (m[:, None] * diff).sum(0)  # pairwise antisymmetric
    assert np.abs(total).max() < 1e-12 * (m[:, None] * np.abs(diff)).sum(0).max()


def test_molteni_colagrossi_diffusion_in_the_rates_pass():
    """At rest (v = 0: x, rho* unchanged), rho(t+dt) = rho + dt delta h c0 D_i with the NumPy D of Molteni &
    Colagrossi; the default renormalized form gives another D."""
    fluid = Fluid(density=1000.0, sound_speed=10.0, viscosity=0.0, delta=0.1)
    dt = 1e-4
    out = {}
    for diffusion in ("molteni_colagrossi", "renormalized"):
        model, x, v, rho, box = periodic_box({"diffusion": diffusion}, fluid)
        s0 = model.initial_state()
        s0.v.zero_()
        s1 = model.empty_state()
        solver = Solver(model)
        solver.step(s0, s1, dt)
        out[diffusion] = s1.rho.numpy()
    d, r, nb, g = pair_geometry(x, *box[:2], box[2], 2, model.h)
    m = model.mass.numpy()
    share = numpy_mc(rho[:, None], rho[None, :], np.where(nb[..., None], d, 1.0), g, (m / rho)[None, :])
    D = np.where(nb, share, 0.0).sum(1)
    ref = rho + dt * fluid.delta * model.h * fluid.sound_speed * D
    np.testing.assert_allclose(out["molteni_colagrossi"], ref, rtol=1e-13, atol=0)
    assert np.abs(out["renormalized"] - out["molteni_colagrossi"]).max() > 1e-9 * np.abs(ref - rho).max()


@pytest.mark.parametrize("field, value", [("artificial_viscosity", -0.1), ("artificial_viscosity", float("nan")),
                                          ("diffusion", "antuono")])
def test_numerics_validation_names_the_field(field, value):
    with pytest.raises(ValueError, match=f"Numerics.{field}"):
        Numerics(dx=0.01, **{field: value})


def _generated_sources(kernel):
    """The generated C++/CUDA sources of a kernel's Warp module in the kernel cache."""
    name = kernel.module.name
    pattern = re.compile(re.escape(f"wp_{name}_") + r"[0-9a-f]{7}")
    root = pathlib.Path(wp.config.kernel_cache_dir)
    return [f for d in root.iterdir() if pattern.fullmatch(d.name) for f in d.iterdir()
            if f.suffix in (".cpp", ".cu")]


def test_default_scene_compiles_no_extra_term():
    """The default passes (renormalized diffusion, no artificial viscosity) contain neither new term; the
    specialized ones do (wp.static branches of fluid.fluid_passes)."""
    rates = []
    for numerics in ({}, {"artificial_viscosity": 0.1, "diffusion": "molteni_colagrossi"}):
        model, *_ = periodic_box(numerics, Fluid(density=1000.0, sound_speed=10.0))
        solver = Solver(model)
        solver.initialize(model.initial_state())
        rates.append(solver._rates)  # the variant this solver compiled (with or without pair lists)
    default, special = (_generated_sources(kernel) for kernel in rates)
    assert default and special
    for f in default:
        text = f.read_text()
        assert "rates_pair" in text and "monaghan_viscosity" not in text and "molteni_colagrossi" not in text
    assert all("monaghan_viscosity" in f.read_text() and "molteni_colagrossi" in f.read_text() for f in special)
