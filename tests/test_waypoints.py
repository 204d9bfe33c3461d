"""Waypoint paths: a spline through points travelled by arc length, in scenarios and both loops
(the polyline with rounded corners: tests/test_polyline.py)."""

import numpy as np
import pytest
from helpers import assert_same_run

import cdpr
from cdpr.scenario import ScenarioError
from cdpr.trajectory import DoubleS, LinePath, Trajectory, WaypointPath


@pytest.mark.parametrize("interpolation", ["spline", "polyline"])
def test_points_on_a_line_give_the_line(interpolation):
    line = LinePath((18.0, 4.0), (23.0, 6.0))
    points = ((18.0, 4.0), (19.0, 4.4), (21.5, 5.4), (23.0, 6.0))
    path = WaypointPath(points, interpolation=interpolation)
    assert path.length == pytest.approx(line.length, rel=1e-14)
    s = np.linspace(0.0, line.length, 101)
    v, a = np.linspace(0.0, 3.0, 101), np.linspace(-2.0, 2.0, 101)
    for got, expected in zip(path.evaluate(s, v, a), line.evaluate(s, v, a), strict=True):
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("interpolation", ["spline", "polyline"])
def test_arc_length_parametrisation_is_exact(interpolation):
    """|dp/ds| = 1, and p_s, p_ss agree with central differences of the position in s."""
    points = ((2.0, 1.0), (4.0, 3.0), (7.0, 2.5), (8.0, 5.0), (6.0, 7.0))
    path = WaypointPath(points, interpolation=interpolation)
    s = np.linspace(0.05, path.length - 0.05, 40)
    one, zero = np.ones_like(s), np.zeros_like(s)
    position, tangent, _ = path.evaluate(s, one, zero)
    _, _, curvature = path.evaluate(s, one, zero)
    np.testing.assert_allclose(np.linalg.norm(tangent, axis=1), 1.0, rtol=0, atol=1e-12)
    h = 1e-4
    ahead, behind = path.evaluate(s + h, one, zero)[0], path.evaluate(s - h, one, zero)[0]
    np.testing.assert_allclose((ahead - behind) / (2 * h), tangent, rtol=0, atol=1e-7)
    second = (ahead - 2 * position + behind) / h**2
    np.testing.assert_allclose(second, curvature, rtol=0, atol=1e-5 * np.abs(curvature).max())
    # u(s) inverts the arc length S(u) (16-point Gauss–Legendre over the table's intervals)
    s_fine = np.linspace(0.0, path.length, 5001)
    np.testing.assert_allclose(
        path.arc_length(path.parameter(s_fine)), s_fine, rtol=0, atol=1e-12 * path.length
    )
    # the arc length from fine chords of the curve (an independent quadrature)
    u = np.linspace(0.0, path.knots[-1], 400_001)
    chords = np.linalg.norm(np.diff(path.curve(u), axis=0), axis=1).sum()
    assert path.length == pytest.approx(chords, rel=1e-9)


@pytest.mark.parametrize("radius", [None, 0.05])
def test_the_arc_length_holds_round_sharp_corners(radius):
    """Corners turning 124-167° (a blend's |p'| dips to cos of half the turn, down to 0.11):
    S(u) against scipy's adaptive quadrature of |p'| to 1e-11 m (the 16-point rule over a
    whole blend was out by up to 2 cm on such paths), u(S(u)) = u to 1e-12 of the parameter
    range, and p_s the central difference of the position in s there to 1e-7 (the code before
    this test: 7e-3)."""
    from scipy.integrate import quad

    points = ((0.0, 0.0), (9.0, 1.0), (0.5, 3.0), (9.5, 4.5), (1.0, 5.0), (4.0, 9.0))
    path = WaypointPath(points, interpolation="polyline", corner_radius=radius)
    speed = lambda x: path._speed(np.array([x]))[0]  # noqa: E731
    u = np.linspace(0.0, path.knots[-1], 61)[1:]
    starts = np.concatenate([[0.0], u[:-1]])
    pieces = [
        quad(speed, a, b, epsabs=1e-13, epsrel=1e-13, limit=400)[0]
        for a, b in zip(starts, u, strict=True)
    ]
    exact = np.cumsum(pieces)
    np.testing.assert_allclose(path.arc_length(u), exact, rtol=0, atol=1e-11)
    np.testing.assert_allclose(path.parameter(exact), u, rtol=0, atol=1e-12 * path.knots[-1])
    s = exact[:-1]
    one, zero, h = np.ones_like(s), np.zeros_like(s), 1e-5  # h² |p_sss| / 6 ≤ 1e-8 here
    tangent = path.evaluate(s, one, zero)[1]
    ahead, behind = path.evaluate(s + h, one, zero)[0], path.evaluate(s - h, one, zero)[0]
    np.testing.assert_allclose((ahead - behind) / (2 * h), tangent, rtol=0, atol=1e-7)


def test_closed_splines_through_circle_points_converge_to_the_circle():
    """Cubic splines converge at fourth order in position and length, second in curvature
    (h = 2π R / n): the measured slopes over n = 16 … 128 points."""
    radius, centre = 2.5, np.array([20.0, 5.0])
    counts = np.array([16, 32, 64, 128])
    errors = []
    for n in counts:
        angles = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        points = centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])
        path = WaypointPath(tuple(map(tuple, points)), closed=True, interpolation="spline")
        s = np.linspace(0.0, path.length, 4000)
        position, _, curvature = path.evaluate(s, np.ones_like(s), np.zeros_like(s))
        errors.append(
            [
                abs(path.length / (2 * np.pi * radius) - 1),
                np.abs(np.linalg.norm(position - centre, axis=1) - radius).max(),
                np.abs(radius * np.linalg.norm(curvature, axis=1) - 1).max(),
            ]
        )
    slopes = -np.polyfit(np.log(counts), np.log(np.array(errors)), 1)[0]
    np.testing.assert_allclose(slopes, [4.0, 4.0, 2.0], atol=0.1)
    assert errors[-1][1] < 1e-7 * radius


def test_the_double_s_law_runs_along_the_spline():
    path = WaypointPath(((18.0, 4.0), (20.0, 6.0), (23.0, 5.0)))
    law = DoubleS(path.length, 3.0, 6.0, 30.0)
    trajectory = Trajectory(path, law, 0.1, 0.5)
    t = np.linspace(0.0, trajectory.duration, 2001)
    pose, rate, _ = trajectory(t)
    speed = np.linalg.norm(rate[:, :2], axis=1)
    assert speed.max() <= 3.0 * (1 + 1e-12)
    np.testing.assert_allclose(pose[0, :2], (18.0, 4.0), atol=1e-12)
    np.testing.assert_allclose(pose[-1, :2], (23.0, 5.0), atol=1e-12)
    assert np.all(pose[:, 2] == 0.1)
    samples = trajectory.sample(t[:, None])
    assert samples.shape == (len(t), 1, 3, 3)
    np.testing.assert_allclose(samples[:, 0, 0], pose, rtol=1e-15, atol=0)


WAYPOINTS = {
    "trajectory.path": "waypoints",
    "trajectory.center": None,
    "trajectory.radius": None,
    "trajectory.points": [[18.0, 4.0], [20.0, 6.5], [23.0, 5.0], [21.0, 3.5]],
}


def test_scenarios_take_waypoints_and_name_their_problems():
    s = cdpr.load("paper-case1").override(WAYPOINTS)
    assert isinstance(s.make_trajectory().path, WaypointPath)
    with pytest.raises(ScenarioError, match="trajectory.points = None: required"):
        cdpr.load("paper-case1").override(WAYPOINTS | {"trajectory.points": None})
    with pytest.raises(ScenarioError, match="trajectory.closed = True: not used by path"):
        cdpr.load("paper-case1").override({"trajectory.closed": True})
    with pytest.raises(ScenarioError, match="trajectory.points .*leaves the frame"):
        cdpr.load("paper-case1").override(WAYPOINTS | {"trajectory.points": [[20, 5], [45, 5]]})
    with pytest.raises(ScenarioError, match="coincide"):
        cdpr.load("paper-case1").override(WAYPOINTS | {"trajectory.points": [[20, 5], [20, 5]]})


@pytest.mark.parametrize("interpolation", ["spline", "polyline"])
def test_a_waypoint_path_runs_in_the_compiled_loop_as_in_the_python_loop(interpolation):
    s = cdpr.load("paper-case1").override(
        WAYPOINTS | {"simulation.duration": 0.8, "trajectory.interpolation": interpolation}
    )
    fast = cdpr.simulate(s, "massive")
    slow = cdpr.simulate(s, "massive", engine="python")
    assert fast.metadata["engine"] == "compiled"
    assert_same_run(fast, slow, 1e-12, pose_tol=1e-13)  # as the circle's (test_compiled)
    assert fast.max_tracking_error < 0.06  # [m]: the loop follows the corners
