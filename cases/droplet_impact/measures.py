"""Footprint measures of the droplet impact (issue 10 item 2), max-spread correlations, the raw numbers of a
run (``summary``) and the plausibility checks with their verdicts (``plausibility``). SI units. Geometry of
``cases.droplet_impact``: the top solid layer (and FE node layer) at height 0 (z in 3D, y in 2D), the wall
surface dx / 2 above it, the impact axis at lateral position 0, the SPH-resolved patch |x|, |y| <= half_width.

* Wetted footprint: the coverage of the near-wall band. Each top solid particle owns a lattice cell of side
  dx centred on it; the cell is wetted when a fluid particle within ``band`` dx of the wall surface lies over
  it. A disordered packing leaves single cells without a particle over them inside a covered region, so the
  set is closed (binary closing with a 3 x 3 block: fills such holes, leaves a convex outline where it is).
  Area A -> equivalent diameter sqrt(4 A / pi) in 3D; in 2D the covered width.
* Wall-force footprint: top solid particles carrying a normal force from the fluid (push or pull) above 10 %
  of the mean over the loaded ones: an independent measure of the same footprint, through the forces that
  load the substrate (it reaches up to the kernel support h beyond the fluid, and misses wetted cells under
  a lamella at nearly zero pressure).
* Fast fringe: fluid particles with few fluid neighbours within the support radius h (the bulk has most of a
  full support, isolated particles ahead of the lamella a handful), reported apart: count and speed.
"""

from __future__ import annotations

import math

import numpy as np

from cases.common import at_most, check, not_compared, relative  # noqa: F401 (also used as measures.check)

BAND_DX = 1.5  # near-wall band: fluid within 1.5 dx of the wall surface
FRINGE_FRACTION = 0.125  # a fringe particle has fewer fluid neighbours within h than 1/8 of a full support


def _cells(lateral: np.ndarray, dx: float, half_width: float) -> tuple[np.ndarray, int]:
    """Lattice cell indices (n, d) of lateral positions over the patch (cell i centred on -half_width + i dx)
    and the number of cells per axis; positions outside the patch are dropped."""
    n = int(round(2 * half_width / dx)) + 1
    idx = np.rint((lateral + half_width) / dx).astype(np.int64)
    return idx[np.all((idx >= 0) & (idx < n), axis=1)], n


def wetted_footprint(x: np.ndarray, dim: int, dx: float, half_width: float, band: float = BAND_DX):
    """(area [m^2] in 3D or width [m] in 2D, equivalent diameter [m], wetted-cell mask) of the fluid positions
    x (n, 3) [m] (see the module docstring)."""
    from scipy import ndimage

    up = dim - 1
    near = x[:, up] < (0.5 + band) * dx
    idx, n = _cells(x[near][:, : dim - 1], dx, half_width)
    mask = np.zeros((n,) * (dim - 1), bool)
    if len(idx):
        # the closing (3 x 3 structure) of the occupied cells' bounding box padded by 2 cells, pasted back: the
        # same cells as closing the whole patch padded by 2 (nothing farther than one cell from an occupied cell
        # is set), at the cost of the footprint's box instead of the patch (the impact monitor calls this every
        # step)
        pad = 2
        lo, hi = idx.min(axis=0), idx.max(axis=0) + 1
        box = np.zeros(tuple(hi - lo), bool)
        box[tuple((idx - lo).T)] = True
        closed = ndimage.binary_closing(np.pad(box, pad), structure=np.ones((3,) * (dim - 1), bool))
        a, b = lo - pad, hi + pad  # the closed box's cells in patch indices, clipped to the patch
        ca, cb = np.maximum(a, 0), np.minimum(b, n)
        mask[tuple(slice(i, j) for i, j in zip(ca, cb))] = closed[tuple(slice(i - k, j - k)
                                                                        for i, j, k in zip(ca, cb, a))]
    count = int(mask.sum())
    if dim == 3:
        area = count * dx * dx
        return area, math.sqrt(4 * area / math.pi), mask
    width = count * dx
    return width, width, mask


def force_footprint(normal: np.ndarray, dim: int, dx: float, floor: float | None = None):
    """(area [m^2] in 3D / width [m] in 2D, equivalent diameter [m], count) of the top solid particles (one
    lattice cell each) whose normal force from the fluid [N] (N/m in 2D) exceeds ``floor`` in magnitude
    (default ``force_floor(normal)``)."""
    floor = force_floor(normal) if floor is None else floor
    count = int(np.count_nonzero(np.abs(normal) > floor))
    if dim == 3:
        area = count * dx * dx
        return area, math.sqrt(4 * area / math.pi), count
    return count * dx, count * dx, count


def fringe(x: np.ndarray, v: np.ndarray, dim: int, dx: float, h: float, v0: float) -> dict:
    """The fast fringe: fluid particles (positions x, velocities v) with fewer fluid neighbours within h than
    FRINGE_FRACTION of a full support; their count, share, speeds in units of v0, and the outermost reach
    (twice the largest lateral distance of a near-wall fluid particle from the axis, + dx/2: the former
    'spread' measure, which follows this fringe)."""
    from scipy.spatial import cKDTree

    if len(x) == 0:
        return {"count": 0, "fraction": 0.0, "speed_median_over_v0": None, "speed_max_over_v0": None,
                "outermost_diameter_m": 0.0}
    full = (4 / 3 * math.pi * (h / dx) ** 3) if dim == 3 else math.pi * (h / dx) ** 2
    counts = cKDTree(x[:, :dim]).query_ball_point(x[:, :dim], h, return_length=True) - 1
    few = counts < FRINGE_FRACTION * full
    speed = np.linalg.norm(v[few], axis=1) / v0
    near = x[:, dim - 1] < (0.5 + BAND_DX) * dx
    radial = np.linalg.norm(x[near][:, : dim - 1], axis=1)
    return {"count": int(few.sum()), "fraction": float(few.mean()),
            "neighbour_threshold": FRINGE_FRACTION * full,
            "speed_median_over_v0": float(np.median(speed)) if len(speed) else None,
            "speed_max_over_v0": float(speed.max()) if len(speed) else None,
            "outermost_diameter_m": 2.0 * (float(radial.max()) + 0.5 * dx) if len(radial) else 0.0}


# ----------------------------------------------------------------------------------------------------------
# max spread
# ----------------------------------------------------------------------------------------------------------
def max_spread_correlations(weber: float, reynolds: float, contact_angle_deg: float = 90.0) -> dict:
    """Maximum spread factor D_max / D of published correlations (We = rho v0^2 D / sigma, Re = rho v0 D / mu)."""
    theta = math.radians(contact_angle_deg)
    return {
        "pasandideh_fard_1996": math.sqrt((weber + 12) / (3 * (1 - math.cos(theta)) + 4 * weber / math.sqrt(reynolds))),
        "scheller_bousfield_1995": 0.61 * (reynolds * math.sqrt(weber)) ** 0.166,
        "roisman_2009": 0.87 * reynolds**0.2 - 0.4 * reynolds**0.4 / math.sqrt(weber),
    }


def early_spread_law(dim: int) -> str:
    return ("sqrt(6 v0 t / D) (Riboux & Gordillo 2014: contact radius sqrt(3 R v0 t))" if dim == 3 else
            "sqrt(8 v0 t / D) (Wagner 1932, a cylinder: contact half-width 2 sqrt(R v0 t))")


def early_spread_factor(t_over_tc, dim: int) -> np.ndarray:
    """Early-time wetted diameter / D at t / t_c = t v0 / D: sqrt(6 t / t_c) for a sphere, sqrt(8 t / t_c) for a
    cylinder (2D)."""
    return np.sqrt((6.0 if dim == 3 else 8.0) * np.asarray(t_over_tc, float))


def time_of_max_spread(contact_time: float) -> float:
    """t_max = 8 D / (3 v0) (Pasandideh-Fard et al. 1996) [s]."""
    return 8.0 / 3.0 * contact_time


LAMELLA_AHEAD = 2.0  # outermost fluid / early-law contact diameter: measured 1.76 (D/dx 16) and 1.84 (D/dx 40)
                    # at 1.75 t_c (docs/verification.md), rounded up


def auto_patch_width(dim: int, dx: float, diameter: float, end_time: float, substrate_width: float,
                     weber: float | None, reynolds: float) -> float:
    """Side of the SPH-resolved patch [m] that holds the spreading fluid until t_end = end_time t_c: the early
    law's contact diameter times LAMELLA_AHEAD (the lamella and its fringe run ahead of the contact line),
    capped in 3D by the largest max-spread correlation (the fluid never reaches further out on the wall), plus
    the kernel support h = 3 dx on each side (fluid within h of the edge still sees a full wall), rounded up
    to an even number of dx, at least D and at most the substrate (rounded down)."""
    reach = LAMELLA_AHEAD * float(early_spread_factor(end_time, dim))
    if dim == 3 and weber is not None:
        reach = min(reach, max(max_spread_correlations(weber, reynolds).values()))
    width = max(reach * diameter + 2 * 3 * dx, diameter)
    cells = math.ceil(width / dx - 1e-9)
    cells += cells % 2
    limit = int(math.floor(substrate_width / dx + 1e-9))
    limit -= limit % 2
    return min(cells, limit) * dx


# Ejecta: the fast fringe leaves the wall and flies on, over the patch edge, until it leaves the domain (removed,
# counted as lost). Their reach at t_end over the early law's contact radius, measured at the CPU defaults
# (D / dx = 16, 1.75 t_c): 2D 2.7 (2 particles of 201 at 5.06 D from the axis, 0.73 D above the wall, up to
# 3.6 v0); 3D at most 1.6 (the outermost near-wall particle at 2.6 D; none of 2,145 left the domain, the
# 11 lost went through the wall). Rounded up; in 3D the patch + 4 h already holds this reach, so the 3D domain
# is the patch's (unchanged).
EJECTA_AHEAD = {2: 3.0, 3: 2.0}


def ejecta_half_width(dim: int, diameter: float, end_time: float) -> float:
    """Lateral distance from the axis [m] that the ejected fringe reaches by t_end = end_time t_c:
    EJECTA_AHEAD[dim] times the early law's contact radius at t_end. The domain holds it (geometry.domain)."""
    return EJECTA_AHEAD[dim] * 0.5 * float(early_spread_factor(end_time, dim)) * diameter


# ----------------------------------------------------------------------------------------------------------
# verdicts
# ----------------------------------------------------------------------------------------------------------
# check, relative and at_most: the verdict entries shared by every case (cases.common)


FORCE_FLOOR = 0.1  # a top solid particle carries a normal force when it is above 10 % of the mean over the loaded ones


def force_floor(normal: np.ndarray) -> float:
    """The force floor of the wall-force footprint [N]: FORCE_FLOOR times the mean normal-force magnitude of the
    top solid particles that carry any (the fluid pushes where it is compressed and pulls where it is in
    tension: both are contact); infinite before any contact."""
    loaded = np.abs(normal[normal != 0])
    return FORCE_FLOOR * float(loaded.mean()) if len(loaded) else math.inf


def summary(rec) -> dict:
    """The raw numbers behind the plausibility checks."""
    p = rec.p
    series = np.array(rec.series) if rec.series else np.zeros((0, 3))
    peak_dev = float(series[:, 1].max()) if len(series) else 0.0
    impact = np.array(rec.impact) if rec.impact else np.zeros((0, 6))
    with np.errstate(invalid="ignore", divide="ignore"):
        contact_pressure = np.where(impact[:, 2] > 0, impact[:, 1] / np.maximum(impact[:, 2], 1e-300), 0.0)
    we = p.fluid_density * p.impact_velocity**2 * p.diameter / p.sigma
    re = p.fluid_density * p.impact_velocity * p.diameter / p.viscosity
    t = np.array([f["time"] for f in rec.frames])
    final, initial = rec.frames[-1], rec.frames[0]
    heat = final["heat_into_solid"]
    return {
        "contact_temperature_analytic_c": p.contact_temperature,
        "peak_surface_temperature_c": [f["peak_surface_temperature"] for f in rec.frames],
        "min_surface_temperature_c": [float(np.min(f["surface_temperature"])) for f in rec.frames
                                      if len(f.get("surface_temperature", ())) > 0],
        "water_hammer_pa": p.fluid_density * p.sound_speed * p.impact_velocity,
        "peak_particle_pressure_pa": float(rec.model.fluid.pressure(p.fluid_density * (1 + peak_dev))),
        "peak_contact_pressure_pa": float(contact_pressure.max()) if len(contact_pressure) else 0.0,
        "peak_contact_pressure_time_over_tc": float(impact[np.argmax(contact_pressure), 0] / p.contact_time)
        if len(contact_pressure) else None,
        "weber": we, "reynolds": re,
        "max_spread_factor_correlations": max_spread_correlations(we, re, p.contact_angle or 180.0),
        "time_of_max_spread_over_tc": time_of_max_spread(p.contact_time) / p.contact_time,
        "t_over_tc": (t / p.contact_time).tolist(),
        "early_spread_law": early_spread_law(p.dim),
        "wetted_factor_early_law": early_spread_factor(t / p.contact_time, p.dim).tolist(),
        "wetted_factor": [f["wetted_diameter"] / p.diameter for f in rec.frames],
        "force_footprint_factor": [f["force_footprint_diameter"] / p.diameter for f in rec.frames],
        "outermost_factor": [f["fringe"]["outermost_diameter_m"] / p.diameter for f in rec.frames],
        "fringe_particles": [f["fringe"]["count"] for f in rec.frames],
        "fringe_speed_max_over_v0": [f["fringe"]["speed_max_over_v0"] for f in rec.frames],
        "fringe_speed_median_over_v0": [f["fringe"]["speed_median_over_v0"] for f in rec.frames],
        "fluid_mass_initial_kg": initial["fluid_mass"],
        "fluid_mass_final_kg": final["fluid_mass"],
        "droplet_mass_rho_v_kg": p.fluid_density * (math.pi / 6 * p.diameter**3 if p.dim == 3
                                                    else math.pi / 4 * p.diameter**2),
        "fluid_lost": rec.fluid_lost(),
        "momentum_balance_residual": [float(np.linalg.norm(f["fluid_force"] + f["wall_force"]) /
                                            max(np.linalg.norm(f["wall_force"]), 1e-300)) for f in rec.frames[1:]],
        "thermal_energy_drift_j": final["thermal_energy"] - initial["thermal_energy"],
        "heat_into_solid_j": heat,
        "thermal_energy_drift_over_heat_into_solid": (final["thermal_energy"] - initial["thermal_energy"]) / heat
        if heat > 0 else None,
    }


def thermal_stress_limit(p) -> float:
    """E alpha (T_c - T_s0) / (1 - nu) [Pa]: the surface von Mises of a half-space whose surface is held at the
    two-body contact temperature T_c, laterally constrained (sigma_xx = sigma_zz = -E alpha dT / (1 - nu),
    sigma_yy = 0; plane strain as in 3D). Under the impact point, once the wetted width is far beyond the solid's
    thermal layer sqrt(alpha_s t), the substrate's stress is k (T_surface - T_s0) with k = E alpha / (1 - nu), and
    T_surface is near T_c (above it where a resolved film keeps flowing: docs/verification.md, resolution
    study)."""
    return thermal_stress_coefficient(p) * (p.contact_temperature - p.solid_temperature)


def thermal_stress_coefficient(p) -> float:
    """k = E alpha / (1 - nu) [Pa/K]: the surface stress of a laterally constrained half-space per kelvin."""
    return p.young * p.expansion / (1.0 - p.poisson)


def _axis_surface_von_mises(frame) -> float:
    """Von Mises [Pa] at the top of the depth line below the impact point (the frame's first depth node)."""
    from solid import stress_fields

    return float(stress_fields(np.asarray(frame["depth_stress"][:1]))["von_mises"][0])


def axis_thermal_stress_check(rec) -> dict:
    """The last output's surface von Mises on the impact axis against thermal_stress_limit (15 %)."""
    p = rec.p
    what = ("surface von Mises on the impact axis at the end time [Pa] against E alpha (T_c - T_s0) / (1 - nu), "
            "the thermal stress of a surface held at the contact temperature")
    frame = rec.frames[-1] if rec.frames else {}
    limit = thermal_stress_limit(p)
    if "depth_stress" not in frame or len(frame["depth_stress"]) == 0:
        return not_compared(what, "the substrate was not solved", "|measured / reference - 1| <= 0.15")
    if abs(p.contact_temperature - p.solid_temperature) < 1e-9:
        return not_compared(what, "no temperature difference between fluid and substrate",
                            "|measured / reference - 1| <= 0.15")
    return relative(_axis_surface_von_mises(frame), limit, 0.15, what,
                    "falls short while the solid's thermal layer sqrt(alpha_s t) spans few FE elements and the "
                    "surface is below T_c; a resolved flowing film heats the surface above T_c and the fluid's "
                    "pressure adds a few MPa, both raising it past the reference (docs/verification.md, "
                    "resolution study of the paper's case)")


def heated_layer_depth(p, t: float) -> float:
    """sqrt(alpha_s t) [m], alpha_s = k / (rho c) of the substrate: the depth of its heated layer at time t."""
    return math.sqrt(p.solid_conductivity / (p.solid_density * p.solid_specific_heat) * max(t, 0.0))


def fe_heated_layer_check(rec) -> dict:
    """The FE's share of the thermal-stress error: the last output's surface von Mises on the impact axis against
    k (T_axis - T_s0), k = E alpha / (1 - nu), at the run's own axis surface temperature (10 %). Linear elements
    across a heated layer sqrt(alpha_s t) only a few elements deep fall short in proportion to the top element's
    depth over the layer's (first order: 37 / 21 / 11 / 5.6 % at 1.6 / 0.8 / 0.4 / 0.2 delta); fe_mesh=graded
    with fe_surface_spacing about delta / 10 brings it within a few per cent (docs/verification.md)."""
    p = rec.p
    k = thermal_stress_coefficient(p)
    what = ("surface von Mises on the impact axis at the end time [Pa] against E alpha (T_axis - T_s0) / (1 - nu) "
            "at the run's own axis surface temperature: does the FE mesh resolve the substrate's heated layer")
    tolerance = "|measured / reference - 1| <= 0.1"
    frame = rec.frames[-1] if rec.frames else {}
    if "depth_stress" not in frame or len(frame["depth_stress"]) == 0 or "axis_surface_temperature" not in frame:
        return not_compared(what, "the substrate was not solved", tolerance)
    rise = frame["axis_surface_temperature"] - p.solid_temperature
    if abs(rise) < 0.5:
        return not_compared(what, f"the axis surface warmed by {rise:.2g} K only (< 0.5 K)", tolerance)
    return relative(_axis_surface_von_mises(frame), k * abs(rise), 0.1, what,
                    f"the solid's heated layer sqrt(alpha_s t) = {1e6 * heated_layer_depth(p, frame['time']):.3g} um; "
                    "short: refine the FE surface (fe_mesh=graded, fe_surface_spacing about a tenth of it); the "
                    "fluid's pressure on the axis adds to the reference's thermal stress")


def plausibility(rec, m: dict) -> dict:
    """Every check with its numbers, tolerance and verdict (ok / suspect)."""
    p = rec.p
    tc = p.contact_time
    checks = {}
    rise_c = p.contact_temperature - p.solid_temperature
    peak_t = max(m["peak_surface_temperature_c"])
    what = ("peak substrate surface temperature [C] (the lowest, for a droplet colder than the substrate) against the "
            "two-body contact temperature")
    if abs(rise_c) < 1e-9:
        checks["contact_temperature"] = not_compared(what, "no temperature difference between fluid and substrate",
                                                     "|T - T_c| <= 10 % of |T_c - T_s0|")
    else:
        if rise_c < 0 and m.get("min_surface_temperature_c"):  # a cold droplet: the surface's lowest temperature
            peak_t = min(m["min_surface_temperature_c"])
        checks["contact_temperature"] = check(
            peak_t, p.contact_temperature, f"|T - T_c| <= 10 % of |T_c - T_s0| ({0.1 * abs(rise_c):.3g} K)",
            abs(peak_t - p.contact_temperature) <= 0.1 * abs(rise_c), what,
            "far from it when the thermal layers sqrt(alpha t) are thinner than dx (docs/verification.md, 'Contact "
            "heat below the thermal-layer resolution')")
    hammer = m["water_hammer_pa"]
    ratio = m["peak_contact_pressure_pa"] / hammer
    checks["water_hammer"] = check(
        ratio, 1.0, "0.1 <= ratio <= 1.2", 0.1 <= ratio <= 1.2,
        "peak mean contact pressure (normal force / contact area) over rho c0 v0",
        "the 1D water hammer bounds it; the first contact is smoothed over h")
    ratio = m["peak_particle_pressure_pa"] / hammer
    checks["peak_particle_pressure"] = at_most(
        ratio, 2.0, "largest particle pressure (Eq. 5 of the largest density) over rho c0 v0",
        "single particles at the contact line", "2")
    # early spreading: the wetted diameter of the impact series at t / t_c = 0.1 ... 0.5
    impact = np.array(rec.impact) if rec.impact else np.zeros((0, 6))
    samples = [s for s in (0.1, 0.2, 0.3, 0.4, 0.5) if len(impact) and impact[-1, 0] >= s * tc * (1 - 1e-3)]
    if samples:
        rows = [int(np.argmin(np.abs(impact[:, 0] - s * tc))) for s in samples]
        measured = [float(impact[r, 4] / p.diameter) for r in rows]
        law = early_spread_factor(impact[rows, 0] / tc, p.dim).tolist()
        dev = max(abs(a / b - 1) for a, b in zip(measured, law))
        checks["early_spread"] = check(
            measured, law, "|wetted / law - 1| <= 0.15 at every time", dev <= 0.15,
            f"wetted diameter / D at t / t_c = {', '.join(f'{s:g}' for s in samples)} against "
            f"{early_spread_law(p.dim)}")
        checks["early_spread"]["deviation"] = dev
    # maximum spread: a bound before t_max, the value after it
    corr = m["max_spread_factor_correlations"]
    widest = max(m["wetted_factor"])
    if p.dim == 3 and p.end_time >= m["time_of_max_spread_over_tc"]:
        mean = float(np.mean(list(corr.values())))
        checks["max_spread"] = relative(widest, mean, 0.15, "largest wetted diameter / D against the "
                                                 "mean of the max-spread correlations", ", ".join(corr))
    elif p.dim == 3:
        checks["max_spread"] = at_most(
            widest, 1.15 * max(corr.values()), "largest wetted diameter / D, bounded by the max-spread "
            "correlations (+15 %)", f"t_end = {p.end_time:g} t_c is before t_max = "
            f"{m['time_of_max_spread_over_tc']:.3g} t_c (Pasandideh-Fard 1996): a bound only", "1.15 max(corr.)")
    wet = np.array(m["wetted_factor"][1:])
    force = np.array(m["force_footprint_factor"][1:])
    allowed = np.maximum(0.15 * wet, 2 * rec.model.h / p.diameter)
    excess = float(np.max(np.abs(force - wet) - allowed)) if len(wet) else 0.0
    checks["footprint_force_vs_wetted"] = check(
        force.tolist(), wet.tolist(), "|force - wetted| <= max(15 % of wetted, 2 h / D) at every output time",
        excess <= 0, "wall-force footprint diameter / D against the wetted diameter / D at the output times",
        "independent measures of the same footprint: the forces reach up to h beyond the fluid and miss "
        "wetted cells under a lamella at nearly zero pressure")
    checks["axis_thermal_stress"] = axis_thermal_stress_check(rec)
    checks["fe_heated_layer"] = fe_heated_layer_check(rec)
    lost = m["fluid_lost"]["mass_fraction"]
    checks["fluid_lost"] = at_most(lost, 0.01, "fluid mass removed (through the wall or over the patch "
                                            "edge) by t_end, fraction", "", "0.01")
    checks["fluid_mass"] = relative(m["fluid_mass_initial_kg"], m["droplet_mass_rho_v_kg"], 0.05,
                                             "droplet mass [kg] against rho0 V" if p.dim == 3 else
                                             "droplet mass per metre of depth [kg/m] against rho0 A (2D)",
                                             "Eq. 38 gives surface particles more mass (fewer neighbours)")
    resid = max(m["momentum_balance_residual"]) if m["momentum_balance_residual"] else 0.0
    checks["momentum_balance"] = at_most(resid, 1e-4, "|sum m a (fluid) + sum F (walls)| / |sum F|, "
                                                  "largest over the output times", "pairwise forces", "1e-4")
    drift = m["thermal_energy_drift_over_heat_into_solid"]
    if drift is not None:
        checks["thermal_energy"] = at_most(abs(drift), 0.01, "|thermal energy drift| / heat into "
                                                    "the solid", "Eq. 29 conserves it", "0.01")
    return checks

