"""Heat conduction operators (Section 3.2): the pair terms of Eq. 29 (Cleary 1998) and Eq. 33 (corrected), the
6 x 6 system of Eqs. 31-32 for the correction tensor L_i and its pivoted solve, and the per-particle heat
kernels (L_i solve, renewal flags, temperature monitor). The neighbour passes are in heat_passes.py."""

import warp as wp

from . import REAL
from .types import FLUID, MAT, MAT66, VEC, VEC6


@wp.func
def harmonic_conductivity(k_i: REAL, k_j: REAL) -> REAL:
    """k_i k_j / (k_i + k_j) of Eqs. 29 and 33 (half the harmonic mean)."""
    return k_i * k_j / (k_i + k_j)


@wp.func
def conduction_conventional(m_j: REAL, rho_i: REAL, rho_j: REAL, k_ij: REAL, t_ij: REAL, r_ij: VEC, grad_w: VEC,
                            eps: REAL) -> REAL:
    """Eq. 29, Park & Zohdi 2019 (Cleary 1998): one neighbour's share of c_i DT_i/Dt,
    4 m_j / (rho_i rho_j) k_ij (T_i - T_j) (r_ij . grad W) / (r^2 + eps)."""
    return REAL(4.0) * m_j / (rho_i * rho_j) * k_ij * t_ij * wp.dot(r_ij, grad_w) / (wp.dot(r_ij, r_ij) + eps)


@wp.func
def conduction_corrected(vol_j: REAL, rho_i: REAL, k_ij: REAL, t_ij: REAL, r: REAL, e_ij: VEC, grad_w: VEC,
                         correction: MAT, grad_t_i: VEC) -> REAL:
    """Eq. 33, Park & Zohdi 2019: one neighbour's share of c_i DT_i/Dt,
    4 / rho_i k_ij (L_i : e_ij (x) grad W) ((T_i - T_j) / r - e_ij . <grad T>_i) V_j."""
    return REAL(4.0) / rho_i * k_ij * wp.dot(e_ij, correction * grad_w) * (t_ij / r - wp.dot(e_ij, grad_t_i)) * vol_j


@wp.func
def temperature_rate(heat_sum: REAL, c_i: REAL) -> REAL:
    """Eq. 28, Park & Zohdi 2019: DT_i/Dt = (sum over neighbours of the Eq. 29 or Eq. 33 terms) / c_i."""
    return heat_sum / c_i


@wp.func
def temperature_step(t_i: REAL, rate: REAL, dt: REAL) -> REAL:
    """Explicit Euler in time (Section 4 step (iii)): T(t+dt) = T + dt DT/Dt (dt is O(h^2), so the error stays
    O(h^2))."""
    return t_i + dt * rate


@wp.func
def solve6(a: MAT66, b: VEC6, min_pivot_ratio: REAL) -> VEC6:
    """Gaussian elimination with partial pivoting of a x = b (6 x 6), written without component writes
    (rows swapped and updated by outer products; no matrix-matrix product). Returns x, or a vector whose first entry
    is 1e30 when the smallest pivot is below min_pivot_ratio times the largest (singular or ill-conditioned)."""
    eye = wp.identity(n=6, dtype=REAL)
    m = MAT66(a)
    rhs = VEC6(b)
    below = VEC6(REAL(1.0), REAL(1.0), REAL(1.0), REAL(1.0), REAL(1.0), REAL(1.0))
    big = REAL(0.0)
    small = REAL(1.0e30)
    for k in range(6):
        e_k = eye[k]
        below = below - e_k
        # pivot: the largest |m[i, k]| for i >= k
        piv = int(k)
        best = REAL(wp.abs(m[k, k]))
        for i in range(k + 1, 6):
            if wp.abs(m[i, k]) > best:
                best = wp.abs(m[i, k])
                piv = i
        e_p = eye[piv]
        if piv != k:
            # rows k and piv swapped by outer products of unit vectors: exact in any precision. (A permutation
            # matrix times m would be a matrix-matrix product, which warp < 1.6 evaluates with fmaf, i.e. in
            # float32 also for float64 matrices: NVIDIA/warp#489.)
            row_k = m[k]
            row_p = m[piv]
            m = m - wp.outer(e_k, row_k) - wp.outer(e_p, row_p) + wp.outer(e_k, row_p) + wp.outer(e_p, row_k)
            rhs_k = rhs[k]
            rhs_p = rhs[piv]
            rhs = rhs - e_k * rhs_k - e_p * rhs_p + e_k * rhs_p + e_p * rhs_k
        pivot = m[k, k]
        big = wp.max(big, wp.abs(pivot))
        small = wp.min(small, wp.abs(pivot))
        if pivot != REAL(0.0):
            factors = wp.cw_mul(m * e_k, below) / pivot
            m = m - wp.outer(factors, m[k])
            rhs = rhs - factors * rhs[k]
    x = VEC6()
    if small <= min_pivot_ratio * big:
        return VEC6(REAL(1.0e30), REAL(0.0), REAL(0.0), REAL(0.0), REAL(0.0), REAL(0.0))
    for kk in range(6):
        k = 5 - kk
        x = x + eye[k] * ((rhs[k] - wp.dot(m[k], x)) / m[k, k])
    return x


@wp.func
def correction_system(
    b_mat: MAT, q0: MAT, q1: MAT, q2: MAT, s0: MAT, s1: MAT, s2: MAT,
    t_xx: MAT, t_yy: MAT, t_zz: MAT, t_xy: MAT, t_yz: MAT, t_xz: MAT, dim: int
) -> MAT66:
    """The linear system of Eqs. 31-32 (as restated in NOTES.md) for the symmetric correction tensor L_i:
    A^{kmn} = B^{kq} Q^{qmn}, M^{op,mn} = A^{kmn} S^{opk} + T^{op,mn}, sum_op L^{op} M^{op,mn} = -delta^{mn}
    for the symmetric pairs mn (rows) and unknowns op, both in the order xx, yy, zz, xy, yz, xz; in 2D the
    z rows are identity. Q^{qmn} = sum r^m r^n g^q V (q0..q2 over q), S^{opk} = sum e^o g^p e^k V (s0..s2
    over k), T^{op,mn} = sum e^o g^p r e^m e^n V (one matrix over op per pair mn)."""
    a0 = q0 * b_mat[0, 0] + q1 * b_mat[0, 1] + q2 * b_mat[0, 2]
    a1 = q0 * b_mat[1, 0] + q1 * b_mat[1, 1] + q2 * b_mat[1, 2]
    a2 = q0 * b_mat[2, 0] + q1 * b_mat[2, 1] + q2 * b_mat[2, 2]
    system = MAT66()
    eye = wp.identity(n=6, dtype=REAL)
    for row in range(6):
        m = 0
        n = 0
        tm = t_xx
        if row == 1:
            m = 1
            n = 1
            tm = t_yy
        elif row == 2:
            m = 2
            n = 2
            tm = t_zz
        elif row == 3:
            m = 0
            n = 1
            tm = t_xy
        elif row == 4:
            m = 1
            n = 2
            tm = t_yz
        elif row == 5:
            m = 0
            n = 2
            tm = t_xz
        mm = s0 * a0[m, n] + s1 * a1[m, n] + s2 * a2[m, n] + tm  # M^{op,(mn)} over op
        coeff = VEC6(mm[0, 0], mm[1, 1], mm[2, 2], mm[0, 1] + mm[1, 0], mm[1, 2] + mm[2, 1], mm[0, 2] + mm[2, 0])
        if dim == 2 and (row == 2 or row == 4 or row == 5):
            coeff = eye[row]
        system = system + wp.outer(eye[row], coeff)
    return system


@wp.kernel(enable_backward=False)
def solve_corrections(system: wp.array(dtype=MAT66), dim: int, min_pivot_ratio: REAL,
                      renew: wp.array(dtype=wp.int32),
                      correction: wp.array(dtype=MAT), fallback: wp.array(dtype=wp.int32)):
    """L_i from its 6 x 6 system (solve6, partial pivoting) for every particle whose system was rebuilt
    (renew != 0) and has one; where the system is singular or ill-conditioned the particle falls back to
    Eq. 29."""
    i = wp.tid()
    if renew[i] == 0 or fallback[i] != 0:
        return
    rhs = VEC6(REAL(-1.0), REAL(-1.0), REAL(-1.0), REAL(0.0), REAL(0.0), REAL(0.0))
    if dim == 2:
        rhs = VEC6(REAL(-1.0), REAL(-1.0), REAL(0.0), REAL(0.0), REAL(0.0), REAL(0.0))
    sol = solve6(system[i], rhs, min_pivot_ratio)
    if sol[0] > REAL(1.0e29):
        fallback[i] = 1
    else:
        correction[i] = MAT(sol[0], sol[3], sol[5], sol[3], sol[1], sol[4], sol[5], sol[4], sol[2])


@wp.kernel(enable_backward=False)
def correction_renewal(kind: wp.array(dtype=wp.int32), wall_seen: wp.array(dtype=wp.int32),
                       seen_before: wp.array(dtype=wp.int32), renew: wp.array(dtype=wp.int32)):
    """Which L_i to rebuild in a scene with moving fluid: every fluid particle, and the wall/solid particles
    that have a fluid neighbour now (wall_seen, set by the fluid's second pass) or had one at the last rebuild
    (so that their L_i forgets the fluid that left). Static solid far from the fluid keeps its L_i."""
    i = wp.tid()
    if kind[i] == FLUID:
        renew[i] = 1
        return
    seen = wall_seen[i]
    renew[i] = wp.max(seen, seen_before[i])
    seen_before[i] = seen


@wp.kernel(enable_backward=False)
def monitor_temperature(temperature: wp.array(dtype=REAL), active: wp.array(dtype=wp.int32),
                        out: wp.array(dtype=float)):
    """Over the active particles: out[0] = number of non-finite temperatures, out[1] = max T, out[2] = max (-T)
    (the caller sets out to [0, -inf, -inf] first)."""
    i = wp.tid()
    if active[i] != 0:
        t = float(temperature[i])
        if wp.isnan(t) or wp.isinf(t):
            wp.atomic_add(out, 0, 1.0)
        else:
            wp.atomic_max(out, 1, t)
            wp.atomic_max(out, 2, -t)
