"""Hash-grid neighbour sets against brute-force O(N^2) search, with and without periodic axes."""

import numpy as np
from conftest import DEVICE
import pytest

from sph_reference import pair_geometry
from warpsph.model import FLUID, Domain, Fluid, Model, Numerics, Particles
from warpsph.solver import Solver


def brute_force(x, h, lower, upper, periodic, dim):
    _, _, nb, _ = pair_geometry(x, lower, upper, periodic, dim, h)
    return [set(np.flatnonzero(nb[i])) for i in range(len(x))]


@pytest.mark.parametrize("dim,periodic", [(2, (False, False, False)), (2, (True, False, False)),
                                          (2, (True, True, False)), (3, (False, False, False)),
                                          (3, (True, True, True))])
def test_hash_grid_matches_brute_force(dim, periodic):
    rng = np.random.default_rng(dim + sum(periodic))
    dx = 0.05
    lower, upper = np.zeros(3), np.array([0.5, 0.4, 0.35])
    n = 900 if dim == 2 else 1500
    x = np.zeros((n, 3))
    x[:, :dim] = rng.uniform(lower[:dim], upper[:dim], (n, dim))
    model = Model(dim, Particles(x, np.full(n, FLUID)), Fluid(), Numerics(dx=dx, precision="float64"),
                  Domain(tuple(lower), tuple(upper), periodic), device=DEVICE)
    solver = Solver(model)
    count, nbrs = solver.neighbour_lists(model.initial_state(), max_neighbours=512)
    assert count.max() < 512
    ref = brute_force(x, model.h, lower, upper, periodic, dim)
    for i in range(n):
        got = nbrs[i, : count[i]]
        assert len(got) == len(set(got)), f"particle {i} sees a neighbour twice"
        assert set(got) == ref[i], f"particle {i}: hash grid and brute force differ"
    assert np.mean(count) > 5
