"""Contact heat below the thermal-layer resolution (Heat.contact_model = "semi_infinite").

Two semi-infinite bodies at T_f and T_s put in contact at t = 0 exchange the flux
q = (T_f - T_s) e_f e_s / (e_f + e_s) / sqrt(pi t), e = sqrt(k rho c) (Carslaw & Jaeger 1959, Conduction of
Heat in Solids, 2nd ed., Ch. II: the composite infinite solid; also the contact temperature of NOTES.md). While
sqrt(alpha t) << dx the particle operator cannot carry it (its interface flux is k (T_i - T_j) / O(dx)), so for
the fluid-wall pairs in contact the model prescribes this flux from each wall particle's wetting time, and
hands over to the SPH operator as the thinner of the two layers grows to resolved_length. Three neighbour passes
(nearest_wall, contact_state before heat_rates, contact_heat_rates after it), launched with
(Neighbourhood, FluidParams, HeatStep).
"""

import warp as wp

from . import REAL
from .heat import conduction_conventional, conduction_corrected, harmonic_conductivity, temperature_rate, \
    temperature_step
from .kernel_fn import kernel_gradient, wendland_w
from .passes import neighbour_pass
from .types import CORRECTED, FLUID, MAT, VEC, WALL, FluidParams, HeatParams, HeatStep, Neighbourhood

TWO_OVER_SQRT_PI = wp.constant(REAL(1.1283791670955126))  # typed: a bare float literal would be a float32 one


@wp.func
def effusivity(k: REAL, rho: REAL, c: REAL) -> REAL:
    """Thermal effusivity e = sqrt(k rho c) [J/(m^2 K s^(1/2))]."""
    return wp.sqrt(k * rho * c)


@wp.func
def two_body_conductance(e_i: REAL, e_j: REAL, tau: REAL, dt: REAL) -> REAL:
    """Mean over [tau, tau + dt] of the two-body contact conductance e_i e_j / (e_i + e_j) / sqrt(pi t)
    [W/(m^2 K)], written 2 e_ij / (sqrt(pi) (sqrt(tau + dt) + sqrt(tau))): exact in time for any dt, finite at
    tau = 0 for dt > 0, 0 when both vanish."""
    root = wp.sqrt(tau + dt) + wp.sqrt(tau)
    if root <= REAL(0.0):
        return REAL(0.0)
    return e_i * e_j / (e_i + e_j) * TWO_OVER_SQRT_PI / root


@wp.func
def contact_blend(alpha: REAL, tau: REAL, resolved_length: REAL) -> REAL:
    """Share of the contact model in a fluid-wall pair, from the contact age tau of one of its particles
    (tau < 0: never in contact, 0) and the smaller diffusivity alpha of the pair: 1 while sqrt(alpha tau) <=
    resolved_length / 2, 0 from sqrt(alpha tau) >= resolved_length, a smoothstep between."""
    if tau < REAL(0.0):
        return REAL(0.0)
    u = wp.clamp(REAL(2.0) * wp.sqrt(alpha * tau) / resolved_length - REAL(1.0), REAL(0.0), REAL(1.0))
    return REAL(1.0) - u * u * (REAL(3.0) - REAL(2.0) * u)


@wp.func
def contact_heat(g: REAL, area: REAL, delta_t: REAL, t_fluid: REAL, t_wall: REAL, w: REAL, weight_sum: REAL) -> REAL:
    """Heat flow [W, per metre of depth in 2D] from a fluid particle to the wall particle it touches: the wall
    particle's two-body flux g delta_t over its surface area, delta_t the far-field fluid-wall temperature
    difference of the two-body problem, fixed when it was first wetted (see contact_state), shared among its
    contact partners by kernel weight w / weight_sum. Zero when the two particles' temperatures differ the
    other way (never against the gradient) and where the wall particle has no partner left (weight_sum = 0)."""
    if (t_fluid - t_wall) * delta_t <= REAL(0.0) or weight_sum <= REAL(0.0):
        return REAL(0.0)
    return g * area * delta_t * w / weight_sum


@wp.func
def in_contact(r: REAL, nearest: REAL, hp: HeatParams) -> bool:
    """A fluid-wall pair at distance r is in contact when r < contact_radius and r < nearest + contact_depth,
    nearest the fluid particle's distance to its nearest wall particle: the fluid touches the outermost wall
    layer only, also where it has come closer to the wall than its spacing (one surface per wall column)."""
    return r < hp.contact_radius and r < nearest + hp.contact_depth


MODULE = __name__ + ".passes"


# --------------------------------------------------------------------------------------------------------------
# Pass 0: nearest conducting wall particle of each fluid particle, and t_ref
# --------------------------------------------------------------------------------------------------------------
@wp.struct
class NearestWall:
    d_min: REAL


@wp.func
def nearest_visit(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> bool:
    f = hs.fields
    if f.kind[i] == FLUID and hs.contact.since[i] < REAL(0.0):
        hs.contact.t_ref[i] = f.temperature[i]
    if f.kind[i] == FLUID and nb.active[i] != 0 and f.conductivity[i] > REAL(0.0):
        return True
    hs.contact.nearest[i] = hs.hp.contact_radius
    return False


@wp.func
def nearest_begin(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> NearestWall:
    acc = NearestWall()
    acc.d_min = hs.hp.contact_radius
    return acc


@wp.func
def nearest_accept(acc: NearestWall, j: int, p: FluidParams, hs: HeatStep) -> bool:
    return hs.fields.kind[j] == WALL and hs.fields.conductivity[j] > REAL(0.0)


@wp.func
def nearest_pair(acc: NearestWall, i: int, j: int, r_ij: VEC, r: REAL, nb: Neighbourhood, p: FluidParams,
                 hs: HeatStep) -> NearestWall:
    out = acc
    out.d_min = wp.min(out.d_min, r)
    return out


@wp.func
def nearest_end(acc: NearestWall, i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep):
    hs.contact.nearest[i] = acc.d_min


@wp.func
def contact_radius_of(p: FluidParams, hs: HeatStep) -> REAL:
    return hs.hp.contact_radius


@wp.func
def walls_only(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> int:
    return 2  # split neighbourhood: the static side holds the walls


@wp.func
def other_kind(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> int:
    """Split neighbourhood: partners of the other kind only (fluid: the static walls; wall: the fluid)."""
    if hs.fields.kind[i] == FLUID:
        return 2
    return 1


nearest_wall = neighbour_pass("nearest_wall", MODULE, HeatStep, nearest_visit, nearest_begin, nearest_pair,
                              nearest_end, accept=nearest_accept, radius=contact_radius_of, sides=walls_only)
nearest_wall.__doc__ = """Contact-model pass 0: for each conducting fluid particle, the distance to its nearest
conducting wall particle closer than hp.contact_radius (the radius itself if none; wall particles: unused), and,
until its first contact, t_ref = T: the fluid temperature of the two-body problem it brings to every wall
particle it wets later (its own temperature then is a mean over a layer that the contact has cooled)."""


# --------------------------------------------------------------------------------------------------------------
# Pass 1: contact partners, first contact times, weights
# --------------------------------------------------------------------------------------------------------------
@wp.struct
class ContactSums:
    kind_i: int
    found: int
    w_sum: REAL
    wt_sum: REAL


@wp.func
def state_visit(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> bool:
    hs.contact.near[i] = 0
    hs.contact.weight_sum[i] = REAL(0.0)
    # live = 0 (heat_skip): a static particle with no fluid neighbour, nothing to find
    return nb.active[i] != 0 and hs.fields.conductivity[i] > REAL(0.0) and hs.scratch.live[i] != 0


@wp.func
def state_begin(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> ContactSums:
    acc = ContactSums()
    acc.kind_i = hs.fields.kind[i]
    return acc


@wp.func
def state_accept(acc: ContactSums, j: int, p: FluidParams, hs: HeatStep) -> bool:
    return hs.fields.kind[j] != acc.kind_i and hs.fields.conductivity[j] > REAL(0.0)


@wp.func
def state_pair(acc: ContactSums, i: int, j: int, r_ij: VEC, r: REAL, nb: Neighbourhood, p: FluidParams,
               hs: HeatStep) -> ContactSums:
    out = acc
    out.found = 1
    d_fluid = hs.contact.nearest[i]
    if out.kind_i == WALL:
        d_fluid = hs.contact.nearest[j]
    if in_contact(r, d_fluid, hs.hp):
        w = wendland_w(r, p.h, p.kernel_norm)
        out.w_sum = out.w_sum + w
        out.wt_sum = out.wt_sum + w * hs.contact.t_ref[j]
    return out


@wp.func
def state_end(acc: ContactSums, i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep):
    c = hs.contact
    c.near[i] = acc.found
    if acc.w_sum > REAL(0.0):
        c.weight_sum[i] = acc.w_sum
        if c.since[i] < REAL(0.0):
            c.since[i] = hs.time
            if acc.kind_i == WALL:
                c.delta_t[i] = acc.wt_sum / acc.w_sum - hs.fields.temperature[i]


contact_state = neighbour_pass("contact_state", MODULE, HeatStep, state_visit, state_begin, state_pair, state_end,
                               accept=state_accept, sides=other_kind)
contact_state.__doc__ = """Contact-model pass 1, at the start time of the heat step: near[i] = 1 where a
conducting particle of the other kind (fluid / wall) is within h; contact partners are those in_contact with it.
since[i] (-1 before) becomes the time of the first contact; weight_sum[i] = sum of W over the contact partners;
for a wall particle at its first contact, delta_t[i] = (W-weighted mean of the partners' t_ref) - T_i."""


# --------------------------------------------------------------------------------------------------------------
# Pass 2: the contact heat replaces the SPH pair terms by the blend b
# --------------------------------------------------------------------------------------------------------------
@wp.struct
class ContactRates:
    t_i: REAL
    k_i: REAL
    rho_i: REAL
    kind_i: int
    e_i: REAL
    alpha_i: REAL
    tau_i: REAL
    use_correction: int
    l_i: MAT
    grad_t_i: VEC
    total: REAL


@wp.func
def contact_age(since: REAL, time: REAL) -> REAL:
    """Time since the first contact, -1 before it."""
    if since < REAL(0.0):
        return REAL(-1.0)
    return time - since


@wp.func
def rates_visit(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> bool:
    return hs.contact.near[i] != 0 and hs.fields.fixed[i] == 0


@wp.func
def rates_begin(i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep) -> ContactRates:
    f = hs.fields
    acc = ContactRates()
    acc.t_i = f.temperature[i]
    acc.k_i = f.conductivity[i]
    acc.rho_i = f.rho[i]
    c_i = f.specific_heat[i]
    acc.kind_i = f.kind[i]
    acc.e_i = effusivity(acc.k_i, acc.rho_i, c_i)
    acc.alpha_i = acc.k_i / (acc.rho_i * c_i)
    acc.tau_i = contact_age(hs.contact.since[i], hs.time)
    if hs.hp.operator_id == CORRECTED:
        if hs.scratch.fallback[i] == 0:
            acc.use_correction = 1
            acc.l_i = hs.scratch.correction[i]
            acc.grad_t_i = hs.scratch.grad_t[i]
    return acc


@wp.func
def rates_accept(acc: ContactRates, j: int, p: FluidParams, hs: HeatStep) -> bool:
    return hs.fields.kind[j] != acc.kind_i and hs.fields.conductivity[j] > REAL(0.0)


@wp.func
def rates_pair(acc: ContactRates, i: int, j: int, r_ij: VEC, r: REAL, nb: Neighbourhood, p: FluidParams,
               hs: HeatStep) -> ContactRates:
    out = acc
    f = hs.fields
    c = hs.contact
    k_j = f.conductivity[j]
    c_j = f.specific_heat[j]
    alpha = wp.min(out.alpha_i, k_j / (f.rho[j] * c_j))
    tau_j = contact_age(c.since[j], hs.time)
    b = wp.max(contact_blend(alpha, out.tau_i, hs.hp.resolved_length),
               contact_blend(alpha, tau_j, hs.hp.resolved_length))
    if b > REAL(0.0):
        g = kernel_gradient(r_ij, r, p.h, p.kernel_norm)
        t_ij = out.t_i - f.temperature[j]
        sph = REAL(0.0)
        if out.use_correction != 0:
            sph = conduction_corrected(f.mass[j] / f.rho[j], out.rho_i, harmonic_conductivity(out.k_i, k_j), t_ij, r,
                                       r_ij / r, g, out.l_i, out.grad_t_i)
        else:
            sph = conduction_conventional(f.mass[j], out.rho_i, f.rho[j], harmonic_conductivity(out.k_i, k_j), t_ij,
                                          r_ij, g, hs.hp.eps)
        model = REAL(0.0)
        wall = j
        fluid = i
        sign = REAL(-1.0)  # i is the fluid particle: it gives the heat
        if out.kind_i == WALL:
            wall = i
            fluid = j
            sign = REAL(1.0)
        if in_contact(r, c.nearest[fluid], hs.hp):
            g_c = two_body_conductance(out.e_i, effusivity(k_j, f.rho[j], c_j), hs.time - c.since[wall], hs.dt)
            model = sign * contact_heat(g_c, hs.hp.contact_area, c.delta_t[wall], f.temperature[fluid],
                                        f.temperature[wall], wendland_w(r, p.h, p.kernel_norm),
                                        c.weight_sum[wall]) / f.mass[i]
        out.total = out.total + b * (model - sph)
    return out


@wp.func
def rates_end(acc: ContactRates, i: int, nb: Neighbourhood, p: FluidParams, hs: HeatStep):
    sc = hs.scratch
    rate = temperature_rate(acc.total, hs.fields.specific_heat[i])
    sc.dtdt[i] = sc.dtdt[i] + rate
    sc.temperature_out[i] = temperature_step(sc.temperature_out[i], rate, hs.dt)


contact_heat_rates = neighbour_pass("contact_heat_rates", MODULE, HeatStep, rates_visit, rates_begin, rates_pair,
                                    rates_end, accept=rates_accept, sides=other_kind)
contact_heat_rates.__doc__ = """Contact-model pass 2, after heat_rates: in every fluid-wall pair the share b of
contact_blend is moved from the SPH term heat_rates added to the two-body flux of contact_heat (pairs in contact
only); dtdt and temperature_out are corrected by that difference. Both particles of a pair evaluate the same pair
heat with opposite signs, so the total thermal energy is conserved."""
