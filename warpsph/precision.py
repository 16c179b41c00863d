"""Floating-point precision and device selection.

The SPH kernels are written once in the package ``warpsph/kernels/`` against a scalar type ``REAL``; this module
loads that package once per precision as ``warpsph._kernels_<precision>``, giving two independent sets of Warp
modules (float32 and float64).
"""

from __future__ import annotations

import functools
import importlib.util
import pathlib
import sys

import warp as wp

PRECISIONS = {"float32": wp.float32, "float64": wp.float64}


def check_precision(precision: str) -> str:
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {sorted(PRECISIONS)}, got {precision!r}")
    return precision


@functools.cache
def load_kernels(precision: str = "float32"):
    """The kernels module compiled for ``precision`` ('float32' or 'float64')."""
    check_precision(precision)
    name = f"warpsph._kernels_{precision}"
    path = pathlib.Path(__file__).with_name("kernels") / "__init__.py"
    spec = importlib.util.spec_from_file_location(name, path, submodule_search_locations=[str(path.parent)])
    module = importlib.util.module_from_spec(spec)
    module.REAL = PRECISIONS[precision]
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def resolve_device(device: str | None = None, notice=print) -> str:
    """'cpu', 'cuda' or 'cuda:N'. None picks CUDA when present, else the CPU (with a one-line notice)."""
    wp.init()
    if device is None:
        if wp.is_cuda_available():
            return str(wp.get_device("cuda"))
        if notice is not None:
            notice("warpsph: no CUDA device found, running on the CPU")
        return "cpu"
    if not isinstance(device, str) or not (device == "cpu" or device == "cuda" or device.startswith("cuda:")):
        raise ValueError(f"device must be 'cpu', 'cuda' or 'cuda:N' (--device), got {device!r}")
    if device.startswith("cuda"):
        if not wp.is_cuda_available():
            raise ValueError(f"device {device!r} asked for, but no CUDA device is available (use --device cpu)")
        if ":" in device:
            index = device.split(":", 1)[1]
            if not index.isdigit() or int(index) >= wp.get_cuda_device_count():
                raise ValueError(
                    f"device {device!r} does not exist: {wp.get_cuda_device_count()} CUDA device(s) present"
                )
        return str(wp.get_device(device))
    return "cpu"
