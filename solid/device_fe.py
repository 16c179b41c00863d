"""Thermal load vector and nodal stress recovery of 8-node hexahedra on a Warp device (``cuda`` or ``cpu``), float64.

The same weak forms as solid/fem.py (its vectorized NumPy functions are the reference, tests/test_device_amg.py),
one element per thread, 2 x 2 x 2 Gauss points, B-bar / mean dilatation (Hughes 1980) as in the stiffness:

* thermal load (Eq. 37): f_a = sum_g w_g detJ_g grad N_a(g) [2 G alpha dT_g + 3 lambda alpha dT_bar],
  dT_bar the element-mean temperature rise (B-bar; dT_g without it),
* stress (Eq. 35) at the Gauss points, sigma = 2 G eps(u) + (lambda theta - (3 lambda + 2 G) alpha dT_g) 1 with
  theta the element-mean dilatation (B-bar), recovered to the nodes by the lumped L2 projection
  sigma_a = sum_e sum_g w detJ N_a sigma_g / sum_e sum_g w detJ N_a.

At the paper's resolution (4.7e5 elements) the NumPy versions take seconds per output time on the host; these are
a few milliseconds on a GPU.
"""

from __future__ import annotations

import numpy as np
import warp as wp

GAUSS = 0.5773502691896257  # 1 / sqrt(3)


@wp.func
def _corner(a: int) -> wp.vec3d:
    """Reference coordinates of corner a of the H8 element (solid.fem._reference order)."""
    m = a % 4
    sx = wp.float64(-1.0)
    if m == 1 or m == 2:
        sx = wp.float64(1.0)
    sy = wp.float64(-1.0)
    if m >= 2:
        sy = wp.float64(1.0)
    sz = wp.float64(-1.0)
    if a >= 4:
        sz = wp.float64(1.0)
    return wp.vec3d(sx, sy, sz)


@wp.func
def _gauss_point(g: int) -> wp.vec3d:
    """Gauss point g of 2 x 2 x 2 in itertools.product order (z fastest), as solid.fem._reference."""
    q = wp.float64(GAUSS)
    x = -q
    if (g // 4) % 2 == 1:
        x = q
    y = -q
    if (g // 2) % 2 == 1:
        y = q
    z = -q
    if g % 2 == 1:
        z = q
    return wp.vec3d(x, y, z)


@wp.func
def _shape(a: int, xi: wp.vec3d) -> wp.float64:
    c = _corner(a)
    one = wp.float64(1.0)
    return (one + xi[0] * c[0]) * (one + xi[1] * c[1]) * (one + xi[2] * c[2]) / wp.float64(8.0)


@wp.func
def _shape_grad_ref(a: int, xi: wp.vec3d) -> wp.vec3d:
    c = _corner(a)
    one = wp.float64(1.0)
    fx = one + xi[0] * c[0]
    fy = one + xi[1] * c[1]
    fz = one + xi[2] * c[2]
    return wp.vec3d(c[0] * fy * fz, c[1] * fx * fz, c[2] * fx * fy) / wp.float64(8.0)


@wp.func
def _jacobian(nodes: wp.array(dtype=wp.vec3d), elements: wp.array2d(dtype=wp.int32), e: int, xi: wp.vec3d) -> wp.mat33d:
    """J_ij = sum_a X_a,i dN_a/dxi_j."""
    J = wp.mat33d()
    for a in range(8):
        J = J + wp.outer(nodes[elements[e, a]], _shape_grad_ref(a, xi))
    return J


@wp.func
def _grad(invJ: wp.mat33d, a: int, xi: wp.vec3d) -> wp.vec3d:
    """grad N_a = J^-T dN_a/dxi."""
    return wp.transpose(invJ) * _shape_grad_ref(a, xi)


@wp.kernel(enable_backward=False)
def _thermal_load(nodes: wp.array(dtype=wp.vec3d), elements: wp.array2d(dtype=wp.int32),
                  which: wp.array(dtype=wp.int32), dT: wp.array(dtype=wp.float64), lam: wp.float64, G: wp.float64,
                  alpha: wp.float64, bbar: int, f: wp.array(dtype=wp.vec3d)):
    e = which[wp.tid()]
    volume = wp.float64(0.0)
    dT_volume = wp.float64(0.0)
    for g in range(8):
        xi = _gauss_point(g)
        w = wp.determinant(_jacobian(nodes, elements, e, xi))
        dT_g = wp.float64(0.0)
        for a in range(8):
            dT_g += _shape(a, xi) * dT[elements[e, a]]
        volume += w
        dT_volume += w * dT_g
    dT_bar = dT_volume / volume
    for g in range(8):
        xi = _gauss_point(g)
        J = _jacobian(nodes, elements, e, xi)
        w = wp.determinant(J)
        invJ = wp.inverse(J)
        dT_g = wp.float64(0.0)
        for a in range(8):
            dT_g += _shape(a, xi) * dT[elements[e, a]]
        iso = dT_g
        if bbar != 0:
            iso = dT_bar
        c = w * alpha * (wp.float64(2.0) * G * dT_g + wp.float64(3.0) * lam * iso)
        for a in range(8):
            wp.atomic_add(f, elements[e, a], c * _grad(invJ, a, xi))


@wp.kernel(enable_backward=False)
def _nodal_stress(nodes: wp.array(dtype=wp.vec3d), elements: wp.array2d(dtype=wp.int32),
                  u: wp.array(dtype=wp.vec3d), dT: wp.array(dtype=wp.float64), lam: wp.float64, G: wp.float64,
                  alpha: wp.float64, bbar: int, acc: wp.array(dtype=wp.mat33d), weight: wp.array(dtype=wp.float64)):
    e = wp.tid()
    volume = wp.float64(0.0)
    div_volume = wp.float64(0.0)
    for g in range(8):
        xi = _gauss_point(g)
        J = _jacobian(nodes, elements, e, xi)
        w = wp.determinant(J)
        invJ = wp.inverse(J)
        div = wp.float64(0.0)
        for a in range(8):
            div += wp.dot(u[elements[e, a]], _grad(invJ, a, xi))
        volume += w
        div_volume += w * div
    theta_bar = div_volume / volume
    for g in range(8):
        xi = _gauss_point(g)
        J = _jacobian(nodes, elements, e, xi)
        w = wp.determinant(J)
        invJ = wp.inverse(J)
        grad_u = wp.mat33d()
        dT_g = wp.float64(0.0)
        for a in range(8):
            grad_u = grad_u + wp.outer(u[elements[e, a]], _grad(invJ, a, xi))
            dT_g += _shape(a, xi) * dT[elements[e, a]]
        theta = theta_bar
        if bbar == 0:
            theta = wp.trace(grad_u)
        iso = lam * theta - (wp.float64(3.0) * lam + wp.float64(2.0) * G) * alpha * dT_g
        sigma = G * (grad_u + wp.transpose(grad_u)) + iso * wp.identity(n=3, dtype=wp.float64)
        for a in range(8):
            wn = w * _shape(a, xi)
            wp.atomic_add(acc, elements[e, a], wn * sigma)
            wp.atomic_add(weight, elements[e, a], wn)


class DeviceHexFE:
    """Thermal loads and nodal stresses of a hexahedral mesh on a Warp device (3D meshes only)."""

    def __init__(self, mesh, material, bbar: bool, device):
        if mesh.dim != 3 or mesh.elements.shape[1] != 8:
            raise ValueError("the device FE kernels take 8-node hexahedra (3D meshes)")
        self.device = wp.get_device(device)
        self.mesh = mesh
        self.lam, self.G = material.lame
        self.alpha = material.alpha
        self.bbar = int(bbar)
        self.nodes = wp.array(np.asarray(mesh.nodes, np.float64), dtype=wp.vec3d, device=self.device)
        self.elements = wp.array(np.asarray(mesh.elements, np.int32), dtype=wp.int32, device=self.device)

    def _scalar(self, values):
        return wp.array(np.ascontiguousarray(values, np.float64), dtype=wp.float64, device=self.device)

    def _heated_elements(self, dT: np.ndarray) -> np.ndarray:
        """Elements with a non-zero nodal temperature rise (the others carry no thermal load)."""
        return np.flatnonzero(np.any(dT[self.mesh.elements] != 0.0, axis=1)).astype(np.int32)

    def thermal_load(self, dT: np.ndarray) -> np.ndarray:
        """(N, 3) equivalent nodal forces [N] of the nodal temperature rise dT (N,) [K]."""
        which = self._heated_elements(dT)
        f = wp.zeros(self.mesh.n_nodes, dtype=wp.vec3d, device=self.device)
        if len(which):
            wp.launch(_thermal_load, dim=len(which),
                      inputs=[self.nodes, self.elements, wp.array(which, dtype=wp.int32, device=self.device),
                              self._scalar(dT), wp.float64(self.lam), wp.float64(self.G), wp.float64(self.alpha),
                              self.bbar, f], device=self.device)
        return f.numpy()

    def nodal_stress(self, u: np.ndarray, dT: np.ndarray | None) -> np.ndarray:
        """(N, 3, 3) Cauchy stress [Pa] at the nodes."""
        n = self.mesh.n_nodes
        acc = wp.zeros(n, dtype=wp.mat33d, device=self.device)
        weight = wp.zeros(n, dtype=wp.float64, device=self.device)
        dT = np.zeros(n) if dT is None else dT
        wp.launch(_nodal_stress, dim=len(self.mesh.elements),
                  inputs=[self.nodes, self.elements,
                          wp.array(np.ascontiguousarray(u, np.float64).reshape(-1, 3), dtype=wp.vec3d, device=self.device),
                          self._scalar(dT), wp.float64(self.lam), wp.float64(self.G), wp.float64(self.alpha),
                          self.bbar, acc, weight], device=self.device)
        return acc.numpy() / weight.numpy()[:, None, None]
