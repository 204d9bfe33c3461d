"""Trajectories in space: circles in any plane, lines and waypoints in 3-D, and the
orientation turned by slerp under the path's double-S law, each against a reference outside
the code (the geometry of a circle, the plane's own paths, scipy's Slerp, finite
differences)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from cdpr.orientation import Turn, from_angles, rpy_deg
from cdpr.trajectory import CirclePath, DoubleS, LinePath, Trajectory
from cdpr.waypoints import WaypointPath

LAW = dict(v_max=0.8, a_max=1.5, j_max=8.0)
CORNERS = ((0.0, 0.0), (1.2, 0.1), (1.5, 1.0), (0.4, 1.3))


def trajectory(path, turn=None, hold=0.5) -> Trajectory:
    law = DoubleS(path.length, **LAW)
    return Trajectory(path, law, turn if turn is not None else 0.0, hold)


def test_a_circle_in_a_tilted_plane_is_a_circle_there():
    normal = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    centre = np.array([1.0, -2.0, 3.0])
    path = CirclePath(tuple(centre), 0.7, 0.4, -1, 1.25, tuple(normal))
    s = np.linspace(0.0, path.length, 201)
    position, velocity, acceleration = path.evaluate(s, np.full_like(s, 0.9), np.zeros_like(s))
    offset = position - centre
    assert np.abs(np.linalg.norm(offset, axis=1) - 0.7).max() < 1e-12
    assert np.abs(offset @ normal).max() < 1e-12
    assert np.abs(np.linalg.norm(velocity, axis=1) - 0.9).max() < 1e-12
    # at constant speed the acceleration is centripetal: v²/r towards the centre
    np.testing.assert_allclose(acceleration, -(0.9**2 / 0.7) * offset / 0.7, atol=1e-12)
    # clockwise about the normal: (offset × velocity) points along −n
    assert np.all(np.cross(offset, velocity) @ normal < 0)


def test_a_horizontal_circle_starts_on_x_and_turns_counter_clockwise_seen_from_above():
    path = CirclePath((0.0, 0.0, 2.0), 1.0, normal=(0.0, 0.0, 1.0))
    (start,), (quarter,) = path.evaluate(np.array([0.0, np.pi / 2]), 1.0, 0.0)[0][:, None]
    np.testing.assert_allclose(start, [1.0, 0.0, 2.0], atol=1e-15)
    np.testing.assert_allclose(quarter, [0.0, 1.0, 2.0], atol=1e-15)


def test_a_circle_whose_normal_is_x_is_the_planes_circle():
    planar = CirclePath((5.0, 2.0), 1.5, 0.3, 1, 1.0)
    spatial = CirclePath((-4.0, 5.0, 2.0), 1.5, 0.3, 1, 1.0, (1.0, 0.0, 0.0))
    s = np.linspace(0.0, planar.length, 97)
    v, a = np.sin(s), np.cos(s)
    for flat, space in zip(planar.evaluate(s, v, a), spatial.evaluate(s, v, a), strict=True):
        np.testing.assert_allclose(space[:, 1:], flat, atol=1e-12)
    assert np.abs(spatial.evaluate(s, v, a)[0][:, 0] + 4.0).max() < 1e-15


@pytest.mark.parametrize("interpolation", ["polyline", "spline"])
def test_waypoints_in_space_are_the_planes_path_turned_into_space(interpolation):
    """A path through points in space is the planar path through the same points, written
    in the plane's coordinates and turned by a rotation: positions, velocities and
    accelerations turn with the points."""
    turn = Rotation.from_rotvec([0.4, -0.7, 0.2]).as_matrix()
    planar = WaypointPath(CORNERS, interpolation=interpolation)
    lifted = np.array([[0.0, y, z] for y, z in CORNERS]) @ turn.T + [1.0, 2.0, 3.0]
    spatial = WaypointPath(tuple(map(tuple, lifted)), interpolation=interpolation)
    assert spatial.length == pytest.approx(planar.length, rel=1e-12)
    s = np.linspace(0.0, planar.length, 301)
    v, a = np.full_like(s, 0.5), np.full_like(s, 0.2)
    shift = ([1.0, 2.0, 3.0], 0.0, 0.0)  # the points' offset moves positions only
    for flat, space, offset in zip(
        planar.evaluate(s, v, a), spatial.evaluate(s, v, a), shift, strict=True
    ):
        expected = np.column_stack([np.zeros(len(s)), flat]) @ turn.T + offset
        np.testing.assert_allclose(space, expected, atol=1e-9)


def test_a_polyline_in_space_stays_in_its_points_hull_and_a_spline_is_reported():
    points = ((0.0, 0.0, 0.0), (1.0, 0.0, 0.2), (1.0, 1.0, 1.0), (0.0, 1.0, 0.4))
    assert WaypointPath(points).hull_excursion()[0] < 1e-9
    spline = WaypointPath(points, interpolation="spline")
    distance, where = spline.hull_excursion()
    assert distance > 0.05 and where.shape == (3,)


def test_a_line_in_space_is_travelled_along_its_direction():
    path = LinePath((1.0, 2.0, 3.0), (2.0, 4.0, 5.0))
    assert path.length == pytest.approx(3.0, rel=1e-15)
    position, velocity, acceleration = path.evaluate(np.array([1.5]), np.array([2.0]), 3.0)
    np.testing.assert_allclose(position[0], [1.5, 3.0, 4.0], rtol=1e-15)
    np.testing.assert_allclose(velocity[0], [2 / 3, 4 / 3, 4 / 3], rtol=1e-15)
    np.testing.assert_allclose(acceleration[0], [1.0, 2.0, 2.0], rtol=1e-15)


def test_readable_orientations_are_the_rotations_they_name():
    yaw = Rotation.from_quat(from_angles("rpy_deg", [0.0, 0.0, 90.0]))
    np.testing.assert_allclose(yaw.apply([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-15)
    # roll about the fixed x first, then pitch about the fixed y
    turned = Rotation.from_quat(from_angles("rpy", [np.pi / 2, np.pi / 2, 0.0]))
    np.testing.assert_allclose(turned.apply([0.0, 1.0, 0.0]), [1.0, 0.0, 0.0], atol=1e-15)
    rotvec = Rotation.from_quat(from_angles("rotvec", [0.0, 0.0, -np.pi / 2]))
    np.testing.assert_allclose(rotvec.apply([1.0, 0.0, 0.0]), [0.0, -1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(rpy_deg(from_angles("rpy_deg", [10.0, -20.0, 30.0])),
                               [[10.0, -20.0, 30.0]], rtol=1e-12)  # fmt: skip
    with pytest.raises(ValueError, match="three finite numbers"):
        from_angles("rpy", [0.0, 1.0])
    with pytest.raises(ValueError, match="not one of rpy_deg, rpy, rotvec"):
        from_angles("euler", [0.0, 0.0, 0.0])


START = from_angles("rpy_deg", [5.0, -10.0, 20.0])
END = from_angles("rpy_deg", [-15.0, 25.0, 80.0])


def turning() -> Trajectory:
    path = CirclePath((0.0, 0.0, 1.0), 0.5)
    return trajectory(path, Turn(tuple(START), tuple(END)))


def test_the_turn_is_scipys_slerp_at_the_share_of_the_path_travelled():
    traj = turning()
    t = np.linspace(0.0, traj.duration, 53)
    pose = traj(t)[0]
    s = traj.law(t)[0]
    slerp = Slerp([0.0, 1.0], Rotation.from_quat([START, END]))
    expected = slerp(s / traj.path.length)
    error = (Rotation.from_quat(pose[:, 3:7]) * expected.inv()).magnitude()
    assert error.max() < 1e-12
    # the end and the hold keep the end orientation, at rest
    (last,), (rate,), (acceleration,) = traj(np.array([traj.duration]))
    assert (Rotation.from_quat(last[3:7]) * Rotation.from_quat(END).inv()).magnitude() < 1e-12
    assert np.abs(rate).max() == 0.0 and np.abs(acceleration).max() == 0.0


def test_the_turns_rates_are_its_orientations_derivatives():
    """ω against the central difference of the orientation, rotvec(R(t+h) R(t−h)ᵀ)/2h, and
    α against the central difference of ω (errors of order h²)."""
    traj = turning()
    h = 1e-4
    t = np.linspace(0.1, traj.motion_duration - 0.1, 41)
    omega, alpha = traj(t)[1][:, 3:], traj(t)[2][:, 3:]
    after, before = (Rotation.from_quat(traj(t + d)[0][:, 3:7]) for d in (h, -h))
    np.testing.assert_allclose(omega, (after * before.inv()).as_rotvec() / (2 * h), atol=1e-7)
    difference = (traj(t + h)[1][:, 3:] - traj(t - h)[1][:, 3:]) / (2 * h)
    np.testing.assert_allclose(alpha, difference, atol=1e-5)


def test_the_positions_rates_are_the_positions_derivatives_in_space():
    traj = turning()
    h = 1e-5
    t = np.linspace(0.1, traj.motion_duration - 0.1, 41)
    velocity = (traj(t + h)[0][:, :3] - traj(t - h)[0][:, :3]) / (2 * h)
    np.testing.assert_allclose(traj(t)[1][:, :3], velocity, atol=1e-8)


def test_a_turn_needs_a_path_to_turn_along():
    line = LinePath((1.0, 1.0, 1.0), (1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="zero length cannot turn it"):
        trajectory(line, Turn(end=tuple(END)))
    with pytest.raises(ValueError, match="in the plane holds an angle"):
        trajectory(CirclePath((0.0, 0.0), 1.0), Turn())
