"""One-way SPH-to-FEM coupling (paper Sections 4.1 and 4.4). SI units.

Solid SPH particles sit on a lattice of spacing dx. For the fluid they are wall particles (Adami et al. 2012)
with the solid's density; for heat they conduct with the solid's c and k. The coupling hands the FE problem

* the force the fluid exerts on each particle [N] (per unit depth in 2D): pressure and viscous terms, equal and
  opposite to the force the particle exerts on the fluid (``Solver.wall_forces``), and
* each particle's temperature rise T - T0 [K] (thermal load of Eq. 37),

as nodal loads, then solves the quasi-static thermoelastic problem. Either the particles sit on FE nodes (the
fine zone of a ``solid.graded_axis`` mesh is their lattice; ``node_index``: the loads are copied to those
nodes), or the FE mesh is independent of the lattice and a ``solid.transfer.ParticleTransfer`` maps them
(forces by the shape functions at the particles, force and moment exact; temperature rise interpolated on the
lattice). The coupling is one-way (the substrate's deformation does
not move the particles), so the FE problem is solved only at the times results are wanted.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from solid.transfer import tied_transfer

from .model import WALL


def nodes_in_box(mesh, lower, upper, tol: float = 1e-9) -> np.ndarray:
    """Indices of the mesh nodes inside the box [lower, upper] (first mesh.dim entries used), in mesh order."""
    dim = mesh.dim
    lo = np.asarray(lower, float)[:dim]
    hi = np.asarray(upper, float)[:dim]
    scale = max(1.0, float(np.abs(mesh.nodes).max()))
    inside = np.all((mesh.nodes >= lo - tol * scale) & (mesh.nodes <= hi + tol * scale), axis=1)
    return np.flatnonzero(inside)


def check_lattice(mesh, nodes: np.ndarray, dx: float):
    """The SPH particles need a lattice of spacing dx: every node's nearest other node at distance dx."""
    from scipy.spatial import cKDTree

    pts = mesh.nodes[nodes]
    if len(pts) < 2:
        raise ValueError("the SPH-resolved patch holds fewer than 2 FE nodes")
    d, _ = cKDTree(pts).query(pts, k=2)
    if not np.allclose(d[:, 1], dx, rtol=1e-6):
        raise ValueError(f"the FE nodes under the solid particles are not a lattice of spacing dx = {dx:.4g} m "
                         f"(nearest-node distances {d[:, 1].min():.4g}..{d[:, 1].max():.4g} m): put the patch "
                         "inside the fine zone of a graded_axis mesh")


@dataclass
class CouplingResult:
    """FE solution at one time: displacement (N, dim) [m], nodal stress (N, 3, 3) [Pa], nodal temperature
    rise (N,) [K], nodal forces (N, dim) [N], and the solve's statistics."""

    time: float
    displacement: np.ndarray
    stress: np.ndarray
    temperature_rise: np.ndarray
    forces: np.ndarray
    iterations: int
    residual: float
    solve_s: float
    stress_s: float


class Coupling:
    """Maps the wall particles of a Model onto FE nodes and solves the substrate from an SPH state.

    particle_index: the Model's particle indices of the solid particles; then either node_index, the FE node
    under each (same length), or transfer, a ``solid.transfer.ParticleTransfer`` from those particles (in that
    order) to the mesh's nodes; reference_temperature: the solid's initial temperature T0 (the thermal load is
    T - T0); thermal: whether temperatures enter (False in isothermal scenes).

    ``node_index`` after construction: the nodes that receive loads (tied: the node under each particle, in
    particle order; transferred: every node a particle loads, sorted), so nodal loads restricted to them are
    complete (saved loads).
    """

    def __init__(self, substrate, particle_index: np.ndarray, node_index: np.ndarray | None = None,
                 reference_temperature=None, thermal: bool = True, transfer=None):
        particle_index = np.asarray(particle_index, np.int64)
        if (node_index is None) == (transfer is None):
            raise ValueError("give exactly one of node_index (particles on FE nodes) and transfer")
        n_nodes = substrate.mesh.n_nodes
        self.tied = transfer is None
        if self.tied:
            node_index = np.asarray(node_index, np.int64)
            if particle_index.shape != node_index.shape:
                raise ValueError("particle_index and node_index must have the same length")
            transfer = tied_transfer(n_nodes, node_index)
        else:
            if transfer.force.shape != (n_nodes, len(particle_index)) or transfer.temperature.shape != \
                    transfer.force.shape:
                raise ValueError(f"the transfer must map {len(particle_index)} particles to {n_nodes} nodes, got "
                                 f"shapes {transfer.force.shape} and {transfer.temperature.shape}")
            node_index = transfer.loaded_nodes
        self.substrate = substrate
        self.particle_index = particle_index
        self.node_index = node_index
        self.transfer = transfer
        self.thermal = thermal
        self.reference_temperature = reference_temperature
        self.results: list[CouplingResult] = []

    def check(self, model):
        """The mapped particles must be wall particles, at their nodes when tied (before any work starts)."""
        kind = model.kind.numpy()
        if np.any(kind[self.particle_index] != WALL):
            raise ValueError("every coupled particle must be a WALL (solid) particle")
        if not model.record_wall_forces:
            raise ValueError("the coupled model needs Model(record_wall_forces=True)")
        if not self.tied:
            return
        pos = np.asarray(model.particles.positions, float)[self.particle_index, : self.substrate.dim]
        gap = np.abs(pos - self.substrate.mesh.nodes[self.node_index]).max()
        if gap > 1e-6 * model.dx:
            raise ValueError(f"solid particles are up to {gap:.3g} m away from their FE nodes")

    def nodal_loads(self, solver, state) -> tuple[np.ndarray, np.ndarray | None]:
        """(forces (N, dim) [N], temperature rise (N,) [K] or None) on the FE nodes from an SPH state."""
        dim = self.substrate.mesh.dim
        forces = self.transfer.nodal_forces(solver.wall_forces()[self.particle_index, :dim].astype(np.float64))
        rise = None
        if self.thermal and state.temperature is not None:
            t = state.temperature.numpy().astype(np.float64)[self.particle_index]
            rise = self.transfer.nodal_temperature_rise(t - self.reference_temperature)
        return forces, rise

    def solve(self, solver, state) -> CouplingResult:
        """Solve the substrate for the loads of this state (warm-started CG) and recover nodal stresses."""
        forces, rise = self.nodal_loads(solver, state)
        f = self.substrate.load_vector(forces=forces, temperature_rise=rise)
        u, info = self.substrate.solve(f)
        t0 = time.perf_counter()
        stress = self.substrate.nodal_stress(u, rise)
        result = CouplingResult(state.time, u, stress, np.zeros(len(u)) if rise is None else rise, forces,
                                info.iterations, info.relative_residual, info.seconds, time.perf_counter() - t0)
        self.results.append(result)
        return result
