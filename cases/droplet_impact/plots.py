"""PNG figures of the droplet impact case (the paper's Figs. 9-14), from a ``droplet_impact.Recorder``.

Every figure is written to a temporary name and renamed; the data behind them is in the case's CSV / NPZ files.
Conventions (issue 12 item 8): geometry at equal aspect, every axis labelled with its unit, constrained layout (no
clipped or overlapping labels), colour scales shared by the panels of a figure with round colourbar ticks.
"""

from __future__ import annotations

import pathlib

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: pathlib.Path):
    plt = _pyplot()
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    tmp.replace(path)


def figures():
    """(file name, function of the Recorder -> matplotlib Figure) of every figure ``plot_all`` writes."""
    return (("fig09_droplet_shape.png", droplet_shape), ("fig10_surface_temperature.png", surface_map),
            ("fig11_surface_von_mises.png", von_mises_maps), ("fig12_stress_depth.png", stress_depth),
            ("fig13_surface_temperature_time.png", temperature_profiles),
            ("fig14_stress_components.png", stress_components), ("time_series.png", time_series))


def plot_all(rec, folder) -> list[pathlib.Path]:
    folder = pathlib.Path(folder)
    out = []
    for name, fn in figures():
        fig = fn(rec)
        _save(fig, folder / name)
        out.append(folder / name)
    return out


def _panels(n, aspect=None):
    """n panels in a grid. ``aspect``: width / height of each panel's data at equal scale (a flat droplet cross
    section): two columns, each panel as tall as its data and its labels need, so that no blank band is left."""
    plt = _pyplot()
    cols, width = (min(n, 4), 3.2) if aspect is None or aspect < 2.0 else (min(n, 2), 5.6)
    height = 2.8
    if aspect is not None:  # the data at equal scale (less the y label's and the colourbar's share of the
        height = (width - 0.8 - 1.0 / cols) / aspect + 0.8  # width), plus the title and the x label
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False, layout="constrained")
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    return fig, axes.ravel()


def droplet_shape(rec):
    """Fig. 9: droplet cross-section (a slab |y| < dx through the centre in 3D) coloured by temperature."""
    p, up = rec.p, rec.up
    frames = rec.frames
    reach = 1.05 * max(max(float(np.abs(f["particles"][0][:, 0]).max()) for f in frames), p.diameter) * 1e3
    y_lo, y_hi = -0.05 * p.diameter * 1e3, 1.15 * p.diameter * 1e3  # the same axes in every panel
    fig, axes = _panels(len(frames), aspect=2 * reach / (y_hi - y_lo))
    # the colour range spans both temperatures whichever is hotter (a cold droplet on a warm substrate too)
    t_lo, t_hi = sorted((p.solid_temperature, p.fluid_temperature))
    if t_hi == t_lo:
        t_lo, t_hi = t_lo - 0.5, t_hi + 0.5
    for ax, f in zip(axes, frames):
        x, T = f["particles"]
        sel = np.abs(x[:, 1]) < p.dx if p.dim == 3 else np.ones(len(x), bool)
        sc = ax.scatter(x[sel, 0] * 1e3, x[sel, up] * 1e3, c=T[sel], s=6, cmap="coolwarm",
                        vmin=t_lo, vmax=t_hi)
        ax.axhline(0, color="0.5", lw=0.8)
        ax.set_xlim(-reach, reach)
        ax.set_ylim(y_lo, y_hi)
        ax.set_aspect("equal")
        ax.set_title(f"t/t_c = {f['t_over_tc']:.3g}", fontsize=9)
        ax.set_xlabel("x [mm]", fontsize=8)
        ax.set_ylabel(f"{'z' if p.dim == 3 else 'y'} [mm]", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.colorbar(sc, ax=list(axes), label="T [C]", shrink=0.8, ticks=_round_ticks(t_lo, t_hi))
    return fig


def _round_ticks(low, high, n=6):
    """Round tick values (1, 2, 2.5, 5 x 10^k steps) inside [low, high]."""
    from matplotlib.ticker import MaxNLocator

    ticks = MaxNLocator(nbins=n, steps=[1, 2, 2.5, 5, 10]).tick_values(low, high)
    return ticks[(ticks >= low - 1e-9 * abs(high - low)) & (ticks <= high + 1e-9 * abs(high - low))]


def _round_levels(low, high, n=20):
    """Contour levels spanning [low, high] (widened to round values) at a round step."""
    from matplotlib.ticker import MaxNLocator

    if not high > low:
        high = low + 1.0
    return MaxNLocator(nbins=n, steps=[1, 2, 2.5, 5, 10]).tick_values(low, high)


def _surface_xy(rec):
    pts = rec.mesh.nodes[rec.surface]
    return pts[:, 0] * 1e3, (pts[:, 1] * 1e3 if rec.p.dim == 3 else None)


def surface_map(rec):
    """Fig. 10: substrate surface temperature at the last output time."""
    plt = _pyplot()
    f = rec.frames[-1]
    x, y = _surface_xy(rec)
    fig, ax = plt.subplots(figsize=(5, 4), layout="constrained")
    if y is None:
        ax.plot(x, f["surface_temperature"])
        ax.set_ylabel("T [C]")
    else:
        T = f["surface_temperature"]
        levels = _round_levels(float(T.min()), float(T.max()))
        tc = ax.tricontourf(x, y, T, levels=levels, cmap="inferno")
        fig.colorbar(tc, ax=ax, label="T [C]", ticks=levels[::max(1, len(levels) // 6)])
        ax.set_aspect("equal")
        ax.set_ylabel("y [mm]")
    ax.set_xlabel("x [mm]")
    ax.set_title(f"surface temperature, t/t_c = {f['t_over_tc']:.3g}")
    return fig


def von_mises_maps(rec):
    """Fig. 11: surface von Mises stress at every output time."""
    from matplotlib.ticker import MaxNLocator

    frames = rec.frames
    x, y = _surface_xy(rec)
    vmax = max(float(f["surface_von_mises"].max()) for f in frames) / 1e6 or 1.0
    levels = _round_levels(0.0, vmax)  # one scale for every panel
    fig, axes = _panels(len(frames))
    for ax, f in zip(axes, frames):
        if y is None:
            ax.plot(x, f["surface_von_mises"] / 1e6)
            ax.set_ylim(0, levels[-1])
            ax.set_ylabel("surface von Mises [MPa]", fontsize=8)
        else:
            tc = ax.tricontourf(x, y, f["surface_von_mises"] / 1e6, levels=levels, cmap="viridis")
            ax.set_aspect("equal")
            ax.set_ylabel("y [mm]", fontsize=8)
        ax.set_xlabel("x [mm]", fontsize=8)
        ax.set_title(f"t/t_c = {f['t_over_tc']:.3g}", fontsize=9)
        ax.tick_params(labelsize=7)
        ax.xaxis.set_major_locator(MaxNLocator(nbins=4))  # small panels: no overlapping tick labels
    if y is not None:
        fig.colorbar(tc, ax=list(axes), label="von Mises [MPa]", shrink=0.8, ticks=levels[::max(1, len(levels) // 6)])
    return fig


def stress_depth(rec):
    """Fig. 12: stress against depth below the impact point (x = 0) at the last output time."""
    from solid import stress_fields

    plt = _pyplot()
    f = rec.frames[-1]
    depth = -rec.mesh.nodes[rec.depth_line, rec.up] * 1e6
    comps = stress_fields(f["depth_stress"])
    fig, ax = plt.subplots(figsize=(5, 4), layout="constrained")
    shear = "sigma_xy" if rec.p.dim == 2 else "sigma_xz"  # the lateral-vertical shear (y is up in 2D, z in 3D)
    # sigma_xx and sigma_yy coincide on the axis of an axisymmetric load: dashed over solid, both visible
    styles = {"sigma_yy": dict(linestyle="--", linewidth=2.0)}
    for key in ("von_mises", "sigma_xx", "sigma_yy", "sigma_zz", shear):
        ax.plot(comps[key] / 1e6, depth, label=key, **styles.get(key, {}))
    ax.invert_yaxis()
    ax.set_ylim(min(depth.max(), 60.0), 0)
    ax.set_xlabel("stress [MPa]")
    ax.set_ylabel("depth [um]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title(f"x = 0, t/t_c = {f['t_over_tc']:.3g}")
    return fig


def temperature_profiles(rec):
    """Fig. 13: surface temperature against distance from the impact axis, at every output time."""
    plt = _pyplot()
    pts = rec.mesh.nodes[rec.surface]
    r = np.linalg.norm(pts[:, : rec.p.dim - 1], axis=1) * 1e3
    order = np.argsort(r)
    fig, ax = plt.subplots(figsize=(5, 4), layout="constrained")
    rs = r[order]
    bins = np.linspace(0, r.max(), min(60, max(2, len(np.unique(np.round(rs, 9))))))
    idx = np.digitize(rs, bins)
    filled = [k for k in range(1, len(bins) + 1) if np.any(idx == k)]  # empty bins left out, not drawn as gaps
    for f in rec.frames:
        T = f["surface_temperature"][order]
        centre = [rs[idx == k].mean() for k in filled]
        ax.plot(centre, [T[idx == k].mean() for k in filled], label=f"t/t_c = {f['t_over_tc']:.3g}")
    ax.set_xlabel("r [mm]")
    ax.set_ylabel("surface T [C]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return fig


def stress_components(rec):
    """Fig. 14: stress components along the surface line through the impact point (y = 0) at the last time."""
    from matplotlib.ticker import MaxNLocator

    from solid import stress_fields

    plt = _pyplot()
    pts = rec.mesh.nodes[rec.surface]
    line = np.abs(pts[:, 1]) < 1e-12 if rec.p.dim == 3 else np.ones(len(pts), bool)
    order = np.argsort(pts[line, 0])
    f = rec.frames[-1]
    stress = rec.latest[0].stress[rec.surface][line][order]
    comps = stress_fields(stress)
    fig, ax = plt.subplots(figsize=(5, 4), layout="constrained")
    keys = ("sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy") + (("sigma_xz", "sigma_yz") if rec.p.dim == 3 else ())
    for key in keys + ("von_mises",):  # in 2D sigma_xz = sigma_yz = 0 (plane strain): not drawn
        ax.plot(pts[line, 0][order] * 1e3, comps[key] / 1e6, label=key)
    ax.set_xlabel("x [mm] (surface, y = 0)")
    ax.set_ylabel("stress [MPa]")
    ax.xaxis.set_major_locator(MaxNLocator(nbins=6))
    ax.legend(fontsize=7, loc="best", framealpha=0.8)
    ax.grid(alpha=0.3)
    ax.set_title(f"t/t_c = {f['t_over_tc']:.3g}")
    return fig


def time_series(rec):
    """Peak von Mises stress (output times and every other solve), peak surface temperature, and the footprint
    measures (wetted diameter every step of the impact phase and at the output times, wall-force footprint,
    outermost particle) against t / t_c."""
    from . import measures

    plt = _pyplot()
    p = rec.p
    t = [f["t_over_tc"] for f in rec.frames]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), layout="constrained")
    every = [s for s in rec.solves if s["kind"] == "every"]
    if every:
        axes[0].plot([s["time"] / p.contact_time for s in every], [s["peak_von_mises"] / 1e6 for s in every], ".",
                     color="0.6", ms=3, label="every N steps")
    axes[0].plot(t, [f["peak_von_mises"] / 1e6 for f in rec.frames], "o-", label="whole substrate")
    axes[0].plot(t, [f["peak_surface_von_mises"] / 1e6 for f in rec.frames], "s--", label="surface")
    axes[0].set_ylabel("peak von Mises [MPa]")
    axes[0].legend(fontsize=8)
    axes[1].plot(t, [f["peak_surface_temperature"] for f in rec.frames], "o-")
    axes[1].axhline(p.contact_temperature, color="k", ls=":", label="T_c two semi-infinite bodies")
    axes[1].set_ylabel("peak surface T [C]")
    axes[1].legend(fontsize=8)
    if rec.impact:
        impact = np.array(rec.impact)
        axes[2].plot(impact[:, 0] / p.contact_time, impact[:, 4] / p.diameter, "-", color="C0", lw=0.8)
    axes[2].plot(t, [f["wetted_diameter"] / p.diameter for f in rec.frames], "o", color="C0", label="wetted")
    axes[2].plot(t, [f["force_footprint_diameter"] / p.diameter for f in rec.frames], "s", color="C1", mfc="none",
                 label="wall-force footprint")
    axes[2].plot(t, [f["fringe"]["outermost_diameter_m"] / p.diameter for f in rec.frames], "^", color="C3",
                 mfc="none", label="outermost particle (fringe)")
    tt = np.linspace(0, max(t), 50)
    axes[2].plot(tt, measures.early_spread_factor(tt, p.dim), "k:", label=measures.early_spread_law(p.dim)[:16])
    axes[2].axhline(p.patch_width / p.diameter, color="0.5", lw=0.8, ls="--", label="patch width")
    axes[2].set_ylabel("diameter / D [-]")
    axes[2].legend(fontsize=7)
    for ax in axes:
        ax.set_xlabel("t / t_c [-]")
        ax.grid(alpha=0.3)
    return fig
