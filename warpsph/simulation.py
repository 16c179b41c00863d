"""Run loop: adaptive or fixed dt, blow-up detection, snapshots, progress bar, checkpoints and resume."""

from __future__ import annotations

import math
import pathlib
import signal
import sys
import threading
import time as _time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import warp as wp

from . import checkpoint as ckpt
from . import threads
from .model import FLUID, Model, State
from .output import OutputWriter
from .solver import Diagnostics, Solver, TimeStepping


MAX_MACH = 0.5  # above it a run warns: weak compressibility (c0 >~ 10 |v|) is what WCSPH rests on


class SimulationError(RuntimeError):
    """The run went unstable; the message says which quantity, where and when. Outputs written so far stay."""


@dataclass(frozen=True)
class BlowUpTrend:
    """Blow-up detection from trends, before anything is non-finite or past a hard bound (issue 12 item 2).

    After every step the run keeps the last ``window`` values of three quantities: the largest density deviation
    |rho / rho0 - 1| (spray left out), the Mach number |v|max / c0 and the time-step collapse
    (acoustic_cfl h / c0) / dt of the adaptive step's next limit (1 for fluid at rest; it rises when a growing
    acceleration or speed makes the step fall; not for a fixed dt). A quantity is growing exponentially when its log-linear least-squares
    growth rate over the whole window and over each half of it is at least ln(min_growth) / (window - 1) per
    step (``min_growth`` = 8: doubling every 3 steps or faster), the second half's rate is at least half the first
    half's (not slowing down), and its last value is above its floor (so that a start from rest, or noise at
    round-off level, never counts). Growth from zero (an impact, a fluid starting to move: a power of t, whose rate
    per step falls as 1 / t) fails the test on the second half; a numerical instability (a fixed dt
    above its limit, an unstable heat or force term) grows at a constant or rising rate per step. The run then
    stops (SimulationError, exit 3) naming the quantity, its growth, the particle where it is largest and the
    time; nothing of that step is written or handed to an observer (the FE)."""

    window: int = 10
    min_growth: float = 8.0
    density_floor: float = 0.02  # |rho / rho0 - 1|: 2 %, twice the WCSPH design error (Mach 0.1)
    mach_floor: float = 0.02  # |v|max / c0: a fifth of the design Mach number 0.1
    dt_collapse_floor: float = 10.0  # dt 10 x below the acoustic limit of fluid at rest
    enabled: bool = True

    def __post_init__(self):
        if not (isinstance(self.window, int) and self.window >= 6):
            raise ValueError(f"BlowUpTrend.window must be an int >= 6 steps, got {self.window!r}")
        for name in ("min_growth", "density_floor", "mach_floor", "dt_collapse_floor"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"BlowUpTrend.{name} must be positive, got {value}")
        if not self.min_growth > 1:
            raise ValueError(f"BlowUpTrend.min_growth must exceed 1, got {self.min_growth}")

    def growing(self, samples) -> float | None:
        """The growth factor over the window (exp of the fitted rate x (window - 1)) when ``samples`` (the last
        ``window`` values, oldest first) grow exponentially by the rule above, else None."""
        y = np.asarray(samples, float)
        if len(y) < self.window or not (np.isfinite(y).all() and (y > 0).all()):
            return None
        y = np.log(y[-self.window:])
        rate = math.log(self.min_growth) / (self.window - 1)
        half = self.window // 2

        def slope(part):
            n = np.arange(len(part), dtype=float)
            return float(np.polyfit(n, part, 1)[0])

        s, first, second = slope(y), slope(y[:half]), slope(y[-half:])
        if s >= rate and first >= rate and second >= max(rate, 0.5 * first):
            return math.exp(s * (self.window - 1))
        return None


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)  # stop after the current step, with a checkpoint


class RunInterrupted(Exception):
    """The run was stopped between two steps (Ctrl-C / SIGINT, SIGTERM, or ``Simulation.request_stop``) after
    writing a checkpoint (``checkpoint``: its path, or None when the run has no checkpoint schedule);
    ``signal``: the signal's name, None for request_stop."""

    def __init__(self, message: str, checkpoint: pathlib.Path | None, signal_name: str | None = None):
        super().__init__(message)
        self.checkpoint = checkpoint
        self.signal = signal_name


@dataclass
class RunResult:
    state: State
    steps: int
    time: float
    wall_time: float
    dt_min: float
    dt_max: float
    diagnostics: Diagnostics
    outputs: dict = field(default_factory=dict)
    solver: Solver | None = None
    warnings: list = field(default_factory=list)


class Simulation:
    """Advances a Model from its initial state to t_end.

    observers: callables ``f(sim, state)`` called at t = 0 and at every output time (every output_interval
    seconds of simulated time; also when no writer is given). A writer receives particle snapshots then.
    monitors: callables ``f(sim, state, diagnostics)`` called after every step with the step's reductions
    (already on the host: no extra device work).
    Background work (``add_background``, e.g. substrate solves in a worker process) runs beside the stepping:
    the loop collects what it finished after every step (``task.poll()``), shows ``task.note()`` in the
    progress bar, waits for it before returning (``task.wait(timeout) -> bool``, True when all is done) and
    ends it (``task.cancel()``) if the run stops with an error or Ctrl-C.
    checkpointed: objects with ``state_dict()`` / ``load_state_dict(d)`` whose state goes into checkpoints
    (``Scene.checkpointed``), by name. checkpoints: a ``checkpoint.Schedule``; with it the loop writes a
    checkpoint every ``every_s`` wall seconds and, on Ctrl-C (SIGINT) or SIGTERM (main thread), finishes the
    current step, writes one and raises ``RunInterrupted``. ``restore(path)`` before ``run()`` continues from a
    checkpoint.
    """

    def __init__(
        self,
        model: Model,
        t_end: float,
        time_stepping: TimeStepping = TimeStepping(),
        output_interval: float | None = None,
        writer: OutputWriter | None = None,
        observers: tuple[Callable, ...] = (),
        progress: bool = False,
        monitors: tuple[Callable, ...] = (),
        checkpointed: dict | None = None,
        checkpoints: ckpt.Schedule | None = None,
        trend: BlowUpTrend | None = None,
    ):
        if not (math.isfinite(t_end) and t_end > 0):
            raise ValueError(f"t_end must be a positive time in seconds, got {t_end}")
        if output_interval is not None and not output_interval > 0:
            raise ValueError(f"output_interval must be positive, got {output_interval}")
        self.model = model
        self.t_end = t_end
        self.control = time_stepping
        self.output_interval = output_interval
        self.writer = writer
        self.observers = tuple(observers)
        self.monitors = tuple(monitors)
        self.progress = progress
        self.solver = Solver(model)
        self.state = model.initial_state()
        self._spare = model.empty_state()
        self.steps = 0
        self.warnings: list[str] = []
        self._dt_warned: set[str] = set()
        self._temperature_range: tuple[float, float] | None = None  # (min, max) at t = 0, with heat
        self.next_output = math.inf
        self.last_output = -math.inf
        self.dt_range = [math.inf, 0.0]
        self.background: list = []
        self.checkpointed = dict(checkpointed or {})
        self.checkpoints = checkpoints
        self.trend = trend if trend is not None else BlowUpTrend()
        self._trend_samples: dict[str, list[float]] = {}  # quantity -> its last trend.window values (not checkpointed)
        self.stop_requested = False
        self.echo_warnings = False  # the CLI: also print each validity warning on stderr when it is raised
        self._bar = None
        self.stop_signal: str | None = None  # the signal that asked for the stop (None: request_stop)
        self.resumed_from: dict | None = None  # the checkpoint's meta after restore()
        self._wall_before = 0.0  # wall seconds of the run's earlier segments (before a resume)
        self._wall0 = _time.perf_counter()  # start of this segment's run() (reset there)

    @classmethod
    def from_scene(cls, scene, writer: OutputWriter | None = None, progress: bool = False,
                   extra_observers: tuple[Callable, ...] = (), extra_monitors: tuple[Callable, ...] = (),
                   checkpoints: ckpt.Schedule | None = None) -> "Simulation":
        """The Simulation of a ``warpsph.scene.Scene``: its model, end time, time stepping, output interval,
        observers, monitors and checkpointed objects, plus the caller's writer, progress bar, extra observers and
        monitors (e.g. a live viewer) and checkpoint schedule. The one place a scene is wired to the run loop."""
        return cls(scene.model, scene.t_end, scene.time_stepping, scene.output_interval, writer,
                   tuple(scene.observers) + tuple(extra_observers), progress=progress,
                   monitors=tuple(scene.monitors) + tuple(extra_monitors), checkpointed=scene.checkpointed,
                   checkpoints=checkpoints)

    def add_background(self, task):
        """Register work that runs beside the stepping (see the class docstring); once per task."""
        if task not in self.background:
            self.background.append(task)

    def output_due(self, state: State) -> bool:
        """Whether this state is an output time (the observers will see it after the monitors)."""
        return state.time >= self.next_output * (1 - 1e-9)

    def _notes(self) -> str:
        return ", ".join(n for n in (task.note() for task in self.background) if n)

    def log(self, message: str):
        if self.writer is not None:
            self.writer.log.info(message)

    def warn(self, message: str):
        """A model-validity warning: logged, listed in RunResult.warnings (the run's summary shows them), and with
        ``echo_warnings`` printed on stderr at once (above the progress bar)."""
        self.warnings.append(message)
        if self.writer is not None:
            self.writer.log.warning(message)
        if self.echo_warnings:
            line = f"warpsph: warning: {message}"
            if self._bar is not None:
                self._bar.write(line, file=sys.stderr)
            else:
                print(line, file=sys.stderr, flush=True)

    # ----------------------------------------------------------------------------------------------------------
    def snapshot_fields(self, state: State) -> dict[str, np.ndarray]:
        fields = {
            "velocity": state.v.numpy().astype(np.float64),
            "density": state.rho.numpy().astype(np.float64),
            "pressure": self.solver.pressure_of(state),
            "kind": self.model.kind.numpy(),
            "active": state.active.numpy(),
        }
        if state.temperature is not None:
            fields["temperature"] = state.temperature.numpy().astype(np.float64)
        if self.solver.order is not None:  # particles re-sorted during the run: each slot's build index
            fields["id"] = self.solver.order.numpy()
        return fields

    def _output(self, state: State):
        for observe in self.observers:
            observe(self, state)
        if self.writer is not None:
            self.writer.snapshot(state.time, state.x.numpy().astype(np.float64), self.snapshot_fields(state))

    def _cancel_background(self):
        for task in self.background:
            task.cancel()

    def _particle(self, i: int) -> str:
        """'particle i' in a message; with re-sorting also the build index it had (Solver.order)."""
        if self.solver.order is None:
            return f"particle {i}"
        return f"particle {i} (built as {int(self.solver.order.numpy()[i])})"

    def _check(self, state: State, diag: Diagnostics, dt: float):
        c = self.control
        m = self.model
        where = f"at t = {state.time:.6g} s (step {self.steps})"
        if diag.non_finite:
            x = state.x.numpy()
            cols = [x, state.v.numpy(), state.rho.numpy()[:, None]]
            if state.temperature is not None:
                cols.append(state.temperature.numpy()[:, None])
            bad = ~np.isfinite(np.concatenate(cols, axis=1)).all(1)
            i = int(np.flatnonzero(bad)[0])
            raise SimulationError(
                f"non-finite position/velocity/density/temperature in {diag.non_finite} particle(s) {where}; "
                f"first is {self._particle(i)}. Reduce dt or check the parameters."
            )
        if m.heat is not None and self._temperature_range is not None:
            low, high = self._temperature_range
            tol = c.temperature_tolerance * (high - low) + 1e-5 * max(1.0, abs(low), abs(high))
            if diag.min_temperature < low - tol or diag.max_temperature > high + tol:
                t = state.temperature.numpy().astype(np.float64)
                out = np.where(state.active.numpy() != 0, np.maximum(low - t, t - high), 0.0)
                i = int(np.argmax(out))
                raise SimulationError(
                    f"temperature {t[i]:.6g} C at {self._particle(i)}, x = {state.x.numpy()[i].tolist()} {where} "
                    "is outside "
                    f"the initial range [{low:.6g}, {high:.6g}] C by more than the tolerance {tol:.3g} K (heat "
                    "conduction cannot leave it): the heat step is unstable; lower dt or use the adaptive step.")
        if diag.max_density_deviation > c.max_density_deviation:
            rho = state.rho.numpy()
            body = self.solver.fluid_neighbours.numpy() >= m.spray_neighbours  # spray is not checked (kernels.monitor)
            dev = np.where((m.kind.numpy() == FLUID) & (state.active.numpy() != 0) & body,
                           np.abs(rho / m.fluid.density - 1), 0)
            i = int(np.argmax(dev))
            raise SimulationError(
                f"density {rho[i]:.6g} kg/m^3 ({100 * dev[i]:.1f} % from rho0, limit "
                f"{100 * c.max_density_deviation:.0f} %) at {self._particle(i)}, x = {state.x.numpy()[i].tolist()} "
                f"{where}. "
                "c0 is too low for this flow or load (the weakly compressible fluid compresses by about (|v| / c0)^2 "
                "and by rho g H / (rho0 c0^2) under its own weight): raise the sound speed (Fluid.sound_speed, the "
                "cases' sound_speed)" + (" (the initial state itself: a smaller dt cannot help)." if self.steps == 0
                                         else " or lower dt.")
            )
        if c.dt is not None:  # a fixed step: every limit of the adaptive one, with the acoustic stop's margin
            margin = c.max_courant / c.acoustic_cfl
            limits = self.solver.dt_limits(diag, c)
            over = sorted((limit, name) for name, limit in limits.items()
                          if name != "acoustic" and c.dt > margin * limit)  # the acoustic one: the Courant stop
            if over:
                limit, name = over[0]
                also = "; also above " + ", ".join(f"{margin:.3g} x the {n} limit ({v:.3g} s)" for v, n in over[1:]) \
                    if len(over) > 1 else ""
                raise SimulationError(
                    f"the fixed dt = {c.dt:.3g} s exceeds {margin:.3g} x the {name} time-step limit "
                    f"({limit:.3g} s){also} {where}: lower dt or use the adaptive step.")
            for name, limit in limits.items():
                if c.dt > limit * (1 + 1e-6) and name not in self._dt_warned:
                    self._dt_warned.add(name)
                    self.warn(f"the fixed dt = {c.dt:.3g} s is above the adaptive step's {name} limit "
                              f"({limit:.3g} s) {where}: the run is less accurate than the adaptive one "
                              "(compare with the adaptive step)")
        mach = diag.max_speed / m.fluid.sound_speed if m.momentum else 0.0
        if mach > MAX_MACH and "mach" not in self._dt_warned:
            self._dt_warned.add("mach")
            self.warn(f"Mach number |v|max / c0 = {mach:.4g} above {MAX_MACH} {where}: the weakly compressible model's "
                      "density error (~ Mach^2) is no longer small; raise the sound speed")
        courant = dt * (m.fluid.sound_speed + diag.max_speed) / m.h
        if m.momentum and courant > c.max_courant:
            speed = np.linalg.norm(state.v.numpy(), axis=1) * (state.active.numpy() != 0)
            i = int(np.argmax(speed))
            raise SimulationError(
                f"acoustic Courant number dt (c0 + |v|max) / h = {courant:.6g} exceeds {c.max_courant} {where} "
                f"(dt = {dt:.4g} s, |v|max = {diag.max_speed:.4g} m/s at {self._particle(i)}, x = "
                f"{state.x.numpy()[i].tolist()}): lower dt or use the adaptive step."
            )
        if m.momentum and self.trend.enabled and dt > 0:
            self._check_trend(state, diag, dt, where)

    def _check_trend(self, state: State, diag: Diagnostics, dt: float, where: str):
        """BlowUpTrend: stop when the density deviation, the Mach number or the time-step collapse grows
        exponentially over the last trend.window steps (above its floor)."""
        tr, m, c = self.trend, self.model, self.control
        c0 = m.fluid.sound_speed
        values = {
            "density deviation |rho / rho0 - 1|": (diag.max_density_deviation, tr.density_floor),
            "Mach number |v|max / c0": (diag.max_speed / c0, tr.mach_floor),
        }
        if c.dt is None:  # the adaptive step's next limit (not the step taken, which output times and t_end clip)
            values["time-step collapse (acoustic_cfl h / c0) / dt"] = (
                c.acoustic_cfl * m.h / c0 / self.solver.stable_dt(diag, c), tr.dt_collapse_floor)
        for name, (value, floor) in values.items():
            samples = self._trend_samples.setdefault(name, [])
            samples.append(value)
            del samples[:-tr.window]
            if value < floor:
                continue
            growth = tr.growing(samples)
            if growth is None:
                continue
            fluid = (m.kind.numpy() == FLUID) & (state.active.numpy() != 0)
            if name.startswith("density"):
                body = self.solver.fluid_neighbours.numpy() >= m.spray_neighbours
                field_ = np.abs(state.rho.numpy() / m.fluid.density - 1)
                fluid &= body
            elif name.startswith("Mach"):
                field_ = np.linalg.norm(state.v.numpy(), axis=1) / c0
            else:  # an adaptive dt collapses under a growing acceleration (the force limit) or speed
                field_ = np.linalg.norm(state.acc.numpy(), axis=1)
            i = int(np.argmax(np.where(fluid, field_, -np.inf)))
            if name.startswith("density"):
                shown = f"rho = {state.rho.numpy()[i]:.6g} kg/m^3"
            elif name.startswith("Mach"):
                shown = f"|v| = {field_[i] * c0:.3g} m/s"
            else:
                shown = f"|a| = {field_[i]:.3g} m/s^2, next dt = {self.solver.stable_dt(diag, c):.3g} s"
            history = ", ".join(f"{v:.3g}" for v in samples)
            raise SimulationError(
                f"blow-up: {name} = {value:.3g} grew {growth:.3g} x over the last {tr.window} steps (exponential "
                f"growth: at least {tr.min_growth:g} x at a steady or rising rate, floor {floor:g}; values {history}) "
                f"{where}, largest at {self._particle(i)} ({shown}), x = {state.x.numpy()[i].tolist()}. Lower dt or "
                "use the adaptive step, or check the parameters.")

    # --- checkpoints -------------------------------------------------------------------------------------------
    def request_stop(self):
        """Stop after the current step, writing a checkpoint (what Ctrl-C does); run() raises RunInterrupted."""
        self.stop_requested = True

    def _solver_arrays(self):
        """The Solver's device arrays by name (lists, e.g. the two pressure buffers, as name/0, name/1): the
        persistent ones (pressure, wall extrapolation and forces, heat correction, contact state) and scratch
        that every step rewrites (stored too: cheap next to the state, and nothing is missed)."""
        out = {}
        for name, value in vars(self.solver).items():
            if isinstance(value, wp.array):
                out[name] = value
            elif isinstance(value, list) and value and all(isinstance(v, wp.array) for v in value):
                out.update({f"{name}/{i}": v for i, v in enumerate(value)})
        return out

    def save_checkpoint(self, path) -> tuple[int, float]:
        """Write everything needed to continue this run to ``path`` (atomically), after waiting for the
        background work in flight so that the checkpointed objects are complete. (bytes, seconds)."""
        t0 = _time.perf_counter()
        for task in self.background:
            task.wait()
        state = self.state
        arrays = {}
        for name in ("x", "v", "rho", "acc", "drho", "active", "temperature"):
            if getattr(state, name) is not None:
                arrays[f"state/{name}"] = getattr(state, name).numpy()
        for name, value in self._solver_arrays().items():
            arrays[f"solver/{name}"] = value.numpy()
        objects = {name: ckpt.pack(obj.state_dict(), arrays, f"object/{name}")
                   for name, obj in self.checkpointed.items()}
        m = self.model
        meta = {
            "format": ckpt.FORMAT_VERSION, "particles": m.n, "dim": m.dim, "precision": m.numerics.precision,
            "layout": ckpt.layout_fingerprint(m.particles),
            "time": state.time, "steps": self.steps, "next_output": self.next_output, "last_output": self.last_output,
            "dt_range": list(self.dt_range), "warnings": list(self.warnings), "dt_warned": sorted(self._dt_warned),
            "t_end": self.t_end, "wall_s": self._wall_before + (_time.perf_counter() - self._wall0),
            "solver_flags": {k: v for k, v in vars(self.solver).items() if isinstance(v, bool)},
            "series": self.writer.series if self.writer is not None else [],
            "objects": objects,
        }
        arrays["meta"] = ckpt.encode_meta(meta)
        size = ckpt.write_atomic(path, arrays)
        seconds = _time.perf_counter() - t0
        self.log(f"checkpoint: t = {state.time:.6g} s, step {self.steps}, {size / 1e6:.3g} MB in {seconds:.2f} s "
                 f"({path})")
        return size, seconds

    def restore(self, path) -> dict:
        """Continue from the checkpoint at ``path`` (this Simulation must be built from the same scene): state,
        solver arrays, counters, the writer's series and the checkpointed objects. Returns the checkpoint's meta."""
        meta, arrays = ckpt.read(path)
        m = self.model
        mine = {"particles": m.n, "dim": m.dim, "precision": m.numerics.precision}
        for key, value in mine.items():
            if meta[key] != value:
                raise ValueError(f"checkpoint {path} has {key} = {meta[key]!r}, this scene {value!r}: not the same run")
        if meta.get("layout") != ckpt.layout_fingerprint(m.particles):
            raise ValueError(f"checkpoint {path} was written for particles built in other places or another order "
                             "than this scene's: not the same run")
        if meta["t_end"] != self.t_end:
            raise ValueError(f"checkpoint {path} runs to t_end = {meta['t_end']} s, this scene to {self.t_end} s")

        def assign(dst, key):
            if key not in arrays:
                raise ValueError(f"checkpoint {path} holds no {key}: not the same run")
            src, want = arrays[key], dst.numpy()  # want: the host layout (a copy on a GPU; once, at restore)
            if src.dtype != want.dtype or src.shape != want.shape:
                raise ValueError(f"checkpoint {path}: {key} has dtype {src.dtype} shape {src.shape}, this scene "
                                 f"{want.dtype} {want.shape}: not the same run")
            wp.copy(dst, wp.array(src, dtype=dst.dtype, device=dst.device))

        state = self.state
        for name in ("x", "v", "rho", "acc", "drho", "active", "temperature"):
            if getattr(state, name) is not None:
                assign(getattr(state, name), f"state/{name}")
        state.time = meta["time"]
        self._spare.copy_from(state)
        for name, value in self._solver_arrays().items():
            assign(value, f"solver/{name}")
        self.solver.restore_order()  # the model's per-particle data into the checkpoint's slots
        for name, flag in meta["solver_flags"].items():
            setattr(self.solver, name, flag)
        self.solver._grid_built = False  # a static scene's neighbour grid is rebuilt from the restored positions
        self.steps = meta["steps"]
        self.next_output, self.last_output = meta["next_output"], meta["last_output"]
        self.dt_range = list(meta["dt_range"])
        self.warnings = list(meta["warnings"])
        self._dt_warned = set(meta["dt_warned"])
        self._wall_before = meta["wall_s"]
        if self.writer is not None:
            self.writer.restore_series(meta["series"])
        for name, obj in self.checkpointed.items():
            if name not in meta["objects"]:
                raise ValueError(f"checkpoint {path} holds no state of {name!r}")
            obj.load_state_dict(ckpt.unpack(meta["objects"][name], arrays))
        self.resumed_from = meta
        return meta

    def _checkpoint_now(self):
        size, seconds = self.save_checkpoint(self.checkpoints.path)
        self.checkpoints.wrote(size, seconds)

    def _stop_handler(self, bar):
        """Ctrl-C or SIGTERM: the first asks the loop to stop after this step (checkpoint, RunInterrupted); a
        second one stops at once (KeyboardInterrupt, no new checkpoint)."""
        def handler(signum, frame):
            if self.stop_requested:
                raise KeyboardInterrupt
            self.stop_requested = True
            self.stop_signal = signal.Signals(signum).name
            what = "Ctrl-C" if signum == signal.SIGINT else self.stop_signal
            message = f"warpsph: {what}: stopping after this step and writing a checkpoint (again: stop now)"
            (bar.write if bar is not None else print)(message, file=sys.stderr)

        return handler

    # ----------------------------------------------------------------------------------------------------------
    def run(self) -> RunResult:
        m, solver = self.model, self.solver
        state = self.state
        bar = None
        self._wall0 = _time.perf_counter()
        old_handlers = {}
        resumed = self.resumed_from is not None
        try:
            if resumed:
                diag = solver.diagnostics(state)
                if m.heat is not None:  # the maximum principle's range: that of the initial temperatures
                    t0 = np.asarray(m.particles.temperature, float)
                    self._temperature_range = (float(t0.min()), float(t0.max()))
                self.log(f"resumed: t = {state.time:.6g} s, step {self.steps}")
            else:
                solver.initialize(state)
                diag = solver.diagnostics(state)
                if m.heat is not None:
                    self._temperature_range = (diag.min_temperature, diag.max_temperature)
                self._check(state, diag, self.control.dt or 0.0)
                cores = f", {threads.cpu_threads()} CPU thread(s)" if wp.get_device(m.device).is_cpu else ""
                self.log(f"start: {m.n} particles, dim {m.dim}, device {m.device}, precision {m.numerics.precision}"
                         f"{cores}")
                self._output(state)
                self.last_output = state.time
                self.next_output = self.output_interval if self.output_interval else math.inf
            if self.progress:
                from tqdm import tqdm

                bar = tqdm(total=self.t_end, initial=state.time, unit="s", mininterval=1.0,
                           bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} s [{elapsed}<{remaining}{postfix}]")
                self._bar = bar
            if self.checkpoints is not None and threading.current_thread() is threading.main_thread():
                handler = self._stop_handler(bar)
                old_handlers = {sig: signal.signal(sig, handler) for sig in STOP_SIGNALS}
            wall0 = _time.perf_counter()
            steps0 = self.steps
            while state.time < self.t_end * (1 - 1e-12):
                dt = self.control.dt if self.control.dt is not None else solver.stable_dt(diag, self.control)
                dt = min(dt, self.t_end - state.time)
                if self.next_output < math.inf:
                    dt = min(dt, max(self.next_output - state.time, 1e-3 * dt))
                nxt = self._spare
                solver.step(state, nxt, dt)
                self._spare, state = state, nxt
                self.state = state
                self.steps += 1
                if m.numerics.reorder_interval and self.steps % m.numerics.reorder_interval == 0:
                    solver.reorder(state, self._spare)  # the fluid back into cell order, every array alike
                self.dt_range = [min(self.dt_range[0], dt), max(self.dt_range[1], dt)]
                diag = solver.diagnostics(state)
                self._check(state, diag, dt)
                for monitor in self.monitors:
                    monitor(self, state, diag)
                if self.output_due(state):
                    self._output(state)
                    self.last_output = state.time
                    self.next_output += self.output_interval
                for task in self.background:
                    task.poll()
                if bar is not None:
                    bar.update(dt)
                    if self.steps % 20 == 0:
                        notes = self._notes()
                        bar.set_postfix_str(f"{(self.steps - steps0) / (_time.perf_counter() - wall0):.0f} steps/s, "
                                            f"removed {diag.removed}" + (f", {notes}" if notes else ""))
                if self.stop_requested:
                    self._stop(bar)
                if self.checkpoints is not None and self.checkpoints.due():
                    self._checkpoint_now()
            if self.output_interval and state.time > self.last_output * (1 + 1e-9):
                self._output(state)
                self.last_output = state.time  # a stop while waiting below must not repeat it on resume
            stepped = _time.perf_counter() - wall0
            while not all([task.wait(0.5) for task in self.background]):
                if self.stop_requested:
                    self._stop(bar)
                if bar is not None:
                    bar.set_postfix_str(f"stepping done, waiting: {self._notes()}")
            wall = _time.perf_counter() - wall0
        except SimulationError as err:
            self.log(f"stopped: {err}")
            self._cancel_background()
            raise
        except BaseException:  # Ctrl-C included: no worker is left running
            self._cancel_background()
            raise
        finally:
            for sig, old in old_handlers.items():
                signal.signal(sig, old)
            if bar is not None:
                bar.close()
                self._bar = None
        waited = f" (the last {wall - stepped:.2f} s waiting for background work)" if self.background else ""
        dt_min, dt_max = self.dt_range
        self.log(f"done: {self.steps} steps to t = {state.time:.6g} s in {wall:.2f} s wall{waited}, "
                 f"dt in [{dt_min:.3g}, {dt_max:.3g}] s, {diag.removed} particles removed")
        return RunResult(state, self.steps, state.time, self._wall_before + wall, dt_min, dt_max, diag,
                         solver=solver, warnings=self.warnings)

    def _stop(self, bar):
        where = f"t = {self.state.time:.6g} s, step {self.steps}"
        path = None
        if self.checkpoints is not None:
            self._checkpoint_now()
            path = self.checkpoints.path
        how = f" ({self.stop_signal})" if self.stop_signal else ""
        if self.writer is not None:
            self.writer.log.error(f"interrupted{how} at {where}" + (f"; checkpoint {path}" if path else ""))
        raise RunInterrupted(f"interrupted{how} at {where}", path, self.stop_signal)
