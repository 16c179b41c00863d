"""SPHERIC Test 2: 3D dam break with a box obstacle (MARIN experiment), water heights H1-H4 and pressures P1-P8.

Geometry (coordinates here: x along the tank from the downstream wall, y up, z across the tank):
* tank 3.22 x 1.0 x 1.0 m (x, y, z), closed lid by default (``closed_top``);
* water column 1.228 m long, 0.55 m high, the full 1.0 m wide, against the end wall x = 3.22 (x >= 1.992);
* box obstacle 0.161 (x) x 0.161 (y, high) x 0.403 (z) m on the floor, 0.6635 <= x <= 0.8245, centred across
  the tank; its face x = 0.8245 looks at the water;
* water-height probes H1-H4 on the tank's centre line at x = 0.496, 0.992, 1.488, 2.638 (H4 in the column);
* pressure sensors P1-P4 on the obstacle's face x = 0.8245 at heights y = 0.021, 0.061, 0.101, 0.141, and P5-P8
  on its top y = 0.161 at x = 0.8035, 0.7635, 0.7235, 0.6835 (0.021 + 0.04 k behind the front edge), all in
  the obstacle's mid-plane across the tank.

Sources (read through public repositories; the SPHERIC page itself, spheric-sph.org/tests/test-02, holds the
benchmark document and the data, Issa & Violeau 2006, Release 1.1; the experiment is Kleefsman et al. 2005,
J. Comput. Phys. 206, 363-393):
* tank, column, obstacle box and H1-H4: Lethe, github.com/chaos-polymtl/lethe,
  examples/multiphysics/3d-dam-break/tank_with_obstacle.geo (left_box = 0.6635, right_box = 0.8245, box across
  -0.2015..0.2015 in a tank -0.5..0.5, box_top = 0.161), 3d-dam-break_postprocess.py (H1-H4 at x = 0.496, 0.992,
  1.488, 2.638) and doc/source/examples/multiphysics/3d-dam-break/3d-dam-break.rst (column x > 1.992, z < 0.55);
* P1-P8 and a second check of the box: AQUAgpusph, github.com/sanguinariojoe/aquagpusph,
  examples/3D/spheric_testcase2_dambreak (Create.py: box 0.161 x 0.403 x 0.161 with its centre 0.744 m from the
  downstream wall, sensors on the face towards the water at 0.021 + 0.04 k high and on the top 0.021 + 0.04 k
  behind the front edge, on the box's centre line). AQUAgpusph's water-height probes (Sensors.xml) sit 0.032 m
  closer to the downstream wall than Lethe's (0.464, 0.960, 1.456, 2.606); the positions here are Lethe's,
  which also match those quoted for Kleefsman et al. (2005).
* measured series: cases/data/spheric_test2_marin.csv (P1-P8 and H1-H4 of the benchmark's data file, from
  AQUAgpusph's copy; its header says where and how).

Lattice: the tank is round(3.22 / dp) x round(1 / dp) x round(1 / dp) cells, the column round(1.228 / dp) x
round(0.55 / dp) cells against the end wall, the box round(extent / dp) cells from its published corner, so
every extent is within dp / 2 of the published one (the ``geometry`` summary gives the values used).

Numerics, the DualSPHysics configuration this case can reproduce (issue 11 item 4): kernel support 4 dp
(``smoothing_ratio``, our h is the support radius; about 4/3 pi 4^3 = 268 neighbours in the bulk), artificial
viscosity alpha = 0.02, Molteni-Colagrossi density diffusion delta = 0.1, CFL 0.2 (converted to this engine's
acoustic and force limits with DualSPHysics's smoothing length h_D = half the support, see ``time_stepping``),
c0 = 20 sqrt(g 0.55). Walls are NOT DualSPHysics's DBC: this engine's walls are Adami et al. (2012) wall
particles, ceil(h / dp) layers filling the kernel support, whose pressure and velocity are extrapolated from
the fluid each step (DBC walls instead evolve their density with the fluid's continuity equation and repel by
their own pressure, which leaves a gap of the order of the smoothing length between wall and fluid; Adami
walls give no such gap and a wall pressure from the fluid). The obstacle is a solid block of wall particles.

Measures, every ``probe_interval`` seconds (a monitor, so that particle snapshots can be rarer):
* water height at a probe: the fluid particles within h / 2 horizontally of the probe's (x, z), sorted by
  height; the top of the run that starts within 2 dp of the floor with no vertical gap over 2 dp, + dp / 2
  (0 where no fluid touches the floor there: spray above a dry floor does not count);
* pressure at a sensor: Shepard (kernel-weighted, normalized) interpolation of the fluid particles' pressure
  (Eq. 5 of their density) at the sensor moved dp / 2 off the modelled obstacle face into the fluid; 0 where
  the kernel sum of the fluid volume there is below 0.1 (dry).
Outputs: spheric_probes.csv (t, H1-H4, P1-P8), spheric_dambreak.json, spheric_probes.png (against the
measured series).
"""

from __future__ import annotations

import dataclasses
import pathlib
from dataclasses import dataclass

import numpy as np

from cases.common import check, not_compared
from warpsph.geometry import cell_order, fluid_block, hydrostatic_density, lattice, wall_shell
from warpsph.model import FLUID, WALL, Domain, Fluid, Model, Numerics, Particles, wall_layers
from warpsph.precision import check_precision
from warpsph.scene import ListHistory, Scene, param
from warpsph.solver import TimeStepping

DESCRIPTION = "SPHERIC Test 2: 3D dam break on a box obstacle, water heights H1-H4 and pressures P1-P8 (MARIN)"
GRAVITY = 9.81
DATA = pathlib.Path(__file__).with_name("data") / "spheric_test2_marin.csv"

TANK = (3.22, 1.0, 1.0)  # x (length), y (height), z (width) [m]
COLUMN = (1.228, 0.55)  # length along x (against the end wall x = 3.22), height; the full width
BOX_LOWER_X = 0.6635  # obstacle: 0.6635 <= x <= 0.8245 [m], on the floor
BOX = (0.161, 0.161, 0.403)  # x, y (height), z (across, centred) [m]
PROBES_X = {"H1": 0.496, "H2": 0.992, "H3": 1.488, "H4": 2.638}  # on the centre line z = width / 2
SENSOR_OFFSETS = (0.021, 0.061, 0.101, 0.141)  # P1-P4: height on the front face; P5-P8: distance behind it
DIFFUSION_MODES = ("molteni_colagrossi", "renormalized")
WET_KERNEL_SUM = 0.1  # a sensor reads 0 below this kernel sum of the fluid volume (1 in the bulk)


@dataclass(frozen=True)
class Params:
    dp: float = param(0.02, "particle spacing [m] (the DualSPHysics benchmark levels: 0.02, 0.01, 0.006; a CPU "
                            "smoke run: 0.08)")
    end_time: float = param(6.0, "simulated time [s] (the experiment's series last 6 s and more)")
    smoothing_ratio: float = param(4.0, "kernel support radius / dp (4: about 268 neighbours, as DualSPHysics)")
    sound_speed_factor: float = param(20.0, "c0 = factor * sqrt(g 0.55) (DualSPHysics coefsound 20)")
    viscosity: float = param(0.0, "laminar dynamic viscosity [Pa s] (0: none, as in the DualSPHysics "
                                  "configuration, which has artificial viscosity only; water: 1e-3)")
    artificial_viscosity: float = param(0.02, "Monaghan artificial viscosity alpha, as DualSPHysics writes it (Visco = 0.02; "
                                              "0: off; the engine gets alpha / 2, see make_numerics)")
    diffusion: str = param("molteni_colagrossi", "density diffusion: molteni_colagrossi (DualSPHysics DeltaSPH) or "
                                                 "renormalized (this engine's Eqs. 20-21)")
    delta: float = param(0.1, "density-diffusion coefficient delta, as DualSPHysics writes it (0: none; the "
                                 "engine gets delta / 2)")
    cfl: float = param(0.2, "DualSPHysics CFL number: dt = cfl h_D / (c0 + |v|max) and cfl sqrt(h_D / |a|max), "
                            "h_D = half the kernel support (converted to this engine's limits)")
    closed_top: bool = param(True, "a lid at y = 1 m (as AQUAgpusph's SPHERIC Test 2 setup); False: open top")
    probe_interval: float = param(0.005, "seconds between probe readings (the experiment sampled at 1 kHz)")
    output_interval: float = param(0.1, "seconds between particle snapshots")
    precision: str = param("float32", "float32 or float64")
    cell_order: bool = param(True, "store the water's and the walls' particles in the order of the h-sized cells "
                                   "they lie in (memory coherence of the neighbour passes on a GPU); false: "
                                   "lattice order")
    reorder_interval: int = param(20, "steps between re-sorting the water into the neighbour grid's cell order as "
                                      "the flow mixes it (Numerics.reorder_interval; particles written with their "
                                      "build index, id); 0: never")

    def __post_init__(self):
        if not (np.isfinite(self.dp) and 0.0 < self.dp <= BOX[0] / 2):
            raise ValueError(f"dp must be in (0, {BOX[0] / 2}] m (the obstacle needs two particles across), "
                             f"got {self.dp}")
        for name in ("end_time", "sound_speed_factor", "probe_interval", "output_interval"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if not 1.5 <= self.smoothing_ratio <= 6.0:
            raise ValueError(f"smoothing_ratio must be in [1.5, 6] (support radius / dp), got {self.smoothing_ratio}")
        for name in ("viscosity", "artificial_viscosity"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.diffusion not in DIFFUSION_MODES:
            raise ValueError(f"diffusion must be one of {DIFFUSION_MODES}, got {self.diffusion!r}")
        if not 0.0 <= self.delta <= 1.0:
            raise ValueError(f"delta must be in [0, 1], got {self.delta}")
        if self.reorder_interval < 0:
            raise ValueError(f"reorder_interval must be >= 0 (steps; 0: never), got {self.reorder_interval}")
        if not (np.isfinite(self.cfl) and 0.0 < self.cfl <= 1.0):
            raise ValueError(f"cfl must be in (0, 1], got {self.cfl}")
        try:
            check_precision(self.precision)
        except ValueError as err:
            raise ValueError(f"precision: {err}") from None

    @property
    def h(self) -> float:
        return self.smoothing_ratio * self.dp

    @property
    def sound_speed(self) -> float:
        return float(self.sound_speed_factor * np.sqrt(GRAVITY * COLUMN[1]))


def cells(length: float, dp: float) -> int:
    return max(1, int(round(length / dp)))


def geometry(params: Params) -> dict:
    """The extents on the dp lattice [m]: tank (x, y, z), column (x0, x1, height), box lower/upper corners,
    probe points (x, z) and sensor points with their outward normals, plus the counts of lattice cells."""
    dp = params.dp
    L, H, W = (cells(v, dp) * dp for v in TANK)
    n_col = cells(COLUMN[0], dp)
    col = (L - n_col * dp, L, cells(COLUMN[1], dp) * dp)
    nb = [cells(v, dp) for v in BOX]
    z0 = W / 2 - nb[2] * dp / 2
    box_lo = np.array([BOX_LOWER_X, 0.0, z0])
    box_hi = box_lo + np.array(nb) * dp
    zc = W / 2
    sensors = {}
    for k, s in enumerate(SENSOR_OFFSETS):  # published positions, moved onto the modelled faces
        sensors[f"P{k + 1}"] = (np.array([box_hi[0], s, zc]), np.array([1.0, 0.0, 0.0]))
    for k, s in enumerate(SENSOR_OFFSETS):
        sensors[f"P{k + 5}"] = (np.array([box_hi[0] - s, box_hi[1], zc]), np.array([0.0, 1.0, 0.0]))
    return {"tank": (L, H, W), "column": col, "box_lower": box_lo, "box_upper": box_hi,
            "probes": {name: (x, zc) for name, x in PROBES_X.items()}, "sensors": sensors}


def particles(params: Params, fluid: Fluid | None = None) -> tuple[Particles, dict]:
    """(fluid + tank walls + obstacle particles, geometry(params)) without building a Model (counts, tests)."""
    dp = params.dp
    fluid = fluid or make_fluid(params)
    g = geometry(params)
    L, H, W = g["tank"]
    x0, x1, hc = g["column"]
    layers = wall_layers(dp, params.h)
    water = fluid_block((x0, 0.0, 0.0), (x1, hc, W), dp, 3,
                        density=lambda pts: hydrostatic_density(pts, fluid, GRAVITY, hc))
    walls = wall_shell((0.0, 0.0, 0.0), (L, H, W), dp, 3, layers, open_sides=() if params.closed_top else ("+y",))
    box_pts = lattice(g["box_lower"], g["box_upper"], dp, 3)
    box = Particles(box_pts, np.full(len(box_pts), WALL, np.int32))
    g["counts"] = {"fluid": len(water.kind), "tank_wall": len(walls.kind), "obstacle": len(box.kind),
                   "wall_layers": layers}
    solid = Particles.concatenate(walls, box)
    if params.cell_order:  # the water first, then every wall particle (tank and obstacle), each in cell order
        water = water.take(cell_order(water.positions, params.h))
        solid = solid.take(cell_order(solid.positions, params.h))
    return Particles.concatenate(water, solid), g


# DualSPHysics writes its artificial viscosity and density diffusion with its smoothing length h_D, half the
# kernel support; this engine writes them with the support radius h = 2 h_D (warpsph.kernels.momentum /
# continuity). Monaghan's mu_ij and the diffusion's delta h c0 both scale with that length, so the engine's
# coefficients are the published ones times h_D / h = 1/2.
DUALSPHYSICS_LENGTH_RATIO = 0.5


def make_fluid(params: Params) -> Fluid:
    return Fluid(density=1000.0, sound_speed=params.sound_speed, viscosity=params.viscosity,
                 delta=DUALSPHYSICS_LENGTH_RATIO * params.delta)


def make_numerics(params: Params) -> Numerics:
    """Numerics with the case's physics options, the coefficients given as DualSPHysics's (alpha, delta with its
    smoothing length) and converted to this engine's (support radius) by DUALSPHYSICS_LENGTH_RATIO."""
    return Numerics(dx=params.dp, smoothing_ratio=params.smoothing_ratio, precision=params.precision,
                    reorder_interval=params.reorder_interval,
                    artificial_viscosity=DUALSPHYSICS_LENGTH_RATIO * params.artificial_viscosity,
                    diffusion=params.diffusion)


def time_stepping(params: Params) -> TimeStepping:
    """DualSPHysics's dt = CFL min(h_D / (c0 + |v|max), sqrt(h_D / |a|max)), h_D its smoothing length, half its
    (Wendland) kernel support: with the same support (h here is the support radius, h_D = h / 2) that is
    acoustic_cfl = CFL / 2 and force_number = CFL sqrt(1 / 2) in this engine's limits. (DualSPHysics's acoustic
    term uses the largest h_D |v_ij . r_ij| / r_ij^2 where this engine uses |v|max.)"""
    return TimeStepping(acoustic_cfl=0.5 * params.cfl, force_number=params.cfl * float(np.sqrt(0.5)))


def build(params: Params, device=None) -> Scene:
    fluid = make_fluid(params)
    numerics = make_numerics(params)
    parts, geo = particles(params, fluid)
    L, H, W = geo["tank"]
    pad = geo["counts"]["wall_layers"] * params.dp
    top = H + pad if params.closed_top else H + 1.0
    model = Model(3, parts, fluid, numerics, Domain((-pad, -pad, -pad), (L + pad, top, W + pad)),
                  gravity=(0.0, -GRAVITY, 0.0), device=device)
    recorder = ProbeRecorder(model, params, geo)
    return Scene("spheric_dambreak", model, params.end_time, time_stepping(params), params.output_interval,
                 observers=(recorder.observe,), monitors=(recorder.monitor,), finish=recorder.finish,
                 params=params, extra={"geometry": geo},
                 checkpointed={"history": ListHistory(rows=recorder.rows)})


# --- measures ----------------------------------------------------------------------------------------------------

def wendland(q: np.ndarray) -> np.ndarray:
    """Wendland C2 (quintic) shape (1 - q)^4 (1 + 4 q) for q = r / h < 1 (unnormalized)."""
    q = np.clip(q, 0.0, 1.0)
    return (1.0 - q) ** 4 * (1.0 + 4.0 * q)


WENDLAND_3D = 21.0 / (2.0 * np.pi)  # normalization times h^3


def water_height(x: np.ndarray, probe_xz, dp: float, radius: float) -> float:
    """Height [m] of the water column at (x, z) = probe_xz from fluid positions x (n, 3), y up (module docstring)."""
    d2 = (x[:, 0] - probe_xz[0]) ** 2 + (x[:, 2] - probe_xz[1]) ** 2
    ys = np.sort(x[d2 <= radius * radius, 1])
    if ys.size == 0 or ys[0] > 2.0 * dp:
        return 0.0
    gaps = np.flatnonzero(np.diff(ys) > 2.0 * dp)
    return float((ys[gaps[0]] if gaps.size else ys[-1]) + 0.5 * dp)


def sensor_pressure(x: np.ndarray, p: np.ndarray, volume: np.ndarray, point, h: float) -> float:
    """Shepard interpolation [Pa] of the fluid pressures p at point (0 where the kernel sum is below WET_KERNEL_SUM)."""
    r = np.linalg.norm(x - np.asarray(point), axis=1)
    near = r < h
    if not near.any():
        return 0.0
    w = wendland(r[near] / h) * volume[near] * WENDLAND_3D / h**3
    s = float(w.sum())
    return float(np.dot(w, p[near]) / s) if s >= WET_KERNEL_SUM else 0.0


def read_probes(model, state, params: Params, geo: dict) -> tuple[float, ...]:
    """(t, H1..H4, P1..P8) of a state. Every probe and sensor lies in the plane z = W / 2: only the active fluid
    particles within h of it can reach one (the probes' radius is h / 2, the sensors' kernel support h), so the
    rest is left out before the sums (the same readings, over about 2 h / W of the fluid: 18 % at dp = 0.02, 9 % at
    0.01)."""
    fluid = model.kind.numpy() == FLUID
    active = state.active.numpy() != 0
    x = state.x.numpy()
    zc = [xz[1] for xz in geo["probes"].values()] + [pt[2] for pt, _ in geo["sensors"].values()]
    if max(zc) != min(zc):
        raise ValueError("read_probes: the probes and sensors are not in one plane z = const")
    dp, h = params.dp, params.h
    sel = fluid & active & (np.abs(x[:, 2].astype(np.float64) - zc[0]) < h * (1 + 1e-9) + 0.5 * dp)
    x = x.astype(np.float64)[sel]
    rho = state.rho.numpy().astype(np.float64)[sel]
    mass = model.mass.numpy().astype(np.float64)[sel]
    p = model.fluid.pressure(rho)
    heights = [water_height(x, xz, dp, 0.5 * h) for xz in geo["probes"].values()]
    pressures = [sensor_pressure(x, p, mass / rho, pt + 0.5 * dp * n, h) for pt, n in geo["sensors"].values()]
    return (float(state.time), *heights, *pressures)


def experiment() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The measured series {name: (t [s], value)} for H1-H4 [m] and P1-P8 [Pa]."""
    data = np.loadtxt(DATA, delimiter=",", comments="#", skiprows=10)
    names = [f"P{k}" for k in range(1, 9)] + [f"H{k}" for k in range(1, 5)]
    return {name: (data[:, 0], data[:, k + 1]) for k, name in enumerate(names)}


COLUMNS = ("t", *PROBES_X, *(f"P{k}" for k in range(1, 9)))


class ProbeRecorder:
    """Reads the probes at t = 0 and every probe_interval seconds (a monitor: host readback only then)."""

    def __init__(self, model, params: Params, geo: dict):
        self.model, self.params, self.geo = model, params, geo
        self.rows: list[tuple[float, ...]] = []

    def _next_time(self) -> float:
        return self.rows[-1][0] + self.params.probe_interval * (1 - 1e-9) if self.rows else 0.0

    def observe(self, sim, state):
        if not self.rows:
            self.rows.append(read_probes(self.model, state, self.params, self.geo))

    def monitor(self, sim, state, diag):
        if state.time >= self._next_time() or state.time >= sim.t_end * (1 - 1e-12):
            self.rows.append(read_probes(self.model, state, self.params, self.geo))

    def summary(self) -> dict:
        rows = np.array(self.rows)
        out = {"probe_readings": len(self.rows), "final_t": float(rows[-1, 0])}
        for k, name in enumerate(COLUMNS[1:], start=1):
            out[f"{name}_initial"] = float(rows[0, k])
            out[f"{name}_max"] = float(rows[:, k].max())
        c = self.geo["counts"]
        out.update({"fluid_particles": c["fluid"], "wall_particles": c["tank_wall"] + c["obstacle"],
                    "tank_m": list(self.geo["tank"]), "column_m": list(self.geo["column"]),
                    "box_lower_m": self.geo["box_lower"].tolist(), "box_upper_m": self.geo["box_upper"].tolist()})
        height = self.geo["column"][2]
        dp = self.params.dp
        out["plausibility"] = {
            "initial_fill": check(out["H4_initial"], height, f"|H4 - column height| <= dp ({dp:g} m)",
                                  abs(out["H4_initial"] - height) <= dp,
                                  "water height [m] at probe H4 (in the column) at t = 0 against the column height"),
            "marin_experiment": not_compared(
                "probes H1-H4 and sensors P1-P8 against the MARIN experiment (SPHERIC test 2)",
                "plotted against it (spheric_probes.png, docs/spheric.md), no stated tolerance: no verdict"),
        }
        return out

    def finish(self, result, writer):
        summary = self.summary()
        if writer is not None:
            writer.table("spheric_probes.csv", list(COLUMNS), self.rows)
            writer.json("spheric_dambreak.json", summary)
            plot_probes(self.rows, writer.folder / "spheric_probes.png", self.params)
        return summary


def plot_probes(rows, path, params: Params):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = np.array(rows)
    exp = experiment()
    fig, axes = plt.subplots(3, 4, figsize=(14, 9), layout="constrained")
    for k, name in enumerate(COLUMNS[1:]):
        ax = axes.flat[k]
        te, ve = exp[name]
        ax.plot(te, ve, "-", color="0.5", lw=0.8, label="MARIN (SPHERIC Test 2)")
        ax.plot(rows[:, 0], rows[:, k + 1], "-", color="C0", lw=1.0, label=f"warpsph, dp = {params.dp:g} m")
        ax.set_title(name)
        ax.set_xlim(0, max(float(rows[-1, 0]), 1e-3) if rows[-1, 0] < 1.0 else 6.0)
        ax.set_ylabel("h [m]" if name.startswith("H") else "p [Pa]")
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
