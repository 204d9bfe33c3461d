"""Figures of a spatial robot's run: three orthographic views, since a perspective of a
robot tens of metres across hides how far the EE is from its anchors, and the orientation
error beside the position error."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .style import colors, exaggerate, plant_style, sag_below_chord, view_limits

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
        view_limits(ax, np.vstack([anchors, first.reference[:, :3]]), h, v)
        ax.set_xlabel(f"{NAMES[h]} [m]")
        ax.set_ylabel(f"{NAMES[v]} [m]")
        ax.set_title(title, fontsize=8)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)


def plot_orientation_errors(results: Mapping, ax, own) -> None:
    """The angle of R* Rᵀ versus time [deg]."""
    for name, r in results.items():
        ax.plot(r.t, np.degrees(r.orientation_error), lw=1.2, **plant_style(r, own(name, r)))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("orientation error [deg]\n(angle of R* Rᵀ)")
    ax.legend(loc="best", fontsize=8)


def plot_spatial_workspace(result, robot, out_dir, formats=("png",), path=None) -> list:
    """A spatial map's levels side by side, seen from above: the smallest tension margin of
    the sagging cables over the orientations where every one is feasible (colour), the
    poses infeasible
    (white), interfering (red ×) or singular (black dot); the anchors and, where given, the
    path's positions within half a level spacing."""
    from matplotlib.lines import Line2D

    from .style import figure, save, styled
    from .workspace import _edges

    ds = result.dataset
    levels = ds.z.values
    spacing = np.diff(levels).min() if levels.size > 1 else np.inf
    margin = ds.margin_massive.where(ds.feasible_massive.all("orientation"))
    margin = margin.min("orientation").values
    high = np.nanmax(margin) if np.isfinite(margin).any() else 1.0
    clash = ds.interference.any("orientation").values
    singular = ds.singular.any("orientation").values
    area = result.area()
    with styled():
        fig = figure(figsize=(3.3 * len(levels) + 1.0, 3.6), layout="constrained")
        axes = np.atleast_1d(fig.subplots(1, len(levels), sharey=True))
        for k, ax in enumerate(axes):
            mesh = ax.pcolormesh(
                _edges(ds.x.values), _edges(ds.y.values), np.ma.masked_invalid(margin[k]),
                cmap="viridis", vmin=0.0, vmax=high,
            )  # fmt: skip
            for mask, style in ((clash[k], CLASH_MARK), (singular[k], SINGULAR_DOT)):
                rows, cols = np.nonzero(mask)
                ax.plot(ds.x.values[cols], ds.y.values[rows], ls="none", **style)
            ax.plot(robot.anchors[:, 0], robot.anchors[:, 1], "ks", ms=3)
            if path is not None:
                near = np.abs(path[:, 2] - levels[k]) <= spacing / 2
                ax.plot(path[near, 0], path[near, 1], "k.", ms=1)
            ax.set_aspect("equal", adjustable="box")
            ax.set_title(f"z = {levels[k]:g} m: usable {area[k]:.3g} m²", fontsize=8)
            ax.set_xlabel("x [m]")
        axes[0].set_ylabel("y [m]")
        fig.colorbar(mesh, ax=list(axes), label="tension margin, sagging cables [N]", aspect=15)
        handles = [
            Line2D([], [], ls="none", marker="s", color="k", ms=3, label="anchors"),
            Line2D(
                [], [], ls="none", **CLASH_MARK, label=f"cables within {ds.attrs['clearance']:g} m"
            ),
            Line2D([], [], ls="none", **SINGULAR_DOT, label="W singular"),
            Line2D([], [], ls="none", marker="s", mfc="white", mec="0.6", label="infeasible"),
        ]
        fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=7, frameon=False)
        rpy = "; ".join(", ".join(f"{a:g}" for a in row) for row in ds.rpy_deg.values)
        fig.suptitle(
            f"{ds.attrs['title']}: sagging cables hold the EE within [{ds.attrs['f_min']:g}, "
            f"{ds.attrs['f_max']:g}] N for every orientation (roll, pitch, yaw: {rpy} deg)",
            fontsize=9,
        )
        return save(fig, Path(out_dir) / "workspace-levels", formats)


CLASH_MARK = {"marker": "x", "color": "tab:red", "ms": 3, "mew": 0.8}
SINGULAR_DOT = {"marker": ".", "color": "k", "ms": 2}


def plot_usable_volume(result, robot, out_dir, formats=("png",), path=None) -> list:
    """A perspective view of the map: the outline of the usable region at each level (every
    orientation wrench-feasible, no cables within the clearance) drawn at its height, the
    anchors and the path. Beside the levels' maps, not instead of them: a perspective shows
    how the region narrows with height, not distances."""
    from matplotlib import colormaps
    from matplotlib.lines import Line2D

    from .style import figure, save, styled

    ds = result.dataset
    step = float(ds.attrs["step"])
    # padded with unusable poses a step outside the grid, so that each outline closes
    usable = np.pad(result.usable.values.astype(float), ((0, 0), (1, 1), (1, 1)))
    xs = np.concatenate([[ds.x.values[0] - step], ds.x.values, [ds.x.values[-1] + step]])
    ys = np.concatenate([[ds.y.values[0] - step], ds.y.values, [ds.y.values[-1] + step]])
    x, y = np.meshgrid(xs, ys)
    levels = ds.z.values
    shades = colormaps["viridis"](np.linspace(0.0, 0.9, len(levels)))
    with styled():
        fig = figure(figsize=(7.0, 5.6))
        ax = fig.add_subplot(projection="3d")
        for k, z in enumerate(levels):
            if usable[k].any():
                ax.contourf(x, y, usable[k], levels=[0.5, 1.5], offset=z, colors=[shades[k]],
                            alpha=0.3)  # fmt: skip
                ax.contour(x, y, usable[k], levels=[0.5], offset=z, colors=[shades[k]])
        ax.scatter(*robot.anchors.T, color="k", marker="s", s=10, depthshade=False)
        if path is not None:
            ax.plot(*path.T, color="k", lw=0.8, ls="--")
        ax.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]")
        span = np.ptp(robot.anchors, axis=0)
        ax.set_box_aspect(np.maximum(span / span.max(), 0.4))  # heights kept readable
        ax.set_zlim(min(robot.anchors[:, 2].min(), levels.min()), robot.anchors[:, 2].max())
        handles = [
            Line2D([], [], color=shades[k], label=f"usable at z = {z:g} m")
            for k, z in enumerate(levels)
        ]
        handles.append(Line2D([], [], ls="none", marker="s", color="k", ms=3, label="anchors"))
        if path is not None:
            handles.append(Line2D([], [], color="k", lw=0.8, ls="--", label="path"))
        fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=7, frameon=False)
        ax.set_title(f"{ds.attrs['title']}: where every orientation is usable", fontsize=9)
        return save(fig, Path(out_dir) / "workspace-volume", formats)


def plot_spatial_cable_shapes(
    result, out_dir, formats=("png",), prefix: str = "", exaggeration: float | None = None
) -> list[Path]:
    """A spatial robot's cables as they hang at the recorded instant of the largest sag, in
    the three orthographic views, their sag ×``exaggeration`` (default: enough to see it);
    below, each cable's sag below its chord (in its vertical plane) along it, at that
    instant and at the first."""
    from .style import cable_key, figure, save, styled, visible_exaggeration

    shapes = result.shapes
    sags = np.array([sag_below_chord(s) for s in shapes])  # (instants, n, points)
    k = int(np.argmax(np.abs(sags).max(axis=(1, 2))))
    anchors = result.anchors
    if exaggeration is None:
        exaggeration = visible_exaggeration(shapes[k : k + 1], anchors)
    palette = colors(len(anchors))
    drawn = exaggerate(shapes[k], exaggeration)
    scaled = f"sag ×{exaggeration:g}" if exaggeration != 1 else "true to scale"
    sigma = np.linspace(0.0, 1.0, shapes.shape[2])
    with styled():
        fig = figure(figsize=(11, 6.4))
        grid = fig.add_gridspec(2, 3, height_ratios=(1.2, 1))
        for column, (title, h, v) in enumerate(VIEWS):
            ax = fig.add_subplot(grid[0, column])
            for i, cable in enumerate(drawn):
                ax.plot(cable[:, h], cable[:, v], lw=1.0, color=palette[i])
            ends = shapes[k][:, -1, :]
            ax.plot(ends[:, h], ends[:, v], ".", color="0.3", ms=3)
            ax.plot(anchors[:, h], anchors[:, v], "ks", ms=3)
            view_limits(ax, np.vstack([anchors, drawn.reshape(-1, 3)]), h, v)
            ax.set_xlabel(f"{NAMES[h]} [m]")
            ax.set_ylabel(f"{NAMES[v]} [m]")
            ax.set_title(f"{title}, {scaled}", fontsize=8)
        ax = fig.add_subplot(grid[1, :])
        for i in range(len(anchors)):
            ax.plot(sigma, 1e3 * sags[k, i], lw=1.2, color=palette[i])
            if k != 0:
                ax.plot(sigma, 1e3 * sags[0, i], lw=0.8, ls=":", color=palette[i])
        ax.set_xlabel("along the cable, anchor → EE [-]")
        ax.set_ylabel("sag below the chord [mm]")
        when = f"t = {result.shape_time[k]:.2f} s"
        if k != 0:
            when += f" (dotted: t = {result.shape_time[0]:.2f} s)"
        ax.set_title(f"in each cable's vertical plane, {when}", fontsize=8)
        fig.suptitle(
            f"{result.name}: cable shapes at {when.split(' (')[0]}, "
            f"{result.plant_style.get('label')}",
            fontsize=9,
        )
        fig.tight_layout(rect=(0, 0.08, 1, 1))
        cable_key(fig, anchors)
        return save(fig, Path(out_dir) / f"{prefix}shapes", formats)
