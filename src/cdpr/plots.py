"""Figures of results: path, tracking error, tensions, cable shapes (matplotlib lives here only).

Every function writes files atomically and returns their paths.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .results import Result, atomic_write
from .scenario import Scenario, from_toml

PLANT_STYLE = {
    "massless": {"color": "tab:blue", "label": "MSC (massless cables)"},
    "massive": {"color": "tab:red", "label": "MC (massive cables)"},
}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update(
        {
            "figure.dpi": 110,
            "savefig.dpi": 150,
            "font.size": 9,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "axes.spines.top": False,
            "axes.spines.right": False,
        }
    )
    return plt


def save(fig, path: Path, formats: Sequence[str]) -> list[Path]:
    """Save ``fig`` as ``path`` with each suffix in ``formats``, atomically; closes the figure."""
    out = []
    for fmt in formats:
        target = path.with_suffix(f".{fmt}")
        out.append(
            atomic_write(target, lambda tmp, f=fmt: fig.savefig(tmp, format=f, bbox_inches="tight"))
        )
    _pyplot().close(fig)
    return out


def scenario_of(result: Result) -> Scenario:
    return from_toml(result.metadata["scenario"], "result metadata")


def _label(name: str, result: Result) -> dict:
    style = PLANT_STYLE.get(result.plant, {"color": None, "label": result.plant})
    label = style["label"] if name in ("", result.plant) else name
    return {"color": style["color"], "label": label}


def plot_paths(results: Mapping[str, Result], ax) -> None:
    """Desired and actual EE paths on one axis."""
    first = next(iter(results.values()))
    ax.plot(first.reference[:, 0], first.reference[:, 1], "k--", lw=1, label="desired")
    for name, r in results.items():
        ax.plot(r.pose[:, 0], r.pose[:, 1], lw=1.2, **_label(name, r))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("y [m]")
    ax.set_ylabel("z [m]")
    ax.legend(loc="best", fontsize=8)


def plot_errors(results: Mapping[str, Result], ax) -> None:
    """Tracking error norm versus time [mm]."""
    for name, r in results.items():
        ax.plot(r.t, 1e3 * r.tracking_error, lw=1.2, **_label(name, r))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tracking error |p* − p| [mm]")
    ax.legend(loc="best", fontsize=8)


def plot_tensions(result: Result, ax, limits: tuple[float, float], actual: bool = True) -> None:
    """Commanded (and actual end) tensions per cable versus time, with the limits."""
    n = result.tensions_commanded.shape[1]
    colors = _pyplot().get_cmap("tab10")(np.arange(n))
    for i in range(n):
        ax.plot(
            result.t,
            result.tensions_commanded[:, i],
            color=colors[i],
            lw=1.0,
            label=f"cable {i + 1} commanded",
        )
        if actual and result.plant != "massless":
            ax.plot(
                result.t,
                result.tensions_end[:, i],
                color=colors[i],
                lw=0.8,
                ls=":",
                label=f"cable {i + 1} at the EE",
            )
    for limit in limits:
        ax.axhline(limit, color="k", lw=0.8, ls="--")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tension [N]")
    ax.legend(loc="upper right", fontsize=7, ncol=2)


def plot_result(
    result: Result, out_dir: str | Path, formats: Sequence[str] = ("png",), prefix: str = ""
) -> list[Path]:
    """The three standard figures of one run: path, tracking error, tensions."""
    return plot_comparison({"": result}, out_dir, formats, prefix or f"{result.plant}-")


def plot_comparison(
    results: Mapping[str, Result],
    out_dir: str | Path,
    formats: Sequence[str] = ("png",),
    prefix: str = "comparison-",
) -> list[Path]:
    """Path, tracking-error and tension figures for runs of the same scenario."""
    plt = _pyplot()
    out_dir = Path(out_dir)
    first = next(iter(results.values()))
    scenario = scenario_of(first)
    limits = (scenario.cables.f_min, scenario.cables.f_max)
    files: list[Path] = []

    fig, ax = plt.subplots(figsize=(5, 4))
    plot_paths(results, ax)
    ax.set_title(f"{scenario.name}: end-effector path")
    files += save(fig, out_dir / f"{prefix}path", formats)

    fig, ax = plt.subplots(figsize=(6, 3.2))
    plot_errors(results, ax)
    ax.set_title(f"{scenario.name}: tracking error")
    files += save(fig, out_dir / f"{prefix}error", formats)

    fig, axes = plt.subplots(len(results), 1, figsize=(6.5, 3.0 * len(results)), squeeze=False)
    for ax, (name, r) in zip(axes[:, 0], results.items(), strict=True):
        plot_tensions(r, ax, limits)
        ax.set_title(f"{scenario.name}: cable tensions, {_label(name, r)['label']}")
    fig.tight_layout()
    files += save(fig, out_dir / f"{prefix}tensions", formats)

    if any(r.plant != "massless" and len(r.shape_time) for r in results.values()):
        massive = next(r for r in results.values() if r.plant != "massless")
        files += plot_cable_shapes(massive, out_dir, formats, prefix)
    return files


def plot_cable_shapes(
    result: Result,
    out_dir: str | Path,
    formats: Sequence[str] = ("png",),
    prefix: str = "",
    instants: int = 4,
    exaggeration: float = 1.0,
) -> list[Path]:
    """Cable shapes at a few instants; sag (deviation from the chord) scaled by ``exaggeration``."""
    plt = _pyplot()
    picks = np.unique(np.linspace(0, len(result.shape_time) - 1, instants).round().astype(int))
    fig, axes = plt.subplots(1, len(picks), figsize=(3.2 * len(picks), 2.4), squeeze=False)
    scenario = scenario_of(result)
    anchors = np.array(scenario.robot.anchors)
    for ax, k in zip(axes[0], picks, strict=True):
        shapes = exaggerate(result.shapes[k], exaggeration)
        for i, shape in enumerate(shapes):
            ax.plot(shape[:, 0], shape[:, 1], lw=1.0, label=f"cable {i + 1}")
        ends = shapes[:, -1, :]
        ax.fill(ends[:, 0], ends[:, 1], color="0.3", alpha=0.6)
        ax.plot(anchors[:, 0], anchors[:, 1], "ks", ms=3)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"t = {result.shape_time[k]:.2f} s", fontsize=8)
        ax.set_xlabel("y [m]")
    axes[0, 0].set_ylabel("z [m]")
    note = f" (sag ×{exaggeration:g})" if exaggeration != 1 else ""
    fig.suptitle(f"{scenario.name}: cable shapes{note}", fontsize=9)
    fig.tight_layout()
    return save(fig, Path(out_dir) / f"{prefix}shapes", formats)


def exaggerate(shapes: np.ndarray, factor: float) -> np.ndarray:
    """Scale each cable's deviation from its chord by ``factor`` [-]; shapes (n, points, 2)."""
    if factor == 1:
        return shapes
    start, end = shapes[:, :1, :], shapes[:, -1:, :]
    frac = np.linspace(0.0, 1.0, shapes.shape[1])[None, :, None]
    chord = start + frac * (end - start)
    return chord + factor * (shapes - chord)


def plain_ticks(ax, values) -> None:
    """Ticks at the scanned values, labelled plainly (no 10^x minor labels)."""
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    ax.xaxis.set_major_locator(FixedLocator(list(values)))
    ax.xaxis.set_major_formatter(lambda x, _: f"{x:g}")
    ax.xaxis.set_minor_locator(NullLocator())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.tick_params(axis="x", labelsize=6, rotation=45)
