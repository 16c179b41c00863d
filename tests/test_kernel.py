"""Wendland quintic kernel: values against NumPy, normalization in 2D and 3D, compact support, gradient
antisymmetry."""

import math

import numpy as np
from conftest import DEVICE
import pytest
import warp as wp

from warpsph.model import kernel_normalization
from warpsph.precision import load_kernels

k = load_kernels("float64")


@wp.kernel
def eval_kernel(r: wp.array(dtype=wp.float64), h: wp.float64, norm: wp.float64,
                w: wp.array(dtype=wp.float64), dw: wp.array(dtype=wp.float64)):
    i = wp.tid()
    w[i] = k.wendland_w(r[i], h, norm)
    dw[i] = k.wendland_dwdr(r[i], h, norm)


@wp.kernel
def eval_gradient(xi: wp.array(dtype=wp.vec3d), xj: wp.array(dtype=wp.vec3d), h: wp.float64, norm: wp.float64,
                  g_ij: wp.array(dtype=wp.vec3d), g_ji: wp.array(dtype=wp.vec3d)):
    i = wp.tid()
    r_ij = xi[i] - xj[i]
    g_ij[i] = k.kernel_gradient(r_ij, wp.length(r_ij), h, norm)
    g_ji[i] = k.kernel_gradient(-r_ij, wp.length(r_ij), h, norm)


def wendland(r, h, norm):
    q = r / h
    return np.where(q < 1, norm * (1 - q) ** 4 * (1 + 4 * q), 0.0)


def run_kernel(r, h, dim):
    norm = kernel_normalization(h, dim)
    r_wp = wp.array(r, dtype=wp.float64, device=DEVICE)
    w = wp.zeros(len(r), dtype=wp.float64, device=DEVICE)
    dw = wp.zeros(len(r), dtype=wp.float64, device=DEVICE)
    wp.launch(eval_kernel, dim=len(r), inputs=[r_wp, h, norm], outputs=[w, dw], device=DEVICE)
    return w.numpy(), dw.numpy(), norm


@pytest.mark.parametrize("dim", [2, 3])
def test_values_normalization_and_support(dim):
    h = 0.3
    r = np.linspace(0.0, 1.2 * h, 200001)
    w, dw, norm = run_kernel(r, h, dim)
    np.testing.assert_allclose(w, wendland(r, h, norm), rtol=1e-13, atol=1e-12)
    # derivative against a central difference of the NumPy formula
    eps = 1e-7
    fd = (wendland(r + eps, h, norm) - wendland(r - eps, h, norm)) / (2 * eps)
    inside = (r > eps) & (r < h - eps)
    np.testing.assert_allclose(dw[inside], fd[inside], rtol=1e-5, atol=1e-6 * norm / h)
    assert np.all(w[r >= h] == 0) and np.all(dw[r >= h] == 0)
    assert np.all(dw <= 0)
    # integral over the plane / space: 2 pi r W dr (2D), 4 pi r^2 W dr (3D)
    shell = 2 * math.pi * r if dim == 2 else 4 * math.pi * r**2
    integral = np.trapezoid(shell * w, r) if hasattr(np, "trapezoid") else np.trapz(shell * w, r)
    assert abs(integral - 1.0) < 1e-8


@pytest.mark.parametrize("dim", [2, 3])
def test_lattice_sum_is_one(dim):
    """Discrete normalization sum_j W_ij dx^d on a lattice at h = 3 dx."""
    dx, h = 0.1, 0.3
    n = np.arange(-4, 5)
    grids = np.meshgrid(*([n] * dim), indexing="ij")
    r = dx * np.sqrt(sum(g.astype(float) ** 2 for g in grids)).ravel()
    w, _, _ = run_kernel(r, h, dim)
    assert abs(w.sum() * dx**dim - 1.0) < 0.01


def test_gradient_antisymmetric():
    rng = np.random.default_rng(1)
    xi = rng.uniform(-0.2, 0.2, (500, 3))
    xj = rng.uniform(-0.2, 0.2, (500, 3))
    h = 0.3
    norm = kernel_normalization(h, 3)
    arrs = [wp.array(a, dtype=wp.vec3d, device=DEVICE) for a in (xi, xj)]
    g_ij = wp.zeros(500, dtype=wp.vec3d, device=DEVICE)
    g_ji = wp.zeros(500, dtype=wp.vec3d, device=DEVICE)
    wp.launch(eval_gradient, dim=500, inputs=[*arrs, h, norm], outputs=[g_ij, g_ji], device=DEVICE)
    np.testing.assert_allclose(g_ij.numpy(), -g_ji.numpy(), rtol=0, atol=1e-12)
    # the gradient points from i towards j (W decreases with r)
    d = xi - xj
    inside = np.linalg.norm(d, axis=1) < h
    assert np.all(np.sum(g_ij.numpy()[inside] * d[inside], axis=1) <= 0)
