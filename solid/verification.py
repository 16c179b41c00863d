"""FEM verification problems with analytic solutions, shared by the tests and ``warpsph verify fem``.

* manufactured: u_i = sin(pi x) sin(pi y) [sin(pi z)] on the unit box (clamped), body force from -div sigma;
  relative L2 errors of displacement and stress at the Gauss points (expected O(h^2) and O(h)).
* lame_cylinder: thick cylinder under internal pressure, plane strain (Lame), max nodal radial
  displacement error, with and without B-bar, for nu near 1/2 (volumetric locking).
"""

import time

import numpy as np

from .fem import Elastic, _reference, shape_functions
from .mesh import Mesh, box_mesh
from .substrate import Constraint, Substrate, clamp, pressure


def manufactured(dim, n, lam, G, bbar=True):
    """u_i = sin(pi x) sin(pi y) [sin(pi z)] for every component on the unit box, clamped boundary."""
    ax = np.linspace(0.0, 1.0, n + 1)
    mesh = box_mesh(*([ax] * dim))
    pi = np.pi

    def parts(x):
        s = np.sin(pi * x)
        c = np.cos(pi * x)
        return s, c

    def u_exact(x):
        s, _ = parts(x)
        return np.repeat(np.prod(s, axis=1)[:, None], dim, axis=1)

    def grad_exact(x):  # du_i/dx_j, same for every i
        s, c = parts(x)
        g = np.empty((len(x), dim))
        for j in range(dim):
            g[:, j] = pi * c[:, j] * np.prod(np.delete(s, j, axis=1), axis=1)
        return np.repeat(g[:, None, :], dim, axis=1)

    def body_force(x):  # f = -div sigma = -(lam + G) grad(div u) - G lap u
        s, c = parts(x)
        prod_all = np.prod(s, axis=1)
        f = np.empty((len(x), dim))
        for i in range(dim):
            # d/dx_i of div u = sum_j d2 u / dx_i dx_j
            total = -pi**2 * prod_all.copy()
            for j in range(dim):
                if j != i:
                    total += pi**2 * c[:, i] * c[:, j] * np.prod(np.delete(s, [i, j], axis=1), axis=1)
            f[:, i] = -(lam + G) * total + G * dim * pi**2 * prod_all
        return f

    cons = [clamp(mesh, s + a) for a in "xyz"[:dim] for s in "-+"]
    return mesh, cons, u_exact, grad_exact, body_force


def manufactured_errors(dim, n, bbar=True):
    mat = Elastic(E=1.0, nu=0.3)
    lam, G = mat.lame
    mesh, cons, u_exact, grad_exact, body_force = manufactured(dim, n, lam, G)
    sub = Substrate(mesh, mat, cons, bbar=bbar, method="direct")
    u, _ = sub.solve(sub.load_vector(body_force=body_force))
    xg, sigma, w = sub.gauss_point_stress(u)
    _, pts, _ = _reference(dim)
    N, _ = shape_functions(pts, dim)
    u_g = np.einsum("ga,cai->cgi", N, u[mesh.elements])
    ue = u_exact(xg.reshape(-1, dim)).reshape(u_g.shape)
    ge = grad_exact(xg.reshape(-1, dim)).reshape(xg.shape[:2] + (dim, dim))
    eps = 0.5 * (ge + np.swapaxes(ge, -1, -2))
    se = np.zeros(sigma.shape)
    se[..., :dim, :dim] = 2 * G * eps
    for i in range(3):
        se[..., i, i] += lam * np.trace(ge, axis1=-2, axis2=-1)
    e_u = np.sqrt(np.sum(w[..., None] * (u_g - ue) ** 2) / np.sum(w[..., None] * ue**2))
    e_s = np.sqrt(np.sum(w[..., None, None] * (sigma - se) ** 2) / np.sum(w[..., None, None] * se**2))
    return e_u, e_s


def lame_cylinder(n_r, n_t, nu, bbar):
    """Thick cylinder under internal pressure, plane strain, quarter annulus with symmetry rollers."""
    a, b, p, E = 1.0, 2.0, 1e6, 1e9
    base = box_mesh(np.linspace(a, b, n_r + 1), np.linspace(0, np.pi / 2, n_t + 1))
    r, t = base.nodes[:, 0], base.nodes[:, 1]
    mesh = Mesh(np.stack([r * np.cos(t), r * np.sin(t)], axis=1), base.elements, base.shape, None)
    mat = Elastic(E, nu)
    sub = Substrate(mesh, mat, [Constraint(mesh.face_nodes("-y"), (1,)), Constraint(mesh.face_nodes("+y"), (0,))],
                    bbar=bbar)
    u, _ = sub.solve(sub.load_vector(tractions=[pressure("-x", p)]))
    ur = np.linalg.norm(u, axis=1) * np.sign(np.einsum("ni,ni->n", u, mesh.nodes))
    exact = (1 + nu) * p * a**2 / (E * (b**2 - a**2)) * ((1 - 2 * nu) * r + b**2 / r)
    return np.abs(ur - exact).max() / np.abs(exact).max()




def verify(device=None, precision="float64", levels=None):
    """JSON rows: manufactured solutions in 2D and 3D over mesh levels (errors, observed rates, wall time,
    dofs), and the locking comparison. (device and precision are ignored: the FEM runs on the host, float64.)"""
    rows = []
    for dim, lv in ((2, levels or (8, 16, 32, 64)), (3, levels or (4, 8, 16))):
        prev = None
        for n in lv:
            t0 = time.perf_counter()
            eu, es = manufactured_errors(dim, n)
            row = {"case": f"fem_manufactured_{dim}d", "elements_per_side": n, "h": 1.0 / n,
                   "dofs": (n + 1) ** dim * dim, "errors": {"displacement_l2_rel": eu, "stress_l2_rel": es},
                   "wall_time_s": time.perf_counter() - t0, "device": "host (scipy splu)", "precision": "float64"}
            if prev is not None:
                row["errors"]["displacement_rate"] = float(np.log(prev[0] / eu) / np.log(2))
                row["errors"]["stress_rate"] = float(np.log(prev[1] / es) / np.log(2))
            prev = (eu, es)
            rows.append(row)
    for nu in (0.3, 0.49, 0.4999):
        t0 = time.perf_counter()
        rows.append({"case": "fem_lame_cylinder_plane_strain", "nu": nu, "mesh": "8 x 12 Q4",
                     "errors": {"ur_max_rel_bbar": lame_cylinder(8, 12, nu, True),
                                "ur_max_rel_full_integration": lame_cylinder(8, 12, nu, False)},
                     "wall_time_s": time.perf_counter() - t0})
    return rows
