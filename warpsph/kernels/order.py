"""Gathers by an index array: a few rows of a particle field read back without the rest, and the re-sorting of
the moving particles into the neighbour grid's cell order (``Solver.reorder``, ``Numerics.reorder_interval``)."""

from typing import Any

import warp as wp

from .types import MAT, MAT66, REAL, VEC


@wp.kernel(enable_backward=False)
def gather(values: wp.array(dtype=Any), index: wp.array(dtype=wp.int32), out: wp.array(dtype=Any)):
    """out[k] = values[index[k]]."""
    k = wp.tid()
    out[k] = values[index[k]]


# one overload per particle-field type, declared here so that the module compiles once with all of them
for _dtype in (REAL, VEC, wp.int32, MAT, MAT66):
    wp.overload(gather, {"values": wp.array(dtype=_dtype), "index": wp.array(dtype=wp.int32),
                         "out": wp.array(dtype=_dtype)})


@wp.kernel(enable_backward=False)
def grid_cell_order(grid: wp.uint64, order: wp.array(dtype=wp.int32)):
    """order[t] = the particle a pass's thread t visits (wp.hash_grid_point_id, the cell order of the last build):
    the new slot t takes the particle now at order[t]."""
    t = wp.tid()
    order[t] = wp.hash_grid_point_id(grid, t)
