"""Helpers shared by several cases (so that no case imports another): strips of particles, plane Poiseuille flow
(body force, analytic profile, errors), observed convergence rates, and the verdict entries of a run's summary.

Verdicts: every case's ``finish`` puts a ``plausibility`` block into its summary (``summary["plausibility"] =
{name: entry}``), built with :func:`check`, :func:`relative`, :func:`at_most` or :func:`not_compared`. An entry
says what is compared (``what``), the numbers (``measured``, ``reference``), the tolerance in words and the
verdict: ``ok``, ``suspect`` (outside the tolerance) or ``n/a`` (nothing to compare with for these parameters,
the note says why). ``warpsph run`` prints the block as a table (warpsph.scene.format_summary) and
``warpsph sweep`` counts the verdicts (docs/outputs.md)."""

from __future__ import annotations

import math

import numpy as np

from warpsph.model import FLUID


def strip(x_centres: np.ndarray, dx: float, rows: int) -> np.ndarray:
    """Positions of a 2D strip: the given x centres repeated over ``rows`` rows spaced dx."""
    y = (np.arange(rows) + 0.5) * dx
    X, Y = np.meshgrid(x_centres, y, indexing="ij")
    return np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)


def poiseuille_body_force(nu: float, max_velocity: float, height: float) -> float:
    """Body force per unit mass F [m/s^2] whose steady plane Poiseuille profile peaks at max_velocity."""
    return 8.0 * nu * max_velocity / height**2


def poiseuille_velocity(y, flow):
    """u(y) = F / (2 nu) y (H - y) for walls at y = 0 and y = H; ``flow`` has body_force, nu and height."""
    return flow.body_force / (2 * flow.nu) * y * (flow.height - y)


def poiseuille_errors(model, state, flow) -> dict:
    """u_x of the fluid particles against the analytic profile (``flow``: body_force, nu, height, max_velocity):
    relative L2 and max errors, the least-squares factor u ~ scale * u_analytic and the L2 error left after it,
    and the profile (y, u_sph, u_analytic) sorted by y."""
    fluid = model.kind.numpy() == FLUID
    x = state.x.numpy().astype(np.float64)[fluid]
    u = state.v.numpy().astype(np.float64)[fluid, 0]
    u_ref = poiseuille_velocity(x[:, 1], flow)
    order = np.argsort(x[:, 1])
    scale = float(np.dot(u, u_ref) / np.dot(u_ref, u_ref))  # least-squares u ~ scale * u_ref
    return {
        "velocity_l2_rel": float(np.sqrt(np.mean((u - u_ref) ** 2) / np.mean(u_ref**2))),
        "velocity_max_rel": float(np.abs(u - u_ref).max() / flow.max_velocity),
        "velocity_best_scale": scale,
        "velocity_shape_l2_rel": float(np.sqrt(np.mean((u - scale * u_ref) ** 2) / np.mean(u_ref**2))),
        "profile": (x[order, 1], u[order], u_ref[order]),
    }


def add_rates(rows, key):
    """Observed order log(e1/e2)/log(dx1/dx2) between consecutive levels, stored on the finer level."""
    for a, b in zip(rows, rows[1:]):
        b["errors"][f"{key}_rate"] = float(np.log(a["errors"][key] / b["errors"][key]) / np.log(a["dx"] / b["dx"]))


# ----------------------------------------------------------------------------------------------------------
# verdicts of a run's summary (the "plausibility" block)
# ----------------------------------------------------------------------------------------------------------
VERDICTS = ("ok", "suspect", "n/a")


def check(measured, reference, tolerance: str, ok: bool, what: str, note: str = "") -> dict:
    """A verdict entry: what is compared, the numbers, the tolerance in words and the verdict (ok / suspect)."""
    entry = {"what": what, "measured": measured, "reference": reference, "tolerance": tolerance,
             "verdict": "ok" if ok else "suspect"}
    if note:
        entry["note"] = note
    return entry


def relative(measured: float, reference: float, tol: float, what: str, note: str = "") -> dict:
    """ok when |measured / reference - 1| <= tol."""
    dev = measured / reference - 1 if reference else math.inf
    entry = check(measured, reference, f"|measured / reference - 1| <= {tol:g}", abs(dev) <= tol, what, note)
    entry["deviation"] = dev
    return entry


def at_most(measured: float, bound: float, what: str, note: str = "", label: str = "") -> dict:
    """ok when measured <= bound (label: the bound in words, default its value)."""
    return check(measured, bound, f"measured <= {label or f'{bound:.4g}'}", measured <= bound, what, note)


def not_compared(what: str, why: str, tolerance: str = "") -> dict:
    """An entry with verdict n/a: the quantity has no reference for these parameters (``why``)."""
    return {"what": what, "measured": None, "reference": None, "tolerance": tolerance or "-", "verdict": "n/a",
            "note": why}


def verdict_counts(checks: dict) -> dict:
    """{"ok": n, "suspect": n, "n/a": n} of a plausibility block."""
    return {v: sum(c.get("verdict") == v for c in checks.values()) for v in VERDICTS}
