"""Figures as a reader of a paper sees them: plain numbers on log axes, axes that show the
data (log where one curve would lie flat, limits that do not squash the tensions), units on
sweep axes, keys that are short and off the data, line styles told apart at print size,
fonts readable at the printed width."""

import importlib
from types import SimpleNamespace

import numpy as np
import pytest
from helpers import assert_drawn_afresh

import cdpr
from cdpr.plots import style
from cdpr.plots.keys import axis_label, wants_log_axis
from cdpr.plots.results import ACTUAL, COMMANDED, plot_errors, plot_tensions, tension_styles
from cdpr.plots.style import colors, figure, log_scale, save, styled
from cdpr.plots.workspace import singular_to_draw
from cdpr.reproduce import Settings
from cdpr.reproduce import figures as paper

CASES = ("paper-case1", "paper-case2")
PLANTS = ("massless", "massive")
SHORT = {"simulation.duration": 0.3}


@pytest.fixture
def saved(monkeypatch):
    """The figures saved while the test runs (kept for inspection, written as usual)."""
    figures = []
    original = style.save

    def keep(fig, path, formats):
        fig.canvas.draw()  # the layout and the extents, as written
        figures.append(fig)
        return original(fig, path, formats)

    for module in (
        "cdpr.plots.style",
        "cdpr.plots.results",
        "cdpr.plots.sweep",
        "cdpr.plots.workspace",
        "cdpr.reproduce.figures",
    ):
        monkeypatch.setattr(importlib.import_module(module), "save", keep, raising=False)
    return figures


def tick_texts(axis) -> list[str]:
    return [t.get_text() for t in axis.get_ticklabels() + axis.get_ticklabels(minor=True)]


def legend_of(fig):
    (legend,) = fig.legends
    return legend


def overlaps(a, b) -> bool:
    """Whether two display boxes share area (touching edges do not)."""
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def assert_key_off_the_axes(fig) -> None:
    box = legend_of(fig).get_window_extent()
    for ax in fig.axes:
        assert not overlaps(box, ax.get_window_extent()), ax.get_title()


def smallest_font(fig) -> float:
    from matplotlib.text import Text

    return min(t.get_fontsize() for t in fig.findobj(Text) if t.get_text().strip())


# -- log axes, error axes, tension axes -------------------------------------------------------


def test_log_axes_are_labelled_with_plain_numbers(tmp_path):
    """The style draws text literally, so matplotlib's own log labels (mathtext, 10^x) showed
    as '$\\mathdefault{10^{2}}$'; both log_scale and an axis made log directly get plain
    numbers."""
    with styled():
        fig = figure()
        first, second = fig.subplots(1, 2)
        for ax in (first, second):
            ax.plot([1.0, 2.0], [0.01, 100.0])
        log_scale(first, "y")
        second.set_yscale("log")
        save(fig, tmp_path / "log", ("png",))
    for ax in (first, second):
        labels = [t for t in tick_texts(ax.yaxis) if t]
        assert {"0.01", "0.1", "1", "10", "100"} <= set(labels), labels
        assert not any("$" in t or "mathdefault" in t for t in labels)


def run(peak: float, plant: str = "massless"):
    """A stand-in result whose tracking error rises from 0 to ``peak`` [m] and back."""
    t = np.linspace(0.0, 1.0, 201)
    return SimpleNamespace(
        t=t,
        tracking_error=peak * np.sin(np.pi * t),
        plant=plant,
        plant_style={"label": plant, "color": None},
    )


def test_errors_go_on_a_log_axis_when_one_run_would_lie_flat():
    with styled():
        ax = figure().subplots()
        plot_errors({"massless": run(1e-3), "massive": run(20e-3, "massive")}, ax)
        assert ax.get_yscale() == "log"
        bottom, top = ax.get_ylim()
        # the smaller run's median error is 1 mm · sin(π/4) = 0.71 mm: the axis starts at the
        # decade below a tenth of it
        assert bottom == pytest.approx(0.01) and top >= 20.0
        ax = figure().subplots()
        plot_errors({"massless": run(1e-3), "massive": run(2e-3, "massive")}, ax)
        assert ax.get_yscale() == "linear"  # within a factor 5: both read on a linear axis


def tensions(low: float, high: float, limits, end_offset: float = 0.0):
    """A stand-in result whose 4 cables' tensions sweep [low, high] [N]."""
    t = np.linspace(0.0, 1.0, 101)
    commanded = low + (high - low) * (0.5 + 0.5 * np.sin(2 * np.pi * t[:, None] + np.arange(4)))
    return SimpleNamespace(
        t=t,
        tensions_commanded=commanded,
        tensions_end=commanded + end_offset,
        limits=tuple(limits),
    )


def test_the_tension_axis_spans_the_tensions_and_names_a_far_limit():
    """Tensions 50–850 N under limits 10 and 5000 N were drawn on 0–5000 N: the near limit
    stays on the axis, the far one is named in the key instead."""
    with styled():
        ax = figure().subplots()
        off = plot_tensions(tensions(50.0, 850.0, (10.0, 5000.0)), ax)
    bottom, top = ax.get_ylim()
    # 10 N is within half the span (800 N) of the data: taken in; a 6 % margin around 10–850 N
    assert bottom == pytest.approx(10.0 - 0.06 * 840.0) and top == pytest.approx(850 + 0.06 * 840)
    assert off == [5000.0]
    labels = [h.get_label() for h in tension_styles(True, off)]
    assert any("5000 N" in text for text in labels)


def test_commanded_and_actual_tensions_differ_in_style():
    """Solid 1.0 pt and dotted 0.8 pt lines of one colour looked alike at print size."""
    with styled():
        ax = figure().subplots()
        plot_tensions(tensions(500.0, 3000.0, (500.0, 4000.0), end_offset=30.0), ax)
    commanded, actual = ax.lines[0], ax.lines[1]  # cable 1: commanded, then actual
    assert np.array_equal(commanded.get_color(), actual.get_color())
    assert commanded.get_linestyle() == "-" and actual.get_linestyle() == "--"
    assert commanded.get_linewidth() - actual.get_linewidth() >= 1.0  # [pt]
    assert COMMANDED["lw"] == commanded.get_linewidth() and ACTUAL["lw"] == actual.get_linewidth()


# -- sweep axes -------------------------------------------------------------------------------


def test_a_swept_key_is_labelled_with_its_unit():
    assert axis_label("cables.rhoA") == "cables.rhoA: mass per length [kg/m]"
    assert axis_label("controller.natural_frequency").endswith("[rad/s]")
    assert axis_label("massive.integrator") == "massive.integrator"  # no unit known: the key


def test_the_unit_is_the_schemas_and_a_short_description_names_a_key(monkeypatch):
    info = cdpr.Scenario.model_fields["cables"].annotation.model_fields["EA"]
    monkeypatch.setattr(info, "json_schema_extra", {"unit": "kN"})
    assert axis_label("cables.EA") == "cables.EA: axial stiffness [kN]"
    info = cdpr.Scenario.model_fields["trajectory"].annotation.model_fields["start_angle"]
    monkeypatch.setattr(info, "description", "start angle")
    assert axis_label("trajectory.start_angle") == "trajectory.start_angle: start angle [rad]"


@pytest.mark.parametrize(
    ("values", "log"),
    [
        ([0.01, 0.1, 1.0], True),  # ratio 10
        ([1.0, 2.0, 4.0, 8.0], True),  # ratio 2
        ([1.0, 20.0], True),  # more than a decade
        ([1.0, 2.0, 3.0], False),  # arithmetic, within a decade
        ([1.0, 2.0], False),  # two values within a decade
        ([0.0, 1.0, 10.0, 100.0], False),  # a zero
        ([-1.0, 2.0, 30.0], False),
    ],
)
def test_geometric_or_wide_values_want_a_log_axis(values, log):
    assert wants_log_axis(values) is log


def test_a_sweep_over_geometric_values_has_a_log_axis_with_units(tmp_path, saved):
    from cdpr.plots.sweep import plot_sweep

    base = cdpr.load("paper-case2").override({"simulation.duration": 0.05})
    result = cdpr.sweep(base, {"cables.rhoA": [0.01, 0.1, 1.0]}, plant="massless", workers=1)
    plot_sweep(result, tmp_path, formats=("png",))
    (ax,) = saved[-1].axes
    assert ax.get_xscale() == "log"
    assert ax.get_xlabel() == "cables.rhoA: mass per length [kg/m]"


# -- the paper's figures ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def stand_in():
    """A stand-in reproduction: both cases and plants, 0.3 s each; the sensitivity scans'
    summaries made up (their figure's layout is under test, not their numbers)."""
    named = {
        (case, plant): cdpr.simulate(cdpr.load(case).override(SHORT), plant)
        for case in CASES
        for plant in PLANTS
    }

    def outcome(case, plant):
        result = named[case, plant]
        return SimpleNamespace(result=result, summary={"max_tracking_error": 1e-3})

    def summary(group, case, plant, **changes):
        return {"max_tracking_error": 1e-3 * (2.0 if plant == "massive" else 1.0)}

    return SimpleNamespace(settings=Settings.fast(), named=outcome, summary=summary)


def assert_printed(fig) -> None:
    """At most two columns wide, and no text below 7 pt at that size."""
    assert fig.get_figwidth() <= 7.2
    assert smallest_font(fig) >= 7.0


def test_anchor_places_name_the_frames_corners():
    anchors = np.array([[0.0, 0.0], [40.0, 0.0], [40.0, 10.0], [0.0, 10.0], [20.0, 10.0]])
    assert paper.anchor_places(anchors) == [
        "lower left",
        "lower right",
        "upper right",
        "upper left",
        "upper",
    ]


def test_fig4_keys_cables_by_place_with_the_styles_off_the_data(stand_in, tmp_path, saved):
    paper.figure_tensions(stand_in, tmp_path, ("png",))
    fig = saved[-1]
    labels = [t.get_text() for t in legend_of(fig).get_texts()]
    assert labels[:4] == [
        "cable 1, lower left anchor",
        "cable 2, lower right anchor",
        "cable 3, upper right anchor",
        "cable 4, upper left anchor",
    ]
    assert len(labels) <= 8 and not any("case 2 (" in text for text in labels)
    assert_key_off_the_axes(fig)
    assert_printed(fig)
    assert len({ax.get_ylim() for ax in fig.axes}) == 1  # one tension axis for all panels


def drawn_sag(ax) -> float:
    """The largest distance of a drawn cable from its chord [m] in a frame axes."""
    cables = [  # the cables' lines (not the anchors' markers)
        line.get_xydata()
        for line in ax.lines
        if len(line.get_xydata()) > 2 and line.get_linestyle() != "None"
    ]
    assert len(cables) == 4
    largest = 0.0
    for c in cables:
        chord = (c[-1] - c[0]) / np.linalg.norm(c[-1] - c[0])
        offset = c - c[0]
        largest = max(largest, np.abs(chord[0] * offset[:, 1] - chord[1] * offset[:, 0]).max())
    return largest


def test_fig5_frames_show_the_sag(stand_in, tmp_path, saved):
    """True to scale, millimetres of sag on a 40 m frame drew straight lines."""
    paper.figure_shapes(stand_in, tmp_path, ("png",))
    fig = saved[-1]
    frames = [ax for ax in fig.axes if ax.get_xlabel().startswith("y [m]")]
    assert len(frames) == 8
    for row in (frames[:4], frames[4:]):  # a case: one factor for its instants
        largest = max(drawn_sag(ax) for ax in row)
        size = np.ptp(row[0].get_xlim())
        # the factor brings the largest sag to 4 % of the frame, rounded down to 1, 2, 5 × 10^k
        assert largest >= 0.04 / 2.5 * 40 / 44 * size, (row[0].get_title(), largest, size)
        assert all("sag ×" in ax.get_xlabel() for ax in row)
    assert_key_off_the_axes(fig)
    assert_printed(fig)


def test_fig6_has_a_short_key_off_the_data(stand_in, tmp_path, saved):
    paper.figure_sensitivity(stand_in, tmp_path, ("png",))
    fig = saved[-1]
    assert len(legend_of(fig).get_texts()) <= 6  # it had 9
    assert_key_off_the_axes(fig)
    assert_printed(fig)
    assert all(not any("$" in t for t in tick_texts(ax.yaxis)) for ax in fig.axes)


def test_fig2_draws_the_desired_path_above_the_runs(stand_in, tmp_path, saved):
    paper.figure_paths(stand_in, tmp_path, ("png",))
    fig = saved[-1]
    for ax in fig.axes:
        desired = [line for line in ax.lines if line.get_label() == "desired"]
        runs = [line for line in ax.lines if line.get_label() != "desired"]
        assert len(desired) == 1 and len(runs) == 2
        assert all(desired[0].get_zorder() > line.get_zorder() for line in runs)
    assert_printed(fig)


def test_fig3_and_fig7_are_printable(stand_in, tmp_path, saved, monkeypatch):
    from cdpr.reproduce import compensation

    paper.figure_errors(stand_in, tmp_path, ("png",))
    assert_printed(saved[-1])
    assert_key_off_the_axes(saved[-1])
    made_up = lambda rep, case, kind, w, plant="massive": 1e-3 * w  # noqa: E731
    monkeypatch.setattr(compensation, "kind_error", made_up)
    paper.figure_controllers(stand_in, tmp_path, ("png",))
    assert_printed(saved[-1])
    assert_key_off_the_axes(saved[-1])


def test_the_animations_ee_path_is_no_cables_colour(stand_in, tmp_path, monkeypatch):
    from matplotlib.colors import to_rgba

    made = []

    def keep(**kwargs):
        fig = figure(**kwargs)
        made.append(fig)
        return fig

    monkeypatch.setattr(paper, "figure", keep)
    paper.animation(stand_in, tmp_path, fps=2)
    (ax,) = made[0].axes
    (trace,) = [line for line in ax.lines if line.get_label() == "EE path so far"]
    cables = {tuple(c) for c in colors(4)}
    assert tuple(to_rgba(trace.get_color())) not in cables


def test_the_animations_frames_are_the_figure_drawn_afresh(stand_in, tmp_path, monkeypatch):
    """Each frame, drawn over a background kept from the first draw, has exactly the pixels
    of the whole figure drawn anew by matplotlib (as its own movie writer grabs a frame),
    with the EE moved across the whole axes: over gridlines, the path and the cables."""

    from matplotlib.patches import Polygon
    from PIL import Image

    blitted = paper.blitted_frames
    compared = []

    def against_full_draws(fig, moving, update, frames, keep=None):
        (body,) = [artist for artist in moving if isinstance(artist, Polygon)]
        ax = body.axes
        (y0, y1), (z0, z1) = ax.get_xlim(), ax.get_ylim()
        ys = [y for y in ax.get_xticks() if y0 < y < y1]  # where gridlines cross
        zs = [z for z in ax.get_yticks() if z0 < z < z1]
        places = [(ys[k % len(ys)], zs[k // len(ys) % len(zs)]) for k in range(len(frames))]

        def moved(frame):
            update(frame)
            corners = body.get_xy()
            k = list(frames).index(frame)
            body.set_xy(corners - corners.mean(axis=0) + np.array(places[k]))

        images = blitted(fig, moving, moved, frames)
        for artist in moving:
            artist.set_animated(False)
        for frame, image in zip(frames, images, strict=True):
            moved(frame)
            assert_drawn_afresh(fig, image, frame)
            compared.append(frame)
        return images

    monkeypatch.setattr(paper, "blitted_frames", against_full_draws)
    with styled():  # as cdpr reproduce draws it: with the style's grid
        gif = paper.animation(stand_in, tmp_path, fps=20)
    assert len(compared) >= 6
    with Image.open(gif) as read:
        # shapes 40 ms apart at 20 frames/s: each shown, shown 40 ms (real time)
        assert read.n_frames == len(compared) and read.info["duration"] == 40


# -- workspace map ----------------------------------------------------------------------------


def test_singular_poses_are_drawn_only_where_they_bound_a_feasible_region():
    """A singular column through a feasible block and a singular row above it, past it: only
    the poses beside feasible ones are drawn."""
    import xarray as xr

    shape = (1, 8, 8)  # theta, z, y
    feasible = np.zeros(shape, dtype=bool)
    feasible[0, 0:5, 1:7] = True  # rows z 0–4, columns y 1–6
    singular = np.zeros(shape, dtype=bool)
    singular[0, :, 4] = True  # a column through the block ...
    singular[0, 7, :] = True  # ... and a row two rows above it
    feasible &= ~singular  # a singular pose is never feasible
    ds = xr.Dataset(
        {
            "singular": (("theta", "z", "y"), singular),
            "feasible_massless": (("theta", "z", "y"), feasible),
            "feasible_massive": (("theta", "z", "y"), np.zeros(shape, dtype=bool)),
        }
    )
    drawn = singular_to_draw(ds)
    expected = np.zeros((8, 8), dtype=bool)
    expected[0:6, 4] = True  # beside the block: z 0–4, and z 5 diagonal to z 4
    np.testing.assert_array_equal(drawn, expected)


def test_the_sag_below_a_chord_in_space_is_along_its_downward_normal():
    """A cable whose midpoint hangs d below a level chord sags d there; on a chord rising at
    30° a vertical offset d sags d cos 30° (its part normal to the chord in the vertical
    plane), one across the plane nothing; a straight cable nothing; a vertical chord's sag
    is along −x."""
    from cdpr.plots.style import sag_below_chord

    sigma = np.linspace(0.0, 1.0, 11)[:, None]
    d = 0.05
    bump = np.sin(np.pi * sigma)  # (11, 1)
    level = np.array([3.0, 4.0, 0.0]) * sigma
    rising = np.array([np.cos(np.pi / 6), 0.0, np.sin(np.pi / 6)]) * 10 * sigma
    vertical = np.array([0.0, 0.0, 5.0]) * sigma
    shapes = np.array(
        [
            level - d * bump * [0, 0, 1],
            rising - d * bump * [0, 0, 1],
            rising + d * bump * [0, 1, 0],
            rising,
            vertical - d * bump * [1, 0, 0],
        ]
    )
    sag = sag_below_chord(shapes)
    np.testing.assert_allclose(sag[0], d * bump[:, 0], atol=1e-15)
    np.testing.assert_allclose(sag[1], d * np.cos(np.pi / 6) * bump[:, 0], atol=1e-15)
    np.testing.assert_allclose(sag[2:4], 0.0, atol=1e-15)
    np.testing.assert_allclose(sag[4], d * bump[:, 0], atol=1e-15)


def test_a_spatial_run_on_massive_cables_draws_its_cables_as_they_hang(tmp_path):
    """CoGiRo for 0.2 s on both plants: the comparison includes the cable-shape figure (the
    massive run's, three views and the sag below each chord)."""
    from cdpr.plots import plot_comparison

    scenario = cdpr.load("cogiro").override({"simulation.duration": 0.2})
    runs = {plant: cdpr.simulate(scenario, plant) for plant in ("massless", "massive")}
    files = plot_comparison(runs, tmp_path)
    assert tmp_path / "comparison-shapes.png" in files
