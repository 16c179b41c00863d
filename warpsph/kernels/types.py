"""Scalar and vector types, particle kinds, the parameter structs and the particle-field groups that the passes
take (one struct per group, so that a launch names its inputs; :class:`warpsph.solver.Solver` fills them)."""

import warp as wp

from . import REAL

VEC = wp.types.vector(length=3, dtype=REAL)
MAT = wp.types.matrix(shape=(3, 3), dtype=REAL)
VEC6 = wp.types.vector(length=6, dtype=REAL)
MAT66 = wp.types.matrix(shape=(6, 6), dtype=REAL)

# particle kinds
FLUID = wp.constant(0)
WALL = wp.constant(1)

# heat operators (HeatParams.operator_id)
CONVENTIONAL = wp.constant(0)
CORRECTED = wp.constant(1)


@wp.struct
class FluidParams:
    """Static parameters of the fluid step (all SI)."""

    dim: int  # 2 or 3
    h: REAL  # kernel support radius [m]
    kernel_norm: REAL  # Wendland normalization alpha_d / h^d [1/m^d]
    rho0: REAL  # reference density [kg/m^3]
    c0: REAL  # numerical speed of sound [m/s]
    gamma: REAL  # Tait exponent [-]
    background_pressure: REAL  # added to the Tait pressure [Pa]
    wall_pressure_floor: REAL  # the clamp_wall_pressure floor [Pa]: background_pressure - a capillary tension limit
    viscosity: REAL  # dynamic viscosity mu [Pa s]; 0 disables Eq. 18
    viscosity_eps: REAL  # regularization of 1/r^2 in Eq. 18 [m^2]
    artificial_viscosity: REAL  # alpha of monaghan_viscosity (compiled in only when Numerics asks for it)
    delta: REAL  # delta-SPH coefficient (Eq. 19); 0 disables the diffusion term
    min_renorm_det: REAL  # det(C_i) below this: no renormalization for particle i (Eq. 23)
    gravity: VEC  # body force per unit mass [m/s^2]
    lower: VEC  # domain box [m]
    upper: VEC
    periodic: wp.vec3i  # 1 where the axis is periodic
    n_shift: int  # number of periodic image shifts (1 when nothing is periodic)
    clamp_wall_pressure: int  # 1: extrapolated wall pressure >= background pressure
    surface_tension: REAL  # s of Eq. 10 as an acceleration scale [m/s^2]; 0 disables the term
    cohesion_offset: REAL  # c of pairwise_profile: 0 the plain T&M profile, > 0 its bulk-uniform part removed
    adhesion: REAL  # fluid-wall strength s_fs of adhesion_acceleration [m/s^2]; 0 disables the term
    wall_core_strength: REAL  # D of walls.wall_core_acceleration [m^2/s^2]; 0 disables the term
    wall_core_radius: REAL  # r0 of walls.wall_core_acceleration [m]
    record_wall_force: int  # 1: accumulate the force the fluid exerts on each wall particle (SPH-FEM coupling)
    spray_neighbours: int  # a fluid particle with fewer fluid neighbours is spray (monitor: no density stop)


@wp.struct
class HeatParams:
    """Static parameters of the heat step."""

    operator_id: int  # CONVENTIONAL (Eq. 29) or CORRECTED (Eqs. 30-33)
    min_renorm_det: REAL  # det(C_i) below this: no first-derivative renormalization, Eq. 29 for particle i
    min_pivot_ratio: REAL  # |smallest / largest| pivot of the L_i system below this: Eq. 29 for particle i
    eps: REAL  # regularization of 1/r^2 in Eq. 29 [m^2]
    contact_radius: REAL  # fluid-wall pairs closer than this are in contact (contact model) [m]
    contact_depth: REAL  # ... and no farther than this beyond the fluid particle's nearest wall particle [m]
    contact_area: REAL  # wall surface per wall particle, dx^(dim-1) [m^(dim-1)]
    resolved_length: REAL  # sqrt(alpha t) at which the contact model has handed over to the SPH operator [m]


# --------------------------------------------------------------------------------------------------------------
# Particle-field groups
# --------------------------------------------------------------------------------------------------------------
@wp.struct
class Neighbourhood:
    """What every neighbour loop reads (passes.neighbour_pass): the hash grid built on x, the positions, the
    active flags (removed particles are nobody's neighbour) and the periodic image shifts (Model.shifts).

    split = 1 (warpsph.neighbours.NeighbourGrid.split): particles 0..n_moving-1 are the fluid, the others static
    walls; grid holds the fluid particles only (rebuilt every step), static_grid the static ones (built once,
    local index + n_moving), and static_start / static_list the static neighbours within h of each static particle
    (CSR over static index i - n_moving, entries global indices, in static_grid query order; built once).

    first, stride, block: with stride > 1 the pass's thread t handles particle slot ((t // block) stride + first)
    block + t % block, i.e. the blocks of ``block`` slots first, first + stride, ... (0, 0, 0: thread t, slot t):
    a CPU launch split over k threads gives thread k' first = k', stride = k, so that the fluid and the wall slots
    are shared evenly while each thread writes whole cache lines of its own (warpsph.threads.launch_pass).

    pair_list, pair_count: the neighbours a recording pass took for particle i < pair_list.shape[0] (row i,
    codes s n + j, pair_count[i] of them, -1 where the row overflowed), for a replaying pass over the same
    positions (passes.neighbour_pass record / replay; Solver.reuse_pairs); empty where unused."""

    grid: wp.uint64
    x: wp.array(dtype=VEC)
    active: wp.array(dtype=wp.int32)
    shifts: wp.array(dtype=VEC)
    split: int
    n_moving: int
    static_grid: wp.uint64
    static_start: wp.array(dtype=wp.int32)
    static_list: wp.array(dtype=wp.int32)
    first: int
    stride: int
    block: int
    pair_list: wp.array2d(dtype=wp.int32)
    pair_count: wp.array(dtype=wp.int32)


@wp.struct
class FluidFields:
    """Particle fields the two fluid passes read: half-step velocity v+, the old density rho(t) with its Eq. 5
    pressure, masses and kinds."""

    v: wp.array(dtype=VEC)
    rho: wp.array(dtype=REAL)
    pressure: wp.array(dtype=REAL)
    mass: wp.array(dtype=REAL)
    kind: wp.array(dtype=wp.int32)


@wp.struct
class FluidScratch:
    """Written by the first fluid pass, read by the second: rho* and its pressure, <grad rho>, the wall
    extrapolation; wall_seen is written by the second pass for the next step's first."""

    rho_star: wp.array(dtype=REAL)
    pressure_star: wp.array(dtype=REAL)
    grad_rho: wp.array(dtype=VEC)
    wall_pressure: wp.array(dtype=REAL)
    wall_velocity: wp.array(dtype=VEC)
    wall_rho: wp.array(dtype=REAL)
    wall_seen: wp.array(dtype=wp.int32)


@wp.struct
class FluidRates:
    """Outputs of the second fluid pass: a(t+dt), v(t+dt), rho(t+dt) and its pressure, the force on each wall
    particle, the number of fluid neighbours (spray test)."""

    acc: wp.array(dtype=VEC)
    v: wp.array(dtype=VEC)
    rho: wp.array(dtype=REAL)
    pressure: wp.array(dtype=REAL)
    wall_force: wp.array(dtype=VEC)
    fluid_neighbours: wp.array(dtype=wp.int32)


@wp.struct
class FluidStep:
    """Everything the fluid passes take besides the Neighbourhood and FluidParams."""

    dt: REAL
    fields: FluidFields
    scratch: FluidScratch
    out: FluidRates


@wp.struct
class HeatFields:
    """Particle fields the heat passes read."""

    temperature: wp.array(dtype=REAL)
    mass: wp.array(dtype=REAL)
    rho: wp.array(dtype=REAL)
    kind: wp.array(dtype=wp.int32)
    specific_heat: wp.array(dtype=REAL)
    conductivity: wp.array(dtype=REAL)
    fixed: wp.array(dtype=wp.int32)


@wp.struct
class HeatScratch:
    """Corrected-operator state (grad T, the L_i systems and solutions, fallback and renewal flags), the
    outputs DT/Dt and T(t+dt), and the particles the passes visit (live)."""

    renew: wp.array(dtype=wp.int32)
    grad_t: wp.array(dtype=VEC)
    system: wp.array(dtype=MAT66)
    correction: wp.array(dtype=MAT)
    fallback: wp.array(dtype=wp.int32)
    dtdt: wp.array(dtype=REAL)
    temperature_out: wp.array(dtype=REAL)
    live: wp.array(dtype=wp.int32)  # 0: the heat passes skip the particle (exactly zero update, heat_skip.py)


@wp.struct
class ContactFields:
    """State of the contact heat model (contact.py), per particle."""

    since: wp.array(dtype=REAL)
    nearest: wp.array(dtype=REAL)
    t_ref: wp.array(dtype=REAL)
    weight_sum: wp.array(dtype=REAL)
    delta_t: wp.array(dtype=REAL)
    near: wp.array(dtype=wp.int32)


@wp.struct
class HeatStep:
    """Everything the heat passes take besides the Neighbourhood and FluidParams; contact is unused (arrays
    unset) without the contact model."""

    hp: HeatParams
    dt: REAL
    time: REAL  # the step's start time [s]
    fields: HeatFields
    scratch: HeatScratch
    contact: ContactFields
