"""Per-particle kernels of the fluid step that need no neighbours: the opening kick and drift with periodic wrap
and removal, the float32 grid copy, and the monitor reductions."""

import warp as wp

from . import REAL
from .kernel_fn import query_point
from .momentum import half_kick
from .types import FLUID, VEC, FluidParams


@wp.func
def wrap_axis(value: REAL, axis: int, p: FluidParams) -> REAL:
    """Periodic wrap of one coordinate into [lower, upper) where that axis is periodic."""
    if p.periodic[axis] == 0:
        return value
    length = p.upper[axis] - p.lower[axis]
    if value >= p.upper[axis]:
        return value - length
    if value < p.lower[axis]:
        return value + length
    return value


@wp.func
def inside_domain(x: VEC, p: FluidParams) -> bool:
    """Whether a (wrapped) position lies in the domain box (a non-finite position counts as inside, so
    that the blow-up monitor sees it instead of the particle being silently removed)."""
    total = x[0] + x[1] + x[2]
    if wp.isnan(total) or wp.isinf(total):
        return True
    for a in range(3):
        if not (x[a] >= p.lower[a] and x[a] <= p.upper[a]):
            return False
    return True


@wp.func
def drift(x: VEC, v_half: VEC, dt: REAL) -> VEC:
    """Drift of the velocity-Verlet step (Section 4, warpsph.solver): x(t+dt) = x(t) + dt v+."""
    return x + v_half * dt


@wp.kernel(enable_backward=False)
def kick_drift(
    x: wp.array(dtype=VEC),
    v: wp.array(dtype=VEC),
    acc: wp.array(dtype=VEC),
    kind: wp.array(dtype=wp.int32),
    active_in: wp.array(dtype=wp.int32),
    dt: REAL,
    p: FluidParams,
    x_out: wp.array(dtype=VEC),
    v_half: wp.array(dtype=VEC),
    active_out: wp.array(dtype=wp.int32),
):
    """Opening half kick and drift: v+ = v + dt/2 a(t), x(t+dt) = x + dt v+. Periodic axes wrap; a fluid
    particle that leaves a non-periodic side of the domain box is removed (active = 0, velocity zeroed) and
    keeps its last position."""
    i = wp.tid()
    xi = x[i]
    act = int(active_in[i])
    if act == 0 or kind[i] != FLUID:
        x_out[i] = xi
        v_half[i] = v[i]
        active_out[i] = act
        return
    vh = half_kick(v[i], acc[i], dt)
    moved = drift(xi, vh, dt)
    xn = VEC(wrap_axis(moved[0], 0, p), wrap_axis(moved[1], 1, p), wrap_axis(moved[2], 2, p))
    if not inside_domain(xn, p):
        act = 0
    if act == 0:
        x_out[i] = xi
        v_half[i] = VEC()
    else:
        x_out[i] = xn
        v_half[i] = vh
    active_out[i] = act


@wp.kernel(enable_backward=False)
def to_grid_points(x: wp.array(dtype=VEC), points: wp.array(dtype=wp.vec3)):
    """float32 copy of the positions for the hash grid (float64 engine only)."""
    i = wp.tid()
    points[i] = query_point(x[i])


@wp.kernel(enable_backward=False)
def monitor(
    x: wp.array(dtype=VEC),
    v: wp.array(dtype=VEC),
    rho: wp.array(dtype=REAL),
    acc: wp.array(dtype=VEC),
    kind: wp.array(dtype=wp.int32),
    active: wp.array(dtype=wp.int32),
    fluid_neighbours: wp.array(dtype=wp.int32),
    rho0: REAL,
    spray_neighbours: int,
    out: wp.array(dtype=float),
):
    """Reductions for the time-step control and blow-up detection, over active fluid particles:
    out = [max |v|, max |a|, max |rho / rho0 - 1|, number of non-finite values, number removed, number of spray
    particles]. Spray: a particle with fewer than spray_neighbours fluid neighbours (it has left the fluid body;
    its continuity density, frozen when it left, says nothing of the flow's compressibility), counted and left out
    of the density deviation, kept in the speed and acceleration of the time step."""
    i = wp.tid()
    if kind[i] != FLUID:
        return
    if active[i] == 0:
        wp.atomic_add(out, 4, 1.0)
        return
    speed = float(wp.length(v[i]))
    accel = float(wp.length(acc[i]))
    dev = float(wp.abs(rho[i] / rho0 - REAL(1.0)))
    xi = x[i]
    check = speed + accel + dev + float(xi[0] + xi[1] + xi[2])
    if wp.isnan(check) or wp.isinf(check):
        wp.atomic_add(out, 3, 1.0)
        return
    wp.atomic_max(out, 0, speed)
    wp.atomic_max(out, 1, accel)
    if fluid_neighbours[i] < spray_neighbours:
        wp.atomic_add(out, 5, 1.0)
    else:
        wp.atomic_max(out, 2, dev)
