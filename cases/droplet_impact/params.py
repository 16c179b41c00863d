"""Parameters of the droplet impact case: every field with its default and help (``--set``), validation, and the
derived quantities (contact time, contact temperature, the surface tension constant, the FE fine zone)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from warpsph import surface_tension as st
from warpsph.model import CONTACT_MODELS, WALL_MODELS
from warpsph.scene import param

from .materials import fill_materials
from .measures import auto_patch_width


ABSOLUTE_ZERO_C = -273.15  # [C]
SURFACE_SPACING_FRACTION = 0.1  # the default top FE element / the heated layer sqrt(alpha_s t_end): ~3 % short


@dataclass(frozen=True)
class Params:
    dim: int = param(3, "3 (the paper's case) or 2 (a cylinder on a plane-strain substrate, for quick tests)")
    dx: float = param(6.25e-6, "particle spacing [m] (paper: 2.5e-6)")
    diameter: float = param(1.0e-4, "droplet diameter D [m]")
    impact_velocity: float = param(50.0, "v0 [m/s]")
    fluid: str = param("", "ink preset (warpsph materials): water, ethanol, tin, silver_ink; '' = the paper's "
                           "water-like ink (Sec. 6.2); fills the fluid_* fields, viscosity and sigma not given")
    fluid_temperature: float | None = param(None, "[C] (None: the fluid preset's temperature, else 100)")
    fluid_density: float | None = param(None, "rho0 [kg/m^3] (None: the fluid preset's, else 1000)")
    fluid_specific_heat: float | None = param(None, "[J/(kg K)] (None: the fluid preset's, else 4000)")
    fluid_conductivity: float | None = param(None, "[W/(m K)] (None: the fluid preset's, else 0.6)")
    viscosity: float | None = param(None, "fluid (and fluid-solid) dynamic viscosity [Pa s] (None: the fluid "
                                          "preset's, else 3e-4)")
    sound_speed: float = param(500.0, "numerical c0 [m/s]")
    sigma: float | None = param(None, "surface tension [N/m], mapped to s by the calibration (None: the fluid "
                                      "preset's, else 0.059, water at 100 C)")
    s: float = param(0.0, "model constant of Eq. 10 [m/s^2]; > 0 overrides sigma and is used as is")
    contact_angle: float = param(70.0, "static contact angle of the fluid on the substrate [degrees]: fluid-wall "
                                       "adhesion (Fluid.contact_angle, calibrated by the sessile_drop case over "
                                       "20-151 deg in 2D, 59-139 deg in 3D; water on alumina / sapphire: about "
                                       "50-80 deg, He et al. 2020, Phys. Fluids 32, 122103); 0: no adhesion, "
                                       "a non-wetting wall (the paper's model)")
    cohesion: str = param("bulk_free", "form of Eq. 10's cohesion: bulk_free (its bulk-uniform, pressure-like "
                                       "part removed, so the walls do not feel a bulk pressure of ~26 s rho dx; "
                                       "needed by contact_angle) or plain (the paper's profile)")
    solid_temperature: float = param(20.0, "[C]")
    substrate: str = param("alumina", "substrate preset (warpsph materials): alumina (the paper's values), silicon, "
                                      "glass, polyimide, steel; fills the solid_* fields, young, poisson, expansion, "
                                      "strength and failure_criterion not given")
    solid_density: float | None = param(None, "[kg/m^3] (None: the substrate preset's)")
    solid_specific_heat: float | None = param(None, "[J/(kg K)] (None: the substrate preset's)")
    solid_conductivity: float | None = param(None, "[W/(m K)] (None: the substrate preset's)")
    young: float | None = param(None, "E [Pa] (None: the substrate preset's)")
    poisson: float | None = param(None, "Poisson's ratio (None: the substrate preset's)")
    expansion: float | None = param(None, "thermal expansion alpha [1/K] (None: the substrate preset's)")
    strength: float | None = param(None, "substrate strength for the failure check [Pa]: tensile strength "
                                         "(max_principal) or yield strength (von_mises) (None: the preset's)")
    failure_criterion: str = param("", "max_principal (brittle: largest principal stress vs tensile strength) or "
                                       "von_mises (ductile: vs yield strength); '' = the substrate preset's")
    required_safety_factor: float = param(2.0, "failure check: verdict 'fails' when strength / peak stress over "
                                               "the run is below this")
    substrate_width: float = param(2.0e-3, "substrate side (x and y) [m]")
    substrate_thickness: float = param(0.26e-3, "[m]")
    patch_width: float = param(0.0, "side of the SPH-resolved square patch (the FE fine zone) [m]; 0: sized from "
                                    "the expected spread until t_end (measures.auto_patch_width)")
    patch_layers: int = param(3, "solid particle layers = FE node layers of the fine zone (>= 3; paper case: 6)")
    mesh_growth: float = param(1.5, "FE element size growth per element outside the fine zone")
    end_time: float = param(1.75, "run time in units of t_c = D / v0 (the paper: 1.75)")
    outputs: int = param(7, "number of output times (FE solve, snapshots, plots), evenly spaced")
    dt: float = param(0.0, "fixed time step [s] (0: adaptive; the paper: 2.5e-10)")
    max_density_deviation: float = param(0.5, "stop when |rho / rho0 - 1| exceeds this anywhere (0.3 stopped the "
                                              "paper-resolution run at 1.1 us: a lamella-tip particle in tension)")
    operator: str = param("conventional", "heat operator: conventional (Eq. 29) or corrected (Eqs. 30-33); here they "
                                          "agree (see the module docstring), Eq. 29 is faster and conserves energy")
    substrate_snapshots: bool = param(True, "write the substrate VTU at every output time (else the last only)")
    solve_substrate: bool = param(True, "solve the FE problem at the output times; false: only save its nodal "
                                        "loads (substrate_loads.npz) for tools/solve_saved_loads.py")
    fe_method: str = param("amg", "FE solver: amg (pyamg CG) or direct")
    fe_tolerance: float = param(1.0e-6, "relative residual at which CG stops")
    seed: int = param(1, "Poisson-disk seed of the droplet")
    precision: str = param("float32", "float32 or float64")
    cell_order: bool = param(True, "store the droplet's and the solid's particles in the order of the h-sized cells "
                                   "they lie in (memory coherence of the neighbour passes on a GPU); false: "
                                   "build order (sample order, lattice order)")
    plots: bool = param(True, "write the PNG figures (matplotlib)")
    fe_worker: str = param("process", "where the FE solves run: process (a forked worker, beside the particle "
                                      "stepping) or off (in line, between steps); same numbers")
    solve_every: int = param(0, "also solve the substrate every N steps (0: only at the output times); the peak "
                                "stress over all solves and its time are reported")
    solve_every_until: float = param(0.0, "solve every N steps only while t <= this x t_c (0: the whole run; "
                                          "e.g. 0.1 for the impact transient)")
    contact_heat: str = param("semi_infinite", "semi_infinite: two-body contact heat for the fluid-solid pairs in "
                                               "contact while the thermal layer is thinner than dx (Heat."
                                               "contact_model; docs/verification.md, 'Contact heat below the "
                                               "thermal-layer resolution'); none: Eq. 29 alone (the paper's "
                                               "operator)")
    wall: str = param("clamped", "fluid-wall pressure model (warpsph.model.WALL_MODELS): clamped (walls push, "
                                 "never pull), limited (pulls up to 10 sigma / dx of tension, with a repulsive "
                                 "core: for low-speed wetting, 1-8 m/s) or core (pulls without limit, with the "
                                 "core); at 50 m/s both that pull raise the substrate stress "
                                 "(docs/verification.md, 'A wall that pulls up to a capillary tension')")
    fe_mesh: str = param("graded", "substrate FE mesh: graded (the default: independent of the particle lattice, "
                                   "fe_lateral_spacing over the patch, the top refined by fe_surface_spacing, dx in "
                                   "depth over the patch layers, growing by fe_lateral_growth / fe_depth_growth "
                                   "outside; loads by solid.transfer; docs/verification.md, 'An FE mesh that "
                                   "resolves the heated layer') or lattice (its fine zone is the particle lattice: "
                                   "spacing dx over the patch, growing by mesh_growth outside; its top elements are "
                                   "deeper than the substrate's heated layer, so its thermal stress is about half; "
                                   "the earlier default, kept to reproduce its numbers)")
    fe_lateral_spacing: float = param(0.0, "graded FE mesh: lateral element size over the patch [m] (0: the larger "
                                           "of 2 dx and D / 10, so that at fine dx the droplet's scale sets it, as "
                                           "in the 3D resolution study); the fine zone is the patch rounded out to "
                                           "whole elements")
    fe_lateral_growth: float = param(1.5, "graded FE mesh: lateral element size growth per element outside the patch")
    fe_depth_growth: float = param(1.5, "graded FE mesh: element size growth per element below the patch layers")
    fe_surface_spacing: float | None = param(None, "graded FE mesh: depth of the top element [m], growing by 1.5 "
                                                  "per element down to dx (0: dx, no refinement); None: a tenth of "
                                                  "the substrate's heated layer sqrt(alpha_s t_end) (0.31 um in the "
                                                  "paper's case), at most dx, on the graded mesh (0 on the lattice "
                                                  "one): the FE's share of the thermal-stress error then about 3 % "
                                                  "(docs/verification.md, 'An FE mesh that resolves the heated "
                                                  "layer')")
    fe_max_aspect: float = param(0.0, "cap on the FE elements' aspect ratio, both meshes: lateral spacing <= "
                                      "fe_max_aspect x the top layers' depth spacing, depth spacing <= fe_max_aspect "
                                      "x the patch's lateral spacing (0: no cap)")
    fe_device: str = param("", "Warp device for the substrate's AMG-CG and load/stress kernels (cuda, cuda:N, cpu; "
                               "'' = host pyamg); a device solve runs in line (fe_worker does not apply)")
    fe_cache: str = param("", "folder caching the substrate's assembly and AMG hierarchy (npz) across runs "
                              "('' = $WARPSPH_CACHE/substrates if WARPSPH_CACHE is set, else no cache)")

    def __post_init__(self):
        fill_materials(self)
        if self.dim not in (2, 3):
            raise ValueError(f"dim must be 2 or 3, got {self.dim}")
        if self.wall not in WALL_MODELS:
            raise ValueError(f"wall must be one of {tuple(WALL_MODELS)}, got {self.wall!r}")
        if self.contact_heat not in CONTACT_MODELS:
            raise ValueError(f"contact_heat must be one of {CONTACT_MODELS}, got {self.contact_heat!r}")
        for name in ("dx", "diameter", "impact_velocity", "fluid_density", "fluid_specific_heat", "viscosity",
                     "sound_speed", "solid_density", "solid_specific_heat", "young", "substrate_width",
                     "substrate_thickness", "end_time"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be positive, got {value!r}")
        for name in ("fluid_temperature", "solid_temperature"):
            if not getattr(self, name) > ABSOLUTE_ZERO_C:
                raise ValueError(f"{name} must be above absolute zero ({ABSOLUTE_ZERO_C} C), got {getattr(self, name)}")
        if not -1.0 < self.poisson < 0.5:
            raise ValueError(f"poisson must lie in (-1, 0.5) (0.5 is incompressible: no linear FE), got {self.poisson}")
        if self.fluid_conductivity < 0 or self.solid_conductivity < 0:
            raise ValueError("conductivities must be >= 0 W/(m K)")
        if self.diameter < 8 * self.dx:
            raise ValueError(f"diameter must span at least 8 dx (got D / dx = {self.diameter / self.dx:.2f})")
        if self.patch_layers < 3:
            raise ValueError(f"patch_layers must be >= 3 (the wall must fill the kernel support h = 3 dx), got "
                             f"{self.patch_layers}")
        if self.patch_width == 0:  # auto: from the expected spread until t_end
            object.__setattr__(self, "patch_width", auto_patch_width(
                self.dim, self.dx, self.diameter, self.end_time, self.substrate_width,
                self.fluid_density * self.impact_velocity**2 * self.diameter / self.sigma if self.sigma > 0 else None,
                self.fluid_density * self.impact_velocity * self.diameter / self.viscosity))
        elif not (math.isfinite(self.patch_width) and self.patch_width > 0):
            raise ValueError(f"patch_width must be positive (or 0: sized from the expected spread), got "
                             f"{self.patch_width!r}")
        cells = self.patch_width / self.dx
        if abs(cells - round(cells)) > 1e-6 * cells or round(cells) % 2:
            raise ValueError(f"patch_width must be an even number of dx (got {cells:.4g} dx)")
        if self.patch_width < self.diameter:
            raise ValueError("patch_width must be at least the droplet diameter")
        if self.patch_width > self.substrate_width:
            raise ValueError("patch_width cannot exceed substrate_width")
        if (self.patch_layers - 1) * self.dx >= self.substrate_thickness:
            raise ValueError("patch_layers reach through the substrate thickness")
        if not self.mesh_growth >= 1.0:
            raise ValueError(f"mesh_growth must be >= 1, got {self.mesh_growth}")
        if self.outputs < 1:
            raise ValueError(f"outputs must be >= 1, got {self.outputs}")
        if self.dt < 0:
            raise ValueError(f"dt must be >= 0 (0: adaptive), got {self.dt}")
        run_time = self.end_time * self.diameter / self.impact_velocity
        if self.dt >= run_time:
            raise ValueError(f"dt = {self.dt:g} s is not below the run time end_time x D / v0 = {run_time:.3g} s")
        if self.operator not in ("corrected", "conventional"):
            raise ValueError(f"operator must be corrected or conventional, got {self.operator!r}")
        if not 0 < self.fe_tolerance < 1:
            raise ValueError(f"fe_tolerance must be in (0, 1), got {self.fe_tolerance}")
        if self.fe_method not in ("amg", "direct"):
            raise ValueError(f"fe_method must be amg or direct, got {self.fe_method!r}")
        if not (self.sigma > 0 or self.s > 0):
            raise ValueError("give a positive sigma [N/m] or model constant s [m/s^2]")
        if self.cohesion not in ("bulk_free", "plain"):
            raise ValueError(f"cohesion must be bulk_free or plain, got {self.cohesion!r}")
        if self.contact_angle != 0:
            if self.cohesion != "bulk_free":
                raise ValueError("contact_angle needs cohesion=bulk_free (the calibration's form); give "
                                 "contact_angle=0 for the plain cohesion")
            try:
                st.adhesion_ratio(self.contact_angle, self.dim)
            except ValueError as err:
                raise ValueError(f"contact_angle: {err} (or 0: no adhesion)") from None
        if self.seed < 0:
            raise ValueError(f"seed must be >= 0 (the Poisson-disk sampler's seed), got {self.seed}")
        if self.fe_device and not (self.fe_device == "cpu" or self.fe_device.startswith("cuda")):
            raise ValueError(f"fe_device must be '', cpu, cuda or cuda:N, got {self.fe_device!r}")
        if self.fe_worker not in ("process", "off"):
            raise ValueError(f"fe_worker must be process or off, got {self.fe_worker!r}")
        if self.solve_every < 0:
            raise ValueError(f"solve_every must be >= 0 (0: only at the output times), got {self.solve_every}")
        if not (math.isfinite(self.solve_every_until) and self.solve_every_until >= 0):
            raise ValueError(f"solve_every_until must be >= 0 (0: the whole run), got {self.solve_every_until}")
        if self.fe_mesh not in ("lattice", "graded"):
            raise ValueError(f"fe_mesh must be lattice or graded, got {self.fe_mesh!r}")
        if not (math.isfinite(self.fe_lateral_spacing) and self.fe_lateral_spacing >= 0):
            raise ValueError(f"fe_lateral_spacing must be >= 0 m (0: max(2 dx, D / 10)), got "
                             f"{self.fe_lateral_spacing!r}")
        if self.fe_mesh == "graded" and self.fe_fine_half_width > 0.5 * self.substrate_width:
            raise ValueError("fe_lateral_spacing: the graded mesh's fine zone (the patch rounded out to whole "
                             "elements) exceeds the substrate")
        if self.fe_surface_spacing is None:
            from .measures import heated_layer_depth

            auto = min(self.dx, SURFACE_SPACING_FRACTION * heated_layer_depth(self, self.end_time * self.contact_time))
            object.__setattr__(self, "fe_surface_spacing", auto if self.fe_mesh == "graded" else 0.0)
        if not (math.isfinite(self.fe_surface_spacing) and 0 <= self.fe_surface_spacing <= self.dx):
            raise ValueError(f"fe_surface_spacing must lie in [0, dx = {self.dx:g}] m (0: no refinement, the top "
                             f"element dx deep), got {self.fe_surface_spacing!r}")
        if self.fe_surface_spacing > 0 and self.fe_mesh != "graded":
            raise ValueError("fe_surface_spacing needs fe_mesh=graded (the lattice mesh's nodes are the particles)")
        for name in ("fe_lateral_growth", "fe_depth_growth"):
            if not getattr(self, name) >= 1.0:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)!r}")
        if not (self.fe_max_aspect == 0 or self.fe_max_aspect >= 1):
            raise ValueError(f"fe_max_aspect must be >= 1 (or 0: no cap), got {self.fe_max_aspect!r}")

    @property
    def fe_spacing(self) -> float:
        """Lateral FE element size over the patch [m]: dx on the lattice mesh, fe_lateral_spacing on the graded one
        (0: max(2 dx, D / 10): 2 dx at the CPU default, 10 um for the paper's droplet at dx <= 5 um; at dx = 2.5 um
        that is 373,977 dofs and 23 host CG iterations against 1,231,713 and 45 with 2 dx, for the same axis
        stress: docs/performance.md, "Which layers are columns")."""
        if self.fe_mesh == "lattice":
            return self.dx
        return self.fe_lateral_spacing if self.fe_lateral_spacing > 0 else max(2.0 * self.dx, 0.1 * self.diameter)

    @property
    def fe_fine_half_width(self) -> float:
        """Half-width [m] of the FE mesh's laterally fine zone: patch_width / 2 rounded up to whole elements of
        fe_spacing (so that a node line lies on the axis)."""
        return self.fe_spacing * math.ceil(0.5 * self.patch_width / self.fe_spacing - 1e-9)

    @property
    def contact_time(self):
        """t_c = D / v0 [s] (2 us for the paper's droplet)."""
        return self.diameter / self.impact_velocity

    def effusivity(self, side: str) -> float:
        return math.sqrt(getattr(self, f"{side}_conductivity") * getattr(self, f"{side}_density")
                         * getattr(self, f"{side}_specific_heat"))

    @property
    def contact_temperature(self) -> float:
        """Two semi-infinite bodies: T_c = (e_f T_f + e_s T_s) / (e_f + e_s), e = sqrt(k rho c)."""
        ef, es = self.effusivity("fluid"), self.effusivity("solid")
        return (ef * self.fluid_temperature + es * self.solid_temperature) / (ef + es)

    def surface_tension_constant(self) -> tuple[float, str]:
        """(s [m/s^2], how it was obtained)."""
        if self.s > 0:
            return self.s, "given"
        radius = 0.5 * self.diameter
        try:
            return st.coefficient(self.sigma, self.fluid_density, self.dx, self.dim, radius=radius,
                                  bulk_free=self.bulk_free), "calibrated for a drop of the droplet's radius"
        except ValueError:
            return st.coefficient(self.sigma, self.fluid_density, self.dx, self.dim, bulk_free=self.bulk_free), \
                "calibrated for a flat interface (no drop calibration for this dimension and cohesion)"

    @property
    def bulk_free(self) -> bool:
        return self.cohesion == "bulk_free"
