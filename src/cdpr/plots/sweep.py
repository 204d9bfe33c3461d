"""Figures of a sweep: a metric versus one varied key (a line per plant); for two keys, a line
per plant and value of the other key when one of them is a list of names (e.g.
``controller.kind``), else a heat map per plant."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..plants import style as plant_style
from .keys import axis_label, wants_log_axis
from .style import figure, log_scale, plain_ticks, save, styled

LABELS = {
    "max_tracking_error": ("maximum tracking error", 1e3, "mm"),
    "rms_tracking_error": ("RMS tracking error", 1e3, "mm"),
    "max_orientation_error": ("maximum orientation error", 1e3, "mrad"),
    "tension_end_min": ("smallest end tension", 1.0, "N"),
    "tension_end_max": ("largest end tension", 1.0, "N"),
    "slack_events": ("slack events", 1.0, "-"),
    "wall_time": ("wall time", 1.0, "s"),
}


def _label(metric: str) -> tuple[str, float, str]:
    return LABELS.get(metric, (metric.replace("_", " "), 1.0, ""))


def plot_sweep(
    result,
    out_dir: Path,
    metric: str = "max_tracking_error",
    formats: Sequence[str] = ("png", "svg"),
) -> list[Path]:
    """Write the sweep figure; returns [] when more than two keys vary."""
    axes = result.spec.axes
    with styled():
        if len(axes) == 1:
            return _line(result, out_dir, metric, formats)
        if len(axes) == 2 and _numeric(axes[0].values) != _numeric(axes[1].values):
            return _lines_by_name(result, out_dir, metric, formats)
        if len(axes) == 2:
            return _heat_map(result, out_dir, metric, formats)
    return []


def _numeric(values) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def _log(axis) -> bool:
    """A log x axis: a log range, or values geometric or spanning more than a decade."""
    return axis.log or wants_log_axis(axis.values)


def _line(result, out_dir, metric, formats):
    axis = result.spec.axes[0]
    title, factor, unit = _label(metric)
    fig = figure(figsize=(5.5, 3.6))
    ax = fig.subplots()
    numeric = _numeric(axis.values)
    x = np.array(axis.values, dtype=float) if numeric else np.arange(len(axis.values))
    for plant in result.spec.plants:
        style = plant_style(plant)
        ax.plot(
            x,
            factor * result.values(metric, plant),
            marker="o",
            ms=3,
            color=style["color"],
            label=style["label"],
        )
    if numeric and _log(axis):
        log_scale(ax, "x")
    if numeric:
        plain_ticks(ax, x)
    else:
        ax.set_xticks(x, [str(v) for v in axis.values])
    drawn = np.concatenate([factor * result.values(metric, p) for p in result.spec.plants])
    if metric in ("max_tracking_error", "rms_tracking_error") and np.any(drawn > 0):
        log_scale(ax, "y")
    ax.set_xlabel(axis_label(axis.key))
    ax.set_ylabel(f"{title} [{unit}]")
    ax.set_title(f"{result.spec.scenario.name}: {title} versus {axis.key}")
    ax.legend(fontsize=8)
    return save(fig, out_dir / f"sweep-{metric}", formats)


LINE_STYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P")


def series_by_name(result, metric: str):
    """For a numeric key and a key of names: (numeric axis, names axis, {(plant, name): values
    along the numeric axis})."""
    first, second = result.spec.axes
    numeric_first = _numeric(first.values)
    axis, names = (first, second) if numeric_first else (second, first)
    series = {}
    for plant in result.spec.plants:
        grid = result.values(metric, plant).reshape(len(first.values), len(second.values))
        lines = grid.T if numeric_first else grid  # (names, numeric values)
        for k, name in enumerate(names.values):
            series[plant, name] = lines[k]
    return axis, names, series


def _lines_by_name(result, out_dir, metric, formats):
    """The metric versus the numeric key: a colour per plant, a line style per name."""
    axis, names, series = series_by_name(result, metric)
    title, factor, unit = _label(metric)
    fig = figure(figsize=(6.5, 4.0))
    ax = fig.subplots()
    x = np.array(axis.values, dtype=float)
    for (plant, name), values in series.items():
        style = plant_style(plant)
        k = names.values.index(name)
        ax.plot(
            x,
            factor * values,
            color=style["color"],
            ls=LINE_STYLES[k % len(LINE_STYLES)],
            marker=MARKERS[k % len(MARKERS)],
            ms=3,
            label=f"{style['label']}, {name}",
        )
    if _log(axis):
        log_scale(ax, "x")
    plain_ticks(ax, x)
    if metric in ("max_tracking_error", "rms_tracking_error") and np.isfinite(ax.dataLim.y0):
        log_scale(ax, "y")
    ax.set_xlabel(axis_label(axis.key))
    ax.set_ylabel(f"{title} [{unit}]")
    ax.set_title(f"{result.spec.scenario.name}: {title} versus {axis.key}, by {names.key}")
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    return save(fig, out_dir / f"sweep-{metric}", formats)


def _heat_map(result, out_dir, metric, formats):
    first, second = result.spec.axes
    title, factor, unit = _label(metric)
    plants = result.spec.plants
    fig = figure(figsize=(4.6 * len(plants), 3.8), layout="constrained")
    panels = fig.subplots(1, len(plants), squeeze=False)
    for ax, plant in zip(panels[0], plants, strict=True):
        grid = factor * result.values(metric, plant).reshape(len(first.values), len(second.values))
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        ax.grid(False)  # cells, not a plot: the style's grid would cross them
        ax.set_xticks(
            range(len(second.values)),
            [f"{v:.3g}" if isinstance(v, float) else str(v) for v in second.values],
            fontsize=7,
        )
        ax.set_yticks(
            range(len(first.values)),
            [f"{v:.3g}" if isinstance(v, float) else str(v) for v in first.values],
            fontsize=7,
        )
        ax.set_xlabel(axis_label(second.key))
        ax.set_title(plant_style(plant)["label"], fontsize=9)
        fig.colorbar(image, ax=ax, label=f"{title} [{unit}]")
    panels[0, 0].set_ylabel(axis_label(first.key))  # the panels share their rows
    fig.suptitle(f"{result.spec.scenario.name}: {title}", fontsize=9)
    return save(fig, out_dir / f"sweep-{metric}", formats)
