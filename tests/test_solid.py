"""Thermoelastic FEM substrate: patch tests, manufactured solutions with rates, analytic thermal stresses,
volumetric locking, solver agreement and input validation."""

import numpy as np
import pytest

from solid import (Constraint, read_mesh, write_fields, Elastic, Mesh, Substrate, Traction, box_mesh, clamp, graded_axis, refine_top, roller,
                   sample_structured, stress_fields)
from solid.verification import lame_cylinder, manufactured_errors

MAT = Elastic(E=300e9, nu=0.21, alpha=8.1e-6)


def distorted(mesh, amount, seed=0):
    rng = np.random.default_rng(seed)
    nodes = mesh.nodes.copy()
    lo, hi = nodes.min(0), nodes.max(0)
    interior = np.all((nodes > lo + 1e-12) & (nodes < hi - 1e-12), axis=1)
    h = np.min(np.diff(mesh.axes[0]))
    nodes[interior] += rng.uniform(-amount * h, amount * h, (interior.sum(), mesh.dim))
    return Mesh(nodes, mesh.elements, mesh.shape, None), interior


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("bbar", [True, False])
@pytest.mark.parametrize("method", ["direct", "amg"])
def test_patch_test_exact(dim, bbar, method):
    n = 5 if dim == 2 else 4
    ax = np.linspace(0.0, 1e-3, n)
    mesh, interior = distorted(box_mesh(*([ax] * dim)), 0.2, seed=dim)
    rng = np.random.default_rng(3)
    A = rng.normal(0, 1e-4, (dim, dim))
    c = rng.normal(0, 1e-7, dim)
    exact = mesh.nodes @ A.T + c
    boundary = np.flatnonzero(~interior)
    cons = [Constraint(np.array([k]), (i,), float(exact[k, i])) for k in boundary for i in range(dim)]
    sub = Substrate(mesh, MAT, cons, bbar=bbar, method=method, tol=1e-12)
    u, _ = sub.solve(sub.load_vector())
    assert np.abs(u - exact).max() < 1e-10 * np.abs(exact).max()
    _, sigma, _ = sub.gauss_point_stress(u)
    lam, G = MAT.lame
    eps = np.zeros((3, 3))
    eps[:dim, :dim] = 0.5 * (A + A.T)
    sigma_exact = lam * np.trace(eps) * np.eye(3) + 2 * G * eps
    assert np.abs(sigma - sigma_exact).max() < 1e-8 * np.abs(sigma_exact).max()


@pytest.mark.parametrize("dim,levels", [(2, (8, 16, 32)), (3, (4, 8))])
def test_manufactured_solution_rates(dim, levels):
    errs = [manufactured_errors(dim, n) for n in levels]
    for (eu0, es0), (eu1, es1) in zip(errs, errs[1:]):
        assert np.log2(eu0 / eu1) > 1.8  # displacement O(h^2)
        assert np.log2(es0 / es1) > 0.9  # stress O(h)
    assert errs[-1][0] < (0.02 if dim == 2 else 0.1)


@pytest.mark.parametrize("dim", [2, 3])
def test_free_block_uniform_heating_is_stress_free(dim):
    ax = np.linspace(0, 1e-3, 5)
    mesh, _ = distorted(box_mesh(*([ax] * dim)), 0.2)
    cons = [roller(mesh, "-" + a) for a in "xyz"[:dim]]  # removes rigid motion only
    sub = Substrate(mesh, MAT, cons)
    dT = np.full(mesh.n_nodes, 80.0)
    u, _ = sub.solve(sub.load_vector(temperature_rise=dT))
    sigma = sub.nodal_stress(u, dT)
    scale = MAT.E * MAT.alpha * 80.0
    strain = MAT.alpha * 80.0 * (1 + MAT.nu if dim == 2 else 1.0)  # plane strain: (1 + nu) alpha dT in-plane
    assert np.abs(u - strain * mesh.nodes).max() < 1e-9 * strain * 1e-3
    assert np.abs(sigma[:, :dim, :dim]).max() < 1e-8 * scale
    if dim == 2:  # plane strain keeps sigma_zz = -E alpha dT
        assert np.allclose(sigma[:, 2, 2], -scale, rtol=1e-9)


def test_thermal_stress_of_constrained_block():
    """Rollers on every face: sigma = -E alpha dT / (1 - 2 nu) 1. Rollers on the x faces only (plus the -y, -z
    symmetry planes): uniaxial sigma_xx = -E alpha dT, the rest zero."""
    ax = np.linspace(0, 2e-4, 4)
    mesh = box_mesh(ax, ax, ax)
    dT = np.full(mesh.n_nodes, 50.0)
    sub = Substrate(mesh, MAT, [roller(mesh, s + a) for a in "xyz" for s in "-+"])
    sigma = sub.nodal_stress(sub.solve(sub.load_vector(temperature_rise=dT))[0], dT)
    expect = -MAT.E * MAT.alpha * 50.0 / (1 - 2 * MAT.nu)
    assert np.allclose(sigma, expect * np.eye(3), rtol=0, atol=1e-9 * abs(expect))
    sub = Substrate(mesh, MAT, [roller(mesh, "-x"), roller(mesh, "+x"), roller(mesh, "-y"), roller(mesh, "-z")])
    sigma = sub.nodal_stress(sub.solve(sub.load_vector(temperature_rise=dT))[0], dT)
    expect = np.zeros((3, 3))
    expect[0, 0] = -MAT.E * MAT.alpha * 50.0
    assert np.allclose(sigma, expect, rtol=0, atol=1e-8 * MAT.E * MAT.alpha * 50.0)


def test_thin_heated_layer_surface_stress_converges_at_first_order():
    """A half-space heated through its surface (the paper's case under the impact point): dT = dT0 erfc(d / 2
    delta) at depth d, laterally constrained, free on top: sigma_xx = sigma_zz = -E alpha dT / (1 - nu), sigma_yy
    = 0 (plane strain as in 3D). The nodal surface von Mises falls short of E alpha dT0 / (1 - nu) by 37, 21, 11,
    5.6 % at 0.63 ... 5 elements per delta (the alumina's sqrt(alpha t) at 1.75 t_c over dx = 5 ... 0.625 um):
    first order (docs/verification.md, resolution study of the paper's case)."""
    from scipy.special import erfc

    delta, depth, dT0 = 3.14e-6, 40e-6, 16.5
    expect = MAT.E * MAT.alpha * dT0 / (1 - MAT.nu)
    shortfall = []
    for dx in (5e-6, 2.5e-6, 1.25e-6, 0.625e-6):
        mesh = box_mesh(np.linspace(0, 2 * dx, 3), np.linspace(-depth, 0, int(round(depth / dx)) + 1))
        dT = dT0 * erfc(-mesh.nodes[:, 1] / (2 * delta))
        sub = Substrate(mesh, MAT, [roller(mesh, "-x"), roller(mesh, "+x"), roller(mesh, "-y")])
        sigma = sub.nodal_stress(sub.solve(sub.load_vector(temperature_rise=dT))[0], dT)
        top = sigma[np.argmax(mesh.nodes[:, 1])]
        assert top[0, 0] == pytest.approx(top[2, 2], rel=1e-9)  # equibiaxial
        shortfall.append(1 - stress_fields(top[None])["von_mises"][0] / expect)
    assert 0 < shortfall[-1] < 0.06, shortfall
    rates = [a / b for a, b in zip(shortfall, shortfall[1:])]
    assert all(1.6 < r < 2.2 for r in rates), (shortfall, rates)


def test_refined_top_grows_from_its_spacing_and_keeps_the_nodes_below():
    """refine_top: elements of the given depth at the top, each the last x 1.5, until the next would reach the
    axis's top spacing; the axis's nodes deeper than a quarter spacing below the last new one are kept exactly."""
    dx = 5e-6
    axis = graded_axis(-1e-4, 0.0, dx, fine=(-10e-6, 0.0), growth=1.5)
    refined = refine_top(axis, dx / 8)
    d = np.diff(refined)[::-1]  # from the top down
    np.testing.assert_allclose(d[:5], dx / 8 * 1.5 ** np.arange(5), rtol=1e-12)
    assert np.all(d > 0) and d[5] >= 0.25 * dx
    kept = axis[axis < refined[-6] - 0.25 * dx]
    np.testing.assert_array_equal(refined[:len(kept)], kept)
    np.testing.assert_array_equal(refine_top(axis, dx), axis)  # nothing to refine
    for bad in (0.0, 2 * dx):
        with pytest.raises(ValueError, match="surface spacing"):
            refine_top(axis, bad)


def test_refined_top_removes_the_fe_shortfall_of_a_thin_heated_layer():
    """The thin heated layer above on the droplet case's depth axis at dx = 5 um (elements 1.6 delta deep: 37 %
    short): with the top refined to dx / 16 the surface stress comes within 4 % of E alpha dT0 / (1 - nu)."""
    from scipy.special import erfc

    delta, dT0, dx = 3.14e-6, 16.5, 5e-6
    expect = MAT.E * MAT.alpha * dT0 / (1 - MAT.nu)
    depth = graded_axis(-40e-6, 0.0, dx, fine=(-10e-6, 0.0), growth=1.5)
    shortfall = {}
    for name, axis in (("plain", depth), ("refined", refine_top(depth, dx / 16))):
        mesh = box_mesh(np.linspace(0, 2 * dx, 3), axis)
        dT = dT0 * erfc(-mesh.nodes[:, 1] / (2 * delta))
        sub = Substrate(mesh, MAT, [roller(mesh, "-x"), roller(mesh, "+x"), roller(mesh, "-y")])
        sigma = sub.nodal_stress(sub.solve(sub.load_vector(temperature_rise=dT))[0], dT)
        top = sigma[np.argmax(mesh.nodes[:, 1])]
        shortfall[name] = 1 - stress_fields(top[None])["von_mises"][0] / expect
    assert 0.3 < shortfall["plain"] < 0.45 and 0 < shortfall["refined"] < 0.04, shortfall


@pytest.mark.parametrize("dim", [2, 3])
def test_uniform_traction(dim):
    ax = np.linspace(0, 1e-3, 4)
    mesh, _ = distorted(box_mesh(*([ax] * dim)), 0.15)
    t = np.zeros(dim)
    t[0] = 2e6
    cons = [roller(mesh, "-" + a) for a in "xyz"[:dim]]
    sub = Substrate(mesh, MAT, cons)
    u, _ = sub.solve(sub.load_vector(tractions=[Traction("+x", tuple(t))]))
    sigma = sub.nodal_stress(u)
    expect = np.zeros((3, 3))
    expect[0, 0] = 2e6
    if dim == 2:
        expect[2, 2] = MAT.nu * 2e6  # plane strain
    assert np.allclose(sigma, expect, atol=1e-6 * 2e6)


def test_bbar_removes_volumetric_locking():
    err_bbar = lame_cylinder(8, 12, 0.4999, bbar=True)
    err_full = lame_cylinder(8, 12, 0.4999, bbar=False)
    assert err_bbar < 0.01
    assert err_full > 10 * err_bbar
    assert lame_cylinder(8, 12, 0.3, bbar=True) < 0.01  # and nothing lost in the compressible case


def test_amg_matches_direct_and_warm_start_saves_iterations():
    ax = graded_axis(0.0, 1e-3, 2.5e-5, fine=(4e-4, 6e-4), growth=1.3)
    az = graded_axis(0.0, 2.6e-4, 2.5e-5, fine=(1.6e-4, 2.6e-4), growth=1.3)
    mesh = box_mesh(ax, ax, az)
    cons = [clamp(mesh, f) for f in ("-x", "+x", "-y", "+y")]
    rng = np.random.default_rng(0)
    top = mesh.face_nodes("+z")
    forces = np.zeros((mesh.n_nodes, 3))
    forces[top, 2] = -rng.uniform(0, 1e-3, len(top))
    amg = Substrate(mesh, MAT, cons, method="amg", tol=1e-10)
    direct = Substrate(mesh, MAT, cons, method="direct")
    u_amg, info_cold = amg.solve(amg.load_vector(forces=forces))
    u_dir, _ = direct.solve(direct.load_vector(forces=forces))
    assert np.abs(u_amg - u_dir).max() < 1e-7 * np.abs(u_dir).max()
    assert info_cold.relative_residual < 1e-10
    _, info_warm = amg.solve(amg.load_vector(forces=forces * 1.01))
    assert info_warm.iterations < info_cold.iterations


def test_graded_axis_fine_zone_is_exact_lattice():
    ax = graded_axis(-1e-3, 1e-3, 2.5e-6, fine=(-1.5e-4, 1.5e-4), growth=1.2, max_spacing=1e-4)
    fine = ax[(ax >= -1.5e-4 - 1e-15) & (ax <= 1.5e-4 + 1e-15)]
    assert len(fine) == 121
    np.testing.assert_allclose(fine, -1.5e-4 + 2.5e-6 * np.arange(121), rtol=0, atol=1e-18)
    d = np.diff(ax)
    assert ax[0] == -1e-3 and ax[-1] == 1e-3 and np.all(d > 0) and d.max() <= 1e-4 * 1.5
    assert len(ax) < 250  # versus 801 uniform nodes


def test_sampling_and_fields():
    ax = np.linspace(0, 1, 5)
    mesh = box_mesh(ax, ax, ax)
    vals = mesh.nodes @ np.array([1.0, 2.0, 3.0])
    pts = np.array([[0.3, 0.45, 0.9], [1.0, 0.0, 0.5]])
    np.testing.assert_allclose(sample_structured(mesh, vals, pts), pts @ np.array([1.0, 2.0, 3.0]))
    sigma = np.zeros((2, 3, 3))
    sigma[0, 0, 0] = 1.0
    sigma[1] = np.eye(3)
    f = stress_fields(sigma)
    np.testing.assert_allclose(f["von_mises"], [1.0, 0.0], atol=1e-14)
    np.testing.assert_allclose(f["principal_1"], [1.0, 1.0])


@pytest.mark.parametrize("make,match", [
    (lambda: Elastic(E=0.0, nu=0.2), "Young"),
    (lambda: Elastic(E=1e9, nu=0.5), "Poisson"),
    (lambda: Elastic(E=1e9, nu=-1.0), "Poisson"),
])
def test_bad_material(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_unconstrained_body_refused():
    mesh = box_mesh(np.linspace(0, 1, 3), np.linspace(0, 1, 3), np.linspace(0, 1, 3))
    with pytest.raises(ValueError, match="rigid-body"):
        Substrate(mesh, MAT, [])
    with pytest.raises(ValueError, match="rigid-body"):
        Substrate(mesh, MAT, [roller(mesh, "-z")])  # in-plane motion still free


def test_inverted_element_refused():
    mesh = box_mesh(np.linspace(0, 1, 3), np.linspace(0, 1, 3))
    elements = mesh.elements.copy()
    elements[1] = elements[1][::-1]
    with pytest.raises(ValueError, match="element 1 is inverted"):
        Substrate(Mesh(mesh.nodes, elements, mesh.shape, mesh.axes), MAT, [clamp(mesh, "-x")])


def test_write_and_read_back_through_meshio(tmp_path):
    ax = np.linspace(0, 1e-3, 4)
    mesh = box_mesh(ax, ax, np.linspace(0, 2e-4, 3))
    sub = Substrate(mesh, MAT, [clamp(mesh, "-z")])
    dT = np.linspace(0, 10, mesh.n_nodes)
    u, _ = sub.solve(sub.load_vector(temperature_rise=dT))
    path = tmp_path / "substrate.vtu"
    write_fields(path, mesh, u, dT, sub.nodal_stress(u, dT))
    back = read_mesh(path)
    np.testing.assert_allclose(back.nodes, mesh.nodes)
    np.testing.assert_array_equal(back.elements, mesh.elements)
    import meshio

    data = meshio.read(path).point_data
    np.testing.assert_allclose(data["displacement"], u)
    assert {"von_mises", "sigma_xx", "principal_1", "temperature_rise"} <= set(data)
    # a mesh read back solves the same problem
    sub2 = Substrate(back, MAT, [Constraint(back.face_nodes("-z"), (0, 1, 2))])
    u2, _ = sub2.solve(sub2.load_vector(temperature_rise=dT))
    np.testing.assert_allclose(u2, u, rtol=1e-6, atol=1e-6 * np.abs(u).max())


def test_element_shapes_share_the_geometry_of_translates():
    """ElementShapes: a graded box mesh has few shapes; K, the thermal load and the Gauss-point stresses from
    the shared geometry match element-by-element geometry to rounding; a distorted mesh keeps one shape per
    element."""
    import scipy.sparse as sp

    from solid.fem import ElementGeometry, ElementShapes, element_stiffness, element_thermal_load, gauss_stress

    ax = graded_axis(-4e-4, 4e-4, 2.5e-5, fine=(-1e-4, 1e-4), growth=1.5)
    depth = graded_axis(-3e-4, 0.0, 2.5e-5, fine=(-1e-4, 0.0), growth=1.5)
    mesh = box_mesh(ax, ax, depth)
    sub = Substrate(mesh, MAT, [clamp(mesh, "-z")], method="direct")
    n_el = len(mesh.elements)
    assert sub.shapes.count <= n_el / 15  # 100 shapes among 1,792 elements
    geo = ElementGeometry(mesh, np.arange(n_el))  # element by element
    Ke = element_stiffness(geo, MAT)
    dofs = (mesh.elements[:, :, None] * 3 + np.arange(3)).reshape(n_el, -1)
    K_ref = sp.coo_matrix((Ke.ravel(), (np.repeat(dofs, 24, axis=1).ravel(), np.tile(dofs, (1, 24)).ravel())),
                          shape=(sub.ndof, sub.ndof)).tocsr()
    K = sub.assemble()
    assert abs(K - K_ref).max() <= 1e-13 * abs(K_ref).max()
    rng = np.random.default_rng(5)
    rise = rng.uniform(0.0, 10.0, mesh.n_nodes)
    u = rng.normal(0.0, 1e-8, (mesh.n_nodes, 3))
    f_ref = np.zeros(sub.ndof)
    np.add.at(f_ref, dofs.ravel(), element_thermal_load(geo, MAT, rise[mesh.elements]).ravel())
    f = sub.load_vector(temperature_rise=rise)
    assert np.abs(f - f_ref).max() <= 1e-13 * np.abs(f_ref).max()
    s_ref = gauss_stress(geo, MAT, u[mesh.elements], rise[mesh.elements])
    _, s, _ = sub.gauss_point_stress(u, rise)
    assert np.abs(s - s_ref).max() <= 1e-12 * np.abs(s_ref).max()
    bent, _ = distorted(box_mesh(*([np.linspace(0, 1e-3, 5)] * 3)), 0.2)
    assert ElementShapes(bent).count == len(bent.elements)


def test_column_smoother_same_answer_fewer_iterations_symmetric():
    """A 2D substrate refined at its surface (top element dx / 16 under lateral dx: aspect 16) with a thin heated
    layer: smoother 'columns' gives the point smoother's displacement to the CG tolerance in a fraction of the
    iterations (17 against 81), and its V-cycle is a symmetric operator (a valid CG preconditioner)."""
    from scipy.special import erfc

    from solid.column_smoother import thin_top_layers

    dx = 5e-6
    lateral = graded_axis(-4e-4, 4e-4, dx, fine=(-1e-4, 1e-4), growth=1.5)
    depth = refine_top(graded_axis(-2e-4, 0.0, dx, fine=(-10e-6, 0.0), growth=1.5), dx / 16)
    mesh = box_mesh(lateral, depth)
    assert thin_top_layers(mesh.axes) == 9  # the elements under 10 um deep (twice the lateral dx)
    dT = 16.5 * erfc(-mesh.nodes[:, 1] / (2 * 3.14e-6)) * (np.abs(mesh.nodes[:, 0]) < 1e-4)
    runs = {}
    for smoother in ("point", "columns"):
        sub = Substrate(mesh, MAT, [clamp(mesh, "-x"), clamp(mesh, "+x"), clamp(mesh, "-y")], tol=1e-8,
                        smoother=smoother)
        runs[smoother] = (sub,) + tuple(sub.solve(sub.load_vector(temperature_rise=dT)))
    (_, u_point, info_point), (sub, u_col, info_col) = runs["point"], runs["columns"]
    assert "columns of the top 9" in sub.timings.setup_method
    assert np.linalg.norm(u_col - u_point) <= 1e-6 * np.linalg.norm(u_point)
    assert info_col.iterations <= 0.5 * info_point.iterations, (info_col.iterations, info_point.iterations)
    rng = np.random.default_rng(3)
    x, y = rng.standard_normal((2, sub.ndof))
    assert abs(y @ (sub._M @ x) - x @ (sub._M @ y)) <= 1e-10 * np.linalg.norm(sub._M @ x) * np.linalg.norm(y)
    with pytest.raises(ValueError, match="smoother"):
        Substrate(mesh, MAT, [clamp(mesh, "-x")], smoother="lines")
