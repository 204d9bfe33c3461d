"""Figures of a workspace map (``cdpr.workspace``), drawn true to scale in the frame.

- ``workspace-feasible``: where the static wrench is feasible with massless cables, with
  sagging cables, and where only one of them holds it; the singular poses that border it
  (dots); anchors numbered by cable, the reference path when the scenario has one.
- ``workspace-margin``: the tension margin with sagging cables [N] where it is ≥ 0.
- ``workspace-frequency``: the lowest natural frequency [Hz] of the EE on its quasi-static
  cables and of the cables with the EE held (the massive plant, winches locked), with the
  lowest of each marked.

Maps of several orientations show the poses feasible for every orientation (and, for the
margin and frequencies, the smallest value over the orientations).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .style import colors, figure, save, styled

MASSLESS = "#9ecae1"
SINGULAR_MARK = {"marker": "o", "ms": 1.6, "mew": 0, "color": "0.2"}
"""Singular poses: a dot each, a thin line along a singular curve whatever the grid step."""
VECTOR_CELLS = 40_000
"""Maps of more cells are drawn as images in vector files (SVG): a quadrilateral path per
cell made a map of 150 000 poses take 6 minutes and 1.4 kB a pose to write [-]."""


def _raster(values) -> bool:
    return np.size(values) > VECTOR_CELLS


def plot_workspace(result, out_dir: Path, formats: Sequence[str] = ("png", "svg"), path=None):
    """Write the three figures into ``out_dir``; ``path`` (N, 2) [m] is drawn if given,
    otherwise the scenario's reference path."""
    from ..scenario import from_toml

    ds = result.dataset
    scenario = from_toml(ds.attrs["scenario"])
    robot = scenario.make_robot()
    if path is None:
        path = _reference_path(scenario)
    written = []
    with styled():
        written += _feasible(result, robot, path, out_dir / "workspace-feasible", formats)
        written += _margin(result, robot, path, out_dir / "workspace-margin", formats)
        if bool(ds.lowest_frequency.notnull().any()):
            written += _frequency(result, robot, out_dir / "workspace-frequency", formats)
    return written


def _reference_path(scenario):
    trajectory = scenario.make_trajectory()
    times = np.linspace(0.0, trajectory.motion_duration, 400)
    return np.array([trajectory(t)[0][:2] for t in times])


def _new_figure(robot, panels: int = 1):
    """A figure for ``panels`` stacked maps of the frame's aspect (constrained layout)."""
    width, height = np.ptp(robot.anchors, axis=0)
    aspect = max(height, 0.25 * width) / width
    return figure(figsize=(7.5, panels * (6.2 * aspect + 1.0) + 0.6), layout="constrained")


def _frame(ax, robot, path) -> None:
    """Anchors (numbered by cable, in the cable's colour), the frame outline, the path."""
    anchors = robot.anchors
    if np.ptp(anchors[:, 1]) > 0:
        from scipy.spatial import ConvexHull

        hull = anchors[ConvexHull(anchors).vertices]
        ax.fill(hull[:, 0], hull[:, 1], fill=False, ec="0.3", lw=0.8)
    palette = colors(robot.n_cables)
    for i, (y, z) in enumerate(anchors):
        ax.plot(y, z, "s", color=palette[i], ms=6, mec="k", mew=0.5, clip_on=False, zorder=5)
        ax.annotate(
            str(i + 1),
            (y, z),
            xytext=(5, 5),
            textcoords="offset points",
            fontsize=8,
            color=palette[i],
            weight="bold",
            annotation_clip=False,
        )
    if path is not None:
        ax.plot(path[:, 0], path[:, 1], "k--", lw=1.0, label="reference path")
    ax.set_aspect("equal")
    ax.set_xlabel("y [m]")
    ax.set_ylabel("z [m]")


def _edges(values: np.ndarray) -> np.ndarray:
    step = values[1] - values[0] if values.size > 1 else 1.0
    return np.concatenate([values - step / 2, [values[-1] + step / 2]])


def _feasible(result, robot, path, target, formats):
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    ds = result.dataset
    massless = ds.feasible_massless.all("theta").values
    massive = ds.feasible_massive.all("theta").values
    code = np.where(massless & massive, 3, np.where(massless, 1, np.where(massive, 2, 0)))
    fig = _new_figure(robot)
    ax = fig.subplots()
    cmap = ListedColormap(["white", MASSLESS, "#fdae6b", "#3182bd"])
    ax.pcolormesh(
        _edges(ds.y.values),
        _edges(ds.z.values),
        code,
        cmap=cmap,
        vmin=-0.5,
        vmax=3.5,
        rasterized=_raster(code),
    )
    singular = singular_to_draw(ds)
    rows, cols = np.nonzero(singular)
    ax.plot(ds.y.values[cols], ds.z.values[rows], ls="none", **SINGULAR_MARK)
    _frame(ax, robot, path)
    summary = result.summary()
    handles = [
        Patch(
            color="#3182bd",
            label=f"both ({_area(summary['area_massless'] - summary['area_massless_only'])})",
        ),
        Patch(
            color=MASSLESS, label=f"massless cables only ({_area(summary['area_massless_only'])})"
        ),
        Patch(
            color="#fdae6b", label=f"sagging cables only ({_area(summary['area_massive_only'])})"
        ),
    ]
    if singular.any():
        handles.append(Line2D([], [], ls="none", **SINGULAR_MARK | {"ms": 4}, label="W singular"))
    if path is not None:
        handles += ax.get_legend_handles_labels()[0]
    fig.legend(
        handles=handles, loc="outside lower center", ncol=len(handles), fontsize=7, frameon=False
    )
    ax.set_title(
        f"{ds.attrs['title']}: static wrench feasible within "
        f"[{ds.attrs['f_min']:g}, {ds.attrs['f_max']:g}] N{_orientations(ds)}"
    )
    return save(fig, target, formats)


def singular_to_draw(ds) -> np.ndarray:
    """(z, y) poses where W is singular for some orientation and that border a pose feasible
    with either cable model: where a singularity splits the region (elsewhere, past the
    anchors say, it bounds nothing the robot can do)."""
    singular = ds.singular.any("theta").values
    feasible = (ds.feasible_massless | ds.feasible_massive).any("theta").values
    padded = np.pad(feasible, 1)
    rows, cols = feasible.shape
    near = np.zeros_like(feasible)
    for dz in (-1, 0, 1):
        for dy in (-1, 0, 1):
            near |= padded[1 + dz : 1 + dz + rows, 1 + dy : 1 + dy + cols]
    return singular & near


def _area(value: float) -> str:
    return f"{value:.3g} m²"


def _orientations(ds) -> str:
    theta = ds.theta.values
    if theta.size == 1:
        return f", θ = {theta[0]:g} rad"
    return f", every θ in [{theta.min():g}, {theta.max():g}] rad"


def _margin(result, robot, path, target, formats):
    ds = result.dataset
    margin = ds.margin_massive.where(ds.feasible_massive).min("theta").values
    fig = _new_figure(robot)
    ax = fig.subplots()
    mesh = ax.pcolormesh(
        _edges(ds.y.values),
        _edges(ds.z.values),
        np.ma.masked_invalid(margin),
        cmap="viridis",
        rasterized=_raster(margin),
    )
    fig.colorbar(mesh, ax=ax, label="tension margin [N]", aspect=12)
    _frame(ax, robot, path)
    if path is not None:
        fig.legend(loc="outside lower center", fontsize=7, frameon=False)
    ax.set_title(f"{ds.attrs['title']}: tension margin with sagging cables{_orientations(ds)}")
    return save(fig, target, formats)


def _frequency(result, robot, target, formats):
    ds = result.dataset
    fig = _new_figure(robot, 2)
    panels = fig.subplots(2, 1)
    for ax, name, label in (
        (panels[0], "ee_frequency", "EE on quasi-static cables"),
        (panels[1], "cable_frequency", "cables, EE held"),
    ):
        values = ds[name].where(ds.feasible_massive).min("theta")
        mesh = ax.pcolormesh(
            _edges(ds.y.values),
            _edges(ds.z.values),
            np.ma.masked_invalid(values.values),
            cmap="magma",
            rasterized=_raster(values),
        )
        fig.colorbar(mesh, ax=ax, label="lowest frequency [Hz]", aspect=12)
        _frame(ax, robot, None)
        title = label
        if bool(values.notnull().any()):
            where = values.argmin(...)
            y, z = float(ds.y[where["y"]]), float(ds.z[where["z"]])
            low = float(values.isel(where))
            ax.plot(y, z, "c*", ms=11, mec="k", mew=0.6)
            title += f": lowest {low:.3g} Hz at ☆ ({y:g}, {z:g}) m"
        ax.set_title(title, fontsize=9)
    summary = result.summary()
    fig.suptitle(
        f"{ds.attrs['title']}: lowest natural frequencies, winches locked\n(the coupled "
        f"plant's lowest: {summary['lowest_frequency']:.3g} Hz{_orientations(ds)})",
        fontsize=10,
    )
    return save(fig, target, formats)
