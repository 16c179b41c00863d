"""The one neighbour loop of the engine, :func:`neighbour_pass`, and the passes that only count or sum over
neighbours (Eq. 38 masses, the neighbour lists of the tests).

Every pass over neighbours is a kernel made by :func:`neighbour_pass` from the per-pass ``@wp.func``s it is
given (``wp.static`` closures: each pass compiles only the terms it is given):

    visit(i, nb, p, args) -> bool     whether particle i sums over its neighbours (else it wrote its outputs)
    begin(i, nb, p, args) -> Acc      the accumulator struct (particle i's own values, zeroed sums)
    accept(acc, j, p, args) -> bool   optional: whether neighbour j takes part (e.g. only conducting ones)
    pair(acc, i, j, r_ij, r, nb, p, args) -> Acc   one neighbour's contribution, j != i, 0 < r < radius
    end(acc, i, nb, p, args)          writes particle i's outputs

A pass writes only particle i's outputs (and flags every writer sets to the same value), so it may run as
several launches over slices of the particles (``warpsph.threads.launch_pass``: CPU threads) with the result of
one launch; a pass whose pair function scatter-adds into neighbours (CPU atomics are plain adds) must be launched
with ``serial=True``.

The loop: over the periodic image shifts (Model.shifts, the zero shift first) whose image lies within h of the
domain box, a ``wp.hash_grid_query`` around the shifted position, active neighbours only, the exact distance test
r < radius in the engine's precision. Threads run in hash-grid cell order (memory coherence) unless
cell_order=False. The kernel's arguments are (nb: Neighbourhood, p: FluidParams, args: args_type).
"""

import warp as wp

from . import REAL
from .kernel_fn import image_relevant, query_point, wendland_w
from .types import VEC, FluidParams, Neighbourhood


@wp.func
def pair_record(nb: Neighbourhood, i: int, c: int, code: int) -> int:
    """Write neighbour code (s n + j: image shift s, particle j) as particle i's c-th entry of nb.pair_list
    where its row exists and has room; the count so far + 1."""
    if i < nb.pair_list.shape[0] and c < nb.pair_list.shape[1]:
        nb.pair_list[i, c] = code
    return c + 1


def neighbour_pass(name: str, module: str, args_type, visit, begin, pair, end, accept=None, radius=None,
                   include_self: bool = False, cell_order: bool = True, sides=None, record: bool = False,
                   replay: bool = False):
    """A neighbour-pass kernel called ``name`` in Warp module ``module`` (give each specialization its own module:
    Warp compiles a module's kernels together, so a variant nobody launches is never compiled). radius(p, args)
    -> REAL: the neighbour radius (default p.h). include_self: j = i (and coincident particles, r = 0) take
    part too. sides(i, nb, p, args) -> int: with a split neighbourhood (Neighbourhood.split), which neighbours
    particle i can take at all: 1 the fluid (moving) ones, 2 the static ones, 3 both (the default); a pass whose
    accept or pair ignores one side for particle i says so here and skips that side's search (only an
    optimization: it must not change which pairs contribute).

    record / replay (a pair of passes over the same positions, Neighbourhood.pair_list): the recording pass
    writes, for each particle i < pair_list.shape[0] it sums over, the neighbours it took in order into row i
    (pair_count[i] their number; -1 where the row overflowed, where i was not visited or did not search every
    side); the replaying pass takes particle i's neighbours from that row instead of the grid (where
    pair_count[i] >= 0), applies its own accept, and repeats the query loop's r_ij arithmetic, so its sums are
    bit for bit those of a query. The recording pass must have no accept, the replaying one the same radius
    (h) and include_self, and both must run at the same positions and active flags."""

    def pass_kernel(nb: Neighbourhood, p: FluidParams, args: args_type):
        t = wp.tid()
        if nb.stride > 1:  # one thread's share of a launch split over CPU threads (Neighbourhood.first)
            t = ((t // nb.block) * nb.stride + nb.first) * nb.block + t % nb.block
            if t >= nb.x.shape[0]:
                return
        i = t
        if wp.static(cell_order):
            if nb.split != 0:
                if t < nb.n_moving:
                    i = wp.hash_grid_point_id(nb.grid, t)
                else:
                    i = nb.n_moving + wp.hash_grid_point_id(nb.static_grid, t - nb.n_moving)
            else:
                i = wp.hash_grid_point_id(nb.grid, t)
        if not wp.static(visit)(i, nb, p, args):
            if wp.static(record):
                if i < nb.pair_count.shape[0]:
                    nb.pair_count[i] = -1  # no list of this step: a replaying pass queries the grid for i
            return
        acc = wp.static(begin)(i, nb, p, args)
        rad = p.h
        if wp.static(radius is not None):
            rad = wp.static(radius)(p, args)
        xi = nb.x[i]
        c = int(0)  # neighbours recorded (record)
        want = int(3)  # split neighbourhood: the sides searched
        use_query = True
        if wp.static(replay):  # the neighbours a recording pass listed for i in this step, in its order
            listed = int(-1)
            if i < nb.pair_count.shape[0]:
                listed = nb.pair_count[i]
            if listed >= 0:
                use_query = False
                n_all = nb.x.shape[0]
                for k_l in range(listed):
                    j_l = nb.pair_list[i, k_l]
                    s_l = int(0)
                    if p.n_shift > 1:  # code s n + j: a periodic image
                        s_l = j_l // n_all
                        j_l = j_l - s_l * n_all
                    r_l = VEC()
                    if nb.split == 0:  # the query loop's arithmetic, for the same bits
                        r_l = (xi + nb.shifts[s_l]) - nb.x[j_l]
                    else:
                        r_l = xi - nb.x[j_l]
                    take_l = True
                    if wp.static(accept is not None):
                        take_l = wp.static(accept)(acc, j_l, p, args)
                    if take_l:
                        acc = wp.static(pair)(acc, i, j_l, r_l, wp.length(r_l), nb, p, args)
        if use_query:
            if nb.split == 0:
                for s in range(p.n_shift):
                    q = xi + nb.shifts[s]
                    if image_relevant(q, s, p):
                        query = wp.hash_grid_query(nb.grid, query_point(q), float(rad) * 1.0001)
                        j = int(0)
                        while wp.hash_grid_query_next(query, j):
                            if (j != i or s != 0 or wp.static(include_self)) and nb.active[j] != 0:
                                take = True
                                if wp.static(accept is not None):
                                    take = wp.static(accept)(acc, j, p, args)
                                if take:
                                    r_ij = q - nb.x[j]
                                    r = wp.length(r_ij)
                                    if r < rad and (r > REAL(0.0) or wp.static(include_self)):
                                        acc = wp.static(pair)(acc, i, j, r_ij, r, nb, p, args)
                                        if wp.static(record):
                                            c = pair_record(nb, i, c, s * nb.x.shape[0] + j)
            else:  # split (no periodic images): the fluid grid, then the static neighbours
                if wp.static(sides is not None):
                    want = wp.static(sides)(i, nb, p, args)
                qp = query_point(xi)
                if (want & 1) != 0:
                    query_m = wp.hash_grid_query(nb.grid, qp, float(rad) * 1.0001)
                    jm = int(0)
                    while wp.hash_grid_query_next(query_m, jm):
                        if (jm != i or wp.static(include_self)) and nb.active[jm] != 0:
                            take_m = True
                            if wp.static(accept is not None):
                                take_m = wp.static(accept)(acc, jm, p, args)
                            if take_m:
                                r_m = xi - nb.x[jm]
                                rm = wp.length(r_m)
                                if rm < rad and (rm > REAL(0.0) or wp.static(include_self)):
                                    acc = wp.static(pair)(acc, i, jm, r_m, rm, nb, p, args)
                                    if wp.static(record):
                                        c = pair_record(nb, i, c, jm)
                if (want & 2) != 0:
                    if i >= nb.n_moving and rad <= p.h and not wp.static(include_self):
                        # a static particle's static neighbours never change: the list built once
                        k0 = nb.static_start[i - nb.n_moving]
                        k1 = nb.static_start[i - nb.n_moving + 1]
                        for k in range(k0, k1):
                            js = nb.static_list[k]
                            if nb.active[js] != 0:
                                take_s = True
                                if wp.static(accept is not None):
                                    take_s = wp.static(accept)(acc, js, p, args)
                                if take_s:
                                    r_s = xi - nb.x[js]
                                    rs = wp.length(r_s)
                                    if rs < rad:
                                        acc = wp.static(pair)(acc, i, js, r_s, rs, nb, p, args)
                                        if wp.static(record):
                                            c = pair_record(nb, i, c, js)
                    else:
                        query_s = wp.hash_grid_query(nb.static_grid, qp, float(rad) * 1.0001)
                        jl = int(0)
                        while wp.hash_grid_query_next(query_s, jl):
                            jg = jl + nb.n_moving
                            if (jg != i or wp.static(include_self)) and nb.active[jg] != 0:
                                take_g = True
                                if wp.static(accept is not None):
                                    take_g = wp.static(accept)(acc, jg, p, args)
                                if take_g:
                                    r_g = xi - nb.x[jg]
                                    rg = wp.length(r_g)
                                    if rg < rad and (rg > REAL(0.0) or wp.static(include_self)):
                                        acc = wp.static(pair)(acc, i, jg, r_g, rg, nb, p, args)
                                        if wp.static(record):
                                            c = pair_record(nb, i, c, jg)
        if wp.static(record):
            if i < nb.pair_count.shape[0]:
                if c > nb.pair_list.shape[1] or want != 3:
                    c = -1  # more than the row holds, or not every neighbour: a replaying pass queries the grid
                nb.pair_count[i] = c
        wp.static(end)(acc, i, nb, p, args)

    pass_kernel.__name__ = pass_kernel.__qualname__ = name
    pass_kernel.__module__ = module
    return wp.kernel(pass_kernel, enable_backward=False)  # the engine never differentiates: half the compile time


@wp.kernel(enable_backward=False)
def static_neighbour_lists(nb: Neighbourhood, h: REAL, fill: int, start: wp.array(dtype=wp.int32),
                           count: wp.array(dtype=wp.int32), neighbours: wp.array(dtype=wp.int32)):
    """Static particle n_moving + t: its static neighbours j != i with 0 < r < h in static_grid query order;
    fill = 0 counts them (count[t]), fill = 1 writes them from start[t] on."""
    t = wp.tid()
    i = nb.n_moving + t
    xi = nb.x[i]
    c = int(0)
    query = wp.hash_grid_query(nb.static_grid, query_point(xi), float(h) * 1.0001)
    jl = int(0)
    while wp.hash_grid_query_next(query, jl):
        j = jl + nb.n_moving
        if j != i:
            r = wp.length(xi - nb.x[j])
            if r < h and r > REAL(0.0):
                if fill != 0:
                    neighbours[start[t] + c] = j
                c += 1
    if fill == 0:
        count[t] = c


# --------------------------------------------------------------------------------------------------------------
# Eq. 38: number-density masses
# --------------------------------------------------------------------------------------------------------------
@wp.struct
class MassArgs:
    mass: wp.array(dtype=REAL)  # output: m_i [kg]


@wp.struct
class MassSum:
    total: REAL  # sum_j W_ij, j = i included


@wp.func
def mass_visit(i: int, nb: Neighbourhood, p: FluidParams, args: MassArgs) -> bool:
    return True


@wp.func
def mass_begin(i: int, nb: Neighbourhood, p: FluidParams, args: MassArgs) -> MassSum:
    return MassSum()


@wp.func
def mass_pair(acc: MassSum, i: int, j: int, r_ij: VEC, r: REAL, nb: Neighbourhood, p: FluidParams,
              args: MassArgs) -> MassSum:
    out = acc
    out.total = out.total + wendland_w(r, p.h, p.kernel_norm)
    return out


@wp.func
def number_density_mass_of(total_w: REAL, rho0: REAL) -> REAL:
    """Eq. 38, Park & Zohdi 2019: m_i = rho0 / sum_j W_ij (the sum includes j = i)."""
    return rho0 / total_w


@wp.func
def mass_end(acc: MassSum, i: int, nb: Neighbourhood, p: FluidParams, args: MassArgs):
    args.mass[i] = number_density_mass_of(acc.total, p.rho0)


number_density_mass = neighbour_pass("number_density_mass", __name__ + ".mass", MassArgs, mass_visit, mass_begin,
                                     mass_pair, mass_end, include_self=True, cell_order=False)


# --------------------------------------------------------------------------------------------------------------
# Neighbour lists (tests): the sets every pass visits
# --------------------------------------------------------------------------------------------------------------
@wp.struct
class ListArgs:
    max_neighbours: int
    count: wp.array(dtype=wp.int32)  # output: number of neighbours
    neighbours: wp.array2d(dtype=wp.int32)  # output: the first max_neighbours of them


@wp.struct
class ListCount:
    n: int


@wp.func
def list_visit(i: int, nb: Neighbourhood, p: FluidParams, args: ListArgs) -> bool:
    return True


@wp.func
def list_begin(i: int, nb: Neighbourhood, p: FluidParams, args: ListArgs) -> ListCount:
    return ListCount()


@wp.func
def list_pair(acc: ListCount, i: int, j: int, r_ij: VEC, r: REAL, nb: Neighbourhood, p: FluidParams,
              args: ListArgs) -> ListCount:
    out = acc
    if out.n < args.max_neighbours:
        args.neighbours[i, out.n] = j
    out.n = out.n + 1
    return out


@wp.func
def list_end(acc: ListCount, i: int, nb: Neighbourhood, p: FluidParams, args: ListArgs):
    args.count[i] = acc.n


neighbour_lists = neighbour_pass("neighbour_lists", __name__ + ".lists", ListArgs, list_visit, list_begin, list_pair,
                                 list_end, cell_order=False)
