"""The two neighbour passes of the fluid step (warpsph.solver), made by passes.neighbour_pass from the terms a
scene needs: :func:`fluid_passes` (cached) returns (moments, rates) for one choice of density diffusion and
artificial viscosity; a term the scene does not use is not compiled (wp.static).

* moments (first pass, at x(t+dt) with v+ and rho(t)): fluid particle: <grad rho>_i (Eqs. 22-23, renormalized
  diffusion only) and rho* = rho + dt (Eq. 19 first term at the mid-step separation), walls counting with their
  initial volume and own velocity; wall particle: the Adami et al. (2012) extrapolation (walls.py). Wall
  particles no fluid particle saw in the previous step's second pass (wall_seen = 0) are skipped: their values
  are never read. fields.pressure holds Eq. 5 of rho, scratch.pressure_star receives Eq. 5 of rho*.
* rates (second pass): Eq. 14 at p(rho*) (Eqs. 17, 18, surface tension Eq. 10 for fluid pairs when
  p.surface_tension > 0, adhesion for fluid-wall pairs when p.adhesion > 0, optional artificial viscosity), the
  density diffusion D_i (Eqs. 20-21 or Molteni & Colagrossi) at the old density, and the closing half kick.
  Walls contribute their extrapolated pressure and density with their initial volume (m_w = rho_w V_w) and
  their ghost velocity; each wall particle seen is marked in wall_seen (zeroed before this pass). With
  p.record_wall_force, -m_i times the pressure, viscous, artificial-viscous and adhesion acceleration a wall
  particle gives fluid particle i is summed into out.wall_force (zeroed before): equal and opposite by
  construction. out.fluid_neighbours: active fluid particles within h (the monitor's spray test).
"""

import functools

import warp as wp

from . import REAL
from .continuity import (continuity_rate, density_closing, density_diffusion, density_predictor,
                         midstep_kernel_gradient, molteni_colagrossi_diffusion)
from .eos import tait_pressure
from .kernel_fn import (gradient_share, kernel_gradient, renormalization_matrix, renormalization_moment,
                        renormalized_gradient)
from .momentum import (half_kick, momentum_rate, monaghan_viscosity, pressure_acceleration, viscous_acceleration,
                       wall_pressure_acceleration)
from .passes import neighbour_pass
from .surface_tension import adhesion_acceleration, surface_tension_acceleration
from .types import FLUID, MAT, VEC, FluidParams, FluidStep, Neighbourhood
from .walls import WallSums, wall_core_acceleration, wall_extrapolation, wall_sums_add

DIFFUSION = ("renormalized", "molteni_colagrossi")


@wp.struct
class MomentsSum:
    is_fluid: int
    v_i: VEC
    rho_i: REAL
    c: MAT  # Eq. 23 moment matrix C_i
    raw_grad: VEC  # Eq. 22 sum before B_i
    div_rate: REAL  # Eq. 19 first term
    wall: WallSums  # wall particle i: the Adami et al. sums


@wp.struct
class RatesSum:
    v_i: VEC
    rho_i: REAL  # rho(t), for the diffusion
    rho_si: REAL  # rho*
    p_i: REAL  # p(rho*)
    grad_rho_i: VEC
    m_i: REAL
    a: VEC  # sum of the pair accelerations
    diffusion: REAL  # D_i
    n_fluid: int


def _func(fn, module):
    fn.__module__ = module
    return wp.func(fn)


@functools.cache
def fluid_passes(diffusion: str = "renormalized", artificial_viscosity: bool = False, reuse_pairs: bool = False):
    """(moments, rates) kernels for one density diffusion (DIFFUSION) and with or without Monaghan's artificial
    viscosity; launch with (Neighbourhood, FluidParams, FluidStep). reuse_pairs: the moments pass records each
    fluid particle's neighbours in Neighbourhood.pair_list and the rates pass replays them instead of a second
    grid query (both passes sum over the fluid particles' same neighbours at x(t + dt): bit-identical)."""
    if diffusion not in DIFFUSION:
        raise ValueError(f"diffusion must be one of {DIFFUSION}, got {diffusion!r}")
    renormalized = diffusion == "renormalized"
    module = f"{__name__}.{diffusion}{'_av' if artificial_viscosity else ''}{'_pairs' if reuse_pairs else ''}"

    def moments_visit(i: int, nb: Neighbourhood, p: FluidParams, st: FluidStep) -> bool:
        if nb.active[i] == 0:
            return False
        if st.fields.kind[i] != FLUID:
            st.scratch.rho_star[i] = st.fields.rho[i]
            if st.scratch.wall_seen[i] == 0:
                return False
        return True

    def moments_sides(i: int, nb: Neighbourhood, p: FluidParams, st: FluidStep) -> int:
        if st.fields.kind[i] != FLUID:  # a wall particle's extrapolation sums over fluid neighbours only
            return 1
        return 3

    def moments_begin(i: int, nb: Neighbourhood, p: FluidParams, st: FluidStep) -> MomentsSum:
        acc = MomentsSum()
        if st.fields.kind[i] == FLUID:
            acc.is_fluid = 1
        acc.v_i = st.fields.v[i]
        acc.rho_i = st.fields.rho[i]
        return acc

    def moments_pair(acc: MomentsSum, i: int, j: int, r_ij: VEC, r: REAL, nb: Neighbourhood, p: FluidParams,
                     st: FluidStep) -> MomentsSum:
        out = acc
        f = st.fields
        j_fluid = f.kind[j] == FLUID
        if out.is_fluid != 0:
            u_ij = out.v_i - f.v[j]
            grad_mid = midstep_kernel_gradient(r_ij, u_ij, st.dt, p)
            rho_j = f.rho[j]
            vol_j = f.mass[j] / rho_j  # walls: their initial volume
            if wp.static(renormalized):
                if j_fluid:
                    grad_w = kernel_gradient(r_ij, r, p.h, p.kernel_norm)
                    out.c = out.c + renormalization_moment(grad_w, r_ij, vol_j)
                    out.raw_grad = out.raw_grad + gradient_share(grad_w, out.rho_i, rho_j, vol_j)
            out.div_rate = out.div_rate + continuity_rate(out.rho_i, u_ij, grad_mid, vol_j)
        elif j_fluid:
            out.wall = wall_sums_add(out.wall, r, r_ij, f.pressure[j], f.rho[j], f.v[j], p)
        return out

    def moments_end(acc: MomentsSum, i: int, nb: Neighbourhood, p: FluidParams, st: FluidStep):
        sc = st.scratch
        if acc.is_fluid != 0:
            if wp.static(renormalized):
                sc.grad_rho[i] = renormalized_gradient(renormalization_matrix(acc.c, p.dim, p.min_renorm_det),
                                                       acc.raw_grad)
            rs = density_predictor(acc.rho_i, acc.div_rate, st.dt)
            sc.rho_star[i] = rs
            sc.pressure_star[i] = tait_pressure(rs, p)
        else:
            wall = wall_extrapolation(acc.wall, acc.v_i, p)
            sc.wall_pressure[i] = wall.pressure
            sc.wall_rho[i] = wall.rho
            sc.wall_velocity[i] = wall.velocity

    def rates_visit(i: int, nb: Neighbourhood, p: FluidParams, st: FluidStep) -> bool:
        if nb.active[i] == 0 or st.fields.kind[i] != FLUID:
            o = st.out
            o.fluid_neighbours[i] = 0
            o.acc[i] = VEC()
            o.v[i] = st.fields.v[i]
            o.rho[i] = st.scratch.rho_star[i]
            o.pressure[i] = st.fields.pressure[i]
            return False
        return True

    def rates_begin(i: int, nb: Neighbourhood, p: FluidParams, st: FluidStep) -> RatesSum:
        acc = RatesSum()
        acc.v_i = st.fields.v[i]
        acc.rho_i = st.fields.rho[i]
        acc.rho_si = st.scratch.rho_star[i]
        acc.p_i = st.scratch.pressure_star[i]
        if wp.static(renormalized):
            acc.grad_rho_i = st.scratch.grad_rho[i]
        acc.m_i = st.fields.mass[i]
        return acc

    def rates_pair(acc: RatesSum, i: int, j: int, r_ij: VEC, r: REAL, nb: Neighbourhood, p: FluidParams,
                   st: FluidStep) -> RatesSum:
        out = acc
        f = st.fields
        sc = st.scratch
        grad_w = kernel_gradient(r_ij, r, p.h, p.kernel_norm)
        m_j = f.mass[j]
        rho_j = REAL(0.0)
        p_j = REAL(0.0)
        u_ij = VEC()
        j_fluid = f.kind[j] == FLUID
        if j_fluid:
            out.n_fluid = out.n_fluid + 1
            rho_j = sc.rho_star[j]
            p_j = sc.pressure_star[j]
            u_ij = out.v_i - f.v[j]
            if p.delta > REAL(0.0):
                if wp.static(renormalized):
                    out.diffusion = out.diffusion + density_diffusion(out.rho_i, f.rho[j], out.grad_rho_i,
                                                                      sc.grad_rho[j], r_ij, grad_w, m_j / f.rho[j])
                else:
                    out.diffusion = out.diffusion + molteni_colagrossi_diffusion(out.rho_i, f.rho[j], r_ij, grad_w,
                                                                                 m_j / f.rho[j])
            if p.surface_tension > REAL(0.0):
                out.a = out.a + surface_tension_acceleration(p.surface_tension, out.m_i, m_j, r_ij, r, p.h,
                                                             p.cohesion_offset)
        else:
            if sc.wall_seen[j] == 0:  # a store only on the first sight: threads sharing the pass read, not write
                sc.wall_seen[j] = 1
            rho_j = sc.wall_rho[j]
            m_j = rho_j * f.mass[j] / f.rho[j]  # walls keep their initial volume
            p_j = sc.wall_pressure[j]
            u_ij = out.v_i - sc.wall_velocity[j]
        a_pair = VEC()
        if j_fluid or p.clamp_wall_pressure == 0:
            a_pair = pressure_acceleration(m_j, out.p_i, out.rho_si, p_j, rho_j, grad_w)
        else:
            a_pair = wall_pressure_acceleration(m_j, out.p_i, out.rho_si, p_j, rho_j, p.wall_pressure_floor, grad_w)
        if p.viscosity > REAL(0.0):
            a_pair = a_pair + viscous_acceleration(m_j, p.viscosity, p.viscosity, out.rho_si, rho_j, r_ij, grad_w,
                                                   u_ij, p.viscosity_eps)
        if wp.static(artificial_viscosity):
            a_pair = a_pair + monaghan_viscosity(p.artificial_viscosity, p.c0, p.h, m_j, out.rho_si, rho_j, r_ij,
                                                 u_ij, grad_w)
        if not j_fluid and p.adhesion > REAL(0.0):
            a_pair = a_pair + adhesion_acceleration(p.adhesion, out.m_i, p.rho0 * f.mass[j] / f.rho[j], r_ij, r, p.h,
                                                    p.cohesion_offset)
        if not j_fluid and p.wall_core_strength > REAL(0.0):
            a_pair = a_pair + wall_core_acceleration(p.wall_core_strength, p.wall_core_radius, r_ij, r)
        out.a = out.a + a_pair
        if not j_fluid and p.record_wall_force != 0:
            wp.atomic_add(st.out.wall_force, j, a_pair * (-out.m_i))
        return out

    def rates_end(acc: RatesSum, i: int, nb: Neighbourhood, p: FluidParams, st: FluidStep):
        o = st.out
        a = momentum_rate(acc.a, p)
        o.acc[i] = a
        o.fluid_neighbours[i] = acc.n_fluid
        o.v[i] = half_kick(acc.v_i, a, st.dt)  # the closing kick
        rho_new = density_closing(acc.rho_si, acc.diffusion, st.dt, p)
        o.rho[i] = rho_new
        o.pressure[i] = tait_pressure(rho_new, p)

    f = {fn.__name__: _func(fn, module) for fn in (moments_visit, moments_sides, moments_begin, moments_pair,
                                                   moments_end, rates_visit, rates_begin, rates_pair, rates_end)}
    moments = neighbour_pass("moments", module, FluidStep, f["moments_visit"], f["moments_begin"], f["moments_pair"],
                             f["moments_end"], sides=f["moments_sides"], record=reuse_pairs)
    rates = neighbour_pass("rates", module, FluidStep, f["rates_visit"], f["rates_begin"], f["rates_pair"],
                           f["rates_end"], replay=reuse_pairs)
    return moments, rates
