"""Two materials in contact (1D, as a 2D strip periodic across): a hot water-like fluid slab (the paper's
properties: rho 1000, c 4000, k 0.6, at 100 C) against a cold alumina-like solid slab (rho 3950, c 900, k 10,
at 20 C), both at rest (conduction only).

Reference: two semi-infinite bodies. The interface settles at once at T_c = (e_f T_f + e_s T_s) / (e_f + e_s),
e = sqrt(k rho c) (36.5 C here), and each side follows T = T_c + (T_0 - T_c) erf(|x| / (2 sqrt(alpha t))).
The slabs are long enough that the far ends (insulated: nothing beyond them) stay at their initial
temperature to within 1e-6 of the jump. Reports the interface temperature (mean of the two particles next to
x = 0, at +-dx/2, against the analytic mean there), L2 and max errors on each side, and the drift of the total
thermal energy sum m c T relative to the heat that crossed the interface (exactly conserved by Eq. 29, not by
the corrected operator), and the heat into the solid against the two-body value 2 e_f e_s / (e_f + e_s)
(T_f - T_s) sqrt(t / pi) at the end and at the output times. ``contact_model=semi_infinite`` adds the contact
model of Heat.contact_model; with dx >> sqrt(alpha t) (the paper's droplet: dx = 2.5-6.25 um, sqrt(alpha t) =
0.7 um in water at 3.5 us) the SPH operator alone carries a fraction of the two-body heat
(``contact_check_params``, part of ``verify``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import erf

from cases.common import at_most, check, strip
from warpsph.model import CONTACT_MODELS, FLUID, WALL, Domain, Fluid, Heat, Model, Numerics, Particles
from warpsph.scene import ListHistory, Scene, make_params, param, run_scene, verification_row
from warpsph.solver import TimeStepping

DESCRIPTION = "hot fluid slab on a cold solid slab: contact temperature and erf profiles, energy drift"


@dataclass(frozen=True)
class Params:
    dx: float = param(2.5e-6, "particle spacing [m] (the paper's 2.5 um)")
    end_time: float = param(1.6e-4, "[s]: water diffuses 2 sqrt(alpha t) = 10 um, alumina 43 um")
    operator: str = param("corrected", "conventional (Eq. 29) or corrected (Eqs. 30-33)")
    contact_model: str = param("none", "none or semi_infinite (Heat.contact_model: two-body contact heat while "
                                       "sqrt(alpha t) < dx)")
    fluid_length: float = param(5.0e-5, "fluid slab thickness [m]")
    solid_length: float = param(2.0e-4, "solid slab thickness [m]")
    fluid_density: float = param(1000.0, "[kg/m^3]")
    fluid_specific_heat: float = param(4000.0, "[J/(kg K)]")
    fluid_conductivity: float = param(0.6, "[W/(m K)]")
    fluid_temperature: float = param(100.0, "[C]")
    solid_density: float = param(3950.0, "[kg/m^3]")
    solid_specific_heat: float = param(900.0, "[J/(kg K)]")
    solid_conductivity: float = param(10.0, "[W/(m K)]")
    solid_temperature: float = param(20.0, "[C]")
    precision: str = param("float32", "float32 or float64")

    def __post_init__(self):
        for name in ("dx", "end_time", "fluid_length", "solid_length", "fluid_density", "fluid_specific_heat",
                     "fluid_conductivity", "solid_density", "solid_specific_heat", "solid_conductivity"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        for side in ("fluid", "solid"):  # far ends within 1e-6 of the jump: erfc(L / (2 sqrt(alpha t))) < 1e-6
            need = max(4 * self.dx, 7 * np.sqrt(self.diffusivity(side) * self.end_time))
            if getattr(self, f"{side}_length") < need * (1 - 1e-9):
                raise ValueError(f"{side}_length must be at least max(4 dx, 7 sqrt(alpha t_end)) = {need:.3g} m, got "
                                 f"{getattr(self, f'{side}_length'):.3g} m")
        for name in ("fluid_temperature", "solid_temperature"):
            if not getattr(self, name) > -273.15:
                raise ValueError(f"{name} must be above absolute zero (-273.15 C), got {getattr(self, name)}")
        if self.contact_model not in CONTACT_MODELS:
            raise ValueError(f"contact_model must be one of {CONTACT_MODELS}, got {self.contact_model!r}")

    def effusivity(self, side):
        return np.sqrt(getattr(self, f"{side}_conductivity") * getattr(self, f"{side}_density")
                       * getattr(self, f"{side}_specific_heat"))

    def diffusivity(self, side):
        return getattr(self, f"{side}_conductivity") / (getattr(self, f"{side}_density")
                                                        * getattr(self, f"{side}_specific_heat"))

    @property
    def contact_temperature(self):
        ef, es = self.effusivity("fluid"), self.effusivity("solid")
        return (ef * self.fluid_temperature + es * self.solid_temperature) / (ef + es)


def analytic(x, t, p: Params):
    tc = p.contact_temperature
    fluid = x < 0
    a = np.where(fluid, p.diffusivity("fluid"), p.diffusivity("solid"))
    t0 = np.where(fluid, p.fluid_temperature, p.solid_temperature)
    return tc + (t0 - tc) * erf(np.abs(x) / (2 * np.sqrt(a * t)))


def build(params: Params, device=None) -> Scene:
    dx = params.dx
    n_f = int(round(params.fluid_length / dx))
    n_s = int(round(params.solid_length / dx))
    numerics = Numerics(dx=dx, precision=params.precision)
    rows = int(np.ceil(2 * numerics.h / dx)) + 1
    xc = np.concatenate([-(np.arange(n_f)[::-1] + 0.5) * dx, (np.arange(n_s) + 0.5) * dx])
    pos = strip(xc, dx, rows)
    x = pos[:, 0]
    fluid = x < 0

    def pick(fluid_value, solid_value):
        return np.where(fluid, fluid_value, solid_value).astype(float)

    p = params
    particles = Particles(
        pos, np.where(fluid, FLUID, WALL).astype(np.int32),
        density=pick(p.fluid_density, p.solid_density),
        temperature=pick(p.fluid_temperature, p.solid_temperature),
        specific_heat=pick(p.fluid_specific_heat, p.solid_specific_heat),
        conductivity=pick(p.fluid_conductivity, p.solid_conductivity))
    domain = Domain((-params.fluid_length - dx, 0.0, 0.0), (params.solid_length + dx, rows * dx, 0.0),
                    (False, True, False))
    model = Model(2, particles, Fluid(density=p.fluid_density), numerics, domain, device=device,
                  heat=Heat(operator=params.operator, contact_model=params.contact_model), momentum=False)
    energies = []  # (time, sum m c T) at every output time, the last one at the end of the run
    heat_ratios = []  # (time, heat into the solid / two-body value) at the output times after t = 0
    width = rows * dx  # strip cross-section per unit depth
    mc = model.mass.numpy().astype(np.float64) * model.specific_heat.numpy().astype(np.float64)
    e_f, e_s = p.effusivity("fluid"), p.effusivity("solid")

    def heat_into_solid(T):
        """sum m c (T - T_s0) over the solid per unit interface area [J/m^2]."""
        return float(np.sum((mc * (T - p.solid_temperature))[~fluid]) / width)

    def two_body_heat(t):
        """2 e_f e_s / (e_f + e_s) (T_f - T_s) sqrt(t / pi) [J/m^2]."""
        return 2 * e_f * e_s / (e_f + e_s) * (p.fluid_temperature - p.solid_temperature) * np.sqrt(t / np.pi)

    def record(sim, state):
        energies.append((state.time, sim.solver.thermal_energy(state)))
        if state.time > 0:
            T = state.temperature.numpy().astype(np.float64)
            heat_ratios.append((state.time, heat_into_solid(T) / two_body_heat(state.time)))

    def finish(result, writer):
        state = result.state
        T = state.temperature.numpy().astype(np.float64)
        t = result.time
        ref = analytic(x, t, p)
        near = np.abs(x) < dx
        err = T - ref
        transferred = two_body_heat(t)
        into_solid = heat_into_solid(T)
        summary = {
            "contact_temperature_analytic": p.contact_temperature,
            "interface_mean_sph": float(T[near].mean()), "interface_mean_analytic": float(ref[near].mean()),
            "interface_error": float(T[near].mean() - ref[near].mean()),
            "fluid_l2_error": float(np.sqrt(np.mean(err[fluid] ** 2))),
            "solid_l2_error": float(np.sqrt(np.mean(err[~fluid] ** 2))),
            "max_error": float(np.abs(err).max()),
            "energy_drift_rel_to_transferred": float((energies[-1][1] - energies[0][1]) / (transferred * width)),
            "heat_into_solid_j_m2": into_solid, "heat_into_solid_analytic_j_m2": float(transferred),
            "heat_into_solid_over_analytic": into_solid / float(transferred),
            "heat_into_solid_over_analytic_at_outputs": heat_ratios,
            "time_s": t,
        }
        summary["plausibility"] = verdicts(summary, p)
        if writer is not None:
            row0 = np.abs(pos[:, 1] - pos[:, 1].min()) < 0.25 * dx
            order = np.argsort(x[row0])
            writer.table("temperature_profile.csv", ["x_m", "T_sph_C", "T_analytic_C"],
                         zip(x[row0][order], T[row0][order], ref[row0][order]))
            writer.json("heat_contact.json", summary)
        return summary

    return Scene("heat_contact", model, params.end_time, TimeStepping(), params.end_time / 10, observers=(record,),
                 finish=finish, params=params,
                 checkpointed={"history": ListHistory(energies=energies, heat_ratios=heat_ratios)})


CONTACT_CHECK_TIME = 3.5e-6  # [s]: 1.75 t_c of the paper's droplet; sqrt(alpha t) = 0.72 um (water), 3.1 um (alumina)


# the run's verdicts: the report's bounds (warpsph.app.report, CASES "heat_contact"), and energy conservation
FLUID_L2_BOUND_K, FLUID_L2_DX_REF, FLUID_L2_ORDER = 0.25, 2.5e-6, 0.5
HEAT_RATIO_TOLERANCE = 1e-3
ENERGY_DRIFT_BOUND = 1e-3


def verdicts(summary: dict, p: Params) -> dict:
    """Against the two semi-infinite bodies (cases.common entries): without a contact model the fluid's
    temperature profile, with it the heat into the solid; energy conservation in both."""
    out = {}
    if p.contact_model == "none":
        bound = FLUID_L2_BOUND_K * (p.dx / FLUID_L2_DX_REF) ** FLUID_L2_ORDER
        e = summary["fluid_l2_error"]
        out["fluid_temperature"] = check(
            e, bound, f"measured <= 0.25 K (dx / 2.5 um)^0.5 = {bound:.3g} K", e <= bound,
            "L2 error of the fluid's temperature [K] against the erf profile of two semi-infinite bodies (analytic)")
    else:
        r = summary["heat_into_solid_over_analytic"]
        out["heat_into_solid"] = check(
            r, 1.0, f"|measured - 1| <= {HEAT_RATIO_TOLERANCE:g}", abs(r - 1.0) <= HEAT_RATIO_TOLERANCE,
            "heat into the solid over the two-body value (Carslaw & Jaeger), contact model " + p.contact_model)
    out["energy"] = at_most(abs(summary["energy_drift_rel_to_transferred"]), ENERGY_DRIFT_BOUND,
                            "|drift of sum m c T| / heat that crossed the interface", "Eq. 29 conserves it")
    return out


def contact_check_params(dx: float, contact_model: str, precision: str = "float32",
                         end_time: float = CONTACT_CHECK_TIME) -> Params:
    """The contact-heat check (issue 10 item 5): Eq. 29 with or without Heat.contact_model, by default to
    t = 3.5 us, the default materials, slabs just long enough (7 sqrt(alpha t), at least 4 dx, whole dx)."""
    materials = Params()

    def length(side):
        return dx * np.ceil(max(4.0, 7 * np.sqrt(materials.diffusivity(side) * end_time) / dx))

    return make_params(Params, {"dx": dx, "end_time": end_time, "operator": "conventional",
                                "contact_model": contact_model, "precision": precision,
                                "fluid_length": length("fluid"), "solid_length": length("solid")})


def verify(device=None, precision="float32", levels=None):
    """Levels: dx = 2.5 um / level (level 1, 2, 4 by default), both operators, to t = 160 us; then the
    contact-heat check at dx = 2.5, 5, 6.25 um to t = 3.5 us (dx >> sqrt(alpha t)) and at dx = 2.5 um to 160 us
    (through the hand-over), without and with Heat.contact_model."""
    rows = []
    for op in ("conventional", "corrected"):
        prev = None
        for level in levels or (1, 2, 4):
            params = make_params(Params, {"dx": 2.5e-6 / level, "operator": op, "precision": precision})
            scene = build(params, device)
            result, errors, wall, sim = run_scene(scene)
            errors["fallback_particles"] = sim.solver.heat_fallback_count()
            if prev is not None:
                for key in ("fluid_l2_error", "solid_l2_error"):
                    errors[key.replace("error", "rate")] = float(np.log(prev[key] / errors[key]) / np.log(2))
            prev = errors
            rows.append(verification_row("heat_contact", scene, result, errors, wall, precision, operator=op))
    for dx, end_time in ((2.5e-6, CONTACT_CHECK_TIME), (5.0e-6, CONTACT_CHECK_TIME), (6.25e-6, CONTACT_CHECK_TIME),
                         (2.5e-6, 1.6e-4)):  # the last: through the hand-over to the SPH operator
        for contact_model in CONTACT_MODELS:
            scene = build(contact_check_params(dx, contact_model, precision, end_time), device)
            result, errors, wall, sim = run_scene(scene)
            rows.append(verification_row("heat_contact", scene, result, errors, wall, precision,
                                         operator="conventional", contact_model=contact_model))
    return rows
