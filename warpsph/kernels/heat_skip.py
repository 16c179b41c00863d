"""Which particles the heat passes can skip exactly (issue 11 item 3): a static (wall/solid) particle at the
reference temperature T0 whose conducting neighbours are all at T0 and that has no fluid neighbour has a
conduction sum of exactly zero (every pair term carries T_i - T_j = 0) and takes no part in the contact model,
so its heat update is T(t+dt) = T, DT/Dt = 0, what the passes' early exit writes.

Kept cheaply because static particles never move: once a particle leaves T0 (or is a fluid particle of a scene
whose fluid does not move) ``heat_sources`` marks it and its neighbours in ``static_live`` (once:
``hot_seen``); each step ``heat_live_mask`` sets live = fluid, or static_live, or (moving fluid) wall_seen, the
walls a fluid particle saw in this step's fluid rates pass. The heat passes (heat_passes, contact) visit the
live particles only (HeatScratch.live). The mask only grows: a particle back at T0 stays live (still exact)."""

import warp as wp

from . import REAL
from .passes import neighbour_pass
from .types import FLUID, VEC, FluidParams, Neighbourhood


@wp.struct
class HeatSkipArgs:
    t0: REAL  # the reference temperature (NaN: every particle is a source)
    temperature: wp.array(dtype=REAL)
    kind: wp.array(dtype=wp.int32)
    hot_seen: wp.array(dtype=wp.int32)  # 1: already scattered into static_live
    static_live: wp.array(dtype=wp.int32)


@wp.struct
class SourceSum:
    n: int


@wp.func
def source_visit(i: int, nb: Neighbourhood, p: FluidParams, args: HeatSkipArgs) -> bool:
    if nb.active[i] == 0 or args.hot_seen[i] != 0:
        return False
    if args.kind[i] != FLUID and args.temperature[i] == args.t0:
        return False
    args.hot_seen[i] = 1
    args.static_live[i] = 1
    return True


@wp.func
def source_begin(i: int, nb: Neighbourhood, p: FluidParams, args: HeatSkipArgs) -> SourceSum:
    return SourceSum()


@wp.func
def source_pair(acc: SourceSum, i: int, j: int, r_ij: VEC, r: REAL, nb: Neighbourhood, p: FluidParams,
                args: HeatSkipArgs) -> SourceSum:
    if args.static_live[j] == 0:  # a store only on the first sight (threads sharing the pass)
        args.static_live[j] = 1
    return acc


@wp.func
def source_end(acc: SourceSum, i: int, nb: Neighbourhood, p: FluidParams, args: HeatSkipArgs):
    return


heat_sources = neighbour_pass("heat_sources", __name__ + ".sources", HeatSkipArgs, source_visit, source_begin,
                              source_pair, source_end, include_self=True)
heat_sources.__doc__ = """Mark each active particle that is away from T0 for the first time (fluid particles:
at their first visit) and its neighbours within h (coincident ones included) in static_live."""


@wp.kernel(enable_backward=False)
def heat_live_mask(kind: wp.array(dtype=wp.int32), static_live: wp.array(dtype=wp.int32),
                   wall_seen: wp.array(dtype=wp.int32), use_wall_seen: int, live: wp.array(dtype=wp.int32)):
    """live[i] = 1 for fluid particles, marked static particles and (use_wall_seen) walls next to the fluid."""
    i = wp.tid()
    flag = static_live[i]
    if kind[i] == FLUID:
        flag = 1
    elif use_wall_seen != 0:
        if wall_seen[i] != 0:
            flag = 1
    live[i] = flag
