"""Static description of an SPH scene (Model) and its evolving state (State). SI units throughout.

A ``Model`` holds what does not change during a run: particle kinds and masses, material and numerical
parameters, the domain and which physics terms run. A ``State`` holds positions, velocities, densities and
the rates evaluated at them. The stepping lives in :mod:`warpsph.solver`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import warp as wp

from .precision import check_precision, load_kernels, resolve_device

FLUID = 0
WALL = 1


@dataclass(frozen=True)
class Fluid:
    """Weakly compressible fluid (Eq. 5 and Eqs. 17-19).

    density: reference density rho0 [kg/m^3]; sound_speed: numerical c0 [m/s] (>= 10 x the largest expected
    speed keeps density variations near 1 %); viscosity: dynamic viscosity mu [Pa s] (0 disables Eq. 18);
    gamma: Tait exponent; background_pressure [Pa] added to Eq. 5 (0 for free-surface flows);
    delta: delta-SPH coefficient of Eq. 19 (0.1, Antuono et al. 2010; 0 disables the diffusion term);
    surface_tension: the model constant s of Eq. 10 [m/s^2] (0: no surface tension). It is not a physical
    surface tension: :func:`warpsph.surface_tension.coefficient` maps one in N/m to s for a dx, h and density
    (pass it bulk_free=bulk_free_cohesion).
    bulk_free_cohesion: subtract the bulk-uniform, pressure-like part of Eq. 10 (``kernels.pairwise_profile``):
    the plain profile's cohesion is balanced in the bulk by a compressed density, a pressure of about 8 s rho dx
    (2D) / 26 s rho dx (3D), 10-100 x the Laplace pressure, which the walls feel and which pushes the fluid off
    them; without it the bulk pressure is the Laplace pressure. The surface tension changes by a few %.
    contact_angle: static contact angle with the wall particles [degrees, (0, 180)], None: no fluid-wall
    adhesion. It sets the fluid-wall strength s_fs = ratio(angle) s of ``kernels.adhesion_acceleration``
    through the measured calibration :func:`warpsph.surface_tension.adhesion_ratio`; needs surface_tension > 0
    and bulk_free_cohesion (the calibration's form).
    adhesion_ratio: s_fs / s_ff given directly instead of a contact angle (calibration and comparison runs),
    >= 0; also with the plain profile.
    """

    density: float = 1000.0
    sound_speed: float = 50.0
    viscosity: float = 1.0e-3
    gamma: float = 7.0
    background_pressure: float = 0.0
    delta: float = 0.1
    surface_tension: float = 0.0
    bulk_free_cohesion: bool = False
    contact_angle: float | None = None
    adhesion_ratio: float | None = None

    def __post_init__(self):
        _positive("Fluid.density", self.density)
        _positive("Fluid.sound_speed", self.sound_speed)
        _positive("Fluid.gamma", self.gamma)
        if not self.viscosity >= 0.0:
            raise ValueError(f"Fluid.viscosity must be >= 0 Pa s, got {self.viscosity}")
        if not (math.isfinite(self.surface_tension) and self.surface_tension >= 0.0):
            raise ValueError(f"Fluid.surface_tension (s of Eq. 10, m/s^2) must be >= 0, got {self.surface_tension}")
        if not 0.0 <= self.delta <= 1.0:
            raise ValueError(f"Fluid.delta must be in [0, 1], got {self.delta}")
        if self.contact_angle is not None and not (
                isinstance(self.contact_angle, (int, float)) and 0.0 < self.contact_angle < 180.0):
            raise ValueError(f"Fluid.contact_angle must be in (0, 180) degrees or None, got {self.contact_angle!r}")
        if self.adhesion_ratio is not None:
            if not (isinstance(self.adhesion_ratio, (int, float)) and math.isfinite(self.adhesion_ratio)
                    and self.adhesion_ratio >= 0.0):
                raise ValueError(f"Fluid.adhesion_ratio must be a number >= 0 or None, got {self.adhesion_ratio!r}")
            if self.contact_angle is not None:
                raise ValueError("give Fluid.contact_angle or Fluid.adhesion_ratio, not both")
        if self.contact_angle is not None or self.adhesion_ratio is not None:
            name = "contact_angle" if self.contact_angle is not None else "adhesion_ratio"
            if not self.surface_tension > 0.0:
                raise ValueError(f"Fluid.{name} needs Fluid.surface_tension > 0 (adhesion is set relative to the "
                                 "cohesion)")
        if self.contact_angle is not None and not self.bulk_free_cohesion:
            raise ValueError("Fluid.contact_angle needs Fluid.bulk_free_cohesion=True: the adhesion is calibrated for "
                             "that form, and with the plain profile the cohesion's bulk pressure pushes the fluid off "
                             "the wall")

    def pressure(self, rho):
        """Eq. 5 on the host [Pa] (the mirror of ``kernels.tait_pressure``, tested against it):
        p = rho0 c0^2 / gamma ((rho / rho0)^gamma - 1) + background pressure; rho [kg/m^3], scalar or array."""
        rho = np.asarray(rho, dtype=np.float64)
        return self.density * self.sound_speed**2 / self.gamma * ((rho / self.density) ** self.gamma - 1.0) \
            + self.background_pressure

    def wall_adhesion_ratio(self, dim: int) -> float:
        """s_fs / s_ff of the fluid-wall adhesion (0: none): adhesion_ratio, or the calibrated one for
        contact_angle (:func:`warpsph.surface_tension.adhesion_ratio`)."""
        if self.adhesion_ratio is not None:
            return float(self.adhesion_ratio)
        if self.contact_angle is None:
            return 0.0
        from . import surface_tension as st

        return st.adhesion_ratio(self.contact_angle, dim)


@dataclass(frozen=True)
class Domain:
    """Axis-aligned box [lower, upper] in metres; ``periodic[a]`` makes axis a periodic. A fluid particle
    leaving a non-periodic side is removed from the computation and counted. In 2D the z extent is ignored."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    periodic: tuple[bool, bool, bool] = (False, False, False)

    def __post_init__(self):
        for name in ("lower", "upper", "periodic"):
            if len(getattr(self, name)) != 3:
                raise ValueError(f"Domain.{name} needs 3 entries (use 0 for z in 2D), got {getattr(self, name)}")


@dataclass(frozen=True)
class Particles:
    """Host-side particle description: positions (N, 3) [m], kind (N,) FLUID=0 / WALL=1, and optional initial
    velocity (N, 3) [m/s] and density (N,) [kg/m^3] (default: at rest, rho0; for solid/wall particles that
    conduct heat give their own density). For heat: temperature (N,) [K or C], specific_heat c (N,) [J/(kg K)],
    conductivity k (N,) [W/(m K)] (0: the particle does not conduct, an adiabatic wall) and
    fixed_temperature (N,) bool (held at its initial temperature)."""

    positions: np.ndarray
    kind: np.ndarray
    velocity: np.ndarray | None = None
    density: np.ndarray | None = None
    temperature: np.ndarray | None = None
    specific_heat: np.ndarray | None = None
    conductivity: np.ndarray | None = None
    fixed_temperature: np.ndarray | None = None

    OPTIONAL = {"velocity": (3,), "density": (), "temperature": (), "specific_heat": (), "conductivity": (),
                "fixed_temperature": ()}

    def take(self, index) -> "Particles":
        """The particles at index (an integer array: a subset or a permutation), every field taken alike."""
        index = np.asarray(index)
        return Particles(np.asarray(self.positions)[index], np.asarray(self.kind)[index],
                         **{attr: None if getattr(self, attr) is None else np.asarray(getattr(self, attr))[index]
                            for attr in Particles.OPTIONAL})

    @staticmethod
    def concatenate(*parts: "Particles") -> "Particles":
        """Join particle sets; an optional field given for some parts is NaN (0 for velocity, False for
        fixed_temperature) where missing."""

        def join(attr, tail):
            if all(getattr(p, attr) is None for p in parts):
                return None
            fill = 0.0 if attr == "velocity" else (False if attr == "fixed_temperature" else np.nan)
            return np.concatenate([np.asarray(getattr(p, attr)) if getattr(p, attr) is not None
                                   else np.full((len(p.kind),) + tail, fill) for p in parts])

        return Particles(
            positions=np.concatenate([p.positions for p in parts]),
            kind=np.concatenate([p.kind for p in parts]),
            **{attr: join(attr, tail) for attr, tail in Particles.OPTIONAL.items()},
        )


MASS_MODES = ("lattice", "number_density")
# Fluid-wall pressure models, as Numerics keyword arguments (the cases' `wall` parameter): 'clamped', the pair
# term of Eq. 17 kept at or above its background-pressure value (walls push, never pull); 'core', the pair term
# unclamped (a wall holds a wetting lamella in tension) with a repulsive core of reach 0.8 dx and strength
# 0.01 c0^2 on every wall particle (kernels.wall_core_acceleration) so that no fluid is drawn through the wall;
# 'limited', the clamp's floor 10 sigma / dx below the background pressure (a wall holds a lamella in capillary
# tension, not in the acoustic tension of a lamella tip) with the same core.
# docs/verification.md, "A wall that holds the lamella".
WALL_MODELS = {
    "clamped": {"clamp_wall_pressure": True},
    "core": {"clamp_wall_pressure": False, "wall_core": 0.01, "wall_core_radius": 0.8},
    "limited": {"clamp_wall_pressure": True, "wall_tension_limit": 10.0, "wall_core": 0.01, "wall_core_radius": 0.8},
}
DIFFUSION_MODES = ("renormalized", "molteni_colagrossi")


@dataclass(frozen=True)
class Numerics:
    """Discretization: particle spacing dx [m]; kernel support radius h = smoothing_ratio * dx (the paper's
    h = 3 dx); mass: 'lattice' (m_i = rho_i dx^dim with rho_i the initial density, so that every particle
    starts with volume dx^dim; the default, for particles on a lattice) or
    'number_density' (Eq. 38, m_i = rho0 / sum_j W_ij over all particles, for the fluid particles, e.g. a
    Poisson-disk droplet; wall and solid particles keep the lattice mass); min_renorm_det: det(C_i) below which the
    renormalization of Eq. 23 is skipped for that particle; precision: 'float32' or 'float64';
    clamp_wall_pressure: keep the extrapolated wall pressure (Adami et al. 2012) at or above the background
    pressure, so that walls never pull fluid in. On by default: without it a particle of the thin film left
    on the wall of a 2D dam break (a/dx = 80, on a GPU) was sucked into the wall and the run stopped; off, the
    hydrostatic tank keeps its particles closer to rest (drift 0.1 dx instead of 0.4 dx in 3D).
    artificial_viscosity: alpha of Monaghan's (1992) artificial viscosity, >= 0, 0 (the default) leaves it out
    of the compiled kernels (``kernels.monaghan_viscosity``: its length scale is h, the support radius).
    diffusion: the density diffusion of Eq. 19's second term, 'renormalized' (the paper's Eqs. 20-21, Antuono et
    al. 2010) or 'molteni_colagrossi' (Molteni & Colagrossi 2009: no renormalized density gradient).
    wall_core: strength of a repulsive core on every wall particle (``kernels.wall_core_acceleration``, Monaghan
    1994), D = wall_core c0^2, >= 0; 0 (the default) leaves it out. wall_core_radius: its reach r0 in units of
    dx, in (0, 2]. wall_tension_limit: with clamp_wall_pressure, the floor of the clamp lies L sigma / dx below the
    background pressure (L >= 0; sigma the fluid's surface tension at this resolution, Model.wall_tension_limit_pa),
    so that a wall holds a wetting lamella with up to L capillary pressures of tension; 0 (the default): the wall
    never pulls.
    reorder_interval: every this many steps the moving (fluid) particles are re-sorted into the cell order of the
    neighbour grid (``Solver.reorder``: every per-particle array permuted alike, ``Solver.order`` the build index of
    each slot, written to snapshots as ``id``), so that as the flow mixes them a pass still reads its neighbours from
    contiguous memory; needs a split neighbourhood (the fluid first, static walls, no periodic axis); 0 (the
    default): never, the particles keep their build order."""

    dx: float
    smoothing_ratio: float = 3.0
    mass: str = "lattice"
    min_renorm_det: float = 0.05
    precision: str = "float32"
    clamp_wall_pressure: bool = True
    artificial_viscosity: float = 0.0
    diffusion: str = "renormalized"
    wall_core: float = 0.0
    wall_core_radius: float = 1.0
    wall_tension_limit: float = 0.0
    reorder_interval: int = 0

    def __post_init__(self):
        _positive("Numerics.dx", self.dx)
        if not (isinstance(self.reorder_interval, int) and not isinstance(self.reorder_interval, bool)
                and self.reorder_interval >= 0):
            raise ValueError(f"Numerics.reorder_interval (steps between re-sorting the fluid by cell; 0: never) must "
                             f"be an integer >= 0, got {self.reorder_interval!r}")
        if not (isinstance(self.wall_core, (int, float)) and math.isfinite(self.wall_core) and self.wall_core >= 0.0):
            raise ValueError(f"Numerics.wall_core (D / c0^2 of the wall's repulsive core) must be a number >= 0, got "
                             f"{self.wall_core!r}")
        if not (isinstance(self.wall_tension_limit, (int, float)) and math.isfinite(self.wall_tension_limit)
                and self.wall_tension_limit >= 0.0):
            raise ValueError(f"Numerics.wall_tension_limit (L of the wall pressure floor p_b - L sigma / dx) must be a "
                             f"number >= 0, got {self.wall_tension_limit!r}")
        if not (isinstance(self.wall_core_radius, (int, float)) and 0.0 < self.wall_core_radius <= 2.0):
            raise ValueError(f"Numerics.wall_core_radius (r0 / dx) must be in (0, 2], got {self.wall_core_radius!r}")
        if not (isinstance(self.artificial_viscosity, (int, float)) and math.isfinite(self.artificial_viscosity)
                and self.artificial_viscosity >= 0.0):
            raise ValueError(f"Numerics.artificial_viscosity (Monaghan's alpha) must be a number >= 0, got "
                             f"{self.artificial_viscosity!r}")
        if self.diffusion not in DIFFUSION_MODES:
            raise ValueError(f"Numerics.diffusion must be one of {DIFFUSION_MODES}, got {self.diffusion!r}")
        if not 1.5 <= self.smoothing_ratio <= 6.0:
            raise ValueError(f"Numerics.smoothing_ratio must be in [1.5, 6] (h / dx), got {self.smoothing_ratio}")
        if self.mass not in MASS_MODES:
            raise ValueError(f"Numerics.mass must be one of {MASS_MODES}, got {self.mass!r}")
        check_precision(self.precision)

    @property
    def h(self) -> float:
        return self.smoothing_ratio * self.dx


HEAT_OPERATORS = ("conventional", "corrected")
CONTACT_MODELS = ("none", "semi_infinite")


@dataclass(frozen=True)
class Heat:
    """Heat conduction (Eqs. 27-33) through every particle with conductivity > 0.

    operator: 'conventional' (Eq. 29, Cleary 1998) or 'corrected' (Eqs. 30-33, consistent for quadratic
    fields on any particle arrangement; not conservative). Where the correction does not exist (det C_i <
    min_renorm_det, or the L_i system's smallest/largest pivot < min_pivot_ratio), and within h of a material
    interface (a neighbour with another conductivity), that particle uses Eq. 29;
    Solver.heat_fallback_count() says how many did.

    contact_model: 'none' (the SPH operator alone) or 'semi_infinite': fluid-wall contact heat for thermal
    layers thinner than dx. A fluid-wall pair is in contact when closer than contact_radius dx and than the
    fluid particle's nearest wall particle + dx / 2 (the outermost wall layer only). From its first contact at
    t_w a wall particle exchanges with its contact partners the exact flux of two semi-infinite bodies,
    (T_f - T_s) e_f e_s / (e_f + e_s) / sqrt(pi (t - t_w)), e = sqrt(k rho c) (Carslaw & Jaeger 1959), over its
    surface dx^(dim-1), with T_s its temperature at t_w and T_f that of its partners before their own first
    contact (the two-body far field: a particle next to the contact carries the mean over a layer the contact
    has changed). That heat replaces the SPH operator's fluid-wall pair terms until the thinner layer
    sqrt(alpha (t - t_w)) reaches resolved_layer dx / 2 and hands back to them (smoothstep) by resolved_layer dx.
    Pairwise antisymmetric: energy is conserved. For flat walls of lattice particles (one surface area per wall
    particle); see kernels.contact_heat_rates and docs/verification.md (issue 10 item 5)."""

    operator: str = "corrected"
    min_renorm_det: float = 0.05
    min_pivot_ratio: float = 1.0e-4
    contact_model: str = "none"
    contact_radius: float = 1.75
    resolved_layer: float = 1.0

    def __post_init__(self):
        if self.operator not in HEAT_OPERATORS:
            raise ValueError(f"Heat.operator must be one of {HEAT_OPERATORS}, got {self.operator!r}")
        if not (0 < self.min_renorm_det < 1):
            raise ValueError(f"Heat.min_renorm_det must be in (0, 1), got {self.min_renorm_det}")
        if not (0 < self.min_pivot_ratio < 1):
            raise ValueError(f"Heat.min_pivot_ratio must be in (0, 1), got {self.min_pivot_ratio}")
        if self.contact_model not in CONTACT_MODELS:
            raise ValueError(f"Heat.contact_model must be one of {CONTACT_MODELS}, got {self.contact_model!r}")
        if not 1.0 <= self.contact_radius < 3.0:
            raise ValueError(f"Heat.contact_radius must be in [1, 3) dx (pairs of the first layers), got "
                             f"{self.contact_radius}")
        if not (math.isfinite(self.resolved_layer) and self.resolved_layer > 0):
            raise ValueError(f"Heat.resolved_layer must be a positive number of dx, got {self.resolved_layer}")


def kernel_normalization(h: float, dim: int) -> float:
    """Wendland quintic normalization for support radius h: 7/(pi h^2) in 2D, 21/(2 pi h^3) in 3D."""
    return 7.0 / (math.pi * h * h) if dim == 2 else 21.0 / (2.0 * math.pi * h**3)


def wall_layers(dx: float, h: float) -> int:
    """Number of boundary-particle layers that fill the kernel support: ceil(h / dx)."""
    return int(math.ceil(h / dx - 1e-9))


@dataclass
class State:
    """Evolving fields on the device: x, v, rho and the rates acc = Du/Dt, drho = Drho/Dt evaluated at them;
    active = 0 for removed particles; temperature only in scenes with heat (None otherwise)."""

    x: wp.array
    v: wp.array
    rho: wp.array
    acc: wp.array
    drho: wp.array
    active: wp.array
    temperature: wp.array | None = None
    time: float = 0.0

    def copy_from(self, other: "State"):
        for name in ("x", "v", "rho", "acc", "drho", "active", "temperature"):
            if getattr(self, name) is not None:
                wp.copy(getattr(self, name), getattr(other, name))
        self.time = other.time


@dataclass
class Model:
    """Static scene: dimension, particles, materials and numerics, built on one device and precision."""

    dim: int
    particles: Particles
    fluid: Fluid
    numerics: Numerics
    domain: Domain
    gravity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    device: str | None = None
    heat: Heat | None = None
    momentum: bool = True
    record_wall_forces: bool = False
    kernels: object = field(init=False, repr=False)

    def __post_init__(self):
        if self.dim not in (2, 3):
            raise ValueError(f"dim must be 2 or 3, got {self.dim}")
        pos = np.asarray(self.particles.positions, dtype=np.float64)
        kind = np.asarray(self.particles.kind)
        if pos.ndim != 2 or pos.shape[1] != 3 or len(pos) == 0:
            raise ValueError(f"positions must have shape (N, 3) with N > 0, got {pos.shape}")
        if kind.shape != (len(pos),) or not np.isin(kind, (FLUID, WALL)).all():
            raise ValueError("kind must have one entry per particle, each FLUID (0) or WALL (1)")
        if not np.isfinite(pos).all():
            raise ValueError("particle positions must be finite")
        if self.dim == 2 and np.any(pos[:, 2] != 0.0):
            raise ValueError("a 2D scene needs z = 0 for every particle")
        if len(self.gravity) != 3:
            raise ValueError(f"gravity needs 3 components, got {self.gravity}")
        lower = np.array(self.domain.lower, float)
        upper = np.array(self.domain.upper, float)
        h = self.numerics.h
        for a in range(self.dim):
            if not upper[a] > lower[a]:
                raise ValueError(f"Domain: upper[{a}] = {upper[a]} must exceed lower[{a}] = {lower[a]}")
            if self.domain.periodic[a] and upper[a] - lower[a] < 2.0 * h * (1 + 1e-9):
                raise ValueError(
                    f"Domain: periodic axis {a} is {upper[a] - lower[a]:.3g} m long, it must be at least 2 h = "
                    f"{2 * h:.3g} m"
                )
        fluid = kind == FLUID
        outside = np.any((pos[:, : self.dim] < lower[: self.dim]) | (pos[:, : self.dim] > upper[: self.dim]), axis=1)
        if np.any(outside & fluid):
            raise ValueError(f"{int(np.sum(outside & fluid))} fluid particles start outside the domain box")
        if self.momentum and not np.any(fluid):
            raise ValueError("the scene has no fluid particles (set momentum=False for a conduction-only scene)")
        self.device = resolve_device(self.device)
        self.kernels = load_kernels(self.numerics.precision)
        self.n = len(pos)
        self.h = h
        self.dx = self.numerics.dx
        self.has_walls = bool(np.any(kind == WALL))
        # spray: fewer than 1/8 of a full neighbourhood of lattice neighbours within h (h = 3 dx: 3 of 28 in 2D,
        # 14 of 113 in 3D); such a particle has left the fluid body (kernels.monitor)
        full = math.pi * (h / self.dx) ** 2 if self.dim == 2 else 4.0 / 3.0 * math.pi * (h / self.dx) ** 3
        self.spray_neighbours = max(2, int(full / 8))
        if self.record_wall_forces and not (self.has_walls and self.momentum):
            raise ValueError("record_wall_forces needs wall particles and momentum=True")
        self.real = np.float64 if self.numerics.precision == "float64" else np.float32
        k = self.kernels
        self.kind = wp.array(kind.astype(np.int32), dtype=wp.int32, device=self.device)
        self.shifts = wp.array(self._periodic_shifts(lower, upper), dtype=k.VEC, device=self.device)
        self.params = self._fluid_params(lower, upper)
        self.mass = wp.array(self._masses(pos), dtype=k.REAL, device=self.device)
        if self.heat is not None:
            self._thermal_arrays()
        # the build index of the particle in each slot of the per-particle device arrays (mass, kind, heat data)
        # where a Solver has re-sorted them (Numerics.reorder_interval); None: build order (``particles``' order)
        self.slot_order = None

    def per_particle_arrays(self) -> list:
        """The model's device arrays with one value per particle (what a re-sorting permutes)."""
        out = [self.mass, self.kind]
        if self.heat is not None:
            out += [self.specific_heat, self.conductivity, self.fixed_temperature]
        return out

    def _thermal_arrays(self):
        part, k, dev = self.particles, self.kernels, self.device
        n = self.n
        for name in ("temperature", "specific_heat", "conductivity"):
            value = getattr(part, name)
            if value is None or np.shape(value) != (n,) or not np.all(np.isfinite(value)):
                raise ValueError(f"a scene with heat needs Particles.{name}: one finite value per particle")
        if np.any(np.asarray(part.specific_heat) <= 0):
            raise ValueError("Particles.specific_heat must be positive [J/(kg K)]")
        if np.any(np.asarray(part.conductivity) < 0):
            raise ValueError("Particles.conductivity must be >= 0 [W/(m K)] (0: non-conducting)")
        fixed = np.zeros(n, bool) if part.fixed_temperature is None else np.asarray(part.fixed_temperature, bool)
        self.specific_heat = wp.array(np.asarray(part.specific_heat, float), dtype=k.REAL, device=dev)
        self.conductivity = wp.array(np.asarray(part.conductivity, float), dtype=k.REAL, device=dev)
        self.fixed_temperature = wp.array(fixed.astype(np.int32), dtype=wp.int32, device=dev)
        hp = k.HeatParams()
        hp.operator_id = HEAT_OPERATORS.index(self.heat.operator)
        hp.min_renorm_det = k.REAL(self.heat.min_renorm_det)
        hp.min_pivot_ratio = k.REAL(self.heat.min_pivot_ratio)
        hp.eps = k.REAL(1.0e-6 * self.h * self.h)
        hp.contact_radius = k.REAL(self.heat.contact_radius * self.dx)
        hp.contact_depth = k.REAL(0.5 * self.dx)  # the next wall layer is >= 0.62 dx farther (lattice wall)
        hp.contact_area = k.REAL(self.dx ** (self.dim - 1))
        hp.resolved_length = k.REAL(self.heat.resolved_layer * self.dx)
        self.heat_params = hp
        rho = self._initial_density()
        kk = np.asarray(part.conductivity, float)
        conducting = kk > 0
        self.thermal_diffusivity_max = float(np.max(kk[conducting] / (rho[conducting] * np.asarray(part.specific_heat)[conducting]))) if conducting.any() else 0.0

    # ----------------------------------------------------------------------------------------------------------
    def _periodic_shifts(self, lower, upper) -> np.ndarray:
        """Image offsets for periodic neighbour search: the zero shift first, then every combination of
        -L, 0, +L over the periodic axes."""
        axes = [a for a in range(self.dim) if self.domain.periodic[a]]
        shifts = [np.zeros(3)]
        for combo in np.ndindex(*([3] * len(axes))):
            s = np.zeros(3)
            for a, c in zip(axes, combo):
                s[a] = (c - 1) * (upper[a] - lower[a])
            if np.any(s != 0):
                shifts.append(s)
        return np.array(shifts)

    def _fluid_params(self, lower, upper):
        k = self.kernels
        R = k.REAL
        f = self.fluid
        p = k.FluidParams()
        p.dim = self.dim
        p.h = R(self.h)
        p.kernel_norm = R(kernel_normalization(self.h, self.dim))
        p.rho0 = R(f.density)
        p.c0 = R(f.sound_speed)
        p.gamma = R(f.gamma)
        p.background_pressure = R(f.background_pressure)
        p.viscosity = R(f.viscosity)
        p.viscosity_eps = R(1.0e-6 * self.h * self.h)  # guards r -> 0 only: 1e-5 dx^2 at h = 3 dx
        p.artificial_viscosity = R(self.numerics.artificial_viscosity)
        p.delta = R(f.delta)
        p.min_renorm_det = R(self.numerics.min_renorm_det)
        p.gravity = k.VEC(*self.gravity)
        big = 1.0e30
        lo = [lower[a] if a < self.dim else -big for a in range(3)]
        hi = [upper[a] if a < self.dim else big for a in range(3)]
        p.lower = k.VEC(*lo)
        p.upper = k.VEC(*hi)
        p.periodic = wp.vec3i(*[int(bool(self.domain.periodic[a]) and a < self.dim) for a in range(3)])
        p.n_shift = self.shifts.shape[0]
        p.clamp_wall_pressure = int(self.numerics.clamp_wall_pressure)
        p.wall_pressure_floor = R(f.background_pressure - self.wall_tension_limit_pa())
        p.spray_neighbours = self.spray_neighbours
        p.surface_tension = R(f.surface_tension)
        p.cohesion_offset = R(0.0)
        if f.bulk_free_cohesion and f.surface_tension > 0:
            from . import surface_tension as st

            p.cohesion_offset = R(st.bulk_offset(self.dim))
        p.adhesion = R(f.surface_tension * f.wall_adhesion_ratio(self.dim) if self.has_walls else 0.0)
        p.record_wall_force = int(self.record_wall_forces and self.has_walls)
        core = self.numerics.wall_core if self.has_walls else 0.0
        p.wall_core_strength = R(core * f.sound_speed**2)
        p.wall_core_radius = R(self.numerics.wall_core_radius * self.dx)
        return p

    def wall_tension_limit_pa(self) -> float:
        """How far below the background pressure the clamped wall pressure may go [Pa]: Numerics.wall_tension_limit
        x sigma / dx, sigma the surface tension [N/m] that Fluid.surface_tension gives at this resolution (0
        without surface tension, a calibration for this h / dx, or a limit)."""
        limit = self.numerics.wall_tension_limit
        f = self.fluid
        if limit == 0.0 or f.surface_tension <= 0.0:
            return 0.0
        from . import surface_tension as st

        sigma = st.equivalent_surface_tension(f.surface_tension, f.density, self.dx, self.dim,
                                              self.numerics.smoothing_ratio, bulk_free=f.bulk_free_cohesion)
        return 0.0 if not sigma else limit * sigma / self.dx

    def _masses(self, pos) -> np.ndarray:
        if self.numerics.mass == "lattice":
            return self._initial_density() * self.dx**self.dim
        # Eq. 38 for the fluid particles, summing W over all particles at the initial positions
        from .neighbours import NeighbourGrid

        k = self.kernels
        x = wp.array(pos, dtype=k.VEC, device=self.device)
        active = wp.ones(len(pos), dtype=wp.int32, device=self.device)
        grid = NeighbourGrid(self, split=False)
        grid.build(x)
        mass = wp.zeros(len(pos), dtype=k.REAL, device=self.device)
        nb = k.Neighbourhood()
        nb.grid, nb.x, nb.active, nb.shifts = grid.id, x, active, self.shifts
        args = k.MassArgs()
        args.mass = mass
        wp.launch(k.number_density_mass, dim=len(pos), inputs=[nb, self.params, args], device=self.device)
        out = mass.numpy()
        wall = np.asarray(self.particles.kind) == WALL  # wall/solid particles sit on a lattice: volume dx^dim
        out[wall] = (self._initial_density() * self.dx**self.dim)[wall]
        return out

    # ----------------------------------------------------------------------------------------------------------
    def _initial_density(self) -> np.ndarray:
        part = self.particles
        rho = np.full(self.n, self.fluid.density) if part.density is None else np.asarray(part.density, float).copy()
        rho[np.isnan(rho)] = self.fluid.density
        return rho

    def initial_state(self) -> State:
        """A State holding the initial particle fields (rates not yet evaluated)."""
        k = self.kernels
        n = self.n
        part = self.particles
        vel = np.zeros((n, 3)) if part.velocity is None else np.asarray(part.velocity, float)
        rho = self._initial_density()
        if vel.shape != (n, 3) or rho.shape != (n,):
            raise ValueError("initial velocity must be (N, 3) and density (N,)")
        if np.any(rho <= 0):
            raise ValueError("initial densities must be positive")
        dev = self.device
        return State(
            x=wp.array(np.asarray(part.positions, float), dtype=k.VEC, device=dev),
            v=wp.array(vel, dtype=k.VEC, device=dev),
            rho=wp.array(rho, dtype=k.REAL, device=dev),
            acc=wp.zeros(n, dtype=k.VEC, device=dev),
            drho=wp.zeros(n, dtype=k.REAL, device=dev),
            active=wp.ones(n, dtype=wp.int32, device=dev),
            temperature=None if self.heat is None else wp.array(np.asarray(part.temperature, float), dtype=k.REAL,
                                                                device=dev),
        )

    def empty_state(self) -> State:
        k = self.kernels
        n, dev = self.n, self.device
        return State(
            x=wp.zeros(n, dtype=k.VEC, device=dev),
            v=wp.zeros(n, dtype=k.VEC, device=dev),
            rho=wp.zeros(n, dtype=k.REAL, device=dev),
            acc=wp.zeros(n, dtype=k.VEC, device=dev),
            drho=wp.zeros(n, dtype=k.REAL, device=dev),
            active=wp.zeros(n, dtype=wp.int32, device=dev),
            temperature=None if self.heat is None else wp.zeros(n, dtype=k.REAL, device=dev),
        )


def _positive(name, value):
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive number, got {value!r}")
