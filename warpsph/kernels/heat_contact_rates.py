"""heat_rates and the contact model's contact_heat_rates in one neighbour loop (issue 11 item 3: fusion).

contact_heat_rates (contact.py) visits the same neighbours as heat_rates (heat_passes.py) in the same order
(the same hash-grid query; its accept filter, the conducting particles of the other kind, is a subset of
heat_rates'), recomputes the same Eq. 29 / Eq. 33 pair term and corrects dtdt and T(t+dt) after heat_rates wrote
them. Here both sums are kept in separate accumulators of one loop and applied in the same two steps,
dtdt = rate_sph + rate_contact and T(t+dt) = (T + dt rate_sph) + dt rate_contact, so the result is bit-identical
to the two passes while the particles in contact (near != 0) loop over their neighbours once instead of twice.
Launch with (Neighbourhood, FluidParams, HeatStep); :func:`make_heat_contact_rates` per operator (cached)."""

import functools

import warp as wp

from . import REAL
from .contact import contact_age, contact_blend, contact_heat, effusivity, in_contact, two_body_conductance
from .heat import conduction_conventional, conduction_corrected, harmonic_conductivity, temperature_rate, \
    temperature_step
from .heat_passes import heat_update_needed
from .kernel_fn import kernel_gradient, wendland_w
from .passes import neighbour_pass
from .types import MAT, VEC, WALL, FluidParams, HeatStep, Neighbourhood


@wp.struct
class HeatContactRatesSum:
    t_i: REAL
    k_i: REAL
    rho_i: REAL
    use_correction: int
    l_i: MAT
    grad_t_i: VEC
    total: REAL  # c_i DT_i/Dt of the SPH operator (heat_rates)
    near: int  # 1: the contact model's correction applies to particle i (contact_heat_rates visits it)
    kind_i: int
    e_i: REAL
    alpha_i: REAL
    tau_i: REAL
    contact_total: REAL  # contact_heat_rates' sum


@wp.func
def fused_accept(acc: HeatContactRatesSum, j: int, p: FluidParams, hs: HeatStep) -> bool:
    return hs.fields.conductivity[j] > REAL(0.0)


@functools.cache
def make_heat_contact_rates(corrected: bool, reuse_pairs: bool = False):
    """heat_rates and contact_heat_rates in one loop for one operator; reuse_pairs: replaying the fluid step's
    recorded neighbours (Neighbourhood.pair_list), as make_heat_kernels."""
    module = f"{__name__}.{'corrected' if corrected else 'conventional'}{'_pairs' if reuse_pairs else ''}"

    def rates_visit(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> bool:
        return heat_update_needed(i, nb, hs)

    def rates_begin(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> HeatContactRatesSum:
        f = hs.fields
        acc = HeatContactRatesSum()
        acc.t_i = f.temperature[i]
        acc.k_i = f.conductivity[i]
        acc.rho_i = f.rho[i]
        if wp.static(corrected):
            if hs.scratch.fallback[i] == 0:
                acc.use_correction = 1
                acc.l_i = hs.scratch.correction[i]
                acc.grad_t_i = hs.scratch.grad_t[i]
        if hs.contact.near[i] != 0:  # contact_heat_rates' visit (fixed particles are out already)
            c_i = f.specific_heat[i]
            acc.near = 1
            acc.kind_i = f.kind[i]
            acc.e_i = effusivity(acc.k_i, acc.rho_i, c_i)
            acc.alpha_i = acc.k_i / (acc.rho_i * c_i)
            acc.tau_i = contact_age(hs.contact.since[i], hs.time)
        return acc

    def rates_pair(acc: HeatContactRatesSum, i: int, j: int, r_ij: VEC, r: REAL, nb: Neighbourhood,
                   p: FluidParams, hs: HeatStep) -> HeatContactRatesSum:
        out = acc
        f = hs.fields
        g = kernel_gradient(r_ij, r, p.h, p.kernel_norm)
        k_j = f.conductivity[j]
        k_ij = harmonic_conductivity(out.k_i, k_j)
        t_ij = out.t_i - f.temperature[j]
        sph = REAL(0.0)
        if out.use_correction != 0:
            sph = conduction_corrected(f.mass[j] / f.rho[j], out.rho_i, k_ij, t_ij, r, r_ij / r, g, out.l_i,
                                       out.grad_t_i)
        else:
            sph = conduction_conventional(f.mass[j], out.rho_i, f.rho[j], k_ij, t_ij, r_ij, g, hs.hp.eps)
        out.total = out.total + sph
        if out.near != 0:
            if f.kind[j] != out.kind_i:  # contact_heat_rates.rates_pair, the same pair term sph
                c = hs.contact
                c_j = f.specific_heat[j]
                alpha = wp.min(out.alpha_i, k_j / (f.rho[j] * c_j))
                tau_j = contact_age(c.since[j], hs.time)
                b = wp.max(contact_blend(alpha, out.tau_i, hs.hp.resolved_length),
                           contact_blend(alpha, tau_j, hs.hp.resolved_length))
                if b > REAL(0.0):
                    model = REAL(0.0)
                    wall = j
                    fluid = i
                    sign = REAL(-1.0)
                    if out.kind_i == WALL:
                        wall = i
                        fluid = j
                        sign = REAL(1.0)
                    if in_contact(r, c.nearest[fluid], hs.hp):
                        g_c = two_body_conductance(out.e_i, effusivity(k_j, f.rho[j], c_j), hs.time - c.since[wall],
                                                   hs.dt)
                        model = sign * contact_heat(g_c, hs.hp.contact_area, c.delta_t[wall], f.temperature[fluid],
                                                    f.temperature[wall], wendland_w(r, p.h, p.kernel_norm),
                                                    c.weight_sum[wall]) / f.mass[i]
                    out.contact_total = out.contact_total + b * (model - sph)
        return out

    def rates_end(acc: HeatContactRatesSum, i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep):
        sc = hs.scratch
        c_i = hs.fields.specific_heat[i]
        rate = temperature_rate(acc.total, c_i)
        t_new = temperature_step(acc.t_i, rate, hs.dt)
        if acc.near != 0:
            rate_c = temperature_rate(acc.contact_total, c_i)
            sc.dtdt[i] = rate + rate_c
            sc.temperature_out[i] = temperature_step(t_new, rate_c, hs.dt)
        else:
            sc.dtdt[i] = rate
            sc.temperature_out[i] = t_new

    funcs = {}
    for fn in (rates_visit, rates_begin, rates_pair, rates_end):
        fn.__module__ = module
        funcs[fn.__name__] = wp.func(fn)
    return neighbour_pass("heat_contact_rates", module, HeatStep, funcs["rates_visit"], funcs["rates_begin"],
                          funcs["rates_pair"], funcs["rates_end"], accept=fused_accept,
                          replay=reuse_pairs)
