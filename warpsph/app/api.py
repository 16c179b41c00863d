"""Python API of the app layer: a case by name, built into a Scene or run with its outputs."""

from __future__ import annotations

from warpsph.output import OutputWriter
from warpsph.scene import make_params
from warpsph.simulation import Simulation

from .registry import get_case


def build_case(name: str, device: str | None = None, **params):
    """The Scene of case ``name`` with keyword parameters in SI units (unknown keys, and values of the wrong type,
    such as the string "8" for an integer field, raise ValueError naming the key)."""
    mod = get_case(name)
    return mod.build(make_params(mod.Params, params, parse_text=False), device)


def run_case(name: str, device: str | None = None, out: str | None = None, **params):
    """Build and run a case; with ``out`` a folder, write its outputs there. Returns (RunResult, Scene)."""
    scene = build_case(name, device, **params)
    writer = OutputWriter(out, {"case": name, "params": scene.params}) if out else None
    sim = Simulation.from_scene(scene, writer)
    try:
        result = sim.run()
        result.outputs = scene.finish(result, writer) if scene.finish else {}
    finally:
        if writer is not None:
            writer.close()
    return result, scene
