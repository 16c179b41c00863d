"""The two heat neighbour passes (Section 3.2), specialized at compile time per operator by
:func:`make_heat_kernels`; launch with (Neighbourhood, FluidParams, HeatStep)."""

import functools

import warp as wp

from . import REAL
from .heat import (conduction_conventional, conduction_corrected, correction_system, harmonic_conductivity,
                   temperature_rate, temperature_step)
from .kernel_fn import gradient_share, kernel_gradient, renormalization_matrix, renormalization_moment, \
    renormalized_gradient
from .passes import neighbour_pass
from .types import MAT, VEC, FluidParams, HeatStep, Neighbourhood


@wp.struct
class HeatMomentsSum:
    t_i: REAL
    k_i: REAL
    do_system: int
    c: MAT  # Eq. 23 moment matrix
    raw: VEC  # Eq. 22 sum for T
    interface: int  # 1: a neighbour of another conductivity
    # Eqs. 31-32 sums (correction_system): Q over q, S over k, T over the symmetric pairs mn
    q0: MAT
    q1: MAT
    q2: MAT
    s0: MAT
    s1: MAT
    s2: MAT
    t_xx: MAT
    t_yy: MAT
    t_zz: MAT
    t_xy: MAT
    t_yz: MAT
    t_xz: MAT


@wp.struct
class HeatRatesSum:
    t_i: REAL
    k_i: REAL
    rho_i: REAL
    use_correction: int
    l_i: MAT
    grad_t_i: VEC
    total: REAL  # c_i DT_i/Dt


@wp.func
def conducting(acc: HeatMomentsSum, j: int, p: FluidParams, hs: HeatStep) -> bool:
    """Heat passes visit the conducting neighbours only (k > 0, fluid and solid alike)."""
    return hs.fields.conductivity[j] > REAL(0.0)


@wp.func
def conducting_rates(acc: HeatRatesSum, j: int, p: FluidParams, hs: HeatStep) -> bool:
    return hs.fields.conductivity[j] > REAL(0.0)


@wp.func
def heat_update_needed(i: int, nb: Neighbourhood, hs: HeatStep) -> bool:
    """Whether particle i's temperature update needs its neighbour sum (heat_rates, heat_contact_rates); if not
    (inactive, not conducting, fixed, or live = 0 from heat_skip, where every pair term would be exactly zero),
    writes the update that sum would give: DT/Dt = 0, T(t+dt) = T(t)."""
    f = hs.fields
    if nb.active[i] == 0 or f.conductivity[i] <= REAL(0.0) or f.fixed[i] != 0 or hs.scratch.live[i] == 0:
        hs.scratch.dtdt[i] = REAL(0.0)
        hs.scratch.temperature_out[i] = f.temperature[i]
        return False
    return True


@functools.cache
def make_heat_kernels(corrected: bool, with_system: bool = True, reuse_pairs: bool = False):
    """The two heat passes specialized at compile time for one operator, so that the conventional one carries
    none of the correction's accumulators; with_system=False gives a first pass that only renews the
    temperature gradient (for particles that do not move, L_i and fallback stay as computed once).
    reuse_pairs: both replay the neighbours the fluid step's moments pass recorded at the same positions
    (Neighbourhood.pair_list; bit-identical to a query). Returns (heat_moments, heat_rates).

    heat_moments: the renormalized temperature gradient <grad_1 T>_i (Eqs. 22-23 applied to T) and, for the
    corrected operator, the system of Eqs. 31-32 for L_i (solved by heat.solve_corrections).
    scratch.fallback[i] = 1 where the correction cannot be used: det C_i < min_renorm_det (too few or one-sided
    neighbours) or a neighbour with another conductivity (a material interface, where T has a kink and Eq. 33
    does not conserve the flux). The system is rebuilt only where scratch.renew[i] != 0 (particles whose
    neighbourhood may have changed); elsewhere system and fallback keep their values.

    heat_rates: DT_i/Dt from Eq. 29 (conventional operator, or where the correction cannot be used) or Eq. 33
    (corrected), and T(t+dt) by explicit Euler. Particles with fixed temperature and non-conducting particles
    (k = 0) keep T, and so do those with scratch.live = 0 (heat_skip: uniform temperature around them, no fluid
    neighbour; their sum would be exactly zero). The first pass skips them too where no L_i system is due."""
    build_system = corrected and with_system
    module = (f"{__name__}.{'corrected' if corrected else 'conventional'}{'' if with_system else '_gradient'}"
              f"{'_pairs' if reuse_pairs else ''}")

    def moments_visit(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> bool:
        if nb.active[i] == 0 or hs.fields.conductivity[i] <= REAL(0.0):
            if wp.static(build_system or not corrected):
                hs.scratch.fallback[i] = 1
            return False
        if hs.scratch.live[i] == 0:  # uniform T around it: grad T is read by nobody this step (heat_skip)
            if wp.static(build_system):
                if hs.scratch.renew[i] == 0:
                    return False
            else:
                if wp.static(not corrected):
                    hs.scratch.fallback[i] = 1
                return False
        return True

    def moments_begin(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> HeatMomentsSum:
        acc = HeatMomentsSum()
        acc.t_i = hs.fields.temperature[i]
        acc.k_i = hs.fields.conductivity[i]
        if wp.static(build_system):
            if hs.scratch.renew[i] != 0:
                acc.do_system = 1
        return acc

    def moments_pair(acc: HeatMomentsSum, i: int, j: int, r_ij: VEC, r: REAL, nb: Neighbourhood, p: FluidParams,
                     hs: HeatStep) -> HeatMomentsSum:
        out = acc
        f = hs.fields
        vol_j = f.mass[j] / f.rho[j]
        g = kernel_gradient(r_ij, r, p.h, p.kernel_norm)
        out.c = out.c + renormalization_moment(g, r_ij, vol_j)
        out.raw = out.raw + gradient_share(g, out.t_i, f.temperature[j], vol_j)
        if wp.static(build_system):
            if out.do_system != 0:
                if wp.abs(f.conductivity[j] - out.k_i) > REAL(1.0e-6) * out.k_i:
                    out.interface = 1
                e = r_ij / r
                rr = wp.outer(r_ij, r_ij) * vol_j
                out.q0 = out.q0 + rr * g[0]
                out.q1 = out.q1 + rr * g[1]
                out.q2 = out.q2 + rr * g[2]
                eg = wp.outer(e, g) * vol_j
                out.s0 = out.s0 + eg * e[0]
                out.s1 = out.s1 + eg * e[1]
                out.s2 = out.s2 + eg * e[2]
                egr = eg * r
                out.t_xx = out.t_xx + egr * (e[0] * e[0])
                out.t_yy = out.t_yy + egr * (e[1] * e[1])
                out.t_zz = out.t_zz + egr * (e[2] * e[2])
                out.t_xy = out.t_xy + egr * (e[0] * e[1])
                out.t_yz = out.t_yz + egr * (e[1] * e[2])
                out.t_xz = out.t_xz + egr * (e[0] * e[2])
        return out

    def moments_end(acc: HeatMomentsSum, i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep):
        sc = hs.scratch
        b_mat = renormalization_matrix(acc.c, p.dim, hs.hp.min_renorm_det)
        sc.grad_t[i] = renormalized_gradient(b_mat, acc.raw)
        if wp.static(build_system):
            if acc.do_system != 0:
                c = acc.c
                cc = c
                if p.dim == 2:
                    cc = MAT(c[0, 0], c[0, 1], REAL(0.0), c[1, 0], c[1, 1], REAL(0.0), REAL(0.0), REAL(0.0), REAL(1.0))
                flag = int(1)
                if wp.determinant(cc) >= hs.hp.min_renorm_det and acc.interface == 0:
                    flag = 0
                    sc.system[i] = correction_system(b_mat, acc.q0, acc.q1, acc.q2, acc.s0, acc.s1, acc.s2, acc.t_xx,
                                                     acc.t_yy, acc.t_zz, acc.t_xy, acc.t_yz, acc.t_xz, p.dim)
                sc.fallback[i] = flag
        if wp.static(not corrected):
            sc.fallback[i] = 1

    def rates_visit(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> bool:
        return heat_update_needed(i, nb, hs)

    def rates_begin(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> HeatRatesSum:
        acc = HeatRatesSum()
        acc.t_i = hs.fields.temperature[i]
        acc.k_i = hs.fields.conductivity[i]
        acc.rho_i = hs.fields.rho[i]
        if wp.static(corrected):
            if hs.scratch.fallback[i] == 0:
                acc.use_correction = 1
                acc.l_i = hs.scratch.correction[i]
                acc.grad_t_i = hs.scratch.grad_t[i]
        return acc

    def rates_pair(acc: HeatRatesSum, i: int, j: int, r_ij: VEC, r: REAL, nb: Neighbourhood, p: FluidParams,
                   hs: HeatStep) -> HeatRatesSum:
        out = acc
        f = hs.fields
        g = kernel_gradient(r_ij, r, p.h, p.kernel_norm)
        k_ij = harmonic_conductivity(out.k_i, f.conductivity[j])
        t_ij = out.t_i - f.temperature[j]
        if out.use_correction != 0:
            out.total = out.total + conduction_corrected(f.mass[j] / f.rho[j], out.rho_i, k_ij, t_ij, r, r_ij / r, g,
                                                         out.l_i, out.grad_t_i)
        else:
            out.total = out.total + conduction_conventional(f.mass[j], out.rho_i, f.rho[j], k_ij, t_ij, r_ij, g,
                                                            hs.hp.eps)
        return out

    def rates_end(acc: HeatRatesSum, i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep):
        rate = temperature_rate(acc.total, hs.fields.specific_heat[i])
        hs.scratch.dtdt[i] = rate
        hs.scratch.temperature_out[i] = temperature_step(acc.t_i, rate, hs.dt)

    funcs = {}
    for fn in (moments_visit, moments_begin, moments_pair, moments_end, rates_visit, rates_begin, rates_pair,
               rates_end):
        fn.__module__ = module
        funcs[fn.__name__] = wp.func(fn)
    heat_moments = neighbour_pass("heat_moments", module, HeatStep, funcs["moments_visit"], funcs["moments_begin"],
                                  funcs["moments_pair"], funcs["moments_end"], accept=conducting,
                                  replay=reuse_pairs)
    heat_rates = neighbour_pass("heat_rates", module, HeatStep, funcs["rates_visit"], funcs["rates_begin"],
                                funcs["rates_pair"], funcs["rates_end"], accept=conducting_rates,
                                replay=reuse_pairs)
    return heat_moments, heat_rates


HEAT_GRADIENT_ONLY = make_heat_kernels(True, with_system=False)[0]
