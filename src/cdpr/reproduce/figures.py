"""Figures of the paper reproduction: paths, tracking error, tensions, shapes, sensitivity.

Each figure is one file per format (PNG and SVG by default), written atomically.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..plants import style as registered_style
from ..plots.animation import EE_PATH, blitted_frames, frame_times, write_gif
from ..plots.results import (
    cable_key,
    draw_shapes,
    drawn_tensions,
    plot_tensions,
    reports_end_tensions,
    tension_styles,
)
from ..plots.style import colors, exaggerate, figure, log_scale, plain_ticks, save, styled
from .plan import CASES, PLANTS, SPEC_ERROR, Reproduction

FORMATS = ("png", "svg")
ERROR_FLOOR_MM = 1e-2
"""Lower end of the tracking-error axes [mm] (the error starts from 0 at t = 0)."""
CASE_TITLE = {"paper-case1": "case 1 (40 × 10 m)", "paper-case2": "case 2 (10 × 2.5 m)"}
WIDTH = 7.16
"""Width of the paper's figures [in]: a two-column figure of a journal page, so that the
fonts below are their printed size."""
PRINTED = {
    "font.size": 8,
    "axes.titlesize": 8,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 7.5,
    "ytick.labelsize": 7.5,
    "lines.markersize": 4,
}
"""Font sizes [pt] and marker size of the paper's figures, at ``WIDTH``."""
KEY_SIZE = PRINTED["legend.fontsize"]


def _style(plant: str) -> dict:
    return registered_style(plant)


def anchor_places(anchors: np.ndarray) -> list[str]:
    """Where each anchor sits on the frame, seen from its centre: "lower left", "upper
    right", "left", … (both cases name the same places: case 2 is case 1 scaled)."""
    centre = 0.5 * (anchors.min(axis=0) + anchors.max(axis=0))
    tolerance = 1e-9 * np.ptp(anchors, axis=0).max()
    places = []
    for y, z in anchors - centre:
        vertical = "lower" if z < -tolerance else "upper" if z > tolerance else ""
        side = "left" if y < -tolerance else "right" if y > tolerance else ""
        places.append(" ".join(w for w in (vertical, side) if w) or "centre")
    return places


def _both_anchors(rep: Reproduction) -> tuple[np.ndarray, list[str]]:
    """Case 1's anchors and a key naming each cable by its anchor's place on the frame."""
    anchors = rep.named(CASES[0], "massless").result.anchors
    return anchors, [f"cable {i + 1}, {p} anchor" for i, p in enumerate(anchor_places(anchors))]


def printed(make):
    """A figure function drawn in the project's style at the paper's printed sizes
    (``PRINTED``)."""

    @functools.wraps(make)
    def drawn(*args, **kwargs):
        with styled(PRINTED):
            return make(*args, **kwargs)

    return drawn


@printed
def figure_paths(rep: Reproduction, out: Path, formats: Sequence[str] = FORMATS) -> list[Path]:
    """Fig. 2 equivalent: desired, massless and massive paths of both cases."""
    fig = figure(figsize=(WIDTH, 3.4))
    axes = fig.subplots(1, 2)
    for ax, case in zip(axes, CASES, strict=True):
        ref = rep.named(case, "massless").result.reference
        ax.plot(
            ref[:, 0], ref[:, 1], color="k", ls=(0, (3, 2.5)), lw=0.9, label="desired", zorder=3
        )
        for plant in PLANTS:
            pose = rep.named(case, plant).result.pose
            ax.plot(pose[:, 0], pose[:, 1], lw=1.1, **_style(plant))
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(CASE_TITLE[case])
        ax.set_xlabel("y [m]")
    axes[0].set_ylabel("z [m]")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.legend(handles, labels, loc="lower center", ncol=3, frameon=False)
    return save(fig, out / "fig2-paths", formats)


@printed
def figure_errors(rep: Reproduction, out: Path, formats: Sequence[str] = FORMATS) -> list[Path]:
    """Fig. 3 equivalent: tracking error versus time, both cases."""
    fig = figure(figsize=(WIDTH, 3.0))
    axes = fig.subplots(1, 2)
    for ax, case in zip(axes, CASES, strict=True):
        for plant in PLANTS:
            r = rep.named(case, plant).result
            ax.plot(r.t, 1e3 * r.tracking_error, lw=1.1, **_style(plant))
        ax.axhline(1e3 * SPEC_ERROR, color="k", lw=0.7, ls=":", label="10 mm")
        log_scale(ax, "y")
        ax.set_ylim(bottom=ERROR_FLOOR_MM)  # the start, where the error grows from 0, is cut
        ax.set_title(CASE_TITLE[case])
        ax.set_xlabel("t [s]")
    axes[0].set_ylabel("tracking error |p* − p| [mm]")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.legend(handles, labels, loc="lower center", ncol=3, frameon=False)
    return save(fig, out / "fig3-tracking-error", formats)


@printed
def figure_tensions(rep: Reproduction, out: Path, formats: Sequence[str] = FORMATS) -> list[Path]:
    """Fig. 4 equivalent: commanded and actual end tensions, with the limits."""
    fig = figure(figsize=(WIDTH, 5.4))
    axes = fig.subplots(2, 2, sharex="col")
    off: set[float] = set()
    results = {(case, plant): rep.named(case, plant).result for case in CASES for plant in PLANTS}
    around = np.concatenate([drawn_tensions(r) for r in results.values()])  # one y axis
    for col, case in enumerate(CASES):
        for row, plant in enumerate(PLANTS):
            ax = axes[row, col]
            off.update(plot_tensions(results[case, plant], ax, around=around))
            ax.set_title(f"{CASE_TITLE[case]}, {_style(plant)['label']}")
            if col > 0:
                ax.set_ylabel("")
            if row == 0:
                ax.set_xlabel("")
    actual = any(reports_end_tensions(r) for r in results.values())
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    cable_key(fig, *_both_anchors(rep), tension_styles(actual, sorted(off)), KEY_SIZE)
    return save(fig, out / "fig4-tensions", formats)


@printed
def figure_shapes(
    rep: Reproduction, out: Path, formats: Sequence[str] = FORMATS, instants: int = 4
) -> list[Path]:
    """Fig. 5 equivalent: the massive plant's cables at a few instants, their sag
    exaggerated enough to see it (the factor under each frame), and their sag below the
    chord [mm] true to scale."""
    fig = figure(figsize=(WIDTH, 6.4))
    axes = fig.subplots(4, instants, squeeze=False, height_ratios=(0.55, 1, 0.55, 1))
    for row, case in enumerate(CASES):
        r = rep.named(case, "massive").result
        label = f"{CASE_TITLE[case].split(' (')[0]}, "
        draw_shapes(r, list(axes[2 * row]), list(axes[2 * row + 1]), label)
    fig.suptitle("massive cables: shapes (sag exaggerated), and sag below the chord")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    cable_key(fig, *_both_anchors(rep), fontsize=KEY_SIZE)
    return save(fig, out / "fig5-cable-shapes", formats)


@printed
def figure_sensitivity(
    rep: Reproduction, out: Path, formats: Sequence[str] = FORMATS
) -> list[Path]:
    """Maximum tracking error versus bandwidth, cable damping and modes: a row per case."""
    s = rep.settings
    fig = figure(figsize=(WIDTH, 4.8))
    axes = fig.subplots(2, 3)
    for row, case in zip(axes, CASES, strict=True):
        _bandwidths(rep, case, row[0])
        for ax, group, values, key, xlabel in (
            (row[1], "damping", s.dampings, "cables.damping", "cable damping c [N·s/m²]"),
            (row[2], "modes", s.mode_counts, "massive.modes", "modes per cable m [-]"),
        ):
            errors = [
                rep.summary(group, case, "massive", **{key: v})["max_tracking_error"]
                for v in values
            ]
            ax.plot(values, 1e3 * np.array(errors), marker="o", color=_style("massive")["color"])
            base = rep.named(case, "massless").summary["max_tracking_error"]
            ax.axhline(1e3 * base, color=_style("massless")["color"], lw=1.0)
            log_scale(ax, "y")
            short = CASE_TITLE[case].split(" (")[0]
            ax.set(xlabel=xlabel, title=f"{short}: {group} (ωn = {s.natural_frequency:g} rad/s)")
        row[1].set_xscale("symlog", linthresh=0.01)
        row[1].set_xlim(left=0.0)
        plain_ticks(row[1], s.dampings)
        plain_ticks(row[2], s.mode_counts)
        row[0].set_ylabel("max tracking error [mm]")
    for ax in axes.ravel():
        ax.axhline(1e3 * SPEC_ERROR, color="k", lw=0.7, ls=":")
    fig.tight_layout(rect=(0, 0.09, 1, 1))
    _sensitivity_key(fig)
    return save(fig, out / "fig6-sensitivity", formats)


def _bandwidths(rep: Reproduction, case: str, ax) -> None:
    """fig6's bandwidth panel of ``case``: with feed-forward (solid) and without (dashed),
    both plants, and the bandwidth of the other panels (grey)."""
    s = rep.settings
    for plant in PLANTS:
        color = _style(plant)["color"]
        ff = [
            rep.summary("bandwidth", case, plant, **{"controller.natural_frequency": w})[
                "max_tracking_error"
            ]
            for w in s.bandwidths
        ]
        pid = [
            rep.summary(
                "pid",
                case,
                plant,
                **{"controller.natural_frequency": w, "controller.feedforward": False},
            )["max_tracking_error"]
            for w in s.pid_bandwidths
        ]
        ax.plot(s.bandwidths, 1e3 * np.array(ff), marker="o", color=color)
        ax.plot(s.pid_bandwidths, 1e3 * np.array(pid), marker="o", ls="--", color=color, mfc="none")
    ax.axvline(s.natural_frequency, color="0.5", lw=0.7)
    log_scale(ax, "x")
    log_scale(ax, "y")
    ax.set(xlabel="controller bandwidth ωn [rad/s]", title=f"{CASE_TITLE[case]}: bandwidth")
    plain_ticks(ax, sorted(set(s.bandwidths) | set(s.pid_bandwidths)))


def _sensitivity_key(fig) -> None:
    """fig6's legend below the panels: plant colours, line styles, the marks."""
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=_style(plant)["color"], lw=1.5, label=_style(plant)["label"])
        for plant in PLANTS
    ]
    handles += [
        Line2D([], [], color="0.3", marker="o", label="PID with feed-forward"),
        Line2D(
            [], [], color="0.3", ls="--", marker="o", mfc="none", label="PID without feed-forward"
        ),
        Line2D([], [], color="k", ls=":", lw=0.7, label="10 mm"),
        Line2D([], [], color="0.5", lw=0.7, label="ωn of the damping and modes panels"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=3, frameon=False)


KIND_STYLE = {
    "pid": {"color": "tab:red", "marker": "o", "label": "PID, massive cables"},
    "compensated": {"color": "tab:orange", "marker": "s", "label": "compensated, massive"},
    "model-based": {"color": "tab:green", "marker": "^", "label": "model-based, massive"},
}


@printed
def figure_controllers(rep: Reproduction, out: Path, formats: Sequence[str] = FORMATS):
    """Maximum tracking error versus bandwidth for every controller kind, both cases."""
    from .compensation import kind_error

    s = rep.settings
    fig = figure(figsize=(WIDTH, 3.4))
    axes = fig.subplots(1, 2, sharey=True)
    for ax, case in zip(axes, CASES, strict=True):
        wn = np.array(s.bandwidths)
        massless = [kind_error(rep, case, "pid", w, "massless") for w in wn]
        ax.plot(
            wn,
            1e3 * np.array(massless),
            ls="--",
            lw=1,
            marker="o",
            mfc="none",
            **_style("massless") | {"label": "PID, massless cables"},
        )
        for kind in ("pid", *s.kinds):
            style = KIND_STYLE.get(kind, {"label": kind})
            errors = [kind_error(rep, case, kind, w) for w in wn]
            ax.plot(wn, 1e3 * np.array(errors), lw=1.1, **style)
        ax.axhline(1e3 * SPEC_ERROR, color="k", lw=0.7, ls=":", label="10 mm")
        log_scale(ax, "x")
        log_scale(ax, "y")
        ax.set(title=CASE_TITLE[case], xlabel="controller bandwidth ωn [rad/s]")
        plain_ticks(ax, wn)
    axes[0].set_ylabel("max tracking error [mm]")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    fig.legend(handles, labels, loc="lower center", ncol=3, frameon=False)
    return save(fig, out / "fig7-controllers", formats)


def animation(
    rep: Reproduction,
    out: Path,
    case: str = "paper-case1",
    fps: int = 20,
    exaggeration: float = 50.0,
    size: float = 10.0,
    dpi: int = 90,
) -> Path:
    """GIF of the robot with its sagging cables (deviation from the chord exaggerated),
    ``size`` inches × ``dpi`` wide (900 px by default)."""
    r = rep.named(case, "massive").result
    anchors = r.anchors
    ee = np.array(r.metadata["attachments"])
    frames, durations = frame_times(r.shape_time, fps)
    drawn = np.concatenate([exaggerate(r.shapes[k], exaggeration) for k in frames], axis=0)
    low = np.minimum(drawn.reshape(-1, 2).min(axis=0), anchors.min(axis=0))
    high = np.maximum(drawn.reshape(-1, 2).max(axis=0), anchors.max(axis=0))
    margin = 0.03 * (high - low).max()
    low, high = low - margin, high + margin
    width = 0.72 * size  # the rest for the legend
    fig = figure(figsize=(size, width * (high[1] - low[1]) / (high[0] - low[0]) + 1.3))
    ax = fig.subplots()
    (frame,) = ax.plot(*np.vstack([anchors, anchors[:1]]).T, color="0.6", lw=0.8, label="frame")
    (reference,) = ax.plot(
        r.reference[:, 0], r.reference[:, 1], "--", color="0.45", lw=0.8, label="reference path"
    )
    palette = colors(len(anchors))
    lines = [
        ax.plot([], [], lw=1.2, color=palette[i], label=f"cable {i + 1}")[0]
        for i in range(len(anchors))
    ]
    (trace,) = ax.plot([], [], color=EE_PATH, lw=1.1, label="EE path so far")
    body = ax.fill([], [], color="0.25")[0]
    (marks,) = ax.plot(anchors[:, 0], anchors[:, 1], "ks", ms=4)
    stamp = ax.text(0.5, 1.01, "", transform=ax.transAxes, fontsize=9, ha="center")
    ax.set_axisbelow(True)  # the grid under the EE: only what moves lies over the background
    ax.set_aspect("equal")
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set(xlabel="y [m]", ylabel="z [m]")
    ax.set_title(f"{CASE_TITLE[case]}: massive cables, sag ×{exaggeration:g}", fontsize=9, pad=16)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    times = r.t

    def draw(k):
        t = r.shape_time[k]
        shapes = exaggerate(r.shapes[k], exaggeration)
        for line, shape in zip(lines, shapes, strict=True):
            line.set_data(shape[:, 0], shape[:, 1])
        upto = times <= t
        trace.set_data(r.pose[upto, 0], r.pose[upto, 1])
        index = min(np.searchsorted(times, t), len(times) - 1)
        pose = r.pose[index]
        c, s = np.cos(pose[2]), np.sin(pose[2])
        corners = pose[:2] + ee @ np.array([[c, s], [-s, c]])
        body.set_xy(corners)
        stamp.set_text(f"t = {t:.2f} s")

    fig.tight_layout()
    fig.set_dpi(dpi)
    # the frame, the path and the anchors' marks stand still but overlap what moves (the EE
    # lies under the path, the marks over the cables): redrawn with it, in the same order
    drawing = [frame, reference, *lines, trace, body, marks, stamp]
    images = blitted_frames(fig, drawing, draw, frames)
    return write_gif(images, out / f"animation-{case}.gif", durations, [*palette, (1, 1, 1)])


def all_figures(rep: Reproduction, out: Path, formats: Sequence[str] = FORMATS) -> list[Path]:
    files = []
    with styled():
        for make in (
            figure_paths,
            figure_errors,
            figure_tensions,
            figure_shapes,
            figure_sensitivity,
            figure_controllers,
        ):
            files += make(rep, out, formats)
        files.append(animation(rep, out))
    return files
