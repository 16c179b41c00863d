"""Dam break: a water column of width a and height 2a collapses on a dry floor (2D or 3D, open top).

The column height (column_height, in a) and the tank (tank_length, tank_height) are parameters:
MARRONE_2011 is the column of Colagrossi & Landrini (2003) / Marrone et al. (2011), H = 0.6 m high and
W = 1.2 m wide in a tank 5.366 H long, compared with the TrixiParticles.jl WCSPH and EDAC fronts of that set-up
(cases/data/trixiparticles_dam_break_2d_front.csv) by ``verify_marrone`` and tools/dam_break_marrone.py.

Output: the surge-front position Z = z / a against T = t sqrt(2 g / a) (dam_break_front.csv and a PNG plot),
compared with the experiment of Martin & Moyce (1952, n^2 = 2) over the times the tank allows.
Three front measures, each + dx / 2:
* tip: the largest x of the fluid particles on the floor (within 2 dx of it); follows the thin jet tip and any
  stray particle ahead of it;
* connected: the end of the floor layer reached from the column without a gap wider than 2 dx along x
  (stray particles ahead of the layer do not count);
* bulk: the x beyond which 0.5 % of the fluid particles lie (ignores the thinnest part of the tip by
  construction; resolution-independent definition);
* max: the largest x of any fluid particle centre, without + dx / 2 (TrixiParticles.jl's ``max_x_coord``, the
  definition of its reference fronts).
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

import numpy as np

from cases.common import check, not_compared
from warpsph.geometry import fluid_block, hydrostatic_density, wall_shell
from warpsph.model import FLUID, Domain, Fluid, Model, Numerics, Particles, wall_layers
from warpsph.scene import ListHistory, Scene, make_params, param, run_scene, verification_row
from warpsph.solver import TimeStepping

DESCRIPTION = "water column collapse: surge front Z(T) against Martin & Moyce (1952) (2D/3D)"
GRAVITY = 9.81
DATA = pathlib.Path(__file__).with_name("data") / "martin_moyce_1952.csv"
OTHER_DATA = pathlib.Path(__file__).with_name("data") / "dam_break_other_experiments.csv"
TRIXI_DATA = pathlib.Path(__file__).with_name("data") / "trixiparticles_dam_break_2d_front.csv"
TRIXI_EXP_DATA = pathlib.Path(__file__).with_name("data") / "trixiparticles_exp_surge_front.csv"
# Colagrossi & Landrini (2003) / Marrone et al. (2011): H = 0.6 m, W = 2 H = column_width, tank 5.366 H x 3 H.
# With a = W = 2 H the case's T = t sqrt(2 g / a) is their t sqrt(g / H), and x / H = 2 Z.
MARRONE_H = 0.6
MARRONE_2011 = {"column_width": 2 * MARRONE_H, "column_height": 0.5, "tank_length": 5.366 / 2,
                "tank_height": 1.5, "end_time": 2.5}


@dataclass(frozen=True)
class Params:
    dim: int = param(2, "2 or 3")
    column_width: float = param(0.05715, "column width a [m] (Martin & Moyce: 2.25 in)")
    column_height: float = param(2.0, "column height in units of a (Martin & Moyce's n^2; Marrone et al. 2011: 0.5)")
    resolution: int = param(40, "particles across the column width (dx = a / resolution)")
    tank_length: float = param(5.0, "tank length in units of a (the front hits the far wall at Z = this)")
    tank_height: float = param(3.0, "height of the tank walls in units of a (the top is open)")
    tank_depth: float = param(1.0, "3D only: tank extent in z in units of a (the column spans it)")
    sound_speed_factor: float = param(10.0, "c0 = factor * sqrt(2 g column height) (the largest expected speed)")
    viscosity: float = param(1.0e-3, "dynamic viscosity [Pa s]")
    end_time: float = param(3.0, "dimensionless end time T = t sqrt(2 g / a)")
    precision: str = param("float32", "float32 or float64")
    reorder_interval: int = param(0, "steps between re-sorting the water into cell order (memory coherence as the "
                                     "flow mixes it; Numerics.reorder_interval); 0: never")

    def __post_init__(self):
        if self.reorder_interval < 0:
            raise ValueError(f"reorder_interval must be >= 0 (steps; 0: never), got {self.reorder_interval}")
        if self.dim not in (2, 3):
            raise ValueError(f"dim must be 2 or 3, got {self.dim}")
        for name in ("column_width", "column_height", "sound_speed_factor", "end_time", "tank_depth"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if 1.0 / (2.0 * self.sound_speed_factor**2) > 0.1:  # g H / c0^2 with c0 = factor sqrt(2 g H)
            raise ValueError(f"sound_speed_factor must be at least sqrt(5) = 2.24 (10 is usual), got "
                             f"{self.sound_speed_factor:g}: the column's own weight would compress it by g H / c0^2 = "
                             f"{1.0 / (2.0 * self.sound_speed_factor**2):.3g} and the flow reach Mach "
                             f"{1.0 / self.sound_speed_factor:.2g}")
        if self.tank_length < 1.5:
            raise ValueError(f"tank_length must be at least 1.5 column widths, got {self.tank_length}")
        if not self.tank_height > self.column_height:
            raise ValueError(f"tank_height ({self.tank_height}) must exceed column_height ({self.column_height})")
        if self.resolution < 4:
            raise ValueError(f"resolution must be at least 4, got {self.resolution}")

    @property
    def dx(self):
        return self.column_width / self.resolution

    @property
    def time_scale(self):
        """t = T * time_scale."""
        return np.sqrt(self.column_width / (2 * GRAVITY))


def build(params: Params, device=None) -> Scene:
    dim, dx, a = params.dim, params.dx, params.column_width
    height = params.column_height * a
    c0 = params.sound_speed_factor * np.sqrt(2 * GRAVITY * height)
    fluid = Fluid(density=1000.0, sound_speed=float(c0), viscosity=params.viscosity)
    numerics = Numerics(dx=dx, precision=params.precision, reorder_interval=params.reorder_interval)
    layers = wall_layers(dx, numerics.h)
    depth_z = params.tank_depth * a
    column_upper = [a, height, depth_z][:dim]

    water = fluid_block([0.0] * dim, column_upper, dx, dim,
                        density=lambda pts: hydrostatic_density(pts, fluid, GRAVITY, height))
    tank_upper = [params.tank_length * a, params.tank_height * a, depth_z][:dim]
    walls = wall_shell([0.0] * dim, tank_upper, dx, dim, layers, open_sides=("+y",))
    pad = layers * dx
    lo = (-pad, -pad, -pad if dim == 3 else 0.0)
    hi = (params.tank_length * a + pad, (params.tank_height + 1.0) * a, depth_z + pad if dim == 3 else 0.0)
    model = Model(dim, Particles.concatenate(water, walls), fluid, numerics, Domain(lo, hi),
                  gravity=(0.0, -GRAVITY, 0.0), device=device)
    front = FrontTracker(model, params)
    t_end = params.end_time * params.time_scale
    return Scene("dam_break", model, t_end, TimeStepping(), t_end / 60, observers=(front,),
                 finish=front.finish, params=params, checkpointed={"history": ListHistory(rows=front.rows)})


def experiment():
    data = np.loadtxt(DATA, delimiter=",", comments="#", skiprows=4)
    return data[:, 0], data[:, 1]


def other_experiments() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """More n^2 = 2 surge-front series, {name: (T, Z)}: Martin & Moyce's smaller column (a = 1.125 in) and
    Koshizuka & Oka (1996); see the CSV's header."""
    rows = [line.split(",") for line in OTHER_DATA.read_text().splitlines()
            if line and not line.startswith(("#", "series"))]
    out = {}
    for name in dict.fromkeys(r[0] for r in rows):
        pts = np.array([(float(r[1]), float(r[2])) for r in rows if r[0] == name])
        out[name] = (pts[:, 0], pts[:, 1])
    return out


# legend labels of the series in dam_break_other_experiments.csv
EXPERIMENT_LABELS = {"martin_moyce_a1.125in": "Martin & Moyce (1952), n$^2$ = 2, a = 1.125 in",
                     "koshizuka_oka_1996": "Koshizuka & Oka (1996)"}

FRONT_MEASURES = ("tip", "connected", "bulk", "max")
# The run's verdicts against Martin & Moyce (n^2 = 2, T <= 3): the bounds of the report (warpsph.app.report,
# CASES "dam_break"; tests/test_report.py checks they agree). key: (bound, what)
FRONT_TOLERANCES = {
    "front_tip_mean_rel_vs_experiment": (0.20, "tip front (largest x on the floor): mean (Z - Z_exp) / Z_exp, T <= 3 "
                                               "(a known SPH lead)"),
    "front_bulk_mean_rel_vs_experiment": (0.10, "bulk front (0.5 % of the fluid ahead): mean (Z - Z_exp) / Z_exp, "
                                                "T <= 3"),
    "front_bulk_best_time_shift_vs_experiment": (0.25, "bulk front: shift dT of the time origin that best fits "
                                                       "Z(T - dT) to the experiment (gate opening)"),
}
FLOOR_BAND_DX = 2.0  # the floor layer: fluid within this many dx of the floor
MAX_GAP_DX = 2.0  # connected front: largest gap along x [dx] inside the floor layer
BULK_FRACTION = 0.005  # bulk front: the fraction of the fluid particles ahead of it


def front_positions(x: np.ndarray, dx: float) -> dict:
    """Front x [m] of the fluid particle positions x (n, >= 2) by each measure of FRONT_MEASURES (see the
    module docstring), each + dx / 2 but max; nan where no fluid touches the floor."""
    floor = np.sort(x[x[:, 1] < FLOOR_BAND_DX * dx, 0])
    if floor.size == 0:
        return {**dict.fromkeys(FRONT_MEASURES, np.nan), "max": float(x[:, 0].max()) if len(x) else np.nan}
    gaps = np.flatnonzero(np.diff(floor) > MAX_GAP_DX * dx)
    connected = floor[gaps[0]] if gaps.size else floor[-1]
    bulk = np.quantile(x[:, 0], 1.0 - BULK_FRACTION)
    return {"tip": floor[-1] + 0.5 * dx, "connected": connected + 0.5 * dx, "bulk": bulk + 0.5 * dx,
            "max": float(x[:, 0].max())}


def front_errors(T: np.ndarray, Z: np.ndarray, T_ref: np.ndarray, Z_ref: np.ndarray, Z_max: float,
                 T_max: float = 3.0) -> dict:
    """Z(T) against reference points (T_ref, Z_ref) with T_ref <= min(T_max, T.max()) and Z_ref < Z_max: the mean
    and largest relative difference, the RMS difference (in a), and the time shift dT that best fits
    Z(T - dT) to the points (least squares over -1 <= dT <= 1, in units of the T scale)."""
    within = (T_ref <= min(T_max, T.max())) & (Z_ref < Z_max)
    if not within.any():  # a run shorter than the first reference time has nothing to compare
        return {"mean_rel": None, "max_rel": None, "rms": None, "points": 0, "best_time_shift": None}
    Tr, Zr = T_ref[within], Z_ref[within]
    rel = (np.interp(Tr, T, Z) - Zr) / Zr
    shifts = np.linspace(-1.0, 1.0, 401)
    misfit = [np.mean((np.interp(Tr - s, T, Z) - Zr) ** 2) for s in shifts]
    return {"mean_rel": float(np.mean(rel)), "max_rel": float(rel[np.argmax(np.abs(rel))]),
            "rms": float(np.sqrt(np.mean((np.interp(Tr, T, Z) - Zr) ** 2))), "points": int(within.sum()),
            "best_time_shift": float(shifts[int(np.argmin(misfit))])}


class FrontTracker:
    """Records Z(T) by each front measure at every output time."""

    def __init__(self, model, params: Params):
        self.fluid = model.kind.numpy() == FLUID
        self.params = params
        self.rows: list[tuple[float, ...]] = []  # (T, Z_tip, Z_connected, Z_bulk, Z_max)

    def __call__(self, sim, state):
        p = self.params
        x = state.x.numpy()[self.fluid]
        x = x[state.active.numpy()[self.fluid] != 0]
        fronts = front_positions(x, p.dx)
        self.rows.append((state.time / p.time_scale, *(fronts[m] / p.column_width for m in FRONT_MEASURES)))

    def errors(self) -> dict:
        """Each measure against Martin & Moyce for T <= 3 (``front_<measure>_...``); the tip measure also under
        its earlier names, with the RMS over every experimental point the tank allows."""
        T, *Zs = np.array(self.rows).T
        T_exp, Z_exp = experiment()
        z_max = self.params.tank_length - 0.5
        out = {}
        for name, Z in zip(FRONT_MEASURES, Zs):
            for key, value in front_errors(T, Z, T_exp, Z_exp, z_max).items():
                out[f"front_{name}_{key}_vs_experiment"] = value
        within = (T_exp <= T.max()) & (Z_exp < z_max)
        diff = np.interp(T_exp[within], T, Zs[0]) - Z_exp[within]
        compared = bool(within.any())  # a run shorter than the first measured time has nothing to compare
        out.update({"front_rms_vs_experiment": float(np.sqrt(np.mean(diff**2))) if compared else None,
                    "front_mean_rel_vs_experiment": float(np.mean(diff / Z_exp[within])) if compared else None,
                    "experiment_points": int(within.sum()), "final_T": float(T[-1]), "final_Z": float(Zs[0][-1]),
                    "final_Z_bulk": float(Zs[2][-1])})
        return out

    def finish(self, result, writer):
        summary = self.errors()
        summary["plausibility"] = front_verdicts(summary, self.params)
        summary["front_curve"] = [list(map(float, r)) for r in self.rows]
        if writer is not None:
            writer.table("dam_break_front.csv", ["T", *(f"Z_{m}" for m in FRONT_MEASURES)], self.rows)
            writer.json("dam_break.json", summary)
            plot_front(self.rows, writer.folder / "dam_break_front.png", self.params)
        return summary


def front_verdicts(errors: dict, params: Params) -> dict:
    """The front against Martin & Moyce (1952) with the tolerances of FRONT_TOLERANCES (cases.common entries);
    n/a for another column than theirs (n^2 = 2) or a run that ends before their first point."""
    if params.column_height != 2.0:
        return {"martin_moyce": not_compared(
            "surge front against Martin & Moyce (1952)",
            f"their column is 2 a high (n^2 = 2), this one {params.column_height:g} a: no experiment to compare with "
            "(the Marrone column: dam_break.verify_marrone against TrixiParticles.jl)")}
    out = {}
    for key, (bound, what) in FRONT_TOLERANCES.items():
        name = key.replace("_vs_experiment", "")
        value = errors.get(key)
        if value is None:
            out[name] = not_compared(what + ", against Martin & Moyce (1952)",
                                     f"the run ends at T = {errors.get('final_T', 0):.3g}, before the experiment's "
                                     "first point", f"|measured| <= {bound:g}")
            continue
        out[name] = check(value, bound, f"|measured| <= {bound:g}", abs(value) <= bound,
                          what + ", against Martin & Moyce (1952)",
                          f"{errors.get('front_bulk_points_vs_experiment', errors.get('experiment_points'))} "
                          "experimental points (docs/report.md, dam break)")
    return out


def plot_front(rows, path, params: Params):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    T, *Zs = np.array(rows).T
    T_exp, Z_exp = experiment()
    fig, ax = plt.subplots(figsize=(5, 4), layout="constrained")
    for name, Z in zip(FRONT_MEASURES, Zs):
        ax.plot(T, Z, "-", label=f"warpsph {params.dim}D, a/dx = {params.resolution}, {name} front")
    keep = T_exp <= T.max() * 1.05
    if params.column_height == 2.0:  # the experiment's column
        ax.plot(T_exp[keep], Z_exp[keep], "o", label="Martin & Moyce (1952), n$^2$ = 2")
    ax.set_xlabel("T = t sqrt(2g/a) [-]")
    ax.set_ylabel("Z = z/a [-]")
    ax.legend()
    ax.grid(alpha=0.3)
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    tmp.replace(path)


def verify(device=None, precision="float32", levels=None):
    rows = []
    for res in levels or (10, 20, 40):
        params = make_params(Params, {"resolution": res, "precision": precision})
        scene = build(params, device)
        result, errors, wall, _ = run_scene(scene)
        curve = errors.pop("front_curve")
        rows.append(verification_row("dam_break", scene, result, errors, wall, precision, dim=params.dim,
                                     resolution=res, front_curve=curve))
    return rows


def trixi_reference() -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """TrixiParticles.jl's reference fronts of the Marrone et al. (2011) column (see the CSV's header):
    (T = t sqrt(g / H), {series: x_max / H}) with series wcsph_40, wcsph_80, wcsph_400, edac_40, edac_80, edac_400
    (method and H / dx)."""
    lines = [line for line in TRIXI_DATA.read_text().splitlines() if line and not line.startswith("#")]
    names = lines[0].split(",")
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return data[:, 0], {name: data[:, j] for j, name in enumerate(names) if j > 0}


def trixi_experiment() -> tuple[np.ndarray, np.ndarray]:
    """The Martin & Moyce points that TrixiParticles.jl plots against its Marrone-column fronts, as it plots them:
    (t sqrt(g) [s m^0.5] with t in s, x / W); see the CSV's header for what this mapping is."""
    rows = [line.split(",") for line in TRIXI_EXP_DATA.read_text().splitlines()
            if line and not line.startswith(("#", "time"))]
    data = np.array(rows, dtype=float)
    return data[:, 0], data[:, 1]


def reference_window(T_ref: np.ndarray, X_ref: np.ndarray, x_end: float = 5.0) -> float:
    """The end of the common time window: the first T at which the reference front reaches x_end (in H; the far
    wall is at 5.366 H)."""
    return float(T_ref[np.argmax(X_ref >= x_end)]) if (X_ref >= x_end).any() else float(T_ref[-1])


def curve_difference(T: np.ndarray, X: np.ndarray, T_ref: np.ndarray, X_ref: np.ndarray, T_end: float,
                     T_start: float = 0.1) -> dict:
    """Front X(T) against a reference curve X_ref(T_ref) (both x / H) at the times T of the first curve with
    T_start <= T <= T_end (the reference interpolated linearly): mean and largest (signed) relative difference of
    x, the mean and largest difference of x in H, and of the advance x - W relative to the reference's."""
    sel = (T >= T_start) & (T <= min(T_end, T_ref[-1]))
    if not sel.any():
        return {"points": 0}
    ref = np.interp(T[sel], T_ref, X_ref)
    rel = (X[sel] - ref) / ref
    adv = (X[sel] - 2.0) / np.maximum(ref - 2.0, 1e-12)  # x - W over the reference's x - W (W = 2 H)
    late = ref - 2.0 >= 0.5  # the advance only where the reference front moved at least H / 2
    out = {"points": int(sel.sum()), "T_window": [float(T[sel][0]), float(T[sel][-1])],
           "mean_rel": float(np.mean(rel)), "max_rel": float(rel[np.argmax(np.abs(rel))]),
           "mean_abs_rel": float(np.mean(np.abs(rel))), "mean_diff_H": float(np.mean(X[sel] - ref)),
           "max_diff_H": float((X[sel] - ref)[np.argmax(np.abs(X[sel] - ref))])}
    if late.any():
        out["mean_rel_advance"] = float(np.mean(adv[late] - 1.0))
    # the time shift dT (in T) that best fits X(T - dT) to the reference over the window: > 0 where X leads
    ref_sel = (T_ref >= T_start) & (T_ref <= min(T_end, T[-1]))
    shifts = np.linspace(-0.5, 0.5, 401)
    misfit = [np.mean((np.interp(T_ref[ref_sel] - s, T, X) - X_ref[ref_sel]) ** 2) for s in shifts]
    best = float(shifts[int(np.argmin(misfit))])
    after = np.interp(T_ref[ref_sel] - best, T, X) - X_ref[ref_sel]
    out.update({"best_time_shift": best, "mean_rel_after_shift": float(np.mean(after / X_ref[ref_sel])),
                "max_rel_after_shift": float((after / X_ref[ref_sel])[np.argmax(np.abs(after))])})
    return out


def marrone_comparison(curve: np.ndarray, measure: str = "max") -> dict:
    """A Marrone-column front curve (rows T, Z_<measure>... as FrontTracker.rows, a = W = 2 H) by one measure
    against each TrixiParticles reference series (window: 0.1 <= T until the finest WCSPH front reaches x = 5 H) and
    against Martin & Moyce as TrixiParticles plots it (points with x / W < 2.6, before the far wall)."""
    T = curve[:, 0]
    X = 2.0 * curve[:, 1 + FRONT_MEASURES.index(measure)]  # x / H
    T_ref, refs = trixi_reference()
    T_end = reference_window(T_ref, refs["wcsph_400"])
    out = {name: curve_difference(T, X, T_ref, X_ref, T_end) for name, X_ref in refs.items()}
    t_exp, z_exp = trixi_experiment()
    T_exp = t_exp / np.sqrt(MARRONE_H)  # t sqrt(g) -> t sqrt(g / H)
    keep = (z_exp < 2.6) & (T_exp <= T.max())
    rel = (np.interp(T_exp[keep], T, X) / 2.0 - z_exp[keep]) / z_exp[keep]
    out["trixi_experiment"] = {"points": int(keep.sum()), "mean_rel": float(np.mean(rel)),
                               "max_rel": float(rel[np.argmax(np.abs(rel))])}
    return out


def verify_marrone(device=None, precision="float32", levels=(20, 40), measures=("max", "bulk"), **overrides):
    """The Marrone et al. (2011) column at H / dx = levels (resolution = 2 x level particles across W), each front
    measure against the TrixiParticles references (``marrone_comparison``)."""
    rows = []
    for level in levels:
        params = make_params(Params, {**MARRONE_2011, "resolution": 2 * level, "precision": precision,
                                      **overrides})
        scene = build(params, device)
        result, errors, wall, _ = run_scene(scene)
        curve = np.array(errors.pop("front_curve"))
        row = verification_row("dam_break_marrone", scene, result, {}, wall, precision, dim=params.dim,
                               H_over_dx=level, front_curve=curve.tolist())
        row["errors"] = {m: marrone_comparison(curve, m) for m in measures}
        rows.append(row)
    return rows
