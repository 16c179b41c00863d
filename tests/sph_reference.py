"""Brute-force NumPy (float64) reference of one Solver.step for a fluid-only periodic box, written from the
paper's equations independently of the Warp kernels: Eqs. 5, 14, 17-23 and the step of warpsph.solver
(continuity at the mid-step separation, pairs taken from the end-of-step neighbour sets)."""

import numpy as np

from warpsph.model import kernel_normalization


def pair_geometry(x, lower, upper, periodic, dim, h):
    d = x[:, None, :] - x[None, :, :]
    for a in range(dim):
        if periodic[a]:
            L = upper[a] - lower[a]
            d[..., a] -= L * np.round(d[..., a] / L)
    r = np.linalg.norm(d, axis=-1)
    np.fill_diagonal(r, np.inf)
    nb = (r < h) & (r > 0)  # coincident particles are no pair (the passes take 0 < r < h)
    norm = kernel_normalization(h, dim)
    q = np.where(nb, r / h, 1.0)
    dwdr = np.where(nb, -20 * norm * q * (1 - q) ** 3 / h, 0.0)
    rr = np.where(nb, r, 1.0)
    grad = d * (dwdr / rr)[..., None]  # grad_i W_ij
    return d, r, nb, grad


def tait(rho, rho0, c0, gamma):
    return rho0 * c0**2 / gamma * ((rho / rho0) ** gamma - 1)


def step(x, v, rho, m, dt, fluid, h, dim, lower, upper, periodic, gravity, min_det=0.05):
    """x, v, rho at t with zero stored acceleration; returns x(t+dt), v(t+dt), rho(t+dt), a(t+dt)."""
    rho0, c0, gamma, mu, delta = fluid.density, fluid.sound_speed, fluid.gamma, fluid.viscosity, fluid.delta
    xn = x + dt * v
    for a in range(dim):
        if periodic[a]:
            L = upper[a] - lower[a]
            xn[:, a] = lower[a] + np.mod(xn[:, a] - lower[a], L)
    d, r, nb, g = pair_geometry(xn, lower, upper, periodic, dim, h)
    vol = m / rho
    # Eq. 23: C_i^{ab} = -sum_j g^a r_ij^b V_j ; Eq. 22
    C = -np.einsum("ija,ijb,j->iab", g, d, vol)
    if dim == 2:
        C[:, 2, :] = 0
        C[:, :, 2] = 0
        C[:, 2, 2] = 1
    B = np.array([np.linalg.inv(c) if np.linalg.det(c) >= min_det else np.eye(3) for c in C])
    raw = np.einsum("ij,ija,j->ia", rho[None, :] - rho[:, None], g, vol)
    grad_rho = np.einsum("iab,ib->ia", B, raw)
    # Eq. 19 first term with v+, at the mid-step separation r_ij - dt/2 (v_i - v_j)
    u = v[:, None, :] - v[None, :, :]
    d_mid = d - 0.5 * dt * u
    r_mid = np.linalg.norm(d_mid, axis=-1)
    q_mid = np.where(nb, r_mid / h, 1.0)
    norm = kernel_normalization(h, dim)
    dw_mid = np.where(nb & (q_mid < 1), -20 * norm * q_mid * (1 - q_mid) ** 3 / h, 0.0)
    g_mid = d_mid * (dw_mid / np.where(nb, r_mid, 1.0))[..., None]
    rho_star = rho + dt * rho * np.einsum("ija,ija,j->i", u, g_mid, vol)
    p = tait(rho_star, rho0, c0, gamma)
    # Eq. 17
    a = -np.einsum("j,ij,ija->ia", m, p[:, None] / rho_star[:, None] ** 2 + p[None, :] / rho_star[None, :] ** 2, g)
    # Eq. 18
    rdotg = np.einsum("ija,ija->ij", d, g)
    eps = 1e-6 * h * h
    rs = rho_star[:, None] + rho_star[None, :]
    fac = np.where(nb, 4 * m[None, :] * 2 * mu * rdotg / (rs**2 * (np.where(nb, r, 0) ** 2 + eps)), 0)
    a += np.einsum("ij,ija->ia", fac, u)
    a += np.asarray(gravity)[None, :]
    # Eqs. 20-21 with the old density
    r_ji = -d
    psi = (rho[None, :] - rho[:, None]) - 0.5 * np.einsum("ija,ija->ij", grad_rho[:, None, :] + grad_rho[None, :, :], r_ji)
    r2 = np.where(nb, r, 1.0) ** 2
    D = 2 * np.sum(np.where(nb, psi * np.einsum("ija,ija->ij", r_ji, g) / r2 * vol[None, :], 0), axis=1)
    v_new = v + 0.5 * dt * a
    rho_new = rho_star + dt * delta * h * c0 * D
    return xn, v_new, rho_new, a
