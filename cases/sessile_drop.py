"""A drop at rest on a wall: the static contact angle of the fluid-wall adhesion (2D or 3D, no gravity).

Reference: Young's law. Without gravity the equilibrium drop is a circular (2D) / spherical (3D) cap that
meets the wall at the static contact angle asked for (``Fluid.contact_angle``, or a direct s_fs / s_ff for the
calibration runs). The wall is a lattice slab of ceil(h / dx) particle layers below y = 0 (its surface);
the drop starts at rest, at rho0, as a cap of ``initial_angle`` (default: the asked angle; lattice- or
Poisson-disk-filled, ``fill``) holding the area / volume of a disk / ball of radius R0. The contact line is
pinned over a wide hysteresis window at R0 = 12 dx (docs/verification.md): the angle measured is the one a drop
placed at (or near) it holds, not one reached from any start. The cohesion is the bulk-free form
(``Fluid.bulk_free_cohesion``; bulk_free=false: the plain one, for comparison) with s for sigma from the
flat-interface calibration; the viscosity is set by
Oh = mu / sqrt(rho sigma R0) (1: about critical damping); the run lasts ``capillary_times`` sqrt(rho R0^3 / sigma).

Measured over the last quarter of the run (every output time there), with y_w = 0 the wall surface:

* ``angle_fit_deg``: a circle (2D) / sphere (3D) fitted by least squares (Kasa) to the free-surface particles
  (fewer than SURFACE_FRACTION of the median neighbour count within h, wall particles counted) more than
  BAND_CELLS dx above the wall, whose radius is moved out by dx / 2 (particle centres lie half a spacing
  inside the fluid's boundary); theta = arccos((y_w - y_c) / R).
* ``angle_cap_deg``: independent of the fit, from the apex height H (highest particle within 1.5 dx of the
  axis, + dx / 2) and the fluid's area / volume V alone, by the cap relations
  A / H^2 = (theta - sin theta cos theta) / (1 - cos theta)^2 (2D), V / H^3 = pi (3 / (1 - cos theta) - 1) / 3 (3D).
* ``angle_base_deg``: 2 atan(2 H / B) with B the wetted width (2D: extent of the first particle layer + dx;
  3D: diameter of the area the first layer covers), reported only: B moves by a spacing at a time.
* the centroid speed |sum m v| / sum m against the capillary speed sqrt(sigma / (rho R0)), the lowest fluid
  particle's height, and the SPH pressure (Eq. 5) inside the drop and on the wall under it against the Laplace
  pressure (d - 1) sigma / R of the fitted cap (the bulk-pressure offset of the plain cohesion shows there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cases.common import check
from warpsph import surface_tension as st
from warpsph.geometry import lattice
from warpsph.model import FLUID, WALL, WALL_MODELS, Domain, Fluid, Model, Numerics, Particles, wall_layers
from warpsph.scene import ListHistory, Scene, make_params, param, run_scene, verification_row
from warpsph.solver import TimeStepping

DESCRIPTION = "drop at rest on a wall with adhesion: measured static contact angle against the asked one"
SURFACE_FRACTION = 0.72  # free-surface particle: fewer neighbours within h than this times the median
BAND_CELLS = 3.0  # the fit leaves out the band within this many dx of the wall (the contact line's layers)
TOLERANCE_DEG = 5.0  # goal of issue 10: measured within +-5 degrees of the asked angle


@dataclass(frozen=True)
class Params:
    dim: int = param(2, "2 or 3")
    contact_angle: float = param(90.0, "asked static contact angle [degrees]")
    adhesion_ratio: float = param(-1.0, "s_fs / s_ff used as is when >= 0 (calibration runs); < 0: from "
                                        "contact_angle through the calibration")
    initial_angle: float = param(0.0, "angle of the starting cap [degrees]; 0: contact_angle")
    radius_cells: float = param(12.0, "R0 / dx, R0 the radius of the disk / ball of the drop's area / volume")
    fill: str = param("lattice", "lattice (aligned with the wall's, as in the calibration) or poisson "
                                 "(Poisson-disk sample of seed)")
    seed: int = param(3, "Poisson-disk seed")
    dx: float = param(2.5e-6, "particle spacing [m]")
    density: float = param(1000.0, "rho0 [kg/m^3]")
    sigma: float = param(0.059, "surface tension [N/m] (water at 100 C); sets s through the flat calibration")
    ohnesorge: float = param(1.0, "mu / sqrt(rho sigma R0): sets the viscosity")
    capillary_times: float = param(4.0, "run time in units of sqrt(rho R0^3 / sigma)")
    compression: float = param(0.02, "sets c0 so that a stress of 8 s rho dx compresses the fluid by about this")
    bulk_free: bool = param(True, "bulk-free cohesion; false: the plain Eq. 10 profile (comparison runs, needs "
                                  "adhesion_ratio >= 0)")
    precision: str = param("float32", "float32 or float64")
    wall: str = param("clamped", "fluid-wall pressure model (warpsph.model.WALL_MODELS): clamped, limited or core "
                                 "(the adhesion table was measured with clamped; with limited or core 30-120 deg "
                                 "stay within +-3.4 deg, 150 deg wets 5-8 deg more)")

    def __post_init__(self):
        if self.dim not in (2, 3):
            raise ValueError(f"dim must be 2 or 3, got {self.dim}")
        if not 0.0 < self.contact_angle < 180.0:
            raise ValueError(f"contact_angle must be in (0, 180) degrees, got {self.contact_angle}")
        if not (self.initial_angle == 0.0 or 10.0 <= self.initial_angle <= 170.0):
            raise ValueError(f"initial_angle must be 0 (the asked angle) or in [10, 170] degrees, got "
                             f"{self.initial_angle}")
        for name in ("dx", "density", "sigma", "ohnesorge", "capillary_times", "compression"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.wall not in WALL_MODELS:
            raise ValueError(f"wall must be one of {tuple(WALL_MODELS)}, got {self.wall!r}")
        if self.fill not in ("poisson", "lattice"):
            raise ValueError(f"fill must be 'poisson' or 'lattice', got {self.fill!r}")
        if not self.radius_cells >= 5:
            raise ValueError(f"radius_cells must be >= 5, got {self.radius_cells}")
        if not self.bulk_free and self.adhesion_ratio < 0:
            raise ValueError("bulk_free=false needs adhesion_ratio >= 0 (the contact-angle calibration is for the "
                             "bulk-free cohesion)")

    @property
    def radius(self):
        return self.radius_cells * self.dx

    @property
    def start_angle(self):
        return self.initial_angle if self.initial_angle > 0 else self.contact_angle

    @property
    def model_constant(self):
        return st.coefficient(self.sigma, self.density, self.dx, self.dim, bulk_free=self.bulk_free)

    @property
    def capillary_time(self):
        return math.sqrt(self.density * self.radius**3 / self.sigma)


def cap_radius(volume: float, angle_deg: float, dim: int) -> float:
    """Radius of the circle / sphere of a cap of the given area (2D) / volume (3D) meeting the wall at angle."""
    t = math.radians(angle_deg)
    if dim == 2:
        return math.sqrt(volume / (t - math.sin(t) * math.cos(t)))
    return (3.0 * volume / (math.pi * (2.0 - 3.0 * math.cos(t) + math.cos(t) ** 3))) ** (1.0 / 3.0)


def cap_points(radius0: float, angle_deg: float, dx: float, dim: int, seed: int | None = None) -> np.ndarray:
    """Points filling the cap of angle_deg on y = 0 whose area / volume is that of a disk / ball of radius0:
    lattice points aligned with the wall lattice (seed None), or a Poisson-disk sample of the cap's ball cut at
    y = dx / 2 (no registry with the wall lattice, whose corrugation pins a lattice drop's contact line)."""
    volume = math.pi * radius0**2 if dim == 2 else 4.0 / 3.0 * math.pi * radius0**3
    rc = cap_radius(volume, angle_deg, dim)
    yc = -rc * math.cos(math.radians(angle_deg))
    if seed is not None:
        from warpsph.geometry import poisson_disk_ball

        pts = poisson_disk_ball((0.0, yc, 0.0), rc, dx, dim, seed=seed)
        return pts[pts[:, 1] > 0.5 * dx]
    n = math.ceil(rc / dx) + 1
    lo = (-n * dx, 0.0, -n * dx if dim == 3 else 0.0)
    hi = (n * dx, (math.ceil((rc + yc) / dx) + 1) * dx, n * dx if dim == 3 else 0.0)
    pts = lattice(lo, hi, dx, dim)
    centre = np.array([0.0, yc, 0.0])
    return pts[np.linalg.norm(pts - centre, axis=1) < rc]


def _fit_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares circle / sphere through points (Kasa): |x|^2 = 2 c . x + k, R^2 = k + |c|^2."""
    a = np.hstack([2.0 * points, np.ones((len(points), 1))])
    sol, *_ = np.linalg.lstsq(a, np.sum(points**2, axis=1), rcond=None)
    centre = sol[:-1]
    return centre, float(math.sqrt(sol[-1] + centre @ centre))


def cap_angle_from_height(volume: float, height: float, dim: int) -> float:
    """Contact angle [degrees] of the cap with this area (2D) / volume (3D) and apex height."""
    from scipy.optimize import brentq

    target = volume / height**dim
    if dim == 2:
        g = lambda t: (t - math.sin(t) * math.cos(t)) / (1.0 - math.cos(t)) ** 2 - target  # noqa: E731
    else:
        g = lambda t: math.pi * (3.0 / (1.0 - math.cos(t)) - 1.0) / 3.0 - target  # noqa: E731
    lo, hi = 1e-3, math.pi - 1e-6
    if g(hi) >= 0:
        return 180.0
    if g(lo) <= 0:
        return 0.0
    return math.degrees(brentq(g, lo, hi, xtol=1e-10))


def measure_angle(x_fluid: np.ndarray, x_wall: np.ndarray, volume: float, dim: int, dx: float, h: float) -> dict:
    """Contact angle measures of a drop on the wall surface y = 0 (see the module docstring): the fitted cap's
    centre and radius, angle_fit_deg, angle_cap_deg, angle_base_deg, apex height and wetted width [m]."""
    from scipy.spatial import cKDTree

    xf = np.asarray(x_fluid, float)[:, :dim]
    xw = np.asarray(x_wall, float)[:, :dim]
    tree = cKDTree(np.vstack([xf, xw]))
    count = np.array([len(n) - 1 for n in tree.query_ball_point(xf, h)])
    surface = (count < SURFACE_FRACTION * np.median(count)) & (xf[:, 1] > BAND_CELLS * dx)
    if surface.sum() < dim + 2:
        raise ValueError(f"only {int(surface.sum())} free-surface particles above the wall band: no cap to fit")
    centre, r_fit = _fit_sphere(xf[surface])
    r_surf = r_fit + 0.5 * dx
    angle_fit = math.degrees(math.acos(float(np.clip(-centre[1] / r_surf, -1.0, 1.0))))
    lateral = np.delete(xf - centre, 1, axis=1)
    axis = np.linalg.norm(lateral, axis=1) < 1.5 * dx
    height = float((xf[axis, 1] if axis.any() else xf[:, 1]).max()) + 0.5 * dx
    first = xf[:, 1] < dx
    if dim == 2:
        width = float(np.ptp(xf[first, 0])) + dx if first.any() else 0.0
    else:
        width = 2.0 * math.sqrt(first.sum() * dx * dx / math.pi)
    return {
        "angle_fit_deg": angle_fit,
        "angle_cap_deg": cap_angle_from_height(volume, height, dim),
        "angle_base_deg": math.degrees(2.0 * math.atan(2.0 * height / width)) if width > 0 else 180.0,
        "cap_radius_m": r_surf,
        "centre_m": centre.tolist(),
        "height_m": height,
        "wetted_width_m": width,
        "surface_particles": int(surface.sum()),
    }


def build(params: Params, device=None) -> Scene:
    p = params
    s = p.model_constant
    ratio = p.adhesion_ratio if p.adhesion_ratio >= 0 else None
    fluid = Fluid(density=p.density, sound_speed=math.sqrt(8.0 * s * p.dx / p.compression),
                  viscosity=p.ohnesorge * math.sqrt(p.density * p.sigma * p.radius), surface_tension=s,
                  bulk_free_cohesion=p.bulk_free, contact_angle=None if ratio is not None else p.contact_angle,
                  adhesion_ratio=ratio)
    numerics = Numerics(dx=p.dx, precision=p.precision, **WALL_MODELS[p.wall])
    drop = cap_points(p.radius, p.start_angle, p.dx, p.dim, p.seed if p.fill == "poisson" else None)
    volume0 = math.pi * p.radius**2 if p.dim == 2 else 4.0 / 3.0 * math.pi * p.radius**3
    # the wall reaches 2 h past the wider of the starting and the asked cap's base (30 % margin)
    half_base = max(cap_radius(volume0, a, p.dim) * math.sin(math.radians(min(a, 90.0)))
                    for a in (p.start_angle, p.contact_angle))
    half = (math.ceil((1.3 * half_base + 2.0 * numerics.h) / p.dx)) * p.dx
    layers = wall_layers(p.dx, numerics.h)
    third = (-half, half) if p.dim == 3 else (0.0, 0.0)
    wall = lattice((-half, -layers * p.dx, third[0]), (half, 0.0, third[1]), p.dx, p.dim)
    top = max(cap_radius(volume0, a, p.dim) * (1.0 - math.cos(math.radians(a))) for a in (p.start_angle,
                                                                                          p.contact_angle))
    domain = Domain((-half, -layers * p.dx, third[0]), (half, top + 4.0 * numerics.h, third[1]))
    kind = np.concatenate([np.full(len(drop), FLUID, np.int32), np.full(len(wall), WALL, np.int32)])
    model = Model(p.dim, Particles(np.vstack([drop, wall]), kind), fluid, numerics, domain, device=device)
    t_end = p.capillary_times * p.capillary_time
    n_fluid = len(drop)
    mass = model.mass.numpy().astype(np.float64)[:n_fluid]
    samples = []

    def record(sim, state):
        if state.time < 0.75 * t_end * (1 - 1e-9):
            return
        active = state.active.numpy()[:n_fluid] != 0
        x = state.x.numpy().astype(np.float64)
        v = state.v.numpy().astype(np.float64)[:n_fluid][active]
        rho = state.rho.numpy().astype(np.float64)[:n_fluid][active]
        xf, xw = x[:n_fluid][active], x[n_fluid:]
        row = measure_angle(xf, xw, float(np.sum(mass[active] / rho)), p.dim, p.dx, model.h)
        m = mass[active]
        row["centroid_speed_m_s"] = float(np.linalg.norm((m[:, None] * v).sum(0)) / m.sum())
        row["lowest_particle_m"] = float(xf[:, 1].min())
        pressure = sim.solver.pressure_of(state)
        centre, r_cap = np.array(row["centre_m"]), row["cap_radius_m"]
        inner = (np.linalg.norm(xf[:, : p.dim] - centre, axis=1) < r_cap - 2.0 * model.h) & (xf[:, 1] > model.h)
        row["sph_pressure_inside_pa"] = float(np.mean(pressure[:n_fluid][active][inner])) if inner.any() else None
        under = (xw[:, 1] > -p.dx) & (np.linalg.norm(np.delete(xw[:, : p.dim], 1, axis=1)
                                                      - np.delete(centre, 1), axis=1)
                                      < 0.5 * row["wetted_width_m"] - model.h)
        row["wall_pressure_under_drop_pa"] = float(np.mean(pressure[n_fluid:][under])) if under.any() else None
        row["removed"] = int((~active).sum())
        samples.append(row)

    def finish(result, writer):
        summary = summarize(samples, p, fluid)
        if writer is not None:
            writer.json("sessile_drop.json", summary)
        return summary

    return Scene("sessile_drop", model, t_end, TimeStepping(), t_end / 40, observers=(record,), finish=finish,
                 params=params, checkpointed={"history": ListHistory(samples=samples)})


def summarize(samples: list[dict], p: Params, fluid: Fluid) -> dict:
    """Means (and sd of the fitted angle) over the recorded samples, errors against the asked angle."""
    if not samples:
        raise ValueError("no samples recorded in the last quarter of the run")

    def mean(key):
        vals = [r[key] for r in samples if r[key] is not None]
        return float(np.mean(vals)) if vals else None

    fit = np.array([r["angle_fit_deg"] for r in samples])
    r_cap = mean("cap_radius_m")
    laplace = (p.dim - 1) * p.sigma / r_cap
    out = {
        "dim": p.dim,
        "contact_angle_asked_deg": p.contact_angle,
        "adhesion_ratio": fluid.wall_adhesion_ratio(p.dim),
        "initial_angle_deg": p.start_angle,
        "samples": len(samples),
        "angle_fit_deg": float(fit.mean()),
        "angle_fit_sd_deg": float(fit.std()),
        "angle_cap_deg": mean("angle_cap_deg"),
        "angle_base_deg": mean("angle_base_deg"),
        "angle_fit_error_deg": float(fit.mean()) - p.contact_angle,
        "angle_cap_error_deg": mean("angle_cap_deg") - p.contact_angle,
        "height_m": mean("height_m"),
        "wetted_width_m": mean("wetted_width_m"),
        "cap_radius_m": r_cap,
        "centroid_speed_m_s": mean("centroid_speed_m_s"),
        "centroid_speed_over_capillary": mean("centroid_speed_m_s") / math.sqrt(p.sigma / (p.density * p.radius)),
        "lowest_particle_over_dx": mean("lowest_particle_m") / p.dx,
        "laplace_pressure_pa": laplace,
        "sph_pressure_inside_over_laplace": None if mean("sph_pressure_inside_pa") is None
        else mean("sph_pressure_inside_pa") / laplace,
        "wall_pressure_under_drop_over_laplace": None if mean("wall_pressure_under_drop_pa") is None
        else mean("wall_pressure_under_drop_pa") / laplace,
        "removed": samples[-1]["removed"],
    }
    out["within_tolerance"] = bool(abs(out["angle_fit_error_deg"]) <= TOLERANCE_DEG
                                   and abs(out["angle_cap_error_deg"]) <= TOLERANCE_DEG)
    started = "" if p.start_angle == p.contact_angle else (
        f"started as a {p.start_angle:g} degree cap: the contact-angle hysteresis keeps it away from the asked "
        "angle (docs/verification.md)")
    out["plausibility"] = {
        "contact_angle": check(out["angle_fit_deg"], p.contact_angle, f"|fit - asked| <= {TOLERANCE_DEG:g} deg",
                               abs(out["angle_fit_error_deg"]) <= TOLERANCE_DEG,
                               "fitted (circle / sphere) contact angle [deg] against the asked one", started),
        "cap_angle": check(out["angle_cap_deg"], p.contact_angle, f"|cap - asked| <= {TOLERANCE_DEG:g} deg",
                           abs(out["angle_cap_error_deg"]) <= TOLERANCE_DEG,
                           "contact angle of the cap of the measured height and volume [deg] against the asked one",
                           started),
    }
    return out


RADIUS_CELLS_3D = 10.0  # the 3D verification drop, R0 / dx: the 3D adhesion table's drop (docs/verification.md)


def verify(device=None, precision="float32", levels=None, hysteresis=True, levels_3d=None):
    """2D, R0 = 12 dx, 4 capillary times: the asked angles (``levels``, degrees; default 30, 45, 60, 90, 120, 150)
    each started as a cap of that angle; then the hysteresis rows, 60 and 120 degrees asked of a drop started as
    a 90 degree cap (unless ``hysteresis`` is False); then 3D, R0 = 10 dx, 2 capillary times, the angles
    ``levels_3d`` (default: 30, 60, 90, 120 and 150 degrees without ``levels``, none with them; about 100 s each
    on 2 CPU cores; at R0 = 6 dx the two angle measures disagreed by 6-9 degrees, docs/verification.md). Each
    row: asked against measured angle."""
    runs = [(2, float(a), 0.0, 12.0, 4.0) for a in (levels or (30, 45, 60, 90, 120, 150))]
    if hysteresis:
        runs += [(2, 60.0, 90.0, 12.0, 4.0), (2, 120.0, 90.0, 12.0, 4.0)]
    if levels_3d is None:
        levels_3d = (30.0, 60.0, 90.0, 120.0, 150.0) if levels is None else ()
    runs += [(3, float(a), 0.0, RADIUS_CELLS_3D, 2.0) for a in levels_3d]
    rows = []
    for dim, angle, start, cells, times in runs:
        params = make_params(Params, {"dim": dim, "contact_angle": angle, "initial_angle": start,
                                      "radius_cells": cells, "capillary_times": times, "precision": precision})
        scene = build(params, device)
        result, summary, wall, _ = run_scene(scene)
        rows.append(verification_row("sessile_drop", scene, result, summary, wall, precision, dim=dim,
                                     contact_angle_deg=angle, initial_angle_deg=params.start_angle))
    return rows
