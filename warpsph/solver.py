"""Time stepping of the SPH fluid (Section 4, steps (i)-(ii)).

``Solver.step(state_in, state_out, dt)`` advances one kick-drift-kick (velocity-Verlet) step with the density
drifted by the half-step velocity, which makes the acoustic (density-velocity) coupling symplectic; one
evaluation of the rates, two neighbour passes per step:

1. opening half kick and drift:  v+ = v + dt/2 a(t),  x(t+dt) = x + dt v+                  (``kick_drift``)
2. (i) neighbour search on x(t+dt)
3. (ii) pass 1 ``moments``: renormalized grad rho (Eqs. 22-23), wall extrapolation (Adami et al. 2012) and
   rho* = rho + dt (-rho div u)(x(t+dt), v+) (Eq. 19, first term)
4. (ii) pass 2 ``rates``: a(t+dt) from Eq. 14 with p(rho*) (Eqs. 5, 17, 18), the delta-SPH diffusion
   (Eqs. 20-21, or Molteni & Colagrossi's with Numerics.diffusion), and the closing half kick
   v(t+dt) = v+ + dt/2 a(t+dt), rho(t+dt) = rho* + dt delta h c0 D

The passes are specialized for the scene (``kernels.fluid_passes``: diffusion form, artificial viscosity) and
launched with named field groups (``kernels.Neighbourhood``, ``FluidStep``, ``HeatStep``) that
``_neighbourhood``, ``_fluid_inputs`` and ``_heat_inputs`` build, the one place a pass's inputs are listed.

Kicking density and velocity together (both with rates from one evaluation) amplifies acoustic modes at any
dt; this staggering does not (see docs/verification.md). With the continuity term evaluated at the mid-step
separation the step is second order in dt (measured 2.0 with delta = 0); the delta-SPH diffusion is applied
by forward Euler, which lowers the observed order to 1.6-1.8 at delta = 0.1.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
import warp as wp

from .model import Model, State
from .neighbours import NeighbourGrid
from .threads import launch_pass


@dataclass(frozen=True)
class TimeStepping:
    """Time-step control (h is the kernel support radius).

    dt: fixed step [s], or None for adaptive dt = min(acoustic_cfl h / (c0 + |v|max),
    viscous_number rho0 h^2 / mu, force_number sqrt(h / |a|max), thermal_number h^2 / max(k / (rho c)),
    capillary_number sqrt(rho0 h^3 / (2 pi sigma))), recomputed every step (the terms of physics the scene
    does not run are left out; sigma is the flat-interface surface tension of the Eq. 10 constant s).
    max_courant: a run stops when dt (c0 + |v|max) / h exceeds it (fixed dt too large, or a blow-up).
    max_density_deviation: a run stops when |rho / rho0 - 1| exceeds it anywhere in the fluid.
    temperature_tolerance: heat conduction has a maximum principle, so a run stops when a temperature leaves the
    initial range [min T0, max T0] by more than this fraction of the range (+ 1e-5 of max(1, |T0|) for rounding).
    """

    dt: float | None = None
    acoustic_cfl: float = 0.1
    viscous_number: float = 0.03
    force_number: float = 0.1
    thermal_number: float = 0.02
    capillary_number: float = 0.25
    max_courant: float = 0.3
    max_density_deviation: float = 0.3
    temperature_tolerance: float = 0.02

    def __post_init__(self):
        if self.dt is not None and not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"TimeStepping.dt must be a positive number of seconds or None, got {self.dt}")
        for name in ("acoustic_cfl", "viscous_number", "force_number", "thermal_number", "capillary_number",
                     "max_courant", "max_density_deviation", "temperature_tolerance"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"TimeStepping.{name} must be positive, got {value}")


@dataclass(frozen=True)
class Diagnostics:
    """Per-step reductions over the active fluid: max speed [m/s], max acceleration [m/s^2], max density
    deviation |rho/rho0 - 1| (spray left out), count of non-finite particles, count of removed particles, count of
    spray particles (fewer than Model.spray_neighbours fluid neighbours: ``kernels.monitor``); with heat, the
    smallest and largest finite temperature over the active particles [C] (NaN without heat)."""

    max_speed: float
    max_acceleration: float
    max_density_deviation: float
    non_finite: int
    removed: int
    spray: int = 0
    min_temperature: float = math.nan
    max_temperature: float = math.nan


class HeatSkip:
    """Which particles the heat passes visit (kernels.heat_skip): live = fluid, or static particles within h of
    one that has left the reference temperature T0, or walls next to the fluid in this step. T0 is the most
    common temperature of the non-fluid particles at the first heat step (NaN without any: all live). Not a
    checkpointed array (an attribute of this object, not of the Solver): after a restore the first step marks
    again every particle away from T0."""

    def __init__(self, n, device):
        self.live = wp.ones(n, dtype=wp.int32, device=device)
        self.hot_seen = wp.zeros(n, dtype=wp.int32, device=device)
        self.static_live = wp.zeros(n, dtype=wp.int32, device=device)
        self.t0 = None

    def update(self, solver, state_in: State, nb):
        m, k = solver.model, solver.model.kernels
        if m.momentum and m.params.n_shift > 1:
            # wall_seen is found from the fluid side; through a periodic image the two sides' distances may differ
            # in the last bit at r = h, so with moving fluid and periodic axes nothing is skipped
            self.live.fill_(1)
            return
        if self.t0 is None:
            static = m.kind.numpy() != 0
            values, counts = np.unique(state_in.temperature.numpy()[static], return_counts=True)
            self.t0 = float(values[np.argmax(counts)]) if values.size else math.nan
        args = k.HeatSkipArgs()
        args.t0 = k.REAL(self.t0)
        args.temperature = state_in.temperature
        args.kind = m.kind
        args.hot_seen = self.hot_seen
        args.static_live = self.static_live
        launch_pass(k.heat_sources, m.n, nb, m.params, args, m.device)
        seen = m.momentum and m.has_walls
        wp.launch(k.heat_live_mask, dim=m.n,
                  inputs=[m.kind, self.static_live, solver.wall_seen if seen else self.static_live, int(seen)],
                  outputs=[self.live], device=m.device)


def reuse_pairs_default() -> bool:
    """Solver.reuse_pairs where it is None: WARPSPH_REUSE_PAIRS (off turns the lists off; unset, auto or on: on)."""
    text = os.environ.get("WARPSPH_REUSE_PAIRS", "auto").strip().lower() or "auto"
    if text not in ("auto", "on", "off"):
        raise ValueError(f"WARPSPH_REUSE_PAIRS must be auto, on or off, got {text!r}")
    return text != "off"


class Solver:
    heat_skip = True  # False: the heat passes visit every particle (kernels.heat_skip; for tests and timings)
    fuse_contact_rates = True  # False: heat_rates and contact_heat_rates as two passes (for tests and timings)
    # the rates and heat passes replay the neighbours the moments pass found (Neighbourhood.pair_list) instead
    # of querying the grid again: True, False, or None = the environment variable WARPSPH_REUSE_PAIRS (on, off;
    # unset or auto: on). H100, session 16: SPHERIC Test 2 -36 % per step, the droplet's kernels -18 %
    reuse_pairs: bool | None = None
    # a larger list is not allocated (the rates pass queries the grid); None: 1 GiB on a CPU, 1/8 of a GPU's memory
    pair_list_bytes_max: int | None = None
    pair_list_width: int | None = None  # entries per row; None: 1.5 x a full support of the lattice + 8

    def __init__(self, model: Model):
        self.model = model
        k = model.kernels
        n, dev = model.n, model.device
        self.grid = NeighbourGrid(model)
        self.pair_list = self.pair_count = None
        if model.momentum:  # fluid scratch: only scenes that move their particles need it
            self.v_half = wp.zeros(n, dtype=k.VEC, device=dev)
            self.rho_star = wp.zeros(n, dtype=k.REAL, device=dev)
            # Eq. 5 of rho (the buffer pass 1 reads and the one pass 2 writes for the next step) and of rho*
            self.pressure = [wp.zeros(n, dtype=k.REAL, device=dev), wp.zeros(n, dtype=k.REAL, device=dev)]
            self.pressure_star = wp.zeros(n, dtype=k.REAL, device=dev)
            self.grad_rho = wp.zeros(n, dtype=k.VEC, device=dev)
            # wall fields are only indexed at wall particles: allocate them only when the scene has walls
            n_wall = n if model.has_walls else 1
            self.wall_pressure = wp.zeros(n_wall, dtype=k.REAL, device=dev)
            self.wall_velocity = wp.zeros(n_wall, dtype=k.VEC, device=dev)
            self.wall_rho = wp.full(n_wall, model.fluid.density, dtype=k.REAL, device=dev)
            self.wall_seen = wp.ones(n_wall, dtype=wp.int32, device=dev)
            # force of the fluid on each wall particle [N] (Section 4.4), summed in pass 2 when recorded
            self.wall_force = wp.zeros(n_wall if model.record_wall_forces else 1, dtype=k.VEC, device=dev)
            self._allocate_pair_list()
            self._moments, self._rates = k.fluid_passes(model.numerics.diffusion,
                                                        model.numerics.artificial_viscosity > 0,
                                                        self.pair_list is not None)
        self._monitor = wp.zeros(6, dtype=float, device=dev)
        self._gather_rows = None  # (rows, their device copy, the output) of wall_forces(rows)
        # Numerics.reorder_interval: the build index of the particle in each slot (the moving prefix is re-sorted)
        self.order = None
        self._grid_current = False  # reorder: the fluid grid was built on the current positions and slots
        if model.numerics.reorder_interval:
            if not (model.momentum and self.grid.split):
                raise ValueError("Numerics.reorder_interval needs moving fluid particles first, then static walls, "
                                 "and no periodic axis (a split neighbourhood); set it to 0 for this scene")
            self.order = wp.array(np.arange(n, dtype=np.int32), dtype=wp.int32, device=dev)
            self._model_to_order(np.arange(n, dtype=np.int32))  # a model an earlier Solver re-sorted: back to build
        self.fluid_neighbours = wp.zeros(n, dtype=wp.int32, device=dev)  # per step, from the rates pass
        self._grid_built = False
        self._capillary_dt = None
        if model.momentum and model.fluid.surface_tension > 0:
            from . import surface_tension as st

            sigma = st.equivalent_surface_tension(model.fluid.surface_tension, model.fluid.density, model.dx,
                                                  model.dim, model.numerics.smoothing_ratio,
                                                  bulk_free=model.fluid.bulk_free_cohesion)
            if sigma:  # no calibration for this h/dx: the force limit alone bounds the step
                self._capillary_dt = st.capillary_time_step(sigma, model.fluid.density, model.h)
        if model.heat is not None:
            corrected = model.heat.operator == "corrected"
            n_corr = n if corrected else 1  # Eq. 29 alone needs no gradient, L_i or fallback flags
            self.grad_t = wp.zeros(n_corr, dtype=k.VEC, device=dev)
            self.correction = wp.zeros(n_corr, dtype=k.MAT, device=dev)
            self.correction_system = wp.zeros(n_corr, dtype=k.MAT66, device=dev)
            reuse = self.pair_list is not None  # the fluid step's moments pass lists the neighbours at x(t+dt)
            self._heat_moments, self._heat_rates = k.make_heat_kernels(corrected, True, reuse)
            self._heat_contact_rates = k.make_heat_contact_rates(corrected, reuse)
            self._correction_ready = False
            self.fallback = wp.zeros(n_corr, dtype=wp.int32, device=dev)
            self.dtdt = wp.zeros(n, dtype=k.REAL, device=dev)
            self._heat_monitor = wp.zeros(3, dtype=float, device=dev)
            self._skip = HeatSkip(n, dev)
            self._heat_monitor_start = np.array([0.0, -np.inf, -np.inf], dtype=np.float32)
            # which L_i to rebuild (all at first; with moving fluid, see kernels.correction_renewal)
            self.renew = wp.ones(n_corr, dtype=wp.int32, device=dev)
            self._track_walls = corrected and model.momentum and model.has_walls
            self._seen_before = wp.ones(n if self._track_walls else 1, dtype=wp.int32, device=dev)
            if model.heat.contact_model == "semi_infinite":  # contact-model state, see kernels.contact_state
                self.contact_since = wp.full(n, -1.0, dtype=k.REAL, device=dev)
                self.contact_weight = wp.zeros(n, dtype=k.REAL, device=dev)
                self.contact_delta_t = wp.zeros(n, dtype=k.REAL, device=dev)
                self.contact_near = wp.zeros(n, dtype=wp.int32, device=dev)
                self.contact_nearest = wp.zeros(n, dtype=k.REAL, device=dev)
                self.contact_t_ref = wp.zeros(n, dtype=k.REAL, device=dev)

    def _allocate_pair_list(self):
        """Rows for the fluid particles' neighbours of one step (kernels.Neighbourhood.pair_list) where reuse_pairs
        applies, else None: 1.5 x the neighbours of a particle in a full support of the lattice, + 8 (a row that
        overflows makes the rates pass query the grid for that particle)."""
        m = self.model
        self.pair_list = self.pair_count = None
        device = wp.get_device(m.device)
        on = reuse_pairs_default() if self.reuse_pairs is None else bool(self.reuse_pairs)
        rows = self.grid.n_moving if self.grid.split else m.n
        support = math.pi * (m.h / m.dx) ** 2 if m.dim == 2 else 4.0 / 3.0 * math.pi * (m.h / m.dx) ** 3
        width = int(math.ceil(1.5 * support)) + 8 if self.pair_list_width is None else int(self.pair_list_width)
        limit = self.pair_list_bytes_max
        if limit is None:
            total = getattr(device, "total_memory", 0) if device.is_cuda else 0
            limit = total // 8 if total else 1 << 30
        if not on or rows * width * 4 > limit or m.n * m.params.n_shift >= 2**31:
            return
        self.pair_list = wp.zeros((rows, width), dtype=wp.int32, device=m.device)
        self.pair_count = wp.full(rows, -1, dtype=wp.int32, device=m.device)

    def initialize(self, state: State):
        """Rates (state.acc) at the initial state: a step of length zero."""
        m = self.model
        if m.momentum:
            wp.launch(m.kernels.eos_pressure, dim=m.n, inputs=[state.rho, m.kind, m.params],
                      outputs=[self.pressure[0]], device=m.device)
        self.step(state, state, 0.0)

    def step(self, state_in: State, state_out: State, dt: float):
        """Advance state_in by dt into state_out (state_out may be state_in only for dt = 0)."""
        m = self.model
        if m.momentum:
            self._fluid_step(state_in, state_out, dt)
        else:
            if state_out is not state_in:
                for name in ("x", "v", "rho", "acc", "drho", "active"):
                    wp.copy(getattr(state_out, name), getattr(state_in, name))
            if not self._grid_built:  # static particles: one neighbour grid for the whole run
                self.grid.build(state_out.x)
                self._grid_built = True
        if m.heat is not None:
            self._heat_step(state_in, state_out, dt)
        state_out.time = state_in.time + dt

    # --- re-sorting the moving particles (Numerics.reorder_interval) -------------------------------------------
    def _particle_arrays(self, states):
        """Every device array that holds one value per particle (length n, 1D) and lives across steps or is read
        by the next: the states' fields, the model's per-particle data, the Solver's and its heat skip's arrays."""
        m = self.model
        out = []
        for st in states:
            out += [getattr(st, f) for f in ("x", "v", "rho", "acc", "drho", "active", "temperature")]
        out += m.per_particle_arrays() + [m.slot_order]
        owners = [self] + ([self._skip] if hasattr(self, "_skip") else [])
        for owner in owners:
            for name, value in vars(owner).items():
                values = value if isinstance(value, list) else [value]
                out += [v for v in values if isinstance(v, wp.array) and name != "order"]
        seen, unique = set(), []
        for a in out:
            if a is not None and a.ndim == 1 and a.shape[0] == m.n and id(a) not in seen:
                seen.add(id(a))
                unique.append(a)
        return unique

    def _permute_moving(self, arrays, perm):
        """a[:n_moving] = a[perm] for each array (perm: new slot -> old slot, a permutation of the moving prefix)."""
        m, k = self.model, self.model.kernels
        n_m = self.grid.n_moving
        for a in arrays:
            tmp = wp.empty(n_m, dtype=a.dtype, device=m.device)
            wp.launch(k.gather, dim=n_m, inputs=[a, perm], outputs=[tmp], device=m.device)
            wp.copy(a, tmp, count=n_m)

    def reorder(self, state: State, *others: State):
        """Re-sort the moving (fluid) particles into the cell order of the neighbour grid last built on state.x
        (the order a pass's threads visit them), permuting every per-particle array alike (state, the other
        states given, the model's masses, kinds and heat data, the Solver's arrays); ``order`` follows, so that slot
        s holds build particle order[s]. The static particles keep their slots. Call between steps, after a step
        has built the grid on state.x."""
        if self.order is None:
            raise ValueError("Solver.reorder needs Numerics.reorder_interval > 0")
        if not self._grid_current:  # the grid's point ids must be those of the current slots
            raise ValueError("Solver.reorder needs a step since the last reorder or restore (the grid is stale)")
        m = self.model
        n_m = self.grid.n_moving
        perm = wp.empty(n_m, dtype=wp.int32, device=m.device)
        wp.launch(m.kernels.grid_cell_order, dim=n_m, inputs=[self.grid.grid.id], outputs=[perm], device=m.device)
        self._permute_moving(self._particle_arrays((state,) + others) + [self.order], perm)
        self._grid_current = False

    def _model_to_order(self, order: np.ndarray):
        """Put the model's per-particle data into the slots ``order`` (slot -> build index), from whatever slots
        an earlier re-sorting left it in (Model.slot_order), and record them there."""
        m = self.model
        n_m = self.grid.n_moving
        current = np.arange(m.n, dtype=np.int32) if m.slot_order is None else m.slot_order.numpy()
        if np.array_equal(current, order):
            if m.slot_order is None:
                m.slot_order = wp.array(order, dtype=wp.int32, device=m.device)
            return
        where = np.empty_like(current)
        where[current] = np.arange(m.n, dtype=np.int32)  # build index -> its current slot
        gather = where[order[:n_m]].astype(np.int32)  # new slot s takes the value now at the slot of order[s]
        self._permute_moving(m.per_particle_arrays(), wp.array(gather, dtype=wp.int32, device=m.device))
        m.slot_order = wp.array(order, dtype=wp.int32, device=m.device)

    def restore_order(self):
        """After a checkpoint's arrays were restored (``order`` among them): put the model's per-particle data in
        the checkpoint's slots (from build order, or from the slots an earlier run on this model left)."""
        if self.order is None:
            return
        n_m = self.grid.n_moving
        order = self.order.numpy()
        if not (np.array_equal(np.sort(order[:n_m]), np.arange(n_m))
                and np.array_equal(order[n_m:], np.arange(n_m, order.size))):
            raise ValueError("checkpoint: Solver.order is not a permutation of the moving particles")
        self._model_to_order(order)
        self._grid_current = False

    # --- launch inputs: the one place each pass's fields are listed ------------------------------------------
    def _neighbourhood(self, state: State):
        """What every neighbour pass reads: the grid (built on state.x), positions, active flags, image shifts."""
        m = self.model
        nb = self.grid.fill(m.kernels.Neighbourhood())
        nb.x = state.x
        nb.active = state.active
        nb.shifts = m.shifts
        if self.pair_list is not None:
            nb.pair_list = self.pair_list
            nb.pair_count = self.pair_count
        return nb

    def _fluid_inputs(self, state_in: State, state_out: State, dt: float):
        """kernels.FluidStep of one step: fields at (x(t+dt), v+, rho(t)), pass-1 scratch, pass-2 outputs."""
        m, k = self.model, self.model.kernels
        fields = k.FluidFields()
        fields.v = self.v_half
        fields.rho = state_in.rho
        fields.pressure = self.pressure[0]
        fields.mass = m.mass
        fields.kind = m.kind
        scratch = k.FluidScratch()
        scratch.rho_star = self.rho_star
        scratch.pressure_star = self.pressure_star
        scratch.grad_rho = self.grad_rho
        scratch.wall_pressure = self.wall_pressure
        scratch.wall_velocity = self.wall_velocity
        scratch.wall_rho = self.wall_rho
        scratch.wall_seen = self.wall_seen
        out = k.FluidRates()
        out.acc = state_out.acc
        out.v = state_out.v
        out.rho = state_out.rho
        out.pressure = self.pressure[1]
        out.wall_force = self.wall_force
        out.fluid_neighbours = self.fluid_neighbours
        step = k.FluidStep()
        step.dt = k.REAL(dt)
        step.fields = fields
        step.scratch = scratch
        step.out = out
        return step

    def _heat_inputs(self, state_in: State, state_out: State, t_out, dt: float):
        """kernels.HeatStep of one heat step: T(t) at the new positions and densities, operator state, outputs
        DT/Dt and T(t+dt) (into t_out), the contact-model state where the scene has it."""
        m, k = self.model, self.model.kernels
        fields = k.HeatFields()
        fields.temperature = state_in.temperature
        fields.mass = m.mass
        fields.rho = state_out.rho
        fields.kind = m.kind
        fields.specific_heat = m.specific_heat
        fields.conductivity = m.conductivity
        fields.fixed = m.fixed_temperature
        scratch = k.HeatScratch()
        scratch.renew = self.renew
        scratch.grad_t = self.grad_t
        scratch.system = self.correction_system
        scratch.correction = self.correction
        scratch.fallback = self.fallback
        scratch.dtdt = self.dtdt
        scratch.temperature_out = t_out
        scratch.live = self._skip.live
        step = k.HeatStep()
        step.hp = m.heat_params
        step.dt = k.REAL(dt)
        step.time = k.REAL(state_in.time)
        step.fields = fields
        step.scratch = scratch
        if hasattr(self, "contact_since"):
            contact = k.ContactFields()
            contact.since = self.contact_since
            contact.nearest = self.contact_nearest
            contact.t_ref = self.contact_t_ref
            contact.weight_sum = self.contact_weight
            contact.delta_t = self.contact_delta_t
            contact.near = self.contact_near
            step.contact = contact
        return step

    # --- stepping ---------------------------------------------------------------------------------------------
    def _fluid_step(self, state_in: State, state_out: State, dt: float):
        m, k = self.model, self.model.kernels
        wp.launch(
            k.kick_drift,
            dim=m.n,
            inputs=[state_in.x, state_in.v, state_in.acc, m.kind, state_in.active, k.REAL(dt), m.params],
            outputs=[state_out.x, self.v_half, state_out.active],
            device=m.device,
        )
        self.grid.build(state_out.x)
        self._grid_current = True
        nb = self._neighbourhood(state_out)
        step = self._fluid_inputs(state_in, state_out, dt)
        launch_pass(self._moments, m.n, nb, m.params, step, m.device)
        if m.has_walls:
            self.wall_seen.zero_()
        if m.record_wall_forces:
            self.wall_force.zero_()
        # the recorded wall force is a scatter-add into the wall particles: one launch
        launch_pass(self._rates, m.n, nb, m.params, step, m.device, serial=m.record_wall_forces)
        self.pressure.reverse()

    def _heat_step(self, state_in: State, state_out: State, dt: float):
        """Section 4 step (iii): heat conduction at the new positions, T(t+dt) = T + dt DT/Dt."""
        m, k = self.model, self.model.kernels
        # L_i depends on positions and volumes only: with static particles it is computed once; with moving
        # fluid it is rebuilt for the fluid and the solid particles next to it (self.renew)
        renew_correction = m.heat.operator == "corrected" and (m.momentum or not self._correction_ready)
        if renew_correction and self._track_walls and self._correction_ready:
            wp.launch(k.correction_renewal, dim=m.n, inputs=[m.kind, self.wall_seen, self._seen_before],
                      outputs=[self.renew], device=m.device)
        # with dt = 0 (initialization) state_out may be state_in: write T into the rate buffer's partner
        t_out = state_out.temperature if state_out is not state_in else self._scratch_temperature()
        nb = self._neighbourhood(state_out)
        if self.heat_skip:
            self._skip.update(self, state_in, nb)
        step = self._heat_inputs(state_in, state_out, t_out, dt)
        inputs = [nb, m.params, step]
        if m.heat.operator == "corrected":  # Eq. 29 alone needs no first pass (no gradient, no L_i)
            moments = self._heat_moments if renew_correction else k.HEAT_GRADIENT_ONLY
            launch_pass(moments, m.n, *inputs, m.device)
        if renew_correction:
            wp.launch(k.solve_corrections, dim=m.n,
                      inputs=[self.correction_system, m.dim, m.heat_params.min_pivot_ratio, self.renew],
                      outputs=[self.correction, self.fallback], device=m.device)
            self._correction_ready = True
        contact = m.heat.contact_model == "semi_infinite"
        if contact:
            launch_pass(k.nearest_wall, m.n, *inputs, m.device)
            launch_pass(k.contact_state, m.n, *inputs, m.device)
        if contact and self.fuse_contact_rates:  # heat_rates + contact_heat_rates in one loop, bit-identical
            launch_pass(self._heat_contact_rates, m.n, *inputs, m.device)
        else:
            launch_pass(self._heat_rates, m.n, *inputs, m.device)
            if contact:
                launch_pass(k.contact_heat_rates, m.n, *inputs, m.device)

    def heat_live_count(self) -> int:
        """Particles the last heat step visited (heat_skip: the others had an exactly zero update)."""
        return int(self._skip.live.numpy().sum()) if self.model.heat is not None else 0

    def _scratch_temperature(self):
        if not hasattr(self, "_t_scratch"):
            self._t_scratch = wp.zeros(self.model.n, dtype=self.model.kernels.REAL, device=self.model.device)
        return self._t_scratch

    def wall_forces(self, rows=None) -> np.ndarray:
        """(N, 3) force [N] the fluid exerted on each wall particle in the last step (pressure and viscous
        terms, equal and opposite to what the wall particles exert on the fluid); zero for fluid particles; only
        the particles at index rows where given. Needs Model(record_wall_forces=True)."""
        if not self.model.record_wall_forces:
            raise ValueError("wall forces are recorded only with Model(record_wall_forces=True)")
        if rows is None:
            return self.wall_force.numpy().astype(np.float64)
        rows = np.asarray(rows)
        if rows.size == 0:
            return np.zeros((0, 3))
        dev = self.model.device
        if self._gather_rows is None or not np.array_equal(self._gather_rows[0], rows):  # the same rows each step
            if rows.ndim != 1 or not np.issubdtype(rows.dtype, np.integer) or rows.min() < 0 \
                    or rows.max() >= self.model.n:
                raise ValueError(f"wall_forces: rows must be particle indices in [0, {self.model.n})")
            self._gather_rows = (rows.copy(), wp.array(rows.astype(np.int32), dtype=wp.int32, device=dev),
                                 wp.zeros(rows.size, dtype=self.model.kernels.VEC, device=dev))
        _, index, out = self._gather_rows
        wp.launch(self.model.kernels.gather, dim=rows.size, inputs=[self.wall_force, index], outputs=[out],
                  device=dev)
        return out.numpy().astype(np.float64)

    def heat_fallback_count(self) -> int:
        """Conducting particles that used Eq. 29 instead of the corrected operator in the last heat evaluation
        (0 for the conventional operator)."""
        m = self.model
        if m.heat is None or m.heat.operator != "corrected":
            return 0
        conducting = (m.conductivity.numpy() > 0) & (self.model.fixed_temperature.numpy() == 0)
        return int(self.fallback.numpy()[conducting].sum())

    def first_contact_times(self) -> np.ndarray:
        """(N,) time [s] at which each particle first touched one of the other kind (fluid / wall; in contact as
        Heat.contact_model defines it), NaN if never; needs Heat(contact_model='semi_infinite')."""
        if not hasattr(self, "contact_since"):
            raise ValueError("first contact times are tracked only with Heat(contact_model='semi_infinite')")
        since = self.contact_since.numpy().astype(np.float64)
        return np.where(since < 0, np.nan, since)

    def thermal_energy(self, state: State) -> float:
        """sum_i m_i c_i T_i [J] (relative to T = 0) over the conducting particles."""
        m = self.model
        k = m.conductivity.numpy() > 0
        return float(np.sum((m.mass.numpy() * m.specific_heat.numpy() * state.temperature.numpy())[k]))

    # --- monitoring and dt ------------------------------------------------------------------------------------
    def diagnostics(self, state: State) -> Diagnostics:
        m = self.model
        t_min = t_max = math.nan
        if m.heat is not None:
            t_non_finite, t_min, t_max = self._temperature_monitor(state)
        if not m.momentum:
            return Diagnostics(0.0, 0.0, 0.0, t_non_finite, 0, min_temperature=t_min, max_temperature=t_max)
        self._monitor.zero_()
        wp.launch(
            m.kernels.monitor,
            dim=m.n,
            inputs=[state.x, state.v, state.rho, state.acc, m.kind, state.active, self.fluid_neighbours,
                    m.kernels.REAL(m.fluid.density), m.params.spray_neighbours],
            outputs=[self._monitor],
            device=m.device,
        )
        out = self._monitor.numpy()
        non_finite = int(out[3])
        if m.heat is not None:
            non_finite += t_non_finite
        return Diagnostics(float(out[0]), float(out[1]), float(out[2]), non_finite, int(out[4]), spray=int(out[5]),
                           min_temperature=t_min, max_temperature=t_max)

    def _temperature_monitor(self, state: State) -> tuple[int, float, float]:
        """(non-finite count, min T, max T) over the active particles."""
        m = self.model
        self._heat_monitor.assign(self._heat_monitor_start)
        wp.launch(m.kernels.monitor_temperature, dim=m.n, inputs=[state.temperature, state.active],
                  outputs=[self._heat_monitor], device=m.device)
        out = self._heat_monitor.numpy()
        return int(out[0]), float(-out[2]) + 0.0, float(out[1])  # + 0.0: no "-0" in messages

    def stable_dt(self, diag: Diagnostics, control: TimeStepping) -> float:
        """Adaptive step: the smallest of ``dt_limits``."""
        return min(self.dt_limits(diag, control).values(), default=math.inf)

    def dt_limits(self, diag: Diagnostics, control: TimeStepping) -> dict[str, float]:
        """Time-step limits [s] of the physics this scene runs, by name: acoustic, viscous, force (body and
        pressure accelerations), capillary, thermal (TimeStepping's coefficients)."""
        m = self.model
        h = m.h
        limits = {}
        if m.momentum:
            limits["acoustic"] = control.acoustic_cfl * h / (m.fluid.sound_speed + diag.max_speed)
            if m.fluid.viscosity > 0:
                limits["viscous"] = control.viscous_number * m.fluid.density * h * h / m.fluid.viscosity
            if diag.max_acceleration > 0:
                limits["force"] = control.force_number * math.sqrt(h / diag.max_acceleration)
            if self._capillary_dt is not None:
                limits["capillary"] = control.capillary_number * self._capillary_dt
        if m.heat is not None and m.thermal_diffusivity_max > 0:
            limits["thermal"] = control.thermal_number * h * h / m.thermal_diffusivity_max
        return limits

    # --- host-side inspection ---------------------------------------------------------------------------------
    def pressure_of(self, state: State) -> np.ndarray:
        """Pressure [Pa]: Eq. 5 of the state's density for fluid particles, the last wall extrapolation for
        wall particles."""
        f = self.model.fluid
        rho = state.rho.numpy().astype(np.float64)
        p = f.pressure(rho)
        if self.model.has_walls and self.model.momentum:
            wall = self.model.kind.numpy() != 0
            p[wall] = self.wall_pressure.numpy()[wall]
        return p

    def neighbour_lists(self, state: State, max_neighbours: int = 256):
        """(count, neighbours) as the SPH passes see them (for tests)."""
        m = self.model
        self.grid.build(state.x)
        args = m.kernels.ListArgs()
        args.max_neighbours = max_neighbours
        args.count = wp.zeros(m.n, dtype=wp.int32, device=m.device)
        args.neighbours = wp.full((m.n, max_neighbours), -1, dtype=wp.int32, device=m.device)
        wp.launch(m.kernels.neighbour_lists, dim=m.n, inputs=[self._neighbourhood(state), m.params, args],
                  device=m.device)
        return args.count.numpy(), args.neighbours.numpy()
