"""A run's animation (``cdpr.plots.animation``, ``cdpr run --animate``): its frames are the
figure drawn afresh, its GIF plays the run in real time in one palette, a spatial robot in
three views."""

import numpy as np
import pytest
from helpers import assert_drawn_afresh, invoke
from PIL import Image

import cdpr
from cdpr.plots import animation
from cdpr.plots.style import colors


@pytest.fixture(scope="module")
def spatial_run():
    """CoGiRo's first 0.8 s (41 recorded shapes, 20 ms apart)."""
    return cdpr.simulate(cdpr.load("cogiro").override({"simulation.duration": 0.8}), "massless")


@pytest.fixture(scope="module")
def planar_run():
    """Case 1's first 0.6 s on massive cables (16 shapes, 40 ms apart)."""
    return cdpr.simulate(cdpr.load("paper-case1").override({"simulation.duration": 0.6}), "massive")


@pytest.mark.parametrize("run", ["spatial_run", "planar_run"])
def test_each_frame_is_the_figure_drawn_afresh(run, request, tmp_path, monkeypatch):
    """Drawn over the background of the first draw, a frame has exactly the pixels of the
    whole figure drawn anew: every artist that a full draw puts over what moves is redrawn,
    in the same order (three views in space, one in the plane)."""
    blitted = animation.blitted_frames
    compared = []

    def against_full_draws(fig, moving, update, frames, keep=None):
        images = blitted(fig, moving, update, frames)
        for artist in moving:
            artist.set_animated(False)
        for frame, image in list(zip(frames, images, strict=True))[::3]:
            update(frame)
            assert_drawn_afresh(fig, image, frame)
            compared.append(frame)
        for artist in moving:
            artist.set_animated(True)
        return [image if keep is None else keep(image) for image in images]

    monkeypatch.setattr(animation, "blitted_frames", against_full_draws)
    animation.animate(request.getfixturevalue(run), tmp_path / "run.gif")
    assert len(compared) >= 4


def test_the_palette_holds_its_colours_exactly_and_maps_others_to_the_nearest():
    """Against a brute-force nearest colour (Euclidean in RGB) over 4000 random colours and
    every palette colour itself; white stays white (Pillow's own mapping drew it 252)."""
    rng = np.random.default_rng(3)
    palette = np.vstack([[255, 255, 255], rng.integers(0, 256, (99, 3))])
    lookup = animation.Lookup(palette)
    probe = rng.integers(0, 256, (4000, 3))
    nearest = ((probe[:, None, :] - palette[None, :, :]) ** 2).sum(axis=2)
    got = lookup(probe[None, :, :].astype(np.uint8))[0]
    assert np.array_equal(nearest[np.arange(4000), got], nearest.min(axis=1))
    assert np.array_equal(lookup(palette[None, :, :].astype(np.uint8))[0], np.arange(100))
    with pytest.raises(ValueError, match="a palette of 255 colours: 1 to 254"):
        animation.Lookup(np.zeros((255, 3), dtype=int))


def test_the_gif_plays_in_real_time_in_whole_centiseconds():
    """Shapes 15 ms apart at 20 frames/s: every third, 45 ms apart, which a GIF cannot hold
    (centiseconds): shown 40 and 50 ms in turn, each frame's start within 5 ms of its
    simulated time, the whole 3 s in 3 s."""
    times = np.arange(201) * 0.015
    frames, durations = animation.frame_times(times, 20)
    assert np.array_equal(frames, np.arange(0, 201, 3))
    assert set(durations) == {40, 50}
    starts = np.concatenate([[0], np.cumsum(durations)[:-1]])
    assert np.abs(starts - 1e3 * times[frames]).max() <= 5.0 + 1e-9
    assert abs(sum(durations) - 67 * 45) <= 5  # 67 frames (0, 3, ..., 198) of 45 ms


def test_the_gif_is_its_drawn_frames_in_one_palette(spatial_run, tmp_path):
    """Shapes 20 ms apart at 20 frames/s (one in two after rounding 2.5): 21 frames of
    40 ms; the decoded last frame is its drawn pixels (white exact, the others within a
    level on average), and every cable's colour is in the palette exactly."""
    made = []
    original = animation.Lookup.indexed

    def keep(self, image):
        made.append(image)
        return original(self, image)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(animation.Lookup, "indexed", keep)
        gif = animation.animate(spatial_run, tmp_path / "run.gif")
    with Image.open(gif) as read:
        assert read.n_frames == 21 and read.info["duration"] == 40 and read.info["loop"] == 0
        assert read.size == made[-1].size and read.size[0] == 900
        palette = np.array(read.getpalette(), dtype=int).reshape(-1, 3)  # the first frame's
        read.seek(read.n_frames - 1)
        decoded = np.asarray(read.convert("RGB"), dtype=int)
    drawn = np.asarray(made[-1], dtype=int)
    white = (drawn == 255).all(axis=2)
    assert (decoded[white] == 255).all() and white.mean() > 0.5
    assert np.abs(decoded - drawn).max(axis=2).mean() < 1.0
    for colour in np.round(255 * colors(8)[:, :3]).astype(int):
        assert (palette == colour).all(axis=1).any(), colour


def test_a_long_run_is_drawn_at_fewer_frames_per_second(spatial_run, tmp_path, monkeypatch):
    """Past ``MOST_FRAMES`` frames the GIF keeps one shape in more, and still plays in real
    time: 41 shapes at most 10 frames take every fifth (0, 5, ..., 40: 9), each 100 ms."""
    monkeypatch.setattr(animation, "MOST_FRAMES", 10)
    gif = animation.animate(spatial_run, tmp_path / "run.gif")
    with Image.open(gif) as read:
        assert read.n_frames == 9 and read.info["duration"] == 100


@pytest.mark.parametrize(
    ("changes", "problem"),
    [
        ({"fps": 0}, "fps = 0: must be a whole number from 1 to 50"),
        ({"fps": 51}, "fps = 51: must be a whole number from 1 to 50"),
        ({"exaggeration": -1.0}, "exaggeration = -1.0: must be a finite number > 0"),
    ],
)
def test_bad_settings_are_one_line_errors(spatial_run, tmp_path, changes, problem):
    with pytest.raises(ValueError, match=problem):
        animation.animate(spatial_run, tmp_path / "run.gif", **changes)


def test_a_result_that_cannot_be_animated_says_why(spatial_run, tmp_path):
    from_csv = cdpr.Result.load(_as_csv(spatial_run, tmp_path))
    with pytest.raises(ValueError, match=r"holds 0 cable shape\(s\).*read from CSV holds none"):
        animation.animate(from_csv, tmp_path / "run.gif")
    with pytest.raises(ValueError, match="not recorded at evenly spaced times"):
        animation.frame_times(np.array([0.0, 0.02, 0.05]), 20)


def _as_csv(result, folder):
    path = folder / "run.csv"
    result.to_csv(path)
    return path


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
    assert "results and animations in long/" in " ".join(done.stdout.split())
    done = invoke(
        "run", "cogiro", "--duration", "0.01", "--animate", "--no-check", "--out", "short"
    )
    assert done.exit_code == 0, done.output
    assert "massless: no animation: the result holds 1 cable shape(s)" in " ".join(
        done.stderr.split()
    )
    assert not (tmp_path / "short" / "massless-animation.gif").exists()
