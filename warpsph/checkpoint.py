"""Checkpoints: everything a run needs to continue, in one ``.npz`` (no pickle), written atomically.

A checkpoint holds the particle State (every array, in its own dtype: float32 or float64 bit for bit), the
Solver's persistent device arrays (the pressure buffers, wall extrapolation, wall forces, heat correction and
contact-model state), the run loop's counters (time, step count, next output time, dt range, warnings), the
output writer's series, and the ``state_dict()`` of every object the scene lists in ``Scene.checkpointed``
(e.g. the droplet case's Recorder: its frames, FE results and the FE warm start). The adaptive time step has
no memory beyond the state (it is recomputed from the state's reductions), and the engine draws no random
numbers while stepping, so these suffice for a resumed run to repeat the uninterrupted one exactly.

Nested Python data (dicts, lists, tuples of numbers, strings and numpy arrays) is stored by ``pack``: a JSON
skeleton with the arrays beside it, so loading never runs pickle. The file is written to a temporary name,
flushed and fsynced, then renamed over the previous checkpoint (``os.replace``), so a crash or SIGKILL at any
moment leaves either the old or the new checkpoint, never a torn one.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import pathlib
import time
import zipfile

import numpy as np

FORMAT_VERSION = 2  # 2: the particle layout fingerprint in meta (session 16: particles built in cell order)
FILE_NAME = "checkpoint.npz"


def pack(tree, arrays: dict, prefix: str):
    """A JSON-able skeleton of ``tree``; its numpy arrays and numpy scalars go into ``arrays`` under keys starting
    with ``prefix``. Containers are tagged (d: dict with string keys, l: list, t: tuple), arrays are {"a": key},
    plain values {"v": value} (floats round-trip exactly through JSON's repr)."""
    if isinstance(tree, dict):
        if not all(isinstance(k, str) for k in tree):
            raise TypeError(f"checkpoint: dict keys must be strings at {prefix}")
        return {"d": {k: pack(v, arrays, f"{prefix}/{k}") for k, v in tree.items()}}
    if isinstance(tree, (list, tuple)):
        items = [pack(v, arrays, f"{prefix}/{i}") for i, v in enumerate(tree)]
        return {"t" if isinstance(tree, tuple) else "l": items}
    if isinstance(tree, (np.ndarray, np.generic)):
        key = f"{prefix}#{len(arrays)}"
        arrays[key] = np.asarray(tree)
        return {"a": key, "scalar": isinstance(tree, np.generic)}
    if tree is None or isinstance(tree, (bool, int, float, str)):
        return {"v": tree}
    raise TypeError(f"checkpoint: cannot store {type(tree).__name__} at {prefix}")


def unpack(skeleton, arrays):
    if "d" in skeleton:
        return {k: unpack(v, arrays) for k, v in skeleton["d"].items()}
    if "l" in skeleton:
        return [unpack(v, arrays) for v in skeleton["l"]]
    if "t" in skeleton:
        return tuple(unpack(v, arrays) for v in skeleton["t"])
    if "a" in skeleton:
        value = np.array(arrays[skeleton["a"]])
        return value[()] if skeleton["scalar"] else value
    return skeleton["v"]


def write_atomic(path: pathlib.Path, arrays: dict) -> int:
    """Write ``arrays`` as an uncompressed npz to ``path`` via a temporary file, fsync, rename; the size in bytes."""
    path = pathlib.Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        np.savez(f, **arrays)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    try:  # the rename itself survives a power cut only once the folder is synced
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:
        pass
    return path.stat().st_size


def read(path: pathlib.Path) -> tuple[dict, dict]:
    """(meta, arrays) of a checkpoint; ValueError naming the file if it is missing or not a warpsph checkpoint."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(f"no checkpoint at {path}")
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
        meta = json.loads(str(arrays.pop("meta")))
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):  # a torn or foreign file
        raise ValueError(f"{path} is not a readable warpsph checkpoint (not an npz archive with warpsph's meta "
                         "record: torn, or another program's file)") from None
    if meta.get("format") != FORMAT_VERSION:
        raise ValueError(f"{path}: checkpoint format {meta.get('format')!r}, this warpsph reads {FORMAT_VERSION} (a "
                         "checkpoint of an earlier warpsph: run the case again)")
    return meta, arrays


def encode_meta(meta: dict) -> np.ndarray:
    return np.array(json.dumps(meta))


class Schedule:
    """When to write checkpoints: every ``every_s`` seconds of wall-clock time (0: only when the run is stopped
    with Ctrl-C), to ``path``."""

    def __init__(self, path, every_s: float = 300.0):
        if not (isinstance(every_s, (int, float)) and math.isfinite(every_s) and every_s >= 0):
            raise ValueError(f"--checkpoint-every must be a number of seconds >= 0 (0: only at Ctrl-C), got "
                             f"{every_s!r}")
        self.path = pathlib.Path(path)
        self.every_s = float(every_s)
        self._last = time.perf_counter()
        self.written = 0
        self.last_size = 0
        self.last_write_s = 0.0

    def due(self) -> bool:
        return self.every_s > 0 and time.perf_counter() - self._last >= self.every_s

    def wrote(self, size: int, seconds: float):
        self._last = time.perf_counter()
        self.written += 1
        self.last_size, self.last_write_s = size, seconds


def layout_fingerprint(particles) -> str:
    """A hash of a scene's particles as built (positions and kinds, in their order): a checkpoint's arrays fit
    only the scene whose particles stand in the same slots."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(np.asarray(particles.positions, np.float64)).tobytes())
    h.update(np.ascontiguousarray(np.asarray(particles.kind, np.int32)).tobytes())
    return h.hexdigest()[:32]
