"""Wall boundary condition of Adami, Hu & Adams (2012, J. Comput. Phys. 231, 7057): each wall particle takes a
pressure, density and no-slip ghost velocity extrapolated from the fluid around it (first fluid pass)."""

import warp as wp

from . import REAL
from .eos import tait_density
from .kernel_fn import wendland_w
from .types import VEC, FluidParams


@wp.struct
class WallSums:
    """The kernel-weighted sums over a wall particle's fluid neighbours that wall_extrapolation needs."""

    w: REAL  # sum W
    pw: REAL  # sum p_f W
    rho_r: VEC  # sum rho_f r_wf W
    vel: VEC  # sum u_f W


@wp.func
def wall_sums_add(sums: WallSums, r: REAL, r_wf: VEC, p_f: REAL, rho_f: REAL, u_f: VEC, p: FluidParams) -> WallSums:
    """Adami, Hu & Adams 2012: add one fluid neighbour f (at r_wf = x_w - x_f) to a wall particle's sums."""
    out = sums
    w = wendland_w(r, p.h, p.kernel_norm)
    out.w = out.w + w
    out.pw = out.pw + p_f * w
    out.rho_r = out.rho_r + r_wf * (rho_f * w)
    out.vel = out.vel + u_f * w
    return out


@wp.struct
class WallState:
    """Extrapolated wall pressure [Pa], density [kg/m^3] and ghost velocity [m/s] of one wall particle."""

    pressure: REAL
    rho: REAL
    velocity: VEC


@wp.func
def wall_extrapolation(sums: WallSums, u_w: VEC, p: FluidParams) -> WallState:
    """Adami, Hu & Adams 2012, wall extrapolation: p_w = (sum p_f W + g . sum rho_f r_wf W) / sum W,
    rho_w = Eq. 5 inverted at p_w, u_ghost = 2 u_w - sum u_f W / sum W (no-slip); with
    p.clamp_wall_pressure the pressure is clamped at p.wall_pressure_floor (the background pressure, or below it
    by a capillary tension limit: Numerics.wall_tension_limit) so that a wall never pulls fluid harder. A wall particle without fluid neighbours gets the background pressure, rho0 and its own
    velocity."""
    out = WallState()
    if sums.w > REAL(0.0):
        p_w = (sums.pw + wp.dot(p.gravity, sums.rho_r)) / sums.w
        if p.clamp_wall_pressure != 0:
            p_w = wp.max(p_w, p.wall_pressure_floor)
        out.pressure = p_w
        out.rho = tait_density(p_w, p)
        out.velocity = u_w * REAL(2.0) - sums.vel / sums.w
    else:
        out.pressure = p.background_pressure
        out.rho = p.rho0
        out.velocity = u_w
    return out


@wp.func
def wall_core_acceleration(strength: REAL, radius: REAL, r_iw: VEC, r: REAL) -> VEC:
    """Repulsive core of a wall particle (Monaghan 1994, J. Comput. Phys. 110, 399, Sec. 4: the Lennard-Jones
    boundary force with exponents 12 and 4), not in the paper: the acceleration of fluid particle i at
    r_iw = x_i - x_w, D ((r0 / r)^12 - (r0 / r)^4) r_iw / r^2 for r < r0, zero beyond (and continuous at r0).
    D = strength [m^2/s^2], r0 = radius [m]. It lets the wall pressure stay unclamped (so that a wetting
    lamella in tension is held on the wall) while no fluid particle is drawn through the wall's top layer."""
    if r >= radius:
        return VEC(REAL(0.0), REAL(0.0), REAL(0.0))
    q2 = (radius / r) * (radius / r)
    q4 = q2 * q2
    return r_iw * (strength * (q4 * q4 * q4 - q4) / (r * r))
