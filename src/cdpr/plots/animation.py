"""An animation of a run as a GIF: the robot with its cables as recorded, the EE's outline,
its path so far beside the desired one, and the tracking error with a cursor at the frame's
time. A planar robot is drawn in its plane; a spatial one in three orthographic views
(``cdpr.plots.spatial.VIEWS``: a perspective of a robot tens of metres across hides how far
the EE is from its anchors)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..geometry import pattern_by_dimension
from .spatial import NAMES, VIEWS
from .style import (
    colors,
    exaggerate,
    figure,
    plant_style,
    styled,
    view_limits,
    visible_exaggeration,
)

PLANE_VIEW = (("", 0, 1),)
"""The one view of a planar robot: (title, horizontal axis, vertical axis) of (y, z)."""
EE_PATH = "k"
"""Colour of the EE's path so far: no cable's (the cables take the tab10 colours)."""
FPS = 20
"""Frames per second of simulated time, played in real time [1/s]."""
MOST_FPS = 50
"""Most frames per second: a GIF's frames last whole centiseconds, and browsers show those of
one centisecond for ten [1/s]."""
MOST_FRAMES = 200
"""Frames of a GIF at most: a longer run is drawn at fewer frames per second [-]."""
COLOURS = 128
"""Colours of a GIF's one palette: the figure's own, then the most frequent of its last frame
(every cable, the EE, the whole path) more than ``APART`` apart, each exact; a pixel of
another colour takes the nearest [-]."""
APART = 6
"""Difference [levels of 255] in some channel that two colours of a palette exceed."""


@styled()  # the project's figure style, as every plotting entry point draws in
def animate(
    result,
    target: str | Path,
    fps: int = FPS,
    exaggeration: float | None = None,
    width: float = 10.0,
    dpi: int = 90,
) -> Path:
    """Write the GIF of ``result`` to ``target``: one frame per 1/``fps`` s of simulated
    time (fewer beyond ``MOST_FRAMES``; ``frame_times``), taken from the recorded cable
    shapes (every ``simulation.shape_every`` ticks; a result with fewer than two, or without
    its attachment points, is a ValueError), each cable's sag ×``exaggeration`` (default:
    a round factor that makes a planar robot's sag visible, ``visible_exaggeration``; 1 in
    space), ``width`` inches × ``dpi`` wide, played in real time. Returns the path written
    (atomically)."""
    d = result.layout.dimension
    times = np.asarray(result.shape_time)
    if len(times) < 2:
        raise ValueError(
            f"the result holds {len(times)} cable shape(s): an animation needs two or more "
            "(record them more often: simulation.shape_every; a result read from CSV holds "
            "none, its NetCDF does)"
        )
    if "attachments" not in result.metadata:
        raise ValueError("the result names no attachment points (metadata 'attachments')")
    if exaggeration is None:
        planar = d == 2
        exaggeration = visible_exaggeration(result.shapes, result.anchors) if planar else 1.0
    if not (np.isfinite(exaggeration) and exaggeration > 0):
        raise ValueError(f"exaggeration = {exaggeration}: must be a finite number > 0")
    frames, durations = frame_times(times, fps)
    views = VIEWS if d == 3 else PLANE_VIEW
    names = NAMES if d == 3 else result.layout.coords
    shapes = np.stack([exaggerate(result.shapes[k], exaggeration) for k in frames])
    anchors, reference = result.anchors, result.reference[:, :d]
    rows = _rows(result.t, times[frames])  # the pose drawn with each frame's cables
    ends = _outlines(result, rows)
    everything = np.vstack([anchors, reference, shapes.reshape(-1, d)])

    fig = figure(figsize=(width, _height(width, views, everything)), layout="constrained")
    grid = fig.add_gridspec(2, len(views), height_ratios=(3.0, 1.0))
    palette = colors(len(anchors))
    style = plant_style(result)
    moving: list = []
    cables, traces, bodies = [], [], []
    for j, (title, h, v) in enumerate(views):
        ax = fig.add_subplot(grid[0, j])
        # the anchors and the path stand still but a full draw puts the EE (a patch) under
        # them: redrawn over each frame, in the same order
        marks = ax.plot(anchors[:, h], anchors[:, v], "ks", ms=3, label="anchors")[0]
        path = ax.plot(reference[:, h], reference[:, v], "--", color="0.45", lw=0.8,
                       label="desired path")[0]  # fmt: skip
        cables.append([ax.plot([], [], lw=1.0, color=palette[i])[0] for i in range(len(anchors))])
        traces.append(ax.plot([], [], color=EE_PATH, lw=1.1, label="EE path so far")[0])
        bodies.append(ax.fill([], [], color="0.25", label="EE")[0])
        moving += [marks, path, *cables[-1], traces[-1], bodies[-1]]
        view_limits(ax, everything, h, v)
        ax.set_axisbelow(True)
        ax.set_xlabel(f"{names[h]} [m]")
        ax.set_ylabel(f"{names[v]} [m]")
        if title:
            ax.set_title(title, fontsize=8)
    error_ax = fig.add_subplot(grid[1, :])
    error_ax.plot(result.t, 1e3 * result.tracking_error, lw=1.0, color=style.get("color"))
    error_ax.set(xlabel="t [s]", ylabel="position error [mm]", xlim=(result.t[0], result.t[-1]))
    cursor = error_ax.axvline(times[0], color="k", lw=0.8)
    moving.append(cursor)
    handles, labels = fig.axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    sag = f", sag ×{exaggeration:g}" if exaggeration != 1 else ""
    stamp = fig.suptitle("", fontsize=9)
    moving.append(stamp)
    heading = f"{result.name}: {style['label']}{sag}"

    def draw(k: int) -> None:
        t = times[frames[k]]
        upto = slice(0, rows[k] + 1)
        outline = ends[k]
        for j, (_, h, v) in enumerate(views):
            for line, shape in zip(cables[j], shapes[k], strict=True):
                line.set_data(shape[:, h], shape[:, v])
            traces[j].set_data(result.pose[upto, h], result.pose[upto, v])
            bodies[j].set_xy(_silhouette(outline[:, [h, v]]))
        cursor.set_xdata([t, t])
        stamp.set_text(f"{heading} · t = {t:.2f} s")

    draw(0)
    fig.set_dpi(dpi)
    fig.canvas.draw()  # the layout, with every artist in place, then kept for every frame
    fig.set_layout_engine("none")
    # the palette from the last frame (every cable, the EE, the whole path), then each frame
    # indexed as it is drawn: no frame kept in RGB
    (last,) = blitted_frames(fig, moving, draw, [len(frames) - 1])
    lookup = Lookup(palette_of(last, [(1, 1, 1), (0, 0, 0), *palette]))
    images = blitted_frames(fig, moving, draw, range(len(frames)), keep=lookup.indexed)
    return write_gif(images, Path(target), durations)


def frame_times(times: np.ndarray, fps: int) -> tuple[np.ndarray, list[int]]:
    """The recorded shapes a GIF shows (indices into ``times`` [s], evenly spaced, about
    ``fps`` per second and at most ``MOST_FRAMES``) and how long each is shown [ms]: whole
    centiseconds (a GIF's unit) whose sum follows the simulated time, so that it plays in
    real time (one shape in ``step`` at 1/fps s may not be a whole number of centiseconds)."""
    if not (isinstance(fps, int | np.integer) and 1 <= fps <= MOST_FPS):
        raise ValueError(f"fps = {fps}: must be a whole number from 1 to {MOST_FPS}")
    spacing = np.diff(times)
    if not (np.all(spacing > 0) and np.allclose(spacing, spacing[0], rtol=1e-6)):
        raise ValueError("the result's cable shapes are not recorded at evenly spaced times")
    step = max(1, int(round(1.0 / fps / spacing[0])), int(np.ceil(len(times) / MOST_FRAMES)))
    frames = np.arange(0, len(times), step)
    shown = np.append(times[frames], times[frames[-1]] + step * spacing[0]) - times[0]
    centiseconds = np.round(100.0 * shown).astype(int)
    return frames, [10 * int(c) for c in np.maximum(np.diff(centiseconds), 1)]


def write_gif(images: Sequence, target: Path, durations: Sequence[int], seeds=()) -> Path:
    """The frames as a looping GIF at ``target``, atomically, frame k shown
    ``durations[k]`` [ms]. RGB frames are indexed in one palette of their last frame and
    ``seeds`` (``palette_of``; Pillow's own palette per frame took ten times as long, for a
    file twice the size); indexed ones (``Lookup.indexed``) are written as they are."""
    from ..atomic import atomic_write

    if images[0].mode != "P":
        lookup = Lookup(palette_of(images[-1], seeds))
        images = [lookup.indexed(image) for image in images]
    atomic_write(
        target,
        lambda tmp: images[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=list(images[1:]),
            duration=list(durations),
            loop=0,
        ),
    )
    return target


def palette_of(image, seeds=()) -> np.ndarray:
    """``COLOURS`` colours (k, 3): ``seeds`` (RGB in [0, 1], e.g. the cables' colours: a
    thin line's own colour is rare among its edges' blends), then the RGB image's colours,
    the most frequent first, each more than ``APART`` levels from the others in some
    channel (else the shades of grey of the text's edges take the palette)."""
    chosen = [tuple(int(round(255 * c)) for c in seed[:3]) for seed in seeds]
    for _, colour in sorted(image.getcolors(image.width * image.height), reverse=True):
        if all(max(abs(a - b) for a, b in zip(colour, c, strict=True)) > APART for c in chosen):
            chosen.append(colour)
            if len(chosen) == COLOURS:
                break
    return np.array(chosen, dtype=np.int64)


class Lookup:
    """Each RGB colour's index in a palette (k < 255, 3): exact for the palette's own
    colours, the nearest (Euclidean in RGB) for the others, kept in a table over every
    24-bit colour (16 MiB; Pillow's own mapping onto a given palette works on a coarse colour
    grid: it drew white as (252, 252, 252))."""

    UNSET = 255

    def __init__(self, palette: np.ndarray) -> None:
        if not 1 <= len(palette) < self.UNSET:
            raise ValueError(f"a palette of {len(palette)} colours: 1 to {self.UNSET - 1}")
        self.palette = np.asarray(palette, dtype=np.uint32)
        self._levels = self.palette.astype(np.uint8).ravel().tolist()  # as Pillow takes it
        self.table = np.full(1 << 24, self.UNSET, dtype=np.uint8)
        self.table[_packed(self.palette)] = np.arange(len(palette), dtype=np.uint8)

    def __call__(self, rgb: np.ndarray) -> np.ndarray:
        """The indices (h, w) of an RGB image's pixels (h, w, 3) of 8-bit levels."""
        packed = _packed(rgb.astype(np.uint32))
        indices = self.table[packed]
        unset = indices == self.UNSET
        if unset.any():
            new = np.unique(packed[unset])
            colours = np.stack([new >> 16, (new >> 8) & 255, new & 255], axis=1).astype(float)
            distance = ((colours[:, None, :] - self.palette[None, :, :]) ** 2).sum(axis=2)
            self.table[new] = np.argmin(distance, axis=1).astype(np.uint8)
            indices = self.table[packed]
        return indices

    def indexed(self, image):
        """A Pillow RGB or RGBA image as an indexed ("P") image in the palette."""
        from PIL import Image

        frame = Image.fromarray(self(np.asarray(image)[..., :3]), mode="P")
        frame.putpalette(self._levels)
        return frame


def _packed(rgb: np.ndarray) -> np.ndarray:
    """Colours (..., 3) of 8-bit levels as one integer each, 0xRRGGBB."""
    return (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]


def _rows(t: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The last recorded row at or before each time ``at`` [s] (the first, before it)."""
    return np.clip(np.searchsorted(t, at + 1e-9 * max(abs(t[-1]), 1.0), side="right") - 1, 0, None)


def _outlines(result, rows: np.ndarray) -> np.ndarray:
    """The EE's attachment points (k, n, d) [m] at the recorded poses ``rows``."""
    d = result.layout.dimension
    pattern = pattern_by_dimension(d)
    attachments = np.asarray(result.metadata["attachments"], dtype=float)
    return np.stack(
        [result.pose[k, :d] + pattern.attachment_vectors(result.pose[k], attachments) for k in rows]
    )


def _silhouette(points: np.ndarray) -> np.ndarray:
    """The convex outline (m, 2) of points (n, 2) seen in a view; points on one line (a
    platform seen edge-on) give that line's two ends."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        return points[ConvexHull(points).vertices]
    except QhullError:
        centred = points - points.mean(axis=0)
        direction = np.linalg.svd(centred, full_matrices=False)[2][0]
        along = centred @ direction
        return points[[int(np.argmin(along)), int(np.argmax(along))]]


def _height(width: float, views: Sequence, points: np.ndarray) -> float:
    """A figure height [in] that gives the views (equal axes) their width and the error
    panel, title and legend their room."""
    spans = np.ptp(points, axis=0)
    tallest = max(spans[v] / max(spans[h], 1e-9) for _, h, v in views)
    per_view = width / len(views)
    return min(max(per_view * tallest, 1.5), 1.2 * width) * 0.9 + 2.6


def blitted_frames(fig, moving: Sequence, update, frames, keep=None) -> list:
    """The frames of an animation as Pillow images: ``fig`` drawn once without the ``moving``
    artists, then per frame ``update(frame)`` and the moving artists drawn over that
    background in the order a full draw takes them (by zorder, ties in the order given:
    the order the axes holds them). Where ``moving`` holds, besides what changes, every
    artist a full draw puts over it, a frame has the pixels of the whole figure drawn afresh
    (``tests/test_figures.py``, ``tests/test_animation.py``), in a tenth of the time (most of
    a frame is axes, ticks and legend, which do not change). ``keep(image)``: what is kept of
    each frame's RGB image (default: the image)."""
    from PIL import Image

    for artist in moving:
        artist.set_animated(True)
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    order = sorted(moving, key=lambda a: a.get_zorder())  # stable: ties keep their order
    images = []
    for frame in frames:
        canvas.restore_region(background)
        update(frame)
        for artist in order:
            fig.draw_artist(artist)
        rgba = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba())
        image = rgba.convert("RGB")  # opaque, as matplotlib's Pillow writer hands it
        images.append(image if keep is None else keep(image))
    return images
