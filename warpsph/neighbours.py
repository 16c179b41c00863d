"""Neighbour search (Section 4.2): a ``wp.HashGrid`` with cell size h, rebuilt every evaluation.

The grid stores float32 points; the float64 engine keeps a float32 copy of its positions for it (the exact
distance test r < h is done in the engine's precision inside each kernel). Periodic axes are handled in the
kernels by querying the images of a particle shifted by the box length (Model.shifts).
"""

from __future__ import annotations

import numpy as np
import warp as wp


class NeighbourGrid:
    def __init__(self, model):
        self.model = model
        lower = np.array(model.domain.lower, float)[: model.dim]
        upper = np.array(model.domain.upper, float)[: model.dim]
        cells = np.clip(np.ceil((upper - lower) / model.h).astype(int), 1, 128 if model.dim == 3 else 1024)
        dims = list(cells) + [1] * (3 - model.dim)
        self.grid = wp.HashGrid(int(dims[0]), int(dims[1]), int(dims[2]), device=model.device)
        self.float64 = model.numerics.precision == "float64"
        self.points = wp.zeros(model.n, dtype=wp.vec3, device=model.device) if self.float64 else None

    @property
    def id(self):
        return self.grid.id

    def build(self, x: wp.array):
        if self.float64:
            wp.launch(self.model.kernels.to_grid_points, dim=self.model.n, inputs=[x], outputs=[self.points],
                      device=self.model.device)
        else:
            self.points = x
        self.grid.build(self.points, float(self.model.h))
