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


@pytest.mark.parametrize("dim", [2, 3])
def test_split_neighbourhood_matches_brute_force(dim):
    """Fluid first, then static walls (NeighbourGrid.split): the fluid grid, the static grid and the static
    particles' lists give every particle the same neighbour set as brute force, and as one grid of all particles."""
    from warpsph.model import WALL
    from warpsph.neighbours import NeighbourGrid

    rng = np.random.default_rng(7 + dim)
    dx = 0.05
    lower, upper = np.zeros(3), np.array([0.5, 0.4, 0.35])
    n_f, n_w = (500, 400) if dim == 2 else (700, 800)
    x = np.zeros((n_f + n_w, 3))
    x[:, :dim] = rng.uniform(lower[:dim], upper[:dim], (n_f + n_w, dim))
    x[n_f + 1] = x[n_f]  # coincident static particles: not neighbours of each other (r = 0)
    kind = np.concatenate([np.full(n_f, FLUID), np.full(n_w, WALL)])
    model = Model(dim, Particles(x, kind), Fluid(), Numerics(dx=dx, precision="float64"),
                  Domain(tuple(lower), tuple(upper)), device=DEVICE)
    solver = Solver(model)
    assert solver.grid.split
    count, nbrs = solver.neighbour_lists(model.initial_state(), max_neighbours=512)
    ref = brute_force(x, model.h, lower, upper, (False, False, False), dim)
    for i in range(n_f + n_w):
        got = nbrs[i, : count[i]]
        assert len(got) == len(set(got)), f"particle {i} sees a neighbour twice"
        assert set(got) == ref[i] - ({n_f, n_f + 1} - {i} if i in (n_f, n_f + 1) else set()), \
            f"particle {i}: split neighbourhood and brute force differ"
    assert np.mean(count) > 5
    NeighbourGrid.split_static = False
    try:
        one = Solver(model)
        assert not one.grid.split
        count1, nbrs1 = one.neighbour_lists(model.initial_state(), max_neighbours=512)
    finally:
        NeighbourGrid.split_static = True
    assert np.array_equal(count, count1)
    for i in range(n_f + n_w):
        assert set(nbrs[i, : count[i]]) == set(nbrs1[i, : count1[i]])
