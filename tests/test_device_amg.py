"""The Warp AMG-CG (solid.device_amg) against the host pyamg solve of the same hierarchy, and the on-disk cache.

Warp's CPU device runs the same kernels as CUDA, so CI (no GPU) covers the device code; tools/bench_solid.py
repeats the comparison on a GPU.
"""

import numpy as np
import pyamg
import pytest

from solid import Elastic, Substrate, box_mesh, clamp, graded_axis

MAT = Elastic(E=300e9, nu=0.21, alpha=8.1e-6)


def plate(dim):
    """A small graded plate like the droplet substrate: fine zone at the top centre, clamped sides."""
    ax = graded_axis(-3e-4, 3e-4, 2.5e-5, fine=(-5e-5, 5e-5), growth=1.5)
    az = graded_axis(-1.5e-4, 0.0, 2.5e-5, fine=(-5e-5, 0.0), growth=1.5)
    mesh = box_mesh(ax, ax, az) if dim == 3 else box_mesh(ax, az)
    faces = ["-x", "+x"] + (["-y", "+y"] if dim == 3 else [])
    return mesh, [clamp(mesh, f) for f in faces]


def loads(mesh):
    up = mesh.dim - 1
    x = mesh.nodes
    r = np.linalg.norm(x[:, :up], axis=1)
    dT = 60.0 * np.exp(x[:, up] / 3e-5) * np.exp(-(r / 1e-4) ** 2)
    forces = np.zeros_like(x)
    top = np.abs(x[:, up]) < 1e-12
    forces[top & (r < 6e-5), up] = -1e-3
    return forces, dT


@pytest.mark.parametrize("dim", [2, 3])
def test_device_cg_matches_host_cg_of_the_same_hierarchy(dim):
    mesh, cons = plate(dim)
    sub = Substrate(mesh, MAT, cons, tol=1e-8, device="cpu")
    forces, dT = loads(mesh)
    f = sub.load_vector(forces=forces, temperature_rise=dT)
    u_dev, info = sub.solve(f, warm_start=False)
    assert info.method == "amg-cg on cpu"
    # host: pyamg's own CG with the very hierarchy (Chebyshev smoothers, host mirror) the device runs
    rhs = f - sub._lift
    rhs[sub._fixed] = 0.0
    residuals = []
    u_host, status = pyamg.krylov.cg(sub._K_free, rhs, x0=np.zeros(sub.ndof), tol=1e-8, M=sub._M,
                                     residuals=residuals)
    assert status == 0
    assert abs(info.iterations - (len(residuals) - 1)) <= 2
    scale = np.abs(u_host).max()
    assert np.abs(u_dev.ravel() - u_host).max() < 1e-6 * scale
    # and the default host path (Gauss-Seidel smoothing) gives the same displacement to the tolerance
    u_gs, _ = Substrate(mesh, MAT, cons, tol=1e-10).solve(f)
    assert np.abs(u_dev - u_gs).max() < 1e-6 * scale
    assert info.relative_residual < 1e-8


def test_device_warm_start_takes_fewer_iterations():
    mesh, cons = plate(3)
    sub = Substrate(mesh, MAT, cons, tol=1e-8, device="cpu")
    forces, dT = loads(mesh)
    u_cold, cold = sub.solve(sub.load_vector(forces=forces, temperature_rise=dT))
    kept = u_cold.copy()
    u_warm, warm = sub.solve(sub.load_vector(forces=1.01 * forces, temperature_rise=1.01 * dT))
    assert warm.iterations < cold.iterations
    assert np.array_equal(u_cold, kept)  # a later solve does not overwrite an earlier result
    assert np.abs(u_warm - 1.01 * kept).max() < 1e-6 * np.abs(kept).max()


@pytest.mark.parametrize("device", [None, "cpu"])
def test_cached_assembly_and_hierarchy_give_the_same_solve(tmp_path, device):
    mesh, cons = plate(3)
    first = Substrate(mesh, MAT, cons, tol=1e-8, device=device, cache_dir=tmp_path)
    assert len(list(tmp_path.glob("substrate_*.npz"))) == 1
    second = Substrate(mesh, MAT, cons, tol=1e-8, device=device, cache_dir=tmp_path)
    assert second.timings.setup_method.startswith("cached")
    assert second.timings.assembly_s == 0.0
    forces, dT = loads(mesh)
    f = first.load_vector(forces=forces, temperature_rise=dT)
    u1, i1 = first.solve(f)
    u2, i2 = second.solve(f)
    assert i1.iterations == i2.iterations
    assert np.array_equal(u1, u2)
    # another material is another key
    Substrate(mesh, Elastic(E=70e9, nu=0.3, alpha=2e-5), cons, device=device, cache_dir=tmp_path)
    assert len(list(tmp_path.glob("substrate_*.npz"))) == 2


def test_device_solve_refuses_direct_method():
    mesh, cons = plate(2)
    with pytest.raises(ValueError, match="device"):
        Substrate(mesh, MAT, cons, method="direct", device="cpu")


def test_device_load_and_stress_kernels_match_numpy():
    """solid.device_fe against the vectorized NumPy weak forms of solid.fem (B-bar on and off)."""
    from solid.device_fe import DeviceHexFE

    mesh, cons = plate(3)
    rng = np.random.default_rng(3)
    u = rng.normal(size=(mesh.n_nodes, 3)) * 1e-9
    _, dT = loads(mesh)
    for bbar in (True, False):
        host = Substrate(mesh, MAT, cons, bbar=bbar, method="direct")
        dev = DeviceHexFE(mesh, MAT, bbar, "cpu")
        f_host = host.load_vector(temperature_rise=dT).reshape(-1, 3)
        assert np.abs(dev.thermal_load(dT) - f_host).max() < 1e-12 * np.abs(f_host).max()
        s_host = host.nodal_stress(u, dT)
        assert np.abs(dev.nodal_stress(u, dT) - s_host).max() < 1e-10 * np.abs(s_host).max()


def refined_plate():
    """A 2D substrate refined at its surface (top element dx / 16 under lateral dx: aspect 16), clamped, with the
    temperature rise of a thin heated layer."""
    from scipy.special import erfc

    from solid import refine_top

    dx = 5e-6
    lateral = graded_axis(-4e-4, 4e-4, dx, fine=(-1e-4, 1e-4), growth=1.5)
    mesh = box_mesh(lateral, refine_top(graded_axis(-2e-4, 0.0, dx, fine=(-10e-6, 0.0), growth=1.5), dx / 16))
    cons = [clamp(mesh, "-x"), clamp(mesh, "+x"), clamp(mesh, "-y")]
    dT = 16.5 * erfc(-mesh.nodes[:, 1] / (2 * 3.14e-6)) * (np.abs(mesh.nodes[:, 0]) < 1e-4)
    return mesh, cons, dT


def test_device_column_smoother_matches_its_host_mirror_in_fewer_iterations():
    """The refined plate on the device: smoother 'columns' (Chebyshev on line-Jacobi blocks,
    solid.column_smoother.column_blocks) takes the iterations of pyamg's CG with its host mirror (within 2) and the
    same answer, in under half the iterations of the point blocks, and its V-cycle is symmetric (a valid CG
    preconditioner)."""
    mesh, cons, dT = refined_plate()
    runs = {}
    for smoother in ("point", "columns"):
        sub = Substrate(mesh, MAT, cons, tol=1e-8, device="cpu", smoother=smoother)
        f = sub.load_vector(temperature_rise=dT)
        runs[smoother] = (sub, f) + tuple(sub.solve(f, warm_start=False))
    (_, _, u_point, point), (sub, f, u_col, col) = runs["point"], runs["columns"]
    assert "columns of the top 9" in sub.timings.setup_method
    assert col.iterations <= 0.5 * point.iterations, (col.iterations, point.iterations)
    scale = np.abs(u_point).max()
    assert np.abs(u_col - u_point).max() < 1e-6 * scale
    rhs = f - sub._lift
    rhs[sub._fixed] = 0.0
    residuals = []
    u_host, status = pyamg.krylov.cg(sub._K_free, rhs, x0=np.zeros(sub.ndof), tol=1e-8, M=sub._M,
                                     residuals=residuals)
    assert status == 0 and abs(col.iterations - (len(residuals) - 1)) <= 2
    assert np.abs(u_col.ravel() - u_host).max() < 1e-6 * scale
    rng = np.random.default_rng(3)
    x, y = rng.standard_normal((2, sub.ndof))
    assert abs(y @ (sub._M @ x) - x @ (sub._M @ y)) <= 1e-10 * np.linalg.norm(sub._M @ x) * np.linalg.norm(y)


def test_device_column_smoothing_step_equals_the_host_mirror_and_survives_the_cache(tmp_path):
    """One device smoothing step on the finest level with column blocks equals chebyshev_smoother (the host
    mirror) to round-off, from zero and from a given x; a device substrate loaded from the on-disk cache gets the
    same column blocks, iterations and displacement as the one that built it."""
    import warp as wp

    from solid.device_amg import chebyshev_smoother

    mesh, cons, dT = refined_plate()
    sub = Substrate(mesh, MAT, cons, tol=1e-8, device="cpu", smoother="columns", cache_dir=tmp_path)
    amg, level = sub._device_cg.amg, sub._amg.levels[0]
    lv = amg.levels[0]
    assert len(lv.blocks) == 2 and lv.blocks[0][2] == 2 * sub.column_layers
    rng = np.random.default_rng(5)
    b, x0 = rng.standard_normal((2, sub.ndof))
    for start in (None, x0):
        x_host = np.zeros(sub.ndof) if start is None else start.copy()
        level.presmoother(level.A, x_host, b)
        x_dev = wp.array(np.zeros(sub.ndof) if start is None else start, dtype=wp.float64, device="cpu")
        amg._smooth(lv, x_dev, wp.array(b, dtype=wp.float64, device="cpu"), from_zero=start is None)
        assert np.abs(x_dev.numpy() - x_host).max() <= 1e-12 * np.abs(x_host).max()
    assert level.presmoother.func is chebyshev_smoother
    f = sub.load_vector(temperature_rise=dT)
    u_built, built = sub.solve(f, warm_start=False)
    again = Substrate(mesh, MAT, cons, tol=1e-8, device="cpu", smoother="columns", cache_dir=tmp_path)
    assert again.timings.setup_method.startswith("cached") and "columns of the top" in again.timings.setup_method
    u_cached, cached = again.solve(f, warm_start=False)
    assert cached.iterations == built.iterations
    assert np.abs(u_cached - u_built).max() <= 1e-12 * np.abs(u_built).max()
