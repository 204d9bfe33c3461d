"""A run's animation (``cdpr.plots.animation``, ``cdpr run --animate``): its frames are the
figure drawn afresh, its GIF plays the run in real time in one palette, a spatial robot in
three views."""

import io

import numpy as np
import pytest
from helpers import invoke
from PIL import Image

import cdpr
from cdpr.plots import animation
from cdpr.plots.style import colors, styled


@pytest.fixture(scope="module")
def spatial_run():
    """CoGiRo's first 0.8 s (41 recorded shapes, 20 ms apart)."""
    return cdpr.simulate(cdpr.load("cogiro").override({"simulation.duration": 0.8}), "massless")


def test_each_frame_is_the_figure_drawn_afresh(spatial_run, tmp_path, monkeypatch):
    """Drawn over the background of the first draw, a frame has exactly the pixels of the
    whole figure drawn anew: every artist that a full draw puts over what moves is redrawn,
    in the same order, in each of the three views."""
    blitted = animation.blitted_frames
    compared = []

    def against_full_draws(fig, moving, update, frames):
        images = blitted(fig, moving, update, frames)
        for artist in moving:
            artist.set_animated(False)
        for frame, image in list(zip(frames, images, strict=True))[::7]:
            update(frame)
            raw = io.BytesIO()
            fig.savefig(raw, format="rgba", dpi=fig.dpi)
            full = Image.frombuffer("RGBA", image.size, raw.getbuffer(), "raw", "RGBA", 0, 1)
            assert np.array_equal(np.asarray(full.convert("RGB")), np.asarray(image)), frame
            compared.append(frame)
        return images

    monkeypatch.setattr(animation, "blitted_frames", against_full_draws)
    with styled():
        animation.animate(spatial_run, tmp_path / "run.gif")
    assert len(compared) >= 3


def test_the_gif_plays_the_run_in_real_time_in_one_palette(spatial_run, tmp_path):
    """One frame per 50 ms of simulated time, rounded to whole shapes (every second shape,
    20 ms apart), each shown 40 ms; the palette taken from the last frame holds each
    cable's colour to within 2 of 255 levels, and the frames decoded are their drawn pixels
    to within 2 levels on average."""
    made = []
    original = animation.write_gif

    def keep(images, target, frame_ms):
        made.extend(images)
        return original(images, target, frame_ms)

    with pytest.MonkeyPatch.context() as patch, styled():
        patch.setattr(animation, "write_gif", keep)
        gif = animation.animate(spatial_run, tmp_path / "run.gif")
    times = spatial_run.shape_time
    assert np.isclose(times[1] - times[0], 0.02)
    with Image.open(gif) as read:
        assert read.n_frames == len(range(0, len(times), 2)) == len(made)
        assert read.info["duration"] == 40 and read.info["loop"] == 0
        assert read.size == made[0].size and read.size[0] == 900
        read.seek(read.n_frames - 1)
        decoded = np.asarray(read.convert("RGB"), dtype=float)
        palette = np.array(read.convert("RGB").getcolors(1 << 16), dtype=object)
    drawn = np.asarray(made[-1], dtype=float)
    assert np.abs(decoded - drawn).mean() < 2.0
    shades = np.array([rgb for _, rgb in palette], dtype=float)
    for colour in 255 * colors(8)[:, :3]:
        assert np.abs(shades - colour).max(axis=1).min() <= 2.0, colour


def test_a_long_run_is_drawn_at_fewer_frames_per_second(spatial_run, tmp_path, monkeypatch):
    """Past ``MOST_FRAMES`` frames the GIF keeps one shape in more, and still plays in real
    time: 41 shapes at most 10 frames take every fifth, each shown 100 ms."""
    monkeypatch.setattr(animation, "MOST_FRAMES", 10)
    with styled():
        gif = animation.animate(spatial_run, tmp_path / "run.gif")
    with Image.open(gif) as read:
        assert read.n_frames == len(range(0, 41, 5)) == 9 and read.info["duration"] == 100


@pytest.mark.parametrize(
    ("changes", "problem"),
    [
        ({"fps": 0}, "fps = 0: must be a whole number from 1 to 100"),
        ({"exaggeration": -1.0}, "exaggeration = -1.0: must be a finite number > 0"),
    ],
)
def test_bad_settings_are_one_line_errors(spatial_run, tmp_path, changes, problem):
    with pytest.raises(ValueError, match=problem.replace("(", r"\(")):
        animation.animate(spatial_run, tmp_path / "run.gif", **changes)


def test_cdpr_run_animates_each_plant_and_says_when_a_run_is_too_short(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    done = invoke(
        "run", "paper-case1", "--plant", "both", "--duration", "0.2", "--animate",
        "--no-check", "--no-figures", "--out", "long",
    )  # fmt: skip
    assert done.exit_code == 0, done.output
    for plant in ("massless", "massive"):
        with Image.open(tmp_path / "long" / f"{plant}-animation.gif") as read:
            assert read.n_frames == 6  # shapes every 20 ticks of 2 ms over 0.2 s
    done = invoke(
        "run", "cogiro", "--duration", "0.01", "--animate", "--no-check", "--out", "short"
    )
    assert done.exit_code == 0, done.output
    assert "massless: no animation: the run recorded 1 cable shape(s)" in " ".join(
        done.stderr.split()
    )
    assert not (tmp_path / "short" / "massless-animation.gif").exists()
