"""Figures of results: path, tracking error, tensions, cable shapes.

Every function writes files atomically and returns their paths. What to draw comes from the
results themselves (plant style and robot in their metadata), never from a plant's name.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .style import colors, exaggerate, figure, plant_style, sag_below_chord, save, styled


def plot_paths(results: Mapping, ax) -> None:
    """Desired and actual EE paths on one axis, and the waypoints of a waypoint path."""
    first = next(iter(results.values()))
    ax.plot(first.reference[:, 0], first.reference[:, 1], "k--", lw=1, label="desired")
    points = first.waypoints
    if len(points):
        ax.plot(points[:, 0], points[:, 1], "ko", ms=4, mfc="none", label="waypoints")
    for name, r in results.items():
        ax.plot(r.pose[:, 0], r.pose[:, 1], lw=1.2, **plant_style(r, _own(name, r)))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("y [m]")
    ax.set_ylabel("z [m]")
    ax.legend(loc="best", fontsize=8)


def plot_errors(results: Mapping, ax) -> None:
    """Tracking error norm versus time [mm]."""
    for name, r in results.items():
        ax.plot(r.t, 1e3 * r.tracking_error, lw=1.2, **plant_style(r, _own(name, r)))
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


def plot_tensions(result, ax, actual: bool = True) -> None:
    """Commanded (solid) and actual end (dotted) tensions per cable versus time, with the
    limits (dashed); the key is the figure's (``cable_key``)."""
    palette = colors(result.tensions_commanded.shape[1])
    for i, color in enumerate(palette):
        ax.plot(result.t, result.tensions_commanded[:, i], color=color, lw=1.0)
        if actual and reports_end_tensions(result):
            ax.plot(result.t, result.tensions_end[:, i], color=color, lw=0.8, ls=":")
    for limit in result.limits:
        ax.axhline(limit, color="k", lw=0.8, ls="--")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tension [N]")


def plot_result(
    result,
    out_dir: str | Path,
    formats: Sequence[str] = ("png",),
    prefix: str = "",
    exaggeration: float = 1.0,
) -> list[Path]:
    """The standard figures of one run: path, tracking error, tensions (and cable shapes,
    their sag ×``exaggeration`` in the true-scale row, when the cables sag)."""
    return plot_comparison(
        {"": result}, out_dir, formats, prefix or f"{result.plant}-", exaggeration
    )


def plot_comparison(
    results: Mapping,
    out_dir: str | Path,
    formats: Sequence[str] = ("png",),
    prefix: str = "comparison-",
    exaggeration: float = 1.0,
) -> list[Path]:
    """Path, tracking-error and tension figures for runs of the same scenario, and the
    cable shapes of the first run whose cables sag (``plot_cable_shapes``)."""
    out_dir = Path(out_dir)
    first = next(iter(results.values()))
    name = first.name
    files: list[Path] = []
    with styled():
        fig = figure(figsize=(5, 4))
        ax = fig.subplots()
        plot_paths(results, ax)
        largest = max(1e3 * r.max_tracking_error for r in results.values())
        ax.set_title(
            f"{name}: end-effector path\n(errors up to {largest:.3g} mm: see the error figure)",
            fontsize=9,
        )
        files += save(fig, out_dir / f"{prefix}path", formats)

        fig = figure(figsize=(6, 3.2))
        ax = fig.subplots()
        plot_errors(results, ax)
        ax.set_title(f"{name}: tracking error")
        files += save(fig, out_dir / f"{prefix}error", formats)

        key_height, height = 0.5, 3.0 * len(results) + 0.5  # [in]: the cable key, the figure
        fig = figure(figsize=(6.5, height))
        axes = fig.subplots(len(results), 1, squeeze=False)
        for ax, (key, r) in zip(axes[:, 0], results.items(), strict=True):
            plot_tensions(r, ax)
            ax.set_title(f"{name}: cable tensions, {plant_style(r, _own(key, r))['label']}")
        styles = [("-", "commanded"), ("--", "tension limits")]
        if any(reports_end_tensions(r) for r in results.values()):
            styles.insert(1, (":", "actual, at the EE"))
        fig.tight_layout(rect=(0, 0.9 * key_height / height, 1, 1))
        cable_key(fig, first.anchors, styles=styles)
        files += save(fig, out_dir / f"{prefix}tensions", formats)

    sagging = [r for r in results.values() if sags(r)]
    if sagging:
        files += plot_cable_shapes(sagging[0], out_dir, formats, prefix, exaggeration=exaggeration)
    return files


def draw_shapes(result, frames, sags, label: str = "", exaggeration: float = 1.0) -> None:
    """Cable shapes of ``result`` at a few instants: in ``frames`` (one axes per instant) the
    frame, anchors and cables true to scale (or their sag ×``exaggeration``); in ``sags``
    (same instants) each cable's distance below its chord [mm] along the cable, anchor (0)
    to EE (1)."""
    picks = np.unique(np.linspace(0, len(result.shape_time) - 1, len(frames)).round().astype(int))
    anchors = result.anchors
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
        top.set_aspect("equal", adjustable="datalim")
        scaled = f" (sag ×{exaggeration:g})" if exaggeration != 1 else ""
        top.set_title(f"{label}t = {result.shape_time[k]:.2f} s{scaled}", fontsize=8)
        top.set_xlabel("y [m]", fontsize=7)
        for i, sag in enumerate(sagged[k]):
            bottom.plot(sigma, sag, lw=1.0, color=palette[i])
        bottom.set_ylim(low, high)
        bottom.set_xlabel("along the cable, anchor → EE [-]", fontsize=7)
    frames[0].set_ylabel("z [m]")
    sags[0].set_ylabel("sag below the chord [mm]")


def cable_key(
    fig, anchors: np.ndarray, labels: Sequence[str] | None = None, styles: Sequence = ()
) -> None:
    """A legend below the figure from cable number to colour and anchor position (or the
    given labels), then ``styles``: (line style, meaning) pairs drawn in black."""
    from matplotlib.lines import Line2D

    palette = colors(len(anchors))
    labels = labels or [
        f"cable {i + 1}: anchor ({y:g}, {z:g}) m" for i, (y, z) in enumerate(anchors)
    ]
    handles = [
        Line2D([], [], color=palette[i], lw=1.5, label=text) for i, text in enumerate(labels)
    ]
    handles += [Line2D([], [], color="k", lw=1.0, ls=ls, label=text) for ls, text in styles]
    fig.legend(
        handles=handles,
        loc="lower center",
        ncol=min(len(handles), 4),
        fontsize=7,
        frameon=False,
        bbox_to_anchor=(0.5, -0.02),
    )


def plot_cable_shapes(
    result,
    out_dir: str | Path,
    formats: Sequence[str] = ("png",),
    prefix: str = "",
    instants: int = 4,
    exaggeration: float = 1.0,
) -> list[Path]:
    """Cable shapes at a few instants, true to scale (or their sag ×``exaggeration``), and
    each cable's sag below its chord."""
    with styled():
        fig = figure(figsize=(3.2 * instants, 5.0))
        axes = fig.subplots(2, instants, squeeze=False, height_ratios=(1.4, 1))
        draw_shapes(result, list(axes[0]), list(axes[1]), exaggeration=exaggeration)
        fig.suptitle(f"{result.name}: cable shapes, {result.plant_style.get('label')}", fontsize=9)
        fig.tight_layout(rect=(0, 0.06, 1, 1))
        cable_key(fig, result.anchors)
        return save(fig, Path(out_dir) / f"{prefix}shapes", formats)


def _own(name: str, result) -> str:
    """A comparison's own label for a run, or '' to use the plant's."""
    return "" if name in ("", result.plant) else name
