"""Issue 9 item 3: particle loads onto an FE mesh independent of the particle lattice (solid.transfer)."""

import numpy as np
import pytest

from solid import box_mesh, graded_axis
from solid.transfer import lattice_of, particle_transfer, shape_function_matrix, tied_transfer


def _lattice(origin, dx, counts, seed=0):
    """Lattice points origin + dx k (k < counts per axis), shuffled (the transfer must not rely on the order)."""
    grids = np.meshgrid(*[o + dx * np.arange(n) for o, n in zip(origin, counts)], indexing="ij")
    pts = np.stack([g.ravel() for g in grids], axis=1)
    return pts[np.random.default_rng(seed).permutation(len(pts))]


def _graded_mesh(dim):
    """A mesh graded unlike the lattice: laterally spacing 2.5 dx then growing, in depth dx then growing; the
    lattice's lateral edges fall inside elements."""
    dx = 1e-6
    lateral = graded_axis(-40e-6, 40e-6, 2.5e-6, fine=(-10e-6, 10e-6), growth=1.4)
    depth = graded_axis(-30e-6, 0.0, 1.3e-6, fine=(-2.6e-6 * 3, 0.0), growth=1.3)
    axes = (lateral, depth) if dim == 2 else (lateral, graded_axis(-30e-6, 30e-6, 3e-6, fine=(-9e-6, 9e-6),
                                                                   growth=1.3), depth)
    return box_mesh(*axes), dx


@pytest.mark.parametrize("dim", [2, 3])
def test_force_transfer_conserves_force_and_moment(dim):
    """Random particle forces on a lattice (spacing dx) inside a mesh graded independently of it: the nodal
    forces have the same total force and the same total moment about an off-centre point to 1e-12 relative;
    a particle on a node gives its whole force to that node."""
    mesh, dx = _graded_mesh(dim)
    counts = (23, 5) if dim == 2 else (23, 17, 5)
    origin = (-11e-6, -4e-6) if dim == 2 else (-11e-6, -8e-6, -4e-6)
    pos = _lattice(origin, dx, counts)
    rng = np.random.default_rng(1)
    F = rng.normal(size=(len(pos), dim)) * 1e-3
    tr = particle_transfer(mesh, pos, dx)
    f = tr.nodal_forces(F)
    total = np.abs(F).sum()
    np.testing.assert_allclose(f.sum(axis=0), F.sum(axis=0), rtol=0, atol=1e-12 * total)
    ref = np.array([3e-6, -2e-6, 1e-6])[:dim]

    def moment(x, force):
        r = x - ref
        if dim == 2:
            return np.sum(r[:, 0] * force[:, 1] - r[:, 1] * force[:, 0])
        return np.cross(r, force).sum(axis=0)

    lever = np.abs(pos - ref).max()
    np.testing.assert_allclose(moment(mesh.nodes, f), moment(pos, F), rtol=0, atol=1e-12 * total * lever)
    assert tr.force.shape == (mesh.n_nodes, len(pos))
    # a point exactly on a node: the top-face centre (0, ..., 0) is a node of both
    on_node = np.flatnonzero(np.all(np.abs(pos) < 1e-15, axis=1))
    node = np.flatnonzero(np.all(np.abs(mesh.nodes) < 1e-15, axis=1))
    assert len(on_node) == 1 and len(node) == 1
    row = tr.force[:, on_node[0]].toarray().ravel()
    assert row[node[0]] == pytest.approx(1.0, abs=1e-14) and np.abs(row).sum() == pytest.approx(1.0, abs=1e-14)


@pytest.mark.parametrize("dim", [2, 3])
def test_temperature_transfer_reproduces_linear_fields_and_is_zero_outside(dim):
    """A linear temperature rise on the particles is reproduced exactly at the FE nodes inside the lattice's
    box; nodes outside it get zero; a bilinear (trilinear) product field too, being multilinear."""
    mesh, dx = _graded_mesh(dim)
    counts = (23, 5) if dim == 2 else (23, 17, 5)
    origin = (-11e-6, -4e-6) if dim == 2 else (-11e-6, -8e-6, -4e-6)
    pos = _lattice(origin, dx, counts, seed=3)
    coef = np.array([2.0e6, -3.0e6, 5.0e6])[:dim]

    def linear(x):
        return 40.0 + x @ coef

    def product(x):
        return 10.0 + np.prod(x * 1e5 + 2.0, axis=1)

    tr = particle_transfer(mesh, pos, dx)
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    inside = np.all((mesh.nodes >= lo - 1e-15) & (mesh.nodes <= hi + 1e-15), axis=1)
    assert 10 < inside.sum() < mesh.n_nodes / 2
    for field in (linear, product):
        got = tr.nodal_temperature_rise(field(pos))
        np.testing.assert_allclose(got[inside], field(mesh.nodes[inside]), rtol=1e-12)
        assert np.all(got[~inside] == 0.0)
    assert set(tr.loaded_nodes) >= set(np.flatnonzero(inside))


def test_shape_function_matrix_interpolates_nodal_fields():
    """N(x_p) applied to a nodal field: exact for a trilinear field, independent of the element the point is
    taken in (points on element faces and nodes included)."""
    mesh, _ = _graded_mesh(3)
    rng = np.random.default_rng(5)
    lo = mesh.nodes.min(axis=0)
    hi = mesh.nodes.max(axis=0)
    pts = np.concatenate([lo + rng.random((200, 3)) * (hi - lo), mesh.nodes[::7]])
    N = shape_function_matrix(mesh, pts)

    def field(x):
        return (1 + x[:, 0] * 1e4) * (2 - x[:, 1] * 3e4) * (0.5 + x[:, 2] * 1e5)

    np.testing.assert_allclose(N @ field(mesh.nodes), field(pts), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(N.sum(axis=1).A1, 1.0, rtol=0, atol=1e-14)


def test_tied_transfer_copies_loads():
    mesh, _ = _graded_mesh(2)
    nodes = np.array([5, 0, 17, 3])
    tr = tied_transfer(mesh.n_nodes, nodes)
    F = np.arange(8.0).reshape(4, 2)
    f = tr.nodal_forces(F)
    np.testing.assert_array_equal(f[nodes], F)
    assert np.count_nonzero(f) == np.count_nonzero(F)
    np.testing.assert_array_equal(tr.nodal_temperature_rise(np.array([1.0, 2, 3, 4]))[nodes], [1, 2, 3, 4])
    np.testing.assert_array_equal(tr.loaded_nodes, np.sort(nodes))
    with pytest.raises(ValueError, match="same FE node"):
        tied_transfer(mesh.n_nodes, [1, 1])


def test_transfer_refuses_bad_input():
    mesh, dx = _graded_mesh(2)
    pos = _lattice((-5e-6, -3e-6), dx, (6, 4))
    with pytest.raises(ValueError, match="outside the FE mesh"):
        particle_transfer(mesh, pos + np.array([0.0, 4e-6]), dx)
    with pytest.raises(ValueError, match="not on a lattice"):
        lattice_of(pos + np.array([[0.3e-6, 0.0]] + [[0.0, 0.0]] * (len(pos) - 1)), dx)
    with pytest.raises(ValueError, match="fill their bounding box"):
        lattice_of(pos[1:], dx)
    with pytest.raises(ValueError, match="dx must be positive"):
        lattice_of(pos, 0.0)
    with pytest.raises(ValueError, match="same lattice point"):
        interior = np.flatnonzero(np.all((pos > pos.min(axis=0)) & (pos < pos.max(axis=0)), axis=1))[0]
        lattice_of(np.concatenate([np.delete(pos, interior, axis=0), pos[[interior - 1]]]), dx)


def test_droplet_case_graded_mesh_against_lattice_tied():
    """The 2D droplet case built with fe_mesh=graded (lateral spacing 2 dx over the patch, aspect ratio capped
    at 10) and with the lattice-tied mesh, loaded by the same particle loads (a hot spot and a force patch,
    tools.bench_mesh_grading.synthetic_loads): same total force, peak surface von Mises within 2 % and peak
    surface temperature rise equal (its maximum sits on a node of both meshes), on fewer dofs; the recorder's
    surface nodes lie on the top face inside the patch and its depth line on the axis, top to bottom."""
    from cases import droplet_impact
    from tools.bench_mesh_grading import synthetic_loads
    from solid import von_mises
    from warpsph.scene import make_params

    peaks = {}
    for mesh_kind in ("lattice", "graded"):
        p = make_params(droplet_impact.Params, {"dim": 2, "fe_mesh": mesh_kind, "fe_max_aspect": 10.0,
                                                "plots": False, "fe_surface_spacing": 0.0})  # the lateral meshes alone
        scene = droplet_impact.build(p, "cpu")
        coupling, recorder = scene.extra["coupling"], scene.extra["recorder"]
        mesh = coupling.substrate.mesh
        pos = np.asarray(scene.model.particles.positions, float)[coupling.particle_index, :2]
        forces, rise = synthetic_loads(p, pos)
        f = coupling.transfer.nodal_forces(forces)
        dT = coupling.transfer.nodal_temperature_rise(rise)
        np.testing.assert_allclose(f.sum(axis=0), forces.sum(axis=0), rtol=1e-12)
        sub = coupling.substrate
        u, info = sub.solve(sub.load_vector(forces=f, temperature_rise=dT))
        vm = von_mises(sub.nodal_stress(u, dT))
        surface, line = mesh.nodes[recorder.surface], mesh.nodes[recorder.depth_line]
        assert np.all(surface[:, 1] == 0.0) and np.abs(surface[:, 0]).max() <= 0.5 * p.patch_width * (1 + 1e-9)
        assert np.all(line[:, 0] == 0.0) and line[0, 1] == 0.0 and line[-1, 1] == -p.substrate_thickness
        assert np.all(np.diff(line[:, 1]) < 0)
        peaks[mesh_kind] = (vm[recorder.surface].max(), dT[recorder.surface].max(), sub.ndof)
    (vm_l, t_l, n_l), (vm_g, t_g, n_g) = peaks["lattice"], peaks["graded"]
    assert abs(vm_g / vm_l - 1) < 0.02, peaks
    assert t_g == pytest.approx(t_l, rel=1e-12)
    assert n_g < 0.7 * n_l


def test_droplet_fe_mesh_parameters_refused():
    from cases import droplet_impact
    from warpsph.scene import make_params

    for change, match in (({"fe_mesh": "tied"}, "fe_mesh"), ({"fe_lateral_spacing": -1e-6}, "fe_lateral_spacing"),
                          ({"fe_depth_growth": 0.9}, "fe_depth_growth"), ({"fe_max_aspect": 0.5}, "fe_max_aspect"),
                          ({"fe_mesh": "graded", "fe_lateral_spacing": 2e-3}, "fe_lateral_spacing")):
        with pytest.raises(ValueError, match=match):
            make_params(droplet_impact.Params, change)


def test_coupling_takes_a_tied_map_or_a_transfer():
    """Coupling: exactly one of node_index and transfer; a transfer of the wrong shape is refused; node_index
    after construction lists the loaded nodes (tied: in particle order)."""
    from types import SimpleNamespace

    from warpsph.coupling import Coupling

    mesh, dx = _graded_mesh(2)
    sub = SimpleNamespace(mesh=mesh, dim=2)
    pos = _lattice((-5e-6, -3e-6), dx, (6, 4))
    tr = particle_transfer(mesh, pos, dx)
    with pytest.raises(ValueError, match="exactly one"):
        Coupling(sub, np.arange(len(pos)))
    with pytest.raises(ValueError, match="exactly one"):
        Coupling(sub, np.arange(len(pos)), np.arange(len(pos)), transfer=tr)
    with pytest.raises(ValueError, match="must map"):
        Coupling(sub, np.arange(len(pos) - 1), transfer=tr)
    c = Coupling(sub, np.arange(len(pos)), transfer=tr)
    np.testing.assert_array_equal(c.node_index, tr.loaded_nodes)
    tied = Coupling(sub, np.arange(3), np.array([7, 2, 5]))
    np.testing.assert_array_equal(tied.node_index, [7, 2, 5])
