"""Neighbour passes on several CPU cores (issue 11 item 3).

Warp runs a CPU launch on one thread, but the compiled kernel is called through ctypes, which releases the GIL:
k Python threads that each launch the same pass over a slice of the particles run it on k cores. A neighbour pass
(``kernels.passes.neighbour_pass``) writes only its own particle's outputs, so the slices together give the
result of one launch bit for bit, in float32 and float64 (``tests/test_threads.py``); a pass that scatter-adds
into its neighbours (the recorded wall force: CPU atomics are plain read-add-writes) is launched whole
(``serial=True``). CUDA launches are never split.

The thread count: ``set_cpu_threads(n)`` (the command line's ``--threads``), else the environment variable
``WARPSPH_CPU_THREADS``, else the cores this process may run on. While an FE worker process solves beside the particles (the
droplet case, ``warpsph.fe_worker``), the default leaves it one core (``reserve_core``).
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor, wait

import warp as wp

BLOCK = 64  # slots per block of the interleaved split (whole cache lines of every output per thread)
MIN_SLICE = 1024  # particles per thread below which a pass runs as one launch (a launch costs ~20-50 us)

_requested: int | None = None
_reserved = 0
_pool: ThreadPoolExecutor | None = None
_pool_size = 0
_loaded: set = set()  # (kernel, device) launched once: a first launch may compile or load its module


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS tells it)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def parse_count(text: str, what: str) -> int:
    """A thread count given as text (``what``: where it came from, for the message): a positive integer."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise ValueError(f"{what} must be a positive integer, got {text!r}")
    return n


def _from_environment() -> int | None:
    text = os.environ.get("WARPSPH_CPU_THREADS", "").strip()
    return parse_count(text, "WARPSPH_CPU_THREADS") if text else None


def check_cpu_threads(n) -> int:
    """n as a thread count (a positive int), or ValueError naming what is allowed."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"threads must be a positive integer, got {n!r}")
    return n


def set_cpu_threads(n: int | None):
    """Threads for the CPU neighbour passes from now on (None: WARPSPH_CPU_THREADS or the usable cores)."""
    global _requested
    _requested = None if n is None else check_cpu_threads(n)


def reserve_core():
    """One core fewer for the default thread count while the caller's worker process (an FE worker) runs; an
    explicit count (set_cpu_threads, WARPSPH_CPU_THREADS) is kept as given. Undo with release_core."""
    global _reserved
    _reserved += 1


def release_core():
    global _reserved
    _reserved = max(0, _reserved - 1)


def shutdown_pool():
    """End the pass threads (idle between launches; made again at the next split launch): before a fork, so
    that the child starts from a single-threaded process."""
    global _pool, _pool_size
    if _pool is not None:
        _pool.shutdown(wait=True)
    _pool, _pool_size = None, 0


def cpu_threads() -> int:
    """The threads a CPU neighbour pass is split over now."""
    if _requested is not None:
        return _requested
    env = _from_environment()
    if env is not None:
        return env
    return max(1, usable_cores() - _reserved)


def _executor(n: int) -> ThreadPoolExecutor:
    global _pool, _pool_size
    if _pool is None or _pool_size != n:
        if _pool is not None:
            _pool.shutdown(wait=True)
        _pool = ThreadPoolExecutor(max_workers=n, thread_name_prefix="warpsph-pass")
        _pool_size = n
    return _pool


def _slice(nb, first: int, stride: int):
    """A copy of the Neighbourhood struct ``nb`` whose pass handles the slot blocks first, first + stride, ..."""
    out = nb._cls()
    for name in nb._cls.vars:
        setattr(out, name, getattr(nb, name))
    out.first = int(first)
    out.stride = int(stride)
    out.block = BLOCK
    return out


def launch_pass(kernel, n: int, nb, params, args, device, serial: bool = False):
    """Launch neighbour pass ``kernel`` over particles 0..n-1 with inputs (nb, params, args): one launch on CUDA,
    with serial=True, below MIN_SLICE particles per thread or at a kernel's first launch; otherwise one launch per
    thread over interleaved blocks of BLOCK slots (thread k: blocks k, k + threads, ...), run concurrently."""
    device = wp.get_device(device)
    threads = 1 if (serial or device.is_cuda) else min(cpu_threads(), n // MIN_SLICE)
    key = (kernel, device.alias)
    if threads <= 1 or key not in _loaded:
        wp.launch(kernel, dim=n, inputs=[nb, params, args], device=device)
        _loaded.add(key)
        return
    rounds = -(-n // (BLOCK * threads))  # blocks per thread (the last ones may lie beyond n: those threads return)
    slices = [(_slice(nb, k, threads), rounds * BLOCK) for k in range(threads)]

    def run(piece):
        part, count = piece
        wp.launch(kernel, dim=count, inputs=[part, params, args], device=device)

    futures = [_executor(threads - 1).submit(run, piece) for piece in slices[1:]]
    try:
        run(slices[0])  # the calling thread takes the first slice
    finally:
        wait(futures)  # every slice finished (also when one failed) before anything is raised
    for future in futures:
        future.result()
