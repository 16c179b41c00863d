"""Linear isoparametric elements (Q4 plane strain, H8), vectorized over elements (paper Section 3.3,
Eqs. 34-37). SI units: metres, pascals, kelvin.

Stress (Eq. 35):  sigma = lambda (div v) 1 + 2 G eps(v) - (3 lambda + 2 G) alpha dT 1.
Volumetric locking (nu -> 1/2) is handled by B-bar / mean dilatation (Hughes 1980): the lambda part of the
stiffness and of the stress uses the element-mean dilatation, the G part full 2^dim Gauss integration.
Plane strain in 2D: eps_zz = 0, sigma_zz = lambda div v - (3 lambda + 2 G) alpha dT.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .mesh import Mesh


@dataclass(frozen=True)
class Elastic:
    """Isotropic linear thermoelastic solid: Young's modulus E [Pa], Poisson's ratio nu, thermal expansion
    coefficient alpha [1/K]."""

    E: float
    nu: float
    alpha: float = 0.0

    def __post_init__(self):
        if not (np.isfinite(self.E) and self.E > 0):
            raise ValueError(f"Young's modulus E must be positive (Pa), got {self.E}")
        if not (-1.0 < self.nu < 0.5):
            raise ValueError(f"Poisson's ratio nu must lie in (-1, 0.5), got {self.nu}")
        if not np.isfinite(self.alpha):
            raise ValueError(f"thermal expansion alpha must be finite, got {self.alpha}")

    @property
    def lame(self) -> tuple[float, float]:
        """(lambda, G)."""
        G = self.E / (2 * (1 + self.nu))
        lam = self.E * self.nu / ((1 + self.nu) * (1 - 2 * self.nu))
        return lam, G


def _reference(dim: int):
    """Corner coordinates, Gauss points (2 per axis) and weights of the reference element."""
    if dim == 2:
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    else:
        corners = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
                            [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], float)
    g = 1.0 / np.sqrt(3.0)
    points = np.array(list(itertools.product(*([[-g, g]] * dim))), float)
    weights = np.ones(len(points))
    return corners, points, weights


def shape_functions(xi: np.ndarray, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """N (P, n) and dN/dxi (P, n, dim) at reference points xi (P, dim)."""
    corners, _, _ = _reference(dim)
    factors = 1 + xi[:, None, :] * corners[None, :, :]  # (P, n, dim)
    N = np.prod(factors, axis=2) / 2**dim
    dN = np.empty(factors.shape)
    for d in range(dim):
        others = np.prod(np.delete(factors, d, axis=2), axis=2)
        dN[:, :, d] = corners[None, :, d] * others / 2**dim
    return N, dN


class ElementGeometry:
    """Jacobians and physical shape-function gradients at the Gauss points of a chunk of elements."""

    def __init__(self, mesh: Mesh, elements: np.ndarray):
        dim = mesh.dim
        _, points, weights = _reference(dim)
        self.N, dN = shape_functions(points, dim)
        X = mesh.nodes[mesh.elements[elements]]  # (C, n, dim)
        J = np.einsum("cai,gaj->cgij", X, dN)
        self.detJ = np.linalg.det(J)
        if np.any(self.detJ <= 0):
            bad = elements[np.flatnonzero((self.detJ <= 0).any(axis=1))[0]]
            raise ValueError(f"element {bad} is inverted or degenerate (det J <= 0): check its node order")
        invJ = np.linalg.inv(J)
        self.dNdx = np.einsum("gaj,cgji->cgai", dN, invJ)  # (C, G, n, dim)
        self.wdet = self.detJ * weights[None, :]  # (C, G)
        self.volume = self.wdet.sum(axis=1)
        self.mean_grad = np.einsum("cg,cgai->cai", self.wdet, self.dNdx) / self.volume[:, None, None]
        self.X = X

    def take(self, rows: np.ndarray, X: np.ndarray) -> "ElementGeometry":
        """The geometry of rows ``rows`` of this one for elements with node coordinates X (C, n, dim) that are
        translates of those rows' elements (``ElementShapes``)."""
        g = object.__new__(ElementGeometry)
        g.N = self.N
        g.detJ, g.dNdx, g.wdet = self.detJ[rows], self.dNdx[rows], self.wdet[rows]
        g.volume, g.mean_grad = self.volume[rows], self.mean_grad[rows]
        g.X = X
        return g


class ElementShapes:
    """A mesh's elements grouped by shape up to translation, with the geometry of each shape computed once.

    The Jacobians and shape-function gradients of an isoparametric element depend only on its node coordinates
    relative to one another, so translates share them; a graded box mesh has a few hundred to a few thousand
    shapes among 1e5-1e6 elements (the droplet case's 3D default: 800 shapes among 138,384 elements). Shapes are told
    apart at 1e-9 of the smallest element extent: the elements of one shape differ only by the rounding of their
    coordinates (their geometry, and so K and the stresses, agree with per-element geometry to ~1e-15). Elements
    that are inverted or degenerate are refused as ElementGeometry refuses them."""

    QUANTUM = 1e-9  # of the smallest element extent

    def __init__(self, mesh: Mesh):
        X = mesh.nodes[mesh.elements]  # (E, n, dim)
        local = X - X[:, :1, :]
        extent = np.ptp(X, axis=1)  # (E, dim)
        smallest = extent.min(axis=1)
        if not np.all(smallest > 0):
            bad = int(np.flatnonzero(~(smallest > 0))[0])
            raise ValueError(f"element {bad} is inverted or degenerate (det J <= 0): check its node order")
        key = np.round(local.reshape(len(X), -1) / (self.QUANTUM * smallest.min())).astype(np.int64)
        _, first, self.shape = np.unique(key, axis=0, return_index=True, return_inverse=True)
        self.shape = self.shape.reshape(-1)
        self.mesh = mesh
        self.representatives = first  # an element of each shape
        self.geometry = ElementGeometry(mesh, first)  # (S, ...): refuses an inverted shape, naming its element

    @property
    def count(self) -> int:
        return len(self.representatives)

    def of(self, elements: np.ndarray) -> ElementGeometry:
        """The geometry of the given elements (C, ...), gathered from their shapes."""
        return self.geometry.take(self.shape[elements], self.mesh.nodes[self.mesh.elements[elements]])


def element_stiffness(geo: ElementGeometry, material: Elastic, bbar: bool = True) -> np.ndarray:
    """Element stiffness matrices (C, n dim, n dim), dof order (node, component).
    K = int G (d_ik grad N_a . grad N_b + d_k N_a d_i N_b) + lambda-part (mean dilatation when bbar)."""
    lam, G = material.lame
    d = geo.dNdx
    C, _, n, dim = d.shape
    S = np.einsum("cg,cgai,cgbi->cab", geo.wdet, d, d)
    T = np.einsum("cg,cgak,cgbi->caibk", geo.wdet, d, d)
    K = G * T
    for i in range(dim):
        K[:, :, i, :, i] += G * S
    if bbar:
        b = geo.mean_grad
        K += lam * geo.volume[:, None, None, None, None] * np.einsum("cai,cbk->caibk", b, b)
    else:
        K += lam * np.einsum("cg,cgai,cgbk->caibk", geo.wdet, d, d)
    return K.reshape(C, n * dim, n * dim)


def element_thermal_load(geo: ElementGeometry, material: Elastic, dT_nodes: np.ndarray, bbar: bool = True):
    """Equivalent nodal forces of the thermal strain, int B^T (3 lambda + 2 G) alpha dT m dV, split like the
    stiffness (C, n, dim). dT_nodes: (C, n) nodal temperature rise of each element."""
    lam, G = material.lame
    dT_g = dT_nodes @ geo.N.T  # (C, G)
    a = material.alpha
    f = 2 * G * a * np.einsum("cg,cg,cgai->cai", geo.wdet, dT_g, geo.dNdx)
    if bbar:
        mean_dT = np.einsum("cg,cg->c", geo.wdet, dT_g) / geo.volume
        f += 3 * lam * a * (mean_dT * geo.volume)[:, None, None] * geo.mean_grad
    else:
        f += 3 * lam * a * np.einsum("cg,cg,cgai->cai", geo.wdet, dT_g, geo.dNdx)
    return f


def gauss_stress(geo: ElementGeometry, material: Elastic, u_elem: np.ndarray, dT_nodes: np.ndarray | None,
                 bbar: bool = True) -> np.ndarray:
    """Cauchy stress (C, G, 3, 3) at the Gauss points (Eq. 35), thermal part included; plane strain in 2D."""
    lam, G = material.lame
    dim = geo.dNdx.shape[-1]
    grad = np.einsum("cai,cgaj->cgij", u_elem, geo.dNdx)  # du_i/dx_j
    eps = 0.5 * (grad + np.swapaxes(grad, -1, -2))
    if bbar:
        theta = np.einsum("cai,cai->c", u_elem, geo.mean_grad)[:, None] * np.ones(grad.shape[:2])
    else:
        theta = np.trace(grad, axis1=-2, axis2=-1)
    iso = lam * theta
    if dT_nodes is not None:
        iso = iso - (3 * lam + 2 * G) * material.alpha * (dT_nodes @ geo.N.T)
    sigma = np.zeros(grad.shape[:2] + (3, 3))
    sigma[..., :dim, :dim] = 2 * G * eps
    for i in range(3):
        sigma[..., i, i] += iso
    return sigma


def von_mises(sigma: np.ndarray) -> np.ndarray:
    s = sigma - np.trace(sigma, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) / 3
    return np.sqrt(1.5 * np.einsum("...ij,...ij->...", s, s))


def rigid_body_modes(nodes: np.ndarray) -> np.ndarray:
    """(N dim, 3) in 2D or (N dim, 6) in 3D: translations and rotations about the centroid."""
    n, dim = nodes.shape
    x = nodes - nodes.mean(axis=0)
    if dim == 2:
        R = np.zeros((n, 2, 3))
        R[:, 0, 0] = 1
        R[:, 1, 1] = 1
        R[:, 0, 2] = -x[:, 1]
        R[:, 1, 2] = x[:, 0]
    else:
        R = np.zeros((n, 3, 6))
        for i in range(3):
            R[:, i, i] = 1
        R[:, 1, 3], R[:, 2, 3] = -x[:, 2], x[:, 1]  # rotation about x
        R[:, 0, 4], R[:, 2, 4] = x[:, 2], -x[:, 0]  # about y
        R[:, 0, 5], R[:, 1, 5] = -x[:, 1], x[:, 0]  # about z
    return R.reshape(n * dim, -1)
