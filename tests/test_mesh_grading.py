"""Issue 9 item 2: the droplet substrate mesh's CG iterations come from its element aspect ratios."""

import pytest

from tools.bench_mesh_grading import bench


@pytest.mark.parametrize("fe_mesh,cap", [("lattice", 8), ("graded", 10)])
def test_aspect_ratio_cap_keeps_cg_iterations_low(fe_mesh, cap):
    """2D droplet substrate at the paper's dx = 2.5 um (6 patch layers), synthetic impact load, AMG-CG to 1e-6
    from zero: the tensor-product grading (growth 1.5) pairs 2.5 um deep top layers with lateral elements up to
    ~200 um (aspect ratios 77 lattice-tied, 98 graded) and CG needs 43 and 35 iterations; capping the aspect
    ratio (fe_max_aspect: 8 lattice-tied, 10 graded) brings it to <= 25 (measured 23 and 22) for 1.6 x and
    1.3 x the dofs."""
    base = ["dim=2", "dx=2.5e-6", "patch_layers=6", f"fe_mesh={fe_mesh}", "fe_surface_spacing=0"]  # no refined top
    free = bench(base, ["default"])
    capped = bench(base + [f"fe_max_aspect={cap}"], ["default"])
    assert free["max_aspect_ratio"] > 50 and capped["max_aspect_ratio"] <= cap
    assert free["iterations"]["default"] >= 33
    assert capped["iterations"]["default"] <= 25
    assert capped["dofs"] < 1.8 * free["dofs"]


def test_surface_spacing_refines_the_top_of_the_graded_mesh_only():
    """fe_surface_spacing: the graded droplet mesh's top element that deep, the lateral axes and the deeper nodes
    as without it; refused on the lattice mesh (its nodes are the particles) and outside (0, dx]."""
    import numpy as np

    from cases.droplet_impact import Params, substrate_mesh
    from warpsph.scene import make_params

    base = {"dim": 2, "dx": 5e-6, "patch_layers": 3, "fe_mesh": "graded"}
    plain = substrate_mesh(make_params(Params, {**base, "fe_surface_spacing": 0.0}))
    auto = make_params(Params, base)  # None: a tenth of sqrt(alpha_s t_end) on the graded mesh, 0 on the lattice one
    assert auto.fe_surface_spacing == pytest.approx(0.1 * (auto.solid_conductivity / (
        auto.solid_density * auto.solid_specific_heat) * auto.end_time * auto.contact_time) ** 0.5, rel=1e-12)
    assert make_params(Params, {**base, "fe_mesh": "lattice"}).fe_surface_spacing == 0.0
    refined = substrate_mesh(make_params(Params, {**base, "fe_surface_spacing": 3.125e-7}))
    depth_plain, depth = plain.axes[1], refined.axes[1]
    assert depth[-1] == 0.0 and depth[-1] - depth[-2] == pytest.approx(3.125e-7, rel=1e-12)
    np.testing.assert_array_equal(refined.axes[0], plain.axes[0])
    np.testing.assert_array_equal(depth[depth < -10e-6], depth_plain[depth_plain < -10e-6])
    for bad, word in (({"fe_surface_spacing": 1e-5}, "fe_surface_spacing"),
                      ({"fe_surface_spacing": 1e-7, "fe_mesh": "lattice"}, "fe_mesh=graded")):
        with pytest.raises(ValueError, match=word):
            make_params(Params, {**base, **bad})
