"""Neighbour search (Section 4.2): a ``wp.HashGrid`` with cell size h (``NeighbourGrid.cell_ratio`` x h), rebuilt
every evaluation.

The grid stores float32 points; the float64 engine keeps a float32 copy of its positions for it (the exact
distance test r < h is done in the engine's precision inside each kernel). Periodic axes are handled in the
kernels by querying the images of a particle shifted by the box length (Model.shifts).

Split neighbourhood (``split``, scenes with moving fluid, static walls, no periodic axis, the fluid particles
first): the fluid particles go into a grid rebuilt every evaluation, the static wall particles into a second grid
built once, and the static neighbours of every static particle into a list built once
(``kernels.static_neighbour_lists``). A pass then searches only what it needs (``neighbour_pass``'s sides): a
wall particle's Adami extrapolation or contact search the fluid grid only, a static particle's heat sum its
list plus the fluid grid. The pairs are the same as with one grid; the order of each particle's sum (fluid
neighbours first, then static ones) is not, so results change at the rounding level. ``NeighbourGrid.split_static
= False`` gives the one grid of all particles.
"""

from __future__ import annotations

import numpy as np
import warp as wp


class NeighbourGrid:
    cell_ratio = 1.0  # hash-grid cell size / h (queries of radius h visit ceil(2 / ratio) + 1 cells per axis)
    split_static = True  # False: one grid of all particles even where a split neighbourhood is possible
    static_cell_ratio = 1.0  # cell size / h of the static grid of a split neighbourhood

    def __init__(self, model, split: bool | None = None):
        self.model = model
        self.cell = float(model.h) * self.cell_ratio
        lower = np.array(model.domain.lower, float)[: model.dim]
        upper = np.array(model.domain.upper, float)[: model.dim]
        cap = int(round((128 if model.dim == 3 else 1024) / min(1.0, self.cell_ratio)))  # at most 128^3 of size h
        cells = np.clip(np.ceil((upper - lower) / self.cell).astype(int), 1, cap)
        dims = list(cells) + [1] * (3 - model.dim)
        self.grid = wp.HashGrid(int(dims[0]), int(dims[1]), int(dims[2]), device=model.device)
        self.float64 = model.numerics.precision == "float64"
        self.points = wp.zeros(model.n, dtype=wp.vec3, device=model.device) if self.float64 else None
        self.split = False
        self.n_moving = model.n
        if self.split_static if split is None else split:
            n_moving = self._moving_prefix(model)
            self.split = n_moving is not None
            self.n_moving = n_moving if self.split else model.n
        if self.split:
            # built once and searched by the fluid only (the static particles read their lists): smaller cells pay
            self.static_cell = float(model.h) * self.static_cell_ratio
            cap = int(round((128 if model.dim == 3 else 1024) / min(1.0, self.static_cell_ratio)))
            cells = np.clip(np.ceil((upper - lower) / self.static_cell).astype(int), 1, cap)
            sdims = list(cells) + [1] * (3 - model.dim)
            self.static_grid = wp.HashGrid(int(sdims[0]), int(sdims[1]), int(sdims[2]), device=model.device)
            self.static_start = self.static_list = None

    @staticmethod
    def _moving_prefix(model):
        """The number of fluid particles where they come first, the rest are static walls and no axis is periodic
        (a split neighbourhood is possible); else None."""
        from .model import FLUID

        if not model.momentum or model.params.n_shift != 1:
            return None
        kind = model.kind.numpy()
        n_m = int(np.count_nonzero(kind == FLUID))
        if not 0 < n_m < model.n or not np.all(kind[:n_m] == FLUID):
            return None
        return n_m

    @property
    def id(self):
        return self.grid.id

    def build(self, x: wp.array):
        if self.float64:
            wp.launch(self.model.kernels.to_grid_points, dim=self.model.n, inputs=[x], outputs=[self.points],
                      device=self.model.device)
        else:
            self.points = x
        if not self.split:
            self.grid.build(self.points, self.cell)
            return
        self.grid.build(self.points[: self.n_moving], self.cell)
        if self.static_list is None:  # static walls never move: their grid and lists once
            self.static_grid.build(self.points[self.n_moving:], self.static_cell)
            self._static_lists(x)

    def _static_lists(self, x):
        m = self.model
        k = m.kernels
        n_s = m.n - self.n_moving
        self.static_start = wp.zeros(n_s + 1, dtype=wp.int32, device=m.device)
        self.static_list = wp.zeros(1, dtype=wp.int32, device=m.device)
        count = wp.zeros(n_s, dtype=wp.int32, device=m.device)
        nb = self.fill(k.Neighbourhood())
        nb.x = x
        wp.launch(k.static_neighbour_lists, dim=n_s, inputs=[nb, m.params.h, 0, self.static_start, count,
                                                               self.static_list], device=m.device)
        start = np.zeros(n_s + 1, dtype=np.int64)
        np.cumsum(count.numpy(), out=start[1:])
        if start[-1] >= 2**31:
            raise ValueError(f"{start[-1]} static neighbour pairs: too many for int32 indices")
        self.static_start = wp.array(start.astype(np.int32), dtype=wp.int32, device=m.device)
        self.static_list = wp.zeros(max(int(start[-1]), 1), dtype=wp.int32, device=m.device)
        nb = self.fill(k.Neighbourhood())
        nb.x = x
        wp.launch(k.static_neighbour_lists, dim=n_s, inputs=[nb, m.params.h, 1, self.static_start, count,
                                                               self.static_list], device=m.device)

    def fill(self, nb):
        """Set the grid fields of a kernels.Neighbourhood (grid, split, n_moving, static grid and lists)."""
        nb.grid = self.grid.id
        nb.split = int(self.split)
        nb.n_moving = int(self.n_moving)
        if self.split:
            nb.static_grid = self.static_grid.id
            if self.static_start is not None:
                nb.static_start = self.static_start
                nb.static_list = self.static_list
        return nb
