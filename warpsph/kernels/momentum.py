"""Momentum equation (Eq. 14): the pair terms of the pressure gradient (Eq. 17, and its clamped fluid-wall
form), the viscous term (Eq. 18), Monaghan's artificial viscosity (optional), the sum with the body force and
the half kicks of the velocity."""

import warp as wp

from . import REAL
from .types import VEC, FluidParams


@wp.func
def pressure_acceleration(m_j: REAL, p_i: REAL, rho_i: REAL, p_j: REAL, rho_j: REAL, grad_w: VEC) -> VEC:
    """Eq. 17, Park & Zohdi 2019 (Monaghan 1994): -m_j (p_i / rho_i^2 + p_j / rho_j^2) grad_i W_ij."""
    return grad_w * (-m_j * (p_i / (rho_i * rho_i) + p_j / (rho_j * rho_j)))


@wp.func
def wall_pressure_acceleration(m_w: REAL, p_i: REAL, rho_i: REAL, p_w: REAL, rho_w: REAL, p_b: REAL,
                               grad_w: VEC) -> VEC:
    """Eq. 17, Park & Zohdi 2019, for a fluid-wall pair with the Adami et al. (2012) wall pressure p_w, clamped so
    that the wall pulls the fluid particle no harder than a floor pressure p_b allows: the pair's p_i / rho_i^2 +
    p_w / rho_w^2 is kept at or above its value at p_b (the background pressure: the wall never pulls; or below
    it by a capillary tension limit, Numerics.wall_tension_limit). Clamping p_w alone is not enough: a lone fluid particle (a droplet's
    fast fringe skimming the wall) whose continuity density fell below rho0 has p_i < 0, was drawn to the wall
    particles, bounced with a growing amplitude and went through the wall (measured: cases/droplet_impact 2D
    default, 2 of 201 particles, z oscillating 0.06-1.44 dx at |v_z| up to 190 m/s before crossing)."""
    term = p_i / (rho_i * rho_i) + p_w / (rho_w * rho_w)
    floor = p_b / (rho_i * rho_i) + p_b / (rho_w * rho_w)
    return grad_w * (-m_w * wp.max(term, floor))


@wp.func
def viscous_acceleration(
    m_j: REAL, mu_i: REAL, mu_j: REAL, rho_i: REAL, rho_j: REAL, r_ij: VEC, grad_w: VEC, u_ij: VEC, eps: REAL
) -> VEC:
    """Eq. 18, Park & Zohdi 2019 (Shao & Lo 2003):
    4 m_j (mu_i + mu_j) (r_ij . grad W) / ((rho_i + rho_j)^2 (r^2 + eps)) u_ij."""
    rho_sum = rho_i + rho_j
    factor = REAL(4.0) * m_j * (mu_i + mu_j) * wp.dot(r_ij, grad_w) / (rho_sum * rho_sum * (wp.dot(r_ij, r_ij) + eps))
    return u_ij * factor


@wp.func
def monaghan_viscosity(alpha: REAL, c0: REAL, h: REAL, m_j: REAL, rho_i: REAL, rho_j: REAL, r_ij: VEC, u_ij: VEC,
                       grad_w: VEC) -> VEC:
    """Artificial viscosity (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30, 543, Eq. 4.2 with beta = 0), not
    in the paper: -m_j Pi_ij grad_i W_ij with Pi_ij = -alpha c0 mu_ij / rho_ij, rho_ij = (rho_i + rho_j) / 2,
    mu_ij = h u_ij . r_ij / (r^2 + 0.01 h^2) for approaching pairs (u_ij . r_ij < 0), 0 otherwise.

    h here is the engine's kernel support radius (h = smoothing_ratio dx), not a smoothing length: written with
    the smoothing length h_s = h / 2 of a Wendland kernel of support 2 h_s, mu_ij is twice Monaghan's, so alpha
    here dissipates like 2 alpha with h_s (away from the r -> 0 guard, which is 0.04 h_s^2); a published alpha_s
    for h_s maps to alpha = alpha_s / 2. c0 is the numerical sound speed (weakly compressible: c ~ c0).
    Pairwise antisymmetric (momentum-conserving)."""
    ur = wp.dot(u_ij, r_ij)
    if ur >= REAL(0.0):
        return VEC(REAL(0.0), REAL(0.0), REAL(0.0))
    mu = h * ur / (wp.dot(r_ij, r_ij) + h * h / REAL(100.0))  # not REAL(0.01): a float32 literal in warp 1.5
    pi_ij = -alpha * c0 * mu / (REAL(0.5) * (rho_i + rho_j))
    return grad_w * (-m_j * pi_ij)


@wp.func
def momentum_rate(pair_sum: VEC, p: FluidParams) -> VEC:
    """Eq. 14, Park & Zohdi 2019: Du_i/Dt = -<grad p / rho>_i + <mu / rho lap u>_i + g, the pair terms summed
    (pressure, viscosity, surface tension, adhesion, artificial viscosity) plus the body force."""
    return pair_sum + p.gravity


@wp.func
def half_kick(v: VEC, acc: VEC, dt: REAL) -> VEC:
    """Half kick of the velocity-Verlet step (Section 4, warpsph.solver): v + dt/2 a. Opening kick
    v+ = v(t) + dt/2 a(t) (integrate.kick_drift), closing kick v(t+dt) = v+ + dt/2 a(t+dt) (the rates pass)."""
    return v + acc * (dt * REAL(0.5))
