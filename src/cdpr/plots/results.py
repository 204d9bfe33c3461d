"""Figures of results: path, tracking error, tensions, cable shapes.

Every function writes files atomically and returns their paths. What to draw comes from the
results themselves (plant style and robot in their metadata), never from a plant's name.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .spatial import plot_orientation_errors, plot_paths_3d
from .style import (
    cable_key,
    colors,
    exaggerate,
    figure,
    log_scale,
    plant_style,
    sag_below_chord,
    save,
    styled,
    view_limits,
    visible_exaggeration,
)

ERROR_LOG_RATIO = 5.0
"""Tracking errors go on a log axis when one run's largest is this many times another's [-]:
on a linear axis the smaller would lie flat on zero."""
LIMIT_REACH = 0.5
"""A tension limit further from the tensions drawn than this share of their span stays off
the axis (the key names it) [-]."""
COMMANDED = {"lw": 2.2, "alpha": 0.5, "ls": "-", "solid_capstyle": "butt"}
"""Commanded tensions: wide and pale, so that the actual ones stay visible on top of them."""
ACTUAL = {"lw": 0.9, "ls": (0, (4, 1.5))}
"""Actual tensions at the EE: thin and dashed [pt]."""
LIMIT = {"color": "k", "lw": 0.8, "ls": "-"}
BEYOND = "0.88"
"""Grey of the band beyond a tension limit."""


def plot_paths(results: Mapping, ax) -> None:
    """Desired and actual EE paths on one axis (the desired path on top), and the waypoints
    of a waypoint path."""
    first = next(iter(results.values()))
    ax.plot(first.reference[:, 0], first.reference[:, 1], "k--", lw=1, label="desired", zorder=3)
    points = first.waypoints
    if len(points):
        ax.plot(points[:, 0], points[:, 1], "ko", ms=4, mfc="none", label="waypoints", zorder=3)
    for name, r in results.items():
        ax.plot(r.pose[:, 0], r.pose[:, 1], lw=1.2, **plant_style(r, _own(name, r)))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("y [m]")
    ax.set_ylabel("z [m]")
    ax.legend(loc="best", fontsize=8)


def plot_errors(results: Mapping, ax) -> None:
    """Tracking error norm versus time [mm]; on a log axis when the runs' largest errors
    differ by more than ``ERROR_LOG_RATIO``, from a decade below the smallest run's median."""
    for name, r in results.items():
        ax.plot(r.t, 1e3 * r.tracking_error, lw=1.2, **plant_style(r, _own(name, r)))
    errors = [1e3 * r.tracking_error[r.tracking_error > 0] for r in results.values()]
    peaks = [e.max() for e in errors if e.size]
    if len(peaks) > 1 and max(peaks) > ERROR_LOG_RATIO * min(peaks):
        log_scale(ax, "y")
        typical = min(np.median(e) for e in errors if e.size)
        ax.set_ylim(bottom=10.0 ** np.floor(np.log10(typical / 10)))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tracking error |p* − p| [mm]")
    ax.legend(loc="best", fontsize=8)


def reports_end_tensions(result) -> bool:
    """Whether the plant's end tensions differ from the commanded ones (elastic cables)."""
    return not np.array_equal(result.tensions_end, result.tensions_commanded)


def sags(result) -> bool:
    """Whether the recorded cable shapes leave their chords (cables with mass)."""
    if not len(result.shape_time):
        return False
    return bool(np.abs(exaggerate(result.shapes[0], 0.0) - result.shapes[0]).max() > 1e-9)


def plot_tensions(result, ax, actual: bool = True, around=None) -> list[float]:
    """Commanded (``COMMANDED``) and actual end (``ACTUAL``) tensions per cable versus time;
    the y axis spans the tensions drawn (or those ``around`` [N], to share it between
    panels) with a margin and takes in the limits near them (a line, and grey beyond it).
    Returns the limits left off the axis; the key is the figure's (``cable_key``,
    ``tension_styles``)."""
    palette = colors(result.tensions_commanded.shape[1])
    for i, color in enumerate(palette):
        ax.plot(result.t, result.tensions_commanded[:, i], color=color, **COMMANDED)
        if actual and reports_end_tensions(result):
            ax.plot(result.t, result.tensions_end[:, i], color=color, **ACTUAL)
    if around is None:
        around = drawn_tensions(result, actual)
    off = tension_axis(ax, around, result.limits)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tension [N]")
    return off


def drawn_tensions(result, actual: bool = True) -> np.ndarray:
    """The tensions ``plot_tensions`` draws of ``result`` [N], flattened."""
    drawn = [result.tensions_commanded.ravel()]
    if actual and reports_end_tensions(result):
        drawn.append(result.tensions_end.ravel())
    return np.concatenate(drawn)


def tension_axis(ax, tensions: np.ndarray, limits: Sequence[float]) -> list[float]:
    """y limits around ``tensions`` [N] with a 6 % margin, taking in each of ``limits`` [N]
    within ``LIMIT_REACH`` of their span, drawn as a line with grey beyond it; the limits
    left off."""
    low, high = float(np.nanmin(tensions)), float(np.nanmax(tensions))
    span = max(high - low, 1e-3 * max(abs(high), 1.0))
    near = [f for f in limits if low - LIMIT_REACH * span <= f <= high + LIMIT_REACH * span]
    bottom, top = min([low, *near]), max([high, *near])
    pad = 0.06 * (top - bottom)
    bottom, top = bottom - pad, top + pad
    for f in near:
        ax.axhline(f, **LIMIT)
        below = f <= low
        ax.axhspan(bottom if below else f, f if below else top, color=BEYOND, lw=0, zorder=0)
    ax.set_ylim(bottom, top)
    return [f for f in limits if f not in near]


def tension_styles(actual: bool, off: Sequence[float] = ()) -> list:
    """Key entries of the tension figures' styles: commanded, actual (if drawn), the
    limits, and the limits left off the axis (``plot_tensions``)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Line2D([], [], color="0.3", **COMMANDED, label="commanded")]
    if actual:
        handles.append(Line2D([], [], color="0.3", **ACTUAL, label="actual, at the EE"))
    handles.append(Patch(facecolor=BEYOND, edgecolor="k", lw=0.8, label="beyond the limits"))
    if off:
        where = ", ".join(f"{f:g} N" for f in sorted(off))
        handles.append(Line2D([], [], ls="none", label=f"off the axis: limit {where}"))
    return handles


def plot_result(
    result,
    out_dir: str | Path,
    formats: Sequence[str] = ("png",),
    prefix: str = "",
    exaggeration: float | None = None,
) -> list[Path]:
    """The standard figures of one run: path, tracking error, tensions (and cable shapes,
    their sag ×``exaggeration`` in the frame row, by default enough to see it, when the
    cables sag)."""
    return plot_comparison(
        {"": result}, out_dir, formats, prefix or f"{result.plant}-", exaggeration
    )


def plot_comparison(
    results: Mapping,
    out_dir: str | Path,
    formats: Sequence[str] = ("png",),
    prefix: str = "comparison-",
    exaggeration: float | None = None,
) -> list[Path]:
    """Path, tracking-error and tension figures for runs of the same scenario, and the
    cable shapes of the first run whose cables sag (``plot_cable_shapes``)."""
    out_dir = Path(out_dir)
    first = next(iter(results.values()))
    name = first.name
    files: list[Path] = []
    spatial = first.layout.dimension == 3
    largest = max(1e3 * r.max_tracking_error for r in results.values())
    path_title = f"{name}: end-effector path\n(errors up to {largest:.3g} mm: see the error figure)"
    with styled():
        if spatial:
            fig = figure(figsize=(11, 4.2))
            plot_paths_3d(results, fig, _own)
            fig.suptitle(path_title.replace("\n", " "), fontsize=9)
            fig.tight_layout(rect=(0, 0.08, 1, 1))
        else:
            fig = figure(figsize=(5, 4))
            ax = fig.subplots()
            plot_paths(results, ax)
            ax.set_title(path_title, fontsize=9)
        files += save(fig, out_dir / f"{prefix}path", formats)

        fig = figure(figsize=(6, 5.6 if spatial else 3.2))
        axes = fig.subplots(2 if spatial else 1, 1, squeeze=False)[:, 0]
        plot_errors(results, axes[0])
        axes[0].set_title(f"{name}: tracking error")
        if spatial:
            plot_orientation_errors(results, axes[1], _own)
            fig.tight_layout()
        files += save(fig, out_dir / f"{prefix}error", formats)

        key_height, height = 0.5, 3.0 * len(results) + 0.5  # [in]: the cable key, the figure
        fig = figure(figsize=(6.5, height))
        axes = fig.subplots(len(results), 1, squeeze=False)
        off = set()
        around = np.concatenate([drawn_tensions(r) for r in results.values()])
        for ax, (key, r) in zip(axes[:, 0], results.items(), strict=True):
            off.update(plot_tensions(r, ax, around=around))
            ax.set_title(f"{name}: cable tensions, {plant_style(r, _own(key, r))['label']}")
        actual = any(reports_end_tensions(r) for r in results.values())
        fig.tight_layout(rect=(0, 0.9 * key_height / height, 1, 1))
        cable_key(fig, first.anchors, styles=tension_styles(actual, sorted(off)))
        files += save(fig, out_dir / f"{prefix}tensions", formats)

    sagging = [r for r in results.values() if sags(r)]
    if sagging:
        files += plot_cable_shapes(sagging[0], out_dir, formats, prefix, exaggeration=exaggeration)
    return files


def draw_shapes(result, frames, sags, label: str = "", exaggeration: float | None = None) -> None:
    """Cable shapes of ``result`` at a few instants: in ``frames`` (one axes per instant) the
    frame, anchors and cables, their sag ×``exaggeration`` (default: ``visible_exaggeration``,
    1 when the sag shows true to scale); in ``sags`` (same instants) each cable's distance
    below its chord [mm] along the cable, anchor (0) to EE (1)."""
    picks = np.unique(np.linspace(0, len(result.shape_time) - 1, len(frames)).round().astype(int))
    anchors = result.anchors
    if exaggeration is None:
        exaggeration = visible_exaggeration(result.shapes[picks], anchors)
    palette = colors(len(anchors))
    sigma = np.linspace(0.0, 1.0, result.shapes.shape[2])
    sagged = {k: 1e3 * sag_below_chord(result.shapes[k]) for k in picks}
    low = min(0.0, min(v.min() for v in sagged.values()))
    high = 1.05 * max(max(v.max() for v in sagged.values()), 1e-3)
    for top, bottom, k in zip(frames, sags, picks, strict=False):
        shapes = result.shapes[k]
        for i, shape in enumerate(exaggerate(shapes, exaggeration)):
            top.plot(shape[:, 0], shape[:, 1], lw=1.0, color=palette[i])
        ends = shapes[:, -1, :]
        top.fill(ends[:, 0], ends[:, 1], color="0.3", alpha=0.6)
        top.plot(anchors[:, 0], anchors[:, 1], "ks", ms=3)
        view_limits(top, anchors)
        scaled = f"sag ×{exaggeration:g}" if exaggeration != 1 else "true to scale"
        top.set_title(f"{label}t = {result.shape_time[k]:.2f} s", fontsize=8)
        top.set_xlabel(f"y [m]; {scaled}", fontsize=7)
        for i, sag in enumerate(sagged[k]):
            bottom.plot(sigma, sag, lw=1.0, color=palette[i])
        bottom.set_ylim(low, high)
        bottom.set_xlabel("along the cable, anchor → EE [-]", fontsize=7)
    frames[0].set_ylabel("z [m]")
    sags[0].set_ylabel("sag below the chord [mm]")


def plot_cable_shapes(
    result,
    out_dir: str | Path,
    formats: Sequence[str] = ("png",),
    prefix: str = "",
    instants: int = 4,
    exaggeration: float | None = None,
) -> list[Path]:
    """Cable shapes at a few instants, their sag ×``exaggeration`` (default: enough to see
    it), and each cable's sag below its chord (a spatial robot's: ``spatial_cable_shapes``)."""
    if result.shapes.shape[-1] == 3:
        from .spatial import plot_spatial_cable_shapes

        return plot_spatial_cable_shapes(result, out_dir, formats, prefix, exaggeration)
    with styled():
        fig = figure(figsize=(3.2 * instants, 4.4))
        axes = fig.subplots(2, instants, squeeze=False, height_ratios=(0.8, 1))
        draw_shapes(result, list(axes[0]), list(axes[1]), exaggeration=exaggeration)
        fig.suptitle(f"{result.name}: cable shapes, {result.plant_style.get('label')}", fontsize=9)
        fig.tight_layout(rect=(0, 0.06, 1, 1))
        cable_key(fig, result.anchors)
        return save(fig, Path(out_dir) / f"{prefix}shapes", formats)


def _own(name: str, result) -> str:
    """A comparison's own label for a run, or '' to use the plant's."""
    return "" if name in ("", result.plant) else name
