"""Waypoint paths that stay where they are put: the polyline with rounded corners (the
default), the report of a spline leaving its waypoints' hull, stored runs made before it."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from helpers import flat_text, invoke
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import cdpr
from cdpr.hull import outside_hull
from cdpr.scenario import ScenarioError
from cdpr.trajectory import DoubleS, Trajectory
from cdpr.waypoints import WaypointPath, hull_warning

SQUARE = ((8.0, 4.0), (16.0, 4.0), (16.0, 8.0), (8.0, 8.0))  # the tutorial's loop


def sampled(path, count=20001):
    """Position, unit tangent and curvature vector p_ss at ``count`` arc lengths [m]."""
    s = np.linspace(0.0, path.length, count)
    return s, *path.evaluate(s, np.ones_like(s), np.zeros_like(s))


def inside_square(positions, corners, tolerance):
    low, high = np.min(corners, axis=0), np.max(corners, axis=0)
    return np.all((positions >= low - tolerance) & (positions <= high + tolerance))


coordinate = st.floats(0.0, 10.0, allow_nan=False)
waypoints = st.lists(st.tuples(coordinate, coordinate), min_size=3, max_size=7)


@settings(max_examples=60, deadline=None)
@given(
    waypoints,
    st.booleans(),
    st.one_of(st.none(), st.floats(0.01, 20.0)),
)
def test_a_polyline_never_leaves_its_waypoints_hull(points, closed, radius):
    """On any waypoints (consecutive ones at least 0.1 m apart, no turn back within 2°), every
    point of the path satisfies the inequalities of scipy's hull of the waypoints, and the
    path starts and ends at rest on its first and last waypoint."""
    from scipy.spatial import ConvexHull, QhullError

    p = np.array(points)
    ring = np.vstack([p, p[:1]]) if closed else p
    gaps = np.diff(ring, axis=0)
    assume(np.all(np.linalg.norm(gaps, axis=1) > 0.1))
    units = gaps / np.linalg.norm(gaps, axis=1)[:, None]
    assume(np.all(np.einsum("ij,ij->i", units[:-1], units[1:]) > np.cos(np.radians(178))))
    try:
        hull = ConvexHull(p)
    except QhullError:
        assume(False)
    assume(hull.volume > 1e-3)
    path = WaypointPath(tuple(points), closed, "polyline", radius)
    _, position, *_ = sampled(path, 4001)
    assert (position @ hull.equations[:, :2].T + hull.equations[:, 2]).max() <= 1e-9
    np.testing.assert_allclose(position[0], p[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(position[-1], p[0] if closed else p[-1], rtol=0, atol=1e-12)


def test_the_tutorials_square_loop_stays_in_its_square_and_the_spline_does_not():
    """The periodic spline overshoots the 8 × 4 m square by 12/7 m above and below (a hand
    solution of the periodic spline through a rectangle's corners: z'' = ∓ 6·4/8² at the
    corners, z = 8 + (12/7) in the middle of the long sides is scipy's value too); the
    polyline stays in it."""
    from scipy.interpolate import CubicSpline

    ring = np.vstack([SQUARE, SQUARE[:1]])
    knots = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(ring, axis=0), axis=1))])
    reference = CubicSpline(knots, ring, bc_type="periodic")(np.linspace(0, knots[-1], 24001))
    overshoot = reference[:, 1].max() - 8.0
    assert overshoot == pytest.approx(12 / 7, rel=1e-6)
    spline = WaypointPath(SQUARE, True, "spline")
    _, position, *_ = sampled(spline)
    spline_position = position
    assert position[:, 1].max() - 8.0 == pytest.approx(12 / 7, rel=1e-6)
    assert not inside_square(position, SQUARE, 0.1)
    polyline = WaypointPath(SQUARE, True)
    _, position, *_ = sampled(polyline)
    assert inside_square(position, SQUARE, 1e-12)
    assert hull_warning(polyline) is None
    advice = hull_warning(spline)
    assert "leaves their convex hull by 1.71 m at (y, z) = (12, 9.714) m" in advice
    text = flat_text(Path(__file__).parents[1] / "docs" / "model.md")  # scipy's spline's reach
    assert f"reaches z = 8 + 12/7 m and y = {reference[:, 0].max():.1f} m" in text
    tutorial = flat_text(Path(__file__).parents[1] / "docs" / "tutorial.md")
    top, right = spline_position[:, 1].max(), spline_position[:, 0].max()
    reach = f"it reaches z = {top:.2f} m and y = {right:.1f} m, {top - 8.0:.1f} m above"
    assert reach + " the rectangle" in tutorial


def test_a_shape_preserving_spline_still_leaves_the_hull():
    """docs/model.md: scipy's PCHIP in each coordinate over the chord length, through
    (0, 0), (4, 1), (1, 4) m, passes outside their triangle (how far: its largest signed
    distance beyond the hull's edges, on 20 001 samples)."""
    from scipy.interpolate import PchipInterpolator
    from scipy.spatial import ConvexHull

    points = np.array([[0.0, 0.0], [4.0, 1.0], [1.0, 4.0]])
    knots = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    curve = PchipInterpolator(knots, points)(np.linspace(0, knots[-1], 20001))
    hull = ConvexHull(points)
    outside = (curve @ hull.equations[:, :2].T + hull.equations[:, 2]).max()
    text = flat_text(Path(__file__).parents[1] / "docs" / "model.md")
    assert f"(0, 0), (4, 1), (1, 4) m, PCHIP passes {outside:.2f} m outside it" in text


@pytest.mark.parametrize(
    ("radius", "expected"), [(None, 2 * 0.5 / (1.5 * np.sqrt(0.5))), (0.5, 0.5)]
)
def test_the_corners_radius_of_curvature_is_the_one_asked_for(radius, expected):
    """Measured from second differences of the positions: the smallest radius of curvature is
    corner_radius (0.5 m fits the square's corners); unset, the blends take half of the 4 m
    sides, d = 2 m, and the radius is d cos²(45°) / (1.5 sin 45°). The path passes
    (3/8) d sin 45° inside the corner (the Bézier's midpoint). The curvature is continuous:
    its largest jump between samples halves when the samples are twice as dense."""
    path = WaypointPath(SQUARE, True, "polyline", radius)
    jumps = []
    for count in (20001, 40001):
        s, position, *_ = sampled(path, count)
        h = s[1] - s[0]
        second = (position[2:] - 2 * position[1:-1] + position[:-2]) / h**2
        curvature = np.linalg.norm(second, axis=1)
        jumps.append(np.abs(np.diff(curvature)).max())
    assert 1 / curvature.max() == pytest.approx(expected, rel=1e-4)
    d = 1.5 * expected * np.sin(np.pi / 4) / np.cos(np.pi / 4) ** 2  # the blend's length
    inside = np.linalg.norm(position - SQUARE[1], axis=1).min()
    assert inside == pytest.approx(3 / 8 * d * np.sin(np.pi / 4), rel=1e-6)
    if radius is None:  # the tutorial's square loop
        tutorial = flat_text(Path(__file__).parents[1] / "docs" / "tutorial.md")
        told = f"here {d:g} m of each side, a radius of {expected:.2f} m, passing "
        assert told + f"{inside:.2f} m inside the corner" in tutorial
    assert jumps[1] == pytest.approx(jumps[0] / 2, rel=0.05)
    assert jumps[1] < 0.01 * curvature.max()  # an arc's would be all of it


def test_the_feedforward_acceleration_is_continuous_round_the_corners():
    """The double-S law along the polyline at 2 m/s: the reference acceleration's largest step
    between ticks halves with the tick (continuous; an arc of the corners' 0.5 m radius would
    jump by v²/r = 8 m/s² at its ends), and its largest value is that v²/r."""
    path = WaypointPath(SQUARE, True, "polyline", 0.5)
    law = DoubleS(path.length, 2.0, 3.0, 12.0)
    steps = []
    for tick in (1e-3, 5e-4):
        t = np.arange(0.0, law.duration, tick)
        acceleration = Trajectory(path, law).sample(t)[:, 2, :2]
        steps.append(np.linalg.norm(np.diff(acceleration, axis=0), axis=1).max())
    assert steps[1] == pytest.approx(steps[0] / 2, rel=0.05)
    assert steps[0] < 0.1  # [m/s²]
    assert np.linalg.norm(acceleration, axis=1).max() == pytest.approx(2.0**2 / 0.5, rel=1e-4)


@pytest.mark.parametrize("turn", [180.0, 179.999, 179.9, 179.0])
def test_a_polyline_that_turns_back_on_itself_is_refused(turn):
    """Beyond 178.85° (cos(θ/2) = 1e-2) a corner is refused with one line naming it; 179.7°
    and more broke the arc-length table with scipy's own message."""
    back = np.radians(180.0 - turn)
    third = (2.0 - np.cos(back), np.sin(back))
    with pytest.raises(
        ValueError, match=r"points\[1\]: the path turns back on itself .* at most 178.85°"
    ):
        WaypointPath(((0.0, 0.0), (2.0, 0.0), third))


def test_a_sharp_corner_within_the_limit_is_rounded():
    back = np.radians(180.0 - 178.0)
    path = WaypointPath(((0.0, 0.0), (2.0, 0.0), (2.0 - np.cos(back), np.sin(back))))
    # the legs (2 m and 1 m) less the blend's 0.5 m on each, at least; the legs, at most
    assert 3.0 - 2 * 0.5 < path.length < 3.0


def test_the_hull_distance_against_a_hand_count():
    square = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [1.0, 1.0]])
    positions = [[1.0, 1.0], [1.0, -0.5], [3.0, 3.0], [-1.0, 1.0], [2.0, 2.0]]
    np.testing.assert_allclose(
        outside_hull(square, positions), [0.0, 0.5, np.sqrt(2), 1.0, 0.0], rtol=0, atol=1e-15
    )
    segment = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 3.0]])
    np.testing.assert_allclose(
        outside_hull(segment, [[2.0, 2.0], [4.0, 3.0], [0.0, 2.0]]),
        [0.0, 1.0, np.sqrt(2)],
        rtol=0,
        atol=1e-12,
    )


WAYPOINTS = {
    "trajectory.path": "waypoints",
    "trajectory.center": None,
    "trajectory.radius": None,
    "trajectory.points": [[18.0, 4.0], [23.0, 4.0], [23.0, 6.0], [18.0, 6.0]],
    "trajectory.closed": True,
}


def test_scenarios_join_waypoints_by_a_polyline_unless_told_otherwise():
    base = cdpr.load("paper-case1").override(WAYPOINTS)
    path = base.make_trajectory().path
    assert path.interpolation == "polyline" and path.corner_radius is None
    assert "interpolation" not in base.to_toml()  # circles' files and digests stay as they were
    spline = base.override({"trajectory.interpolation": "spline"}).make_trajectory().path
    assert spline.interpolation == "spline"
    scaled = base.override({"trajectory.corner_radius": 0.4, "robot.scale": 0.5})
    assert scaled.make_trajectory().path.corner_radius == pytest.approx(0.2, rel=1e-15)
    with pytest.raises(ScenarioError, match="trajectory.interpolation = 'spline': not used by"):
        cdpr.load("paper-case1").override({"trajectory.interpolation": "spline"})
    with pytest.raises(ScenarioError, match="corner_radius = 1.0: not used by interpolation"):
        base.override({"trajectory.interpolation": "spline", "trajectory.corner_radius": 1.0})
    with pytest.raises(ScenarioError, match="trajectory.interpolation = 'bezier': Input should"):
        base.override({"trajectory.interpolation": "bezier"})


def test_validate_and_check_report_a_spline_leaving_its_waypoints_hull(tmp_path):
    from cdpr.preflight import check

    spline = cdpr.load("paper-case1").override(
        WAYPOINTS | {"trajectory.interpolation": "spline", "simulation.duration": 2.0}
    )
    polyline = spline.override({"trajectory.interpolation": None})
    for scenario, name in ((spline, "spline.toml"), (polyline, "polyline.toml")):
        (tmp_path / name).write_text(scenario.to_toml())
    done = invoke("validate", str(tmp_path / "spline.toml"))
    assert done.exit_code == 0 and "leaves their convex hull by" in done.stderr
    quiet = invoke("validate", str(tmp_path / "polyline.toml"))
    assert quiet.exit_code == 0 and "hull" not in quiet.output
    findings = {f.kind: f for f in check(spline, frequencies=False).findings}
    assert not findings["path-hull"].problem
    assert "path-hull" not in {f.kind for f in check(polyline, frequencies=False).findings}


def test_a_result_made_when_waypoints_were_splines_reruns_its_spline():
    scenario = cdpr.load("paper-case1").override(WAYPOINTS | {"simulation.duration": 0.05})
    result = cdpr.simulate(scenario, "massless")
    assert result.metadata["waypoints"]["interpolation"] == "polyline"
    np.testing.assert_array_equal(result.waypoints, WAYPOINTS["trajectory.points"])
    now, _, notes = result.stored_run("new.nc")
    assert now == scenario and notes == []
    old = dataclasses.replace(result, metadata=dict(result.metadata))
    del old.metadata["waypoints"]
    pinned, _, notes = old.stored_run("old.nc")
    assert pinned.make_trajectory().path.interpolation == "spline"
    assert len(notes) == 1 and 'trajectory.interpolation = "spline"' in notes[0]
    np.testing.assert_array_equal(old.waypoints, WAYPOINTS["trajectory.points"])


def test_path_figures_draw_the_waypoints():
    from matplotlib.figure import Figure

    from cdpr.plots.results import plot_paths

    scenario = cdpr.load("paper-case1").override(WAYPOINTS | {"simulation.duration": 0.05})
    result = cdpr.simulate(scenario, "massless")
    ax = Figure().subplots()
    plot_paths({"": result}, ax)
    (marks,) = [line for line in ax.get_lines() if line.get_label() == "waypoints"]
    np.testing.assert_array_equal(marks.get_xydata(), WAYPOINTS["trajectory.points"])
    circle = cdpr.load("paper-case1").override({"simulation.duration": 0.05})
    circle = cdpr.simulate(circle, "massless")
    ax = Figure().subplots()
    plot_paths({"": circle}, ax)
    assert "waypoints" not in [line.get_label() for line in ax.get_lines()]


def test_a_blend_is_the_quartic_bezier_of_its_control_points():
    """The blend's power coefficients against scipy's Bernstein polynomial through the control
    points C − d a, C − d a/2, C, C + d b/2, C + d b (here d = 1 m, half the shorter side)."""
    from scipy.interpolate import BPoly

    path = WaypointPath(((0.0, 0.0), (2.0, 0.0), (2.0, 3.0)))
    controls = np.array([[1.0, 0.0], [1.5, 0.0], [2.0, 0.0], [2.0, 0.5], [2.0, 1.0]])
    bezier = BPoly(controls[:, None, :], [0.0, 2.0])
    x = np.linspace(0.0, 2.0, 101)
    np.testing.assert_allclose(path.curve(1.0 + x), bezier(x), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(path.knots, [0.0, 1.0, 3.0, 5.0])


def test_tensions_out_of_limits_are_traced_to_the_splines_overshoot(tmp_path):
    """A spline round [18, 22] × [1.2, 3] on case 1's robot dips to z = 0.33 m, where the
    motion needs tensions outside the limits: ``cdpr run`` (its pre-flight check) says that
    they come where the path leaves its waypoints' hull; the polyline through the same
    points needs none."""
    from cdpr.preflight import check

    low = {
        "trajectory.points": [[18.0, 1.2], [22.0, 1.2], [22.0, 3.0], [18.0, 3.0]],
        "trajectory.v_max": 3.0,
        "trajectory.a_max": 6.0,
        "simulation.duration": 1.2,
    }
    spline = cdpr.load("paper-case1").override(
        WAYPOINTS | low | {"trajectory.interpolation": "spline"}
    )
    (tmp_path / "low.toml").write_text(spline.to_toml())
    done = invoke(
        "run",
        str(tmp_path / "low.toml"),
        "--plant",
        "massless",
        "--no-figures",
        "--out",
        str(tmp_path / "out"),
    )
    assert "even with massless cables the motion needs tensions outside" in done.stderr
    assert "leaves their convex hull by 0.87 m at (y, z) = (20, 0.33" in done.stderr
    assert "come where the path is outside the hull" in done.stderr
    polyline = spline.override({"trajectory.interpolation": None})
    kinds = {f.kind for f in check(polyline, frequencies=False).findings}
    assert not kinds & {"infeasible-massless", "infeasible-massive", "path-hull"}


def test_a_spline_out_of_the_frame_is_told_its_overshoot():
    """A rectangle [3, 9] × [1.5, 4.5] on the tutorial's six-cable robot: the spline dips to
    z = 1.5 − 9/7 m, out of the frame, and the error says so; the polyline fits."""
    anchors = [[0.0, 0.0], [12.0, 0.0], [24.0, 0.0], [24.0, 12.0], [12.0, 12.0], [0.0, 12.0]]
    six = cdpr.load("paper-case1").override(
        WAYPOINTS
        | {
            "robot.anchors": anchors,
            "robot.attachments": [
                [-0.3, -0.3],
                [0, -0.3],
                [0.3, -0.3],
                [0.3, 0.3],
                [0, 0.3],
                [-0.3, 0.3],
            ],
            "trajectory.points": [[3.0, 1.5], [9.0, 1.5], [9.0, 4.5], [3.0, 4.5]],
        }
    )
    assert six.make_trajectory().path.interpolation == "polyline"
    with pytest.raises(
        ScenarioError,
        match=r"leaves the frame .* by 1.29 m at \(y, z\) = \(6, "
        r"0.2143\) m",
    ):
        six.override({"trajectory.interpolation": "spline"})


def test_a_result_stored_before_the_polyline_reruns_the_path_it_ran():
    """tests/data/square-loop-spline-0.1.0.nc: 0.3 s of the tutorial's loop on the massless
    plant, written by cdpr before waypoints had an interpolation (its scenario has no such
    key). Rerun from the file, the reference is the stored one to the last bit, and the pose
    to round-off (1e-12 m: the compiled loop's last bits differ between processors, measured
    4e-17 m); the polyline would have run another."""
    stored = cdpr.Result.load(Path(__file__).parent / "data" / "square-loop-spline-0.1.0.nc")
    assert "interpolation" not in stored.metadata["scenario"]
    scenario, plant, notes = stored.stored_run("old.nc")
    assert len(notes) == 1 and "always joined by a cubic spline" in notes[0]
    rerun = cdpr.simulate(scenario, plant)
    np.testing.assert_array_equal(rerun.reference, stored.reference)
    np.testing.assert_allclose(rerun.pose, stored.pose, rtol=0.0, atol=1e-12)
    polyline = cdpr.simulate(scenario.override({"trajectory.interpolation": None}), plant)
    assert np.abs(polyline.reference - stored.reference).max() > 1e-5
