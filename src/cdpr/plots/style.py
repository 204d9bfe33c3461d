"""How the figures look and are written: one style, matplotlib ``Figure`` objects (never the
pyplot state, so that interactive users keep their backend), atomic files."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..atomic import atomic_write
from ..usertext import LITERAL_TEXT

STYLE = {
    "figure.dpi": 110,
    "savefig.dpi": 150,
    "font.size": 9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    **LITERAL_TEXT,  # names, keys, values and descriptions are drawn as written: no mathtext
}


@contextmanager
def styled(changes: dict | None = None) -> Iterator[None]:
    """The project's figure style (with ``changes`` to it) for what is drawn and saved inside
    the block."""
    import matplotlib

    with matplotlib.rc_context(STYLE | (changes or {})):
        yield


def figure(**kwargs):
    """A new ``matplotlib.figure.Figure`` with an Agg canvas (no pyplot involved)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def view_limits(ax, points: np.ndarray, h: int = 0, v: int = 1) -> None:
    """Equal axes spanning ``points`` (k, d) [m] in the view's two axes (columns h and v) with
    a 5 % margin (no empty bands above and below a wide frame)."""
    low, high = points.min(axis=0)[[h, v]], points.max(axis=0)[[h, v]]
    pad = 0.05 * (high - low).max()
    ax.set_xlim(low[0] - pad, high[0] + pad)
    ax.set_ylim(low[1] - pad, high[1] + pad)
    ax.set_aspect("equal", adjustable="box")


def colors(n: int) -> np.ndarray:
    """n colours of the tab10 cycle, one per cable."""
    import matplotlib

    return matplotlib.colormaps["tab10"](np.arange(n) % 10)


def save(fig, path: Path, formats: Sequence[str]) -> list[Path]:
    """Save ``fig`` as ``path`` with each suffix in ``formats``, atomically (its log axes
    labelled plainly first: ``plain_log_labels``)."""
    plain_log_labels(fig)
    out = []
    for fmt in formats:
        target = Path(path).with_suffix(f".{fmt}")
        out.append(
            atomic_write(target, lambda tmp, f=fmt: fig.savefig(tmp, format=f, bbox_inches="tight"))
        )
    return out


def log_scale(ax, which: str = "y") -> None:
    """A log ``which`` axis ("x" or "y") of ``ax`` labelled with plain numbers (0.01, 1,
    100): matplotlib's own labels are mathtext (10^x), which the style's literal text would
    show as its source. Set it before the figure's layout, which measures the labels."""
    getattr(ax, f"set_{which}scale")("log")
    axis = getattr(ax, f"{which}axis")
    axis.set_major_formatter(_plain_log_formatter(labelOnlyBase=True))
    axis.set_minor_formatter(_plain_log_formatter(labelOnlyBase=False))


def plain_log_labels(fig) -> None:
    """Every log axis of ``fig`` still labelled by matplotlib's mathtext formatter given
    ``log_scale``'s plain labels (a last resort: the layout measured the other labels)."""
    from matplotlib.ticker import LogFormatterSciNotation

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if isinstance(axis.get_major_formatter(), LogFormatterSciNotation):
                axis.set_major_formatter(_plain_log_formatter(labelOnlyBase=True))
            if isinstance(axis.get_minor_formatter(), LogFormatterSciNotation):
                axis.set_minor_formatter(_plain_log_formatter(labelOnlyBase=False))


def _plain_log_formatter(labelOnlyBase: bool):
    """matplotlib's LogFormatter (labels at decades, and between them on short axes) with
    numbers written as %g."""
    from matplotlib.ticker import LogFormatter

    class PlainLogFormatter(LogFormatter):
        def _num_to_string(self, x, vmin, vmax):
            return f"{x:g}"

    return PlainLogFormatter(labelOnlyBase=labelOnlyBase)


def plant_style(result, label: str = "") -> dict:
    """Colour and label of a result's plant (``label`` replaces the plant's own)."""
    style = result.plant_style
    return {"color": style.get("color"), "label": label or style.get("label", result.plant)}


def exaggerate(shapes: np.ndarray, factor: float) -> np.ndarray:
    """Scale each cable's deviation from its chord by ``factor`` [-]; shapes (n, points, d)."""
    if factor == 1:
        return shapes
    start, end = shapes[:, :1, :], shapes[:, -1:, :]
    frac = np.linspace(0.0, 1.0, shapes.shape[1])[None, :, None]
    chord = start + frac * (end - start)
    return chord + factor * (shapes - chord)


VISIBLE_SAG = 0.04
"""The largest sag drawn as this share of the frame's size [-] (``visible_exaggeration``)."""


def visible_exaggeration(shapes: np.ndarray, anchors: np.ndarray) -> float:
    """A round factor (1, 2, 5, 10, 20, …) [-] that draws the largest sag below the chord in
    ``shapes`` (..., n, points, d) [m] at about ``VISIBLE_SAG`` of the frame spanned by
    ``anchors`` [m]; 1 when it shows true to scale."""
    sag = np.abs(sag_below_chord(shapes.reshape(-1, *shapes.shape[-2:])))
    largest = float(sag.max()) if sag.size else 0.0
    if not (np.isfinite(largest) and largest > 0):  # straight cables: nothing to exaggerate
        return 1.0
    wanted = VISIBLE_SAG * np.ptp(anchors, axis=0).max() / largest
    if wanted <= 1:
        return 1.0
    decade = 10.0 ** np.floor(np.log10(wanted))
    return float(max(m for m in (1, 2, 5) if m * decade <= wanted) * decade)


def sag_below_chord(shapes: np.ndarray) -> np.ndarray:
    """Each sampled point's distance below its cable's chord [m], (n, points): the component
    of its offset from the chord along the chord's downward normal in its vertical plane
    (shapes (n, points, d), the last coordinate up; for a vertical chord, in the plane the
    normal to its right seen from the anchor, in space the normal along −x)."""
    start, end = shapes[:, :1, :], shapes[:, -1:, :]
    chord = end - start
    unit = chord / np.maximum(np.linalg.norm(chord, axis=-1, keepdims=True), 1e-300)
    if shapes.shape[-1] == 2:
        normal = np.concatenate([unit[..., 1:], -unit[..., :1]], axis=-1)  # unit turned −90°
        normal = np.where(normal[..., 1:] > 0, -normal, normal)  # pointing down
    else:  # −e_z without its part along the chord
        down = np.zeros_like(unit)
        down[..., -1] = -1.0
        normal = down - np.sum(down * unit, axis=-1, keepdims=True) * unit
        size = np.linalg.norm(normal, axis=-1, keepdims=True)
        vertical = size < 1e-12
        normal = np.where(vertical, np.eye(unit.shape[-1])[0] * -1.0, normal / np.maximum(
            size, 1e-300))  # fmt: skip
    return np.sum((shapes - start) * normal, axis=-1)


def plain_ticks(ax, values) -> None:
    """Ticks at the scanned values, labelled plainly (no 10^x minor labels)."""
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    ax.xaxis.set_major_locator(FixedLocator(list(values)))
    ax.xaxis.set_major_formatter(lambda x, _: f"{x:.3g}")
    ax.xaxis.set_minor_locator(NullLocator())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.tick_params(axis="x", labelsize=7, rotation=0 if len(list(values)) <= 8 else 45)


def cable_key(
    fig,
    anchors: np.ndarray,
    labels: Sequence[str] | None = None,
    styles: Sequence = (),
    fontsize: float = 7,
) -> None:
    """A legend below the figure from cable number to colour and anchor position (or the
    given labels), then ``styles``: legend handles (``tension_styles``) or (line style,
    meaning) pairs drawn in black."""
    from matplotlib.lines import Line2D

    palette = colors(len(anchors))
    labels = labels or [
        f"cable {i + 1}: anchor ({', '.join(f'{c:g}' for c in anchor)}) m"
        for i, anchor in enumerate(anchors)
    ]
    handles = [
        Line2D([], [], color=palette[i], lw=1.5, label=text) for i, text in enumerate(labels)
    ]
    handles += [
        Line2D([], [], color="k", lw=1.0, ls=style[0], label=style[1])
        if isinstance(style, tuple)
        else style
        for style in styles
    ]
    fig.legend(
        handles=handles,
        loc="lower center",
        ncol=min(len(handles), 4),
        fontsize=fontsize,
        frameon=False,
        bbox_to_anchor=(0.5, -0.02),
    )
