"""Figures of a spatial robot's run: three orthographic views, since a perspective of a
robot tens of metres across hides how far the EE is from its anchors, and the orientation
error beside the position error."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .style import colors, plant_style

VIEWS = (("top view", 0, 1), ("front view", 0, 2), ("side view", 1, 2))
"""The orthographic views: (title, horizontal axis, vertical axis), axes x = 0, y = 1, z = 2."""
NAMES = "xyz"
CABLE_ALPHA = 0.55
"""Opacity of the cables drawn at the start pose [-]."""


def plot_paths_3d(results: Mapping, fig, own) -> None:
    """The robot at the start (anchors, cables to the EE, the EE's attachment points) and the
    desired and actual paths of the EE frame's origin, in three orthographic views of
    ``fig``; ``own(name, result)``: a run's label."""
    first = next(iter(results.values()))
    anchors = first.anchors
    shapes = first.shapes[0] if len(first.shape_time) else None
    palette = colors(len(anchors))
    axes = fig.subplots(1, 3)
    for ax, (title, h, v) in zip(axes, VIEWS, strict=True):
        if shapes is not None:
            for i, cable in enumerate(shapes):
                ax.plot(cable[:, h], cable[:, v], lw=0.8, color=palette[i], alpha=CABLE_ALPHA)
            ends = shapes[:, -1, :]
            ax.plot(ends[:, h], ends[:, v], ".", color="0.3", ms=3)
        ax.plot(anchors[:, h], anchors[:, v], "ks", ms=3, label="anchors")
        ax.plot(
            first.reference[:, h], first.reference[:, v], "k--", lw=1, label="desired", zorder=3
        )
        points = first.waypoints
        if len(points):
            ax.plot(points[:, h], points[:, v], "ko", ms=4, mfc="none", label="waypoints")
        for name, r in results.items():
            ax.plot(r.pose[:, h], r.pose[:, v], lw=1.2, **plant_style(r, own(name, r)))
        _limits(ax, np.vstack([anchors, first.reference[:, :3]]), h, v)
        ax.set_xlabel(f"{NAMES[h]} [m]")
        ax.set_ylabel(f"{NAMES[v]} [m]")
        ax.set_title(title, fontsize=8)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)


def _limits(ax, points: np.ndarray, h: int, v: int) -> None:
    """Equal axes spanning ``points`` (k, 3) [m] in the view's two axes with a 5 % margin."""
    low, high = points.min(axis=0)[[h, v]], points.max(axis=0)[[h, v]]
    pad = 0.05 * (high - low).max()
    ax.set_xlim(low[0] - pad, high[0] + pad)
    ax.set_ylim(low[1] - pad, high[1] + pad)
    ax.set_aspect("equal", adjustable="box")


def plot_orientation_errors(results: Mapping, ax, own) -> None:
    """The angle of R* Rᵀ versus time [deg]."""
    for name, r in results.items():
        ax.plot(r.t, np.degrees(r.orientation_error), lw=1.2, **plant_style(r, own(name, r)))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("orientation error [deg]\n(angle of R* Rᵀ)")
    ax.legend(loc="best", fontsize=8)
