"""Substrate solves beside the particle stepping (issue 9 item 5).

``FEWorker`` takes FE jobs (nodal forces [N] and temperature rise [K] on the substrate's nodes, as
``Coupling.nodal_loads`` gives them) and solves them in submission order with the substrate's own
``load_vector`` / ``solve`` (warm-started CG) / ``nodal_stress``, the steps of ``Coupling.solve``, so the
results are those of the synchronous path, number for number; the worker does the load vector and the solve,
the caller the stress recovery and the job's VTU when the displacement comes back. Modes:

* ``"process"``: a worker process forked from this one holds a copy of the assembled substrate (stiffness
  matrix, AMG hierarchy) and solves while the caller keeps stepping the particles. A fork rather than a
  thread: it shares no interpreter (no GIL hand-offs with the stepping loop's Python between Warp launches)
  and can be ended at once, whatever it is doing; a thread measured no better (on the shared 2-core CPU of
  this work neither overlapped a single solve measurably in a microbenchmark; the full run gained 9-12 % with
  the fork: docs/performance.md). Displacements come back through a pipe; the caller collects them with ``poll``
  (non-blocking, every step) or ``wait``. A job may name a VTU path; the caller writes the substrate fields there
  when the job's result comes in.
* ``"off"``: every job is solved in ``submit``, in the caller (the reference for the tests).

Errors in the worker (a CG that does not converge, a worker killed from outside) are raised in the caller as
``FEWorkerError`` (a ``SimulationError``: the run stops, outputs so far stay) naming the job and carrying the
worker's traceback. ``cancel`` ends the worker (SIGKILL); the worker ignores SIGINT and SIGTERM (Ctrl-C or `timeout` reach the
caller too, which stops after its step and cancels it) and is killed by the kernel if the caller dies (Linux PR_SET_PDEATHSIG),
so no run leaves an orphan solving on.
"""

from __future__ import annotations

import collections
import multiprocessing
import os
import signal
import time
import traceback
from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import threads
from .coupling import CouplingResult
from .simulation import SimulationError

MODES = ("process", "off")


class FEWorkerError(SimulationError):
    """An FE job failed in the worker (or the worker died); the message names the job and the cause."""


@dataclass
class Job:
    seq: int
    time: float
    tag: object  # the caller's label, returned with the result
    forces: np.ndarray
    rise: np.ndarray | None
    vtu_path: str | None = None


def _displacement(substrate, job: Job):
    """The worker's share of Coupling.solve after nodal_loads: the load vector and the warm-started solve."""
    f = substrate.load_vector(forces=job.forces, temperature_rise=job.rise)
    return substrate.solve(f)


def _finish(substrate, job: Job, u: np.ndarray, info) -> CouplingResult:
    """The caller's share: nodal stress recovery and the job's VTU. In the caller, not the worker: the worker's
    queue of solves is the run's critical path on a 2-core CPU, while the particle stepping has time to spare
    (docs/performance.md)."""
    t0 = time.perf_counter()
    stress = substrate.nodal_stress(u, job.rise)
    result = CouplingResult(job.time, u, stress, np.zeros(len(u)) if job.rise is None else job.rise, job.forces,
                            info.iterations, info.relative_residual, info.seconds, time.perf_counter() - t0)
    if job.vtu_path is not None:
        from solid import write_fields

        write_fields(job.vtu_path, substrate.mesh, result.displacement, result.temperature_rise, result.stress)
    return result


def _die_with_parent(parent: int):
    """Linux: the kernel sends SIGKILL to this process when the parent exits, however it exits."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def _worker_main(substrate, jobs, results, parent: int, callers_ends):
    """Solve the jobs as they come. A reader thread takes them off the pipe at once, so a caller's send never
    waits for the solve in progress."""
    import queue
    import threading

    # Ctrl-C and SIGTERM reach the whole process group (a terminal, `timeout`, a batch system): the parent stops
    # after its step and writes a checkpoint, so the worker ignores both; it is ended by the parent (cancel:
    # SIGKILL) or dies with it (PR_SET_PDEATHSIG)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _die_with_parent(parent)
    for conn in callers_ends:  # inherited through the fork: only the caller may hold them
        conn.close()
    inbox: queue.Queue = queue.Queue()

    def read():
        while True:
            try:
                job = jobs.recv()
            except (EOFError, OSError):
                job = None
            inbox.put(job)
            if job is None:
                return

    threading.Thread(target=read, daemon=True).start()
    while (job := inbox.get()) is not None:
        try:
            message = ("ok", job.seq, _displacement(substrate, job))
        except Exception as err:  # reported to the caller, which raises it
            message = ("error", job.seq, f"{type(err).__name__}: {err}\n{traceback.format_exc()}")
        try:
            results.send(message)
        except (BrokenPipeError, OSError):
            return


class FEWorker:
    """Solves FE jobs in order, in a forked worker process (``mode="process"``) or in the caller (``"off"``).

    on_result(tag, CouplingResult) is called in the caller's thread, in submission order, from ``submit``
    (mode off), ``poll`` or ``wait``. expected: how many jobs the run will submit, if known (progress note).
    """

    def __init__(self, substrate, on_result: Callable, mode: str = "process", expected: int | None = None):
        if mode not in MODES:
            raise ValueError(f"fe_worker must be one of {', '.join(MODES)}, got {mode!r}")
        self.substrate, self.on_result, self.mode, self.expected = substrate, on_result, mode, expected
        self.pending: collections.deque[Job] = collections.deque()
        self.submitted = 0
        self.done = 0
        self.busy_s = 0.0  # worker seconds of the finished jobs (load vector + solve; mode off: + stress, VTU)
        self._sent_at: dict[int, float] = {}
        self._last_done = 0.0
        self._proc = None
        self._send = self._conn = None
        self._reserved = False

    # --- caller side ---------------------------------------------------------------------------------------
    def _start(self):
        threads.shutdown_pool()  # fork a single-threaded process
        threads.reserve_core()  # the worker's core: the particle passes run on one thread fewer (warpsph.threads)
        self._reserved = True
        ctx = multiprocessing.get_context("fork")
        job_read, job_write = ctx.Pipe(duplex=False)
        result_read, result_write = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=_worker_main, name="warpsph-fe-worker", daemon=True,
                                 args=(self.substrate, job_read, result_write, os.getpid(), (job_write, result_read)))
        self._proc.start()
        job_read.close()
        result_write.close()
        self._send, self._conn = job_write, result_read

    def submit(self, time_s: float, forces: np.ndarray, rise: np.ndarray | None, tag=None,
               vtu_path: str | None = None):
        job = Job(self.submitted, float(time_s), tag, np.asarray(forces, float),
                  None if rise is None else np.asarray(rise, float), None if vtu_path is None else str(vtu_path))
        self.submitted += 1
        if self.mode == "off":
            t0 = time.perf_counter()
            result = _finish(self.substrate, job, *_displacement(self.substrate, job))
            self.busy_s += time.perf_counter() - t0
            self.done += 1
            self.on_result(tag, result)
            return
        if self._proc is None:
            self._start()
        self.pending.append(job)
        self._sent_at[job.seq] = time.perf_counter()
        self._send.send(job)

    def _receive(self):
        try:
            status, seq, payload = self._conn.recv()
        except (EOFError, OSError):
            unfinished = len(self.pending)
            if self._proc is not None:
                self._proc.join(1.0)
            code = self._proc.exitcode if self._proc is not None else None
            self.cancel()
            raise FEWorkerError(f"the FE worker process ended (exit code {code}) with {unfinished} solve(s) "
                                "unfinished") from None
        job = self.pending.popleft()
        assert job.seq == seq, (job.seq, seq)
        if status == "error":
            self.cancel()
            raise FEWorkerError(f"FE solve {seq + 1} (t = {job.time:.6g} s) failed in the worker: {payload}")
        self.done += 1
        now = time.perf_counter()
        self.busy_s += now - max(self._sent_at.pop(seq), self._last_done)  # the worker started it at the later
        self._last_done = now
        self.on_result(job.tag, _finish(self.substrate, job, *payload))

    def poll(self):
        """Collect every finished job without blocking (raises the worker's errors)."""
        while self.pending and self._conn.poll():
            self._receive()

    def wait(self, timeout: float | None = None) -> bool:
        """Collect finished jobs, blocking up to ``timeout`` seconds (None: until all are done). True when
        nothing is left."""
        deadline = None if timeout is None else time.perf_counter() + timeout
        while self.pending:
            left = None if deadline is None else deadline - time.perf_counter()
            if left is not None and left <= 0:
                break
            if self._conn.poll(left):
                self._receive()
            elif not self._proc.is_alive():
                self._receive()  # raises: the worker died
        return not self.pending

    def note(self) -> str:
        """Progress-bar text: 'FE 3/7 solving, 1 queued, ~25 s' (or '' when idle)."""
        if not self.pending:
            return ""
        total = max(self.expected or 0, self.submitted)
        text = f"FE {self.done + 1}/{total} solving"
        if len(self.pending) > 1:
            text += f", {len(self.pending) - 1} queued"
        if self.done:
            text += f", ~{self.busy_s / self.done * len(self.pending):.0f} s"
        return text

    def cancel(self):
        """End the worker now; unfinished jobs are dropped."""
        proc, self._proc = self._proc, None
        self.pending.clear()
        if self._reserved:
            threads.release_core()
            self._reserved = False
        for conn in (self._send, self._conn):
            if conn is not None:
                conn.close()
        self._send = self._conn = None
        if proc is not None and proc.is_alive():
            proc.kill()  # it ignores SIGTERM (above)
            proc.join()

    def close(self):
        """Finish every job, then end the worker."""
        try:
            self.wait()
            if self._send is not None:
                self._send.send(None)
                self._proc.join(5.0)
        finally:
            self.cancel()
