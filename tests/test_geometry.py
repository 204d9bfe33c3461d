"""The motion patterns (``cdpr.geometry``) against references that do not use them: the
structure matrix against finite differences of the cables' lengths along an exact motion,
Newton–Euler against torque-free rotation (energy and momenta conserved, the middle axis
unstable) and against Euler's equations integrated in the body frame by SciPy, the pose error
against the rotation it names, and the planar pattern as the spatial one restricted to a
plane."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from cdpr.geometry import PATTERNS, Body, pattern, pattern_of, planar, spatial

RNG = np.random.default_rng(7)


def random_robot(geometry, n=8):
    """Anchors on a 10 m box and attachments on a 1 m one, random but fixed [m]."""
    d = geometry.DIMENSION
    return RNG.uniform(-5, 5, (n, d)), RNG.uniform(-0.5, 0.5, (n, d))


def random_pose(geometry):
    position = RNG.uniform(-1, 1, geometry.DIMENSION)
    if geometry is planar:
        return np.array([*position, RNG.uniform(-1, 1)])
    return np.concatenate([position, Rotation.random(random_state=RNG).as_quat()])


def moved(geometry, pose, rate, t):
    """The pose after t [s] at the constant rate: translation t v, rotation exp(t ω) R, both
    in the fixed frame (for the plane, θ + t θ̇)."""
    if geometry is planar:
        return pose + t * rate
    turned = Rotation.from_rotvec(t * rate[3:]) * Rotation.from_quat(pose[3:])
    return np.concatenate([pose[:3] + t * rate[:3], turned.as_quat()])


def lengths(geometry, pose, anchors, attachments):
    """|a_i − p − R r_i⁰| with R from the pose as the moved pose spells it."""
    d = geometry.DIMENSION
    if geometry is planar:
        c, s = np.cos(pose[2]), np.sin(pose[2])
        R = np.array([[c, -s], [s, c]])
    else:
        R = Rotation.from_quat(pose[3:]).as_matrix()
    return np.linalg.norm(anchors - pose[:d] - attachments @ R.T, axis=1)


@pytest.mark.parametrize("name", PATTERNS)
def test_the_structure_matrix_is_minus_the_cable_lengths_rate(name):
    """l̇ = −Wᵀ (v, ω): W's transpose maps the EE's rate to the cables' shortening, by
    central differences of the lengths along the exact motion (h = 1e-5 s: O(h²) ≈ 1e-10)."""
    geometry = pattern(name)
    anchors, attachments = random_robot(geometry)
    for _ in range(5):
        pose, rate = random_pose(geometry), RNG.normal(size=geometry.DOF)
        h = 1e-5
        rates = (
            lengths(geometry, moved(geometry, pose, rate, h), anchors, attachments)
            - lengths(geometry, moved(geometry, pose, rate, -h), anchors, attachments)
        ) / (2 * h)
        W = geometry.structure_matrix(pose, anchors, attachments)
        assert W.shape == (geometry.DOF, len(anchors))
        np.testing.assert_allclose(-W.T @ rate, rates, rtol=0, atol=1e-8)


@pytest.mark.parametrize("name", PATTERNS)
def test_the_pose_derivative_is_the_exact_motions(name):
    """dpose/dt at the rate, against central differences of the exact motion (1e-9)."""
    geometry = pattern(name)
    pose, rate = random_pose(geometry), RNG.normal(size=geometry.DOF)
    h = 1e-5
    exact = (moved(geometry, pose, rate, h) - moved(geometry, pose, rate, -h)) / (2 * h)
    np.testing.assert_allclose(geometry.pose_derivative(pose, rate), exact, atol=1e-9)


def rk4(geometry, body, pose, rate, step, ticks, wrench=None, gravity=0.0):
    """The body integrated by classical RK4 on (pose, rate), the pose normalised after each
    step; returns the poses and rates (ticks + 1, ·)."""
    wrench = np.zeros(geometry.DOF) if wrench is None else wrench
    p = geometry.POSE_SIZE

    def f(y):
        return np.concatenate(
            [
                geometry.pose_derivative(y[:p], y[p:]),
                geometry.accelerations(body, y[:p], y[p:], wrench, gravity),
            ]
        )

    y = np.concatenate([pose, rate])
    out = [y]
    for _ in range(ticks):
        k1 = f(y)
        k2 = f(y + step / 2 * k1)
        k3 = f(y + step / 2 * k2)
        k4 = f(y + step * k3)
        y = y + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        y[:p] = geometry.normalised(y[:p])
        out.append(y)
    out = np.array(out)
    return out[:, :p], out[:, p:]


ASYMMETRIC = Body(2.0, np.diag([1.0, 2.0, 3.0]), np.array([0.1, -0.2, 0.05]))
"""A body with three distinct principal moments and its centre of mass off P."""


def momenta(body, pose, rate):
    """Kinetic energy [J], linear momentum [kg·m/s] and angular momentum about the fixed
    origin [kg·m²/s], computed from the centre of mass's motion (not from the pattern)."""
    R = Rotation.from_quat(pose[3:]).as_matrix()
    c = R @ body.com
    v_c = rate[:3] + np.cross(rate[3:], c)
    spin = R @ body.inertia @ R.T @ rate[3:]
    energy = 0.5 * body.mass * v_c @ v_c + 0.5 * rate[3:] @ spin
    linear = body.mass * v_c
    return energy, linear, np.cross(pose[:3] + c, linear) + spin


def test_torque_free_rotation_conserves_energy_and_momenta():
    """4 s of free flight of the asymmetric body (RK4, h = 2 ms): its energy and both momenta
    stay within 1e-9 of their start, relative (RK4's error ~h⁵ a step)."""
    pose = np.array([0.3, -0.1, 0.2, *Rotation.from_rotvec([0.3, -0.5, 0.2]).as_quat()])
    rate = np.array([0.2, -0.1, 0.05, 0.4, 1.0, -0.7])
    poses, rates = rk4(spatial, ASYMMETRIC, pose, rate, 2e-3, 2000)
    start = momenta(ASYMMETRIC, poses[0], rates[0])
    for k in range(0, 2001, 200):
        now = momenta(ASYMMETRIC, poses[k], rates[k])
        assert abs(now[0] - start[0]) <= 1e-9 * start[0]
        np.testing.assert_allclose(now[1], start[1], rtol=0, atol=1e-9 * np.linalg.norm(start[1]))
        np.testing.assert_allclose(now[2], start[2], rtol=0, atol=1e-9 * np.linalg.norm(start[2]))
    assert np.abs(np.linalg.norm(poses[:, 3:], axis=1) - 1).max() < 1e-15


@pytest.mark.parametrize(("axis", "unstable"), [(0, False), (1, True), (2, False)])
def test_rotation_about_the_middle_principal_axis_alone_is_unstable(axis, unstable):
    """Spun at 2 rad/s about one principal axis of I = diag(1, 2, 3) kg·m² with a 1e-4 rad/s
    wobble: about the largest and the smallest axis the spin axis stays within 1e-3 rad of
    its start for 12 s; about the middle one it turns over (Dzhanibekov's tumbling: the
    wobble grows as exp(1.15 t))."""
    body = Body(1.0, np.diag([1.0, 2.0, 3.0]), np.zeros(3))
    spin = np.full(3, 1e-4)
    spin[axis] = 2.0
    pose = spatial.rest_pose(np.zeros(3))
    poses, rates = rk4(spatial, body, pose, np.concatenate([np.zeros(3), spin]), 5e-3, 2400)
    body_rates = Rotation.from_quat(poses[:, 3:]).inv().apply(rates[:, 3:])
    cosine = np.abs(body_rates[:, axis]) / np.linalg.norm(body_rates, axis=1)
    angle = np.arccos(np.minimum(cosine, 1.0)).max()
    assert (angle > 1.0) if unstable else (angle < 1e-3), angle


def test_newton_euler_agrees_with_eulers_equations_in_the_body_frame():
    """The asymmetric body's rotation under a constant body-fixed torque, its centre of mass
    at P: the pattern's RK4 (h = 2 ms, 3 s) against SciPy's DOP853 of Euler's equations
    I ω̇_b + ω_b × I ω_b = τ_b with Ṙ = R [ω_b]× (rtol 1e-12): the final orientation within
    1e-9 rad and ω within 1e-9 rad/s."""
    body = Body(2.0, np.diag([1.0, 2.0, 3.0]), np.zeros(3))
    torque_body = np.array([0.3, -0.2, 0.1])
    R0 = Rotation.from_rotvec([0.2, 0.1, -0.3])
    w0 = np.array([0.5, -0.4, 0.9])  # body frame

    def euler(t, y):
        R, w = y[:9].reshape(3, 3), y[9:]
        wdot = np.linalg.solve(body.inertia, torque_body - np.cross(w, body.inertia @ w))
        return np.concatenate([(R @ spatial.skew(w)).ravel(), wdot])

    ref = solve_ivp(euler, (0, 3), np.concatenate([R0.as_matrix().ravel(), w0]),
                    method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]  # fmt: skip

    # the pattern's rates are in the fixed frame and its torque must follow the body
    pose = np.concatenate([np.zeros(3), R0.as_quat()])
    y = np.concatenate([pose, np.zeros(3), R0.apply(w0)])
    h = 2e-3
    for _ in range(1500):

        def f(y):
            R = Rotation.from_quat(y[3:7])
            wrench = np.concatenate([np.zeros(3), R.apply(torque_body)])
            acc = spatial.accelerations(body, y[:7], y[7:], wrench, 0.0)
            return np.concatenate([spatial.pose_derivative(y[:7], y[7:]), acc])

        k1 = f(y)
        k2 = f(y + h / 2 * k1)
        k3 = f(y + h / 2 * k2)
        k4 = f(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        y[:7] = spatial.normalised(y[:7])
    R_ref = Rotation.from_matrix(ref[:9].reshape(3, 3))
    R_ours = Rotation.from_quat(y[3:7])
    assert (R_ref.inv() * R_ours).magnitude() < 1e-9
    np.testing.assert_allclose(R_ours.inv().apply(y[10:13]), ref[9:], atol=1e-9)


def test_the_rotation_error_is_the_turn_that_takes_the_pose_to_the_target():
    """exp(e) R = R_d for the rotation part e of the spatial pose error, |e| ≤ π, to 1e-12."""
    for _ in range(20):
        pose, target = random_pose(spatial), random_pose(spatial)
        error = spatial.pose_error(target, pose)
        np.testing.assert_allclose(error[:3], target[:3] - pose[:3])
        turned = Rotation.from_rotvec(error[3:]) * Rotation.from_quat(pose[3:])
        assert (turned * Rotation.from_quat(target[3:]).inv()).magnitude() < 1e-12
        assert np.linalg.norm(error[3:]) <= np.pi + 1e-12


def in_space(pose2):
    """A planar pose (y, z, θ) as a spatial one: x = 0, turned by θ about x."""
    return np.array([0.0, pose2[0], pose2[1], *Rotation.from_rotvec([pose2[2], 0, 0]).as_quat()])


def test_the_planar_pattern_is_the_spatial_one_in_the_plane_x_0():
    """A planar robot drawn in the plane x = 0 of space: the spatial W's rows (F_y, F_z, M_x)
    are the planar W and its other rows vanish; the accelerations of a body whose x axis is
    principal, and the pose errors for |Δθ| < π, are the planar ones (to 1e-12)."""
    anchors2, attachments2 = random_robot(planar)
    anchors3, attachments3 = (np.column_stack([np.zeros(8), a]) for a in (anchors2, attachments2))
    plane, other = [1, 2, 3], [0, 4, 5]
    body2 = Body(3.0, 0.4, np.zeros(2))
    body3 = Body(3.0, np.diag([0.4, 0.7, 0.9]), np.zeros(3))
    for _ in range(5):
        pose2, target2 = random_pose(planar), random_pose(planar)
        pose3, rate2 = in_space(pose2), RNG.normal(size=3)
        rate3 = np.array([0.0, rate2[0], rate2[1], rate2[2], 0.0, 0.0])
        W2 = planar.structure_matrix(pose2, anchors2, attachments2)
        W3 = spatial.structure_matrix(pose3, anchors3, attachments3)
        np.testing.assert_allclose(W3[plane], W2, atol=1e-12)
        np.testing.assert_allclose(W3[other], 0.0, atol=1e-12)
        tensions = RNG.uniform(10, 100, 8)
        acc2 = planar.accelerations(body2, pose2, rate2, W2 @ tensions, 9.81)
        acc3 = spatial.accelerations(body3, pose3, rate3, W3 @ tensions, 9.81)
        np.testing.assert_allclose(acc3[plane], acc2, atol=1e-12)
        np.testing.assert_allclose(acc3[other], 0.0, atol=1e-12)
        e2 = planar.pose_error(target2, pose2)
        e3 = spatial.pose_error(in_space(target2), pose3)
        np.testing.assert_allclose(e3[plane], e2, atol=1e-12)


@pytest.mark.parametrize("geometry", [planar, spatial])
def test_the_wrenches_of_forces_at_points_are_newtons_and_eulers(geometry):
    """``force_wrenches``: column i is (F_i, r_i × F_i), against a loop over the cables with
    numpy's cross product (to 1e-12)."""
    n, d = 8, geometry.DIMENSION
    r, forces = RNG.normal(size=(n, d)), RNG.normal(scale=100.0, size=(n, d))
    ours = geometry.force_wrenches(r, forces)
    for i in range(n):
        if d == 2:  # the plane's moment about x (numpy's cross of 2-vectors is deprecated)
            moment = [r[i, 0] * forces[i, 1] - r[i, 1] * forces[i, 0]]
        else:
            moment = np.cross(r[i], forces[i])
        np.testing.assert_allclose(ours[:, i], np.concatenate([forces[i], moment]), atol=1e-12)


def test_each_cable_hangs_in_the_vertical_plane_through_its_chord():
    """``cable_planes``: in space the axes are e_h (horizontal, along the chord's horizontal
    part) and e_z, orthonormal, and the in-plane chord (h, c_z) rebuilds the chord (to
    1e-12); a vertical chord takes e_x and h = 0; in the plane, the chords and axes are the
    plane's own. A chord in the plane x = 0 of space has the planar chord's |c_y| and c_z."""
    chords = RNG.normal(scale=5.0, size=(20, 3))
    chords[0] = [0.0, 0.0, -4.0]
    in_plane, axes = spatial.cable_planes(chords)
    assert in_plane.shape == (20, 2) and axes.shape == (20, 2, 3)
    np.testing.assert_allclose(np.einsum("ni,nid->nd", in_plane, axes), chords, atol=1e-12)
    np.testing.assert_allclose(np.einsum("nid,njd->nij", axes, axes), np.broadcast_to(
        np.eye(2), (20, 2, 2)), atol=1e-12)  # fmt: skip
    assert np.all(axes[:, 0, 2] == 0.0) and np.all(axes[:, 1] == [0.0, 0.0, 1.0])
    assert np.all(in_plane[:, 0] >= 0.0)
    np.testing.assert_array_equal(in_plane[0], [0.0, -4.0])
    np.testing.assert_array_equal(axes[0, 0], [1.0, 0.0, 0.0])
    flat = chords[:, 1:]
    same, eye = planar.cable_planes(flat)
    assert same is flat and np.array_equal(eye, np.broadcast_to(np.eye(2), (20, 2, 2)))
    in_x0, _ = spatial.cable_planes(np.column_stack([np.zeros(20), flat]))
    np.testing.assert_allclose(in_x0, np.column_stack([np.abs(flat[:, 0]), flat[:, 1]]))


def test_a_centre_of_mass_off_p_couples_force_and_moment():
    """At rest, a force through P holds the weight of a body whose centre of mass is 0.3 m
    along y from P (m = 2 kg, I_c,xx = 0.1 kg·m²): gravity's moment about P, c × m g =
    −5.886 N·m about x, turns it. By hand: m (a + α × c) = 0 gives a_z = −0.3 α_x, and
    I_P,xx α_x + m (c × a)_x = −5.886 with I_P,xx = 0.1 + 2 · 0.3² = 0.28 and
    (c × a)_x = 0.3 a_z, so (0.28 − 0.18) α_x = −5.886 (1e-12)."""
    body = Body(2.0, np.diag([0.1, 0.2, 0.3]), np.array([0.0, 0.3, 0.0]))
    pose = spatial.rest_pose(np.zeros(3))
    support = np.array([0.0, 0.0, 2.0 * 9.81, 0.0, 0.0, 0.0])
    acc = spatial.accelerations(body, pose, np.zeros(6), support, 9.81)
    alpha_x = -5.886 / (0.28 - 0.18)
    np.testing.assert_allclose(acc, [0.0, 0.0, -0.3 * alpha_x, alpha_x, 0.0, 0.0], atol=1e-12)


def test_a_pattern_is_named_or_found_by_its_points():
    assert pattern("spatial") is spatial and pattern_of(np.zeros((4, 2))) is planar
    allowed = r"motion pattern = 'cubic': not one of 'planar', 'spatial'"
    with pytest.raises(ValueError, match=allowed):
        pattern("cubic")
    with pytest.raises(ValueError, match="points with 4 coordinates"):
        pattern_of(np.zeros((4, 4)))


@pytest.mark.parametrize("name", PATTERNS)
def test_the_inertial_wrench_inverts_newton_euler(name):
    """inertial_wrench(accelerations(w)) = w at random poses and rates (1e-12 relative)."""
    geometry = pattern(name)
    body = ASYMMETRIC if geometry is spatial else Body(3.0, 0.4, np.zeros(2))
    for _ in range(10):
        pose, rate = random_pose(geometry), RNG.normal(size=geometry.DOF)
        wrench = RNG.normal(scale=50.0, size=geometry.DOF)
        acc = geometry.accelerations(body, pose, rate, wrench, 9.81)
        back = geometry.inertial_wrench(body, pose, rate, acc, 9.81)
        np.testing.assert_allclose(back, wrench, rtol=0, atol=1e-12 * np.abs(wrench).max())


@pytest.mark.parametrize("name", PATTERNS)
def test_the_inertial_wrench_of_many_rows_is_each_rows_own(name):
    """The vectorised ``inertial_wrenches`` (the pre-flight's) row by row against
    ``inertial_wrench`` (1e-12 relative)."""
    geometry = pattern(name)
    body = ASYMMETRIC if geometry is spatial else Body(3.0, 0.4, np.zeros(2))
    poses = np.array([random_pose(geometry) for _ in range(20)])
    rates, accelerations = RNG.normal(size=(2, 20, geometry.DOF))
    many = geometry.inertial_wrenches(body, poses, rates, accelerations, 9.81)
    for k in range(20):
        one = geometry.inertial_wrench(body, poses[k], rates[k], accelerations[k], 9.81)
        np.testing.assert_allclose(many[k], one, rtol=0, atol=1e-12 * np.abs(one).max())


@pytest.mark.parametrize("name", PATTERNS)
def test_the_points_velocities_and_accelerations_are_the_derivatives_of_their_positions(name):
    """Moving the pose by (v t + a t²/2, ω t + α t²/2) (``displaced``: the rotation vector in
    the fixed frame), the EE's points at r move with the pattern's ``point_velocities`` and
    ``point_accelerations`` at t = 0: central differences of their positions, 1e-7."""
    geometry = pattern(name)
    rng = np.random.default_rng(5)
    _, attachments = random_robot(geometry)
    for _ in range(5):
        pose = random_pose(geometry)
        rate, acceleration = rng.normal(size=geometry.DOF), rng.normal(size=geometry.DOF)
        r = geometry.attachment_vectors(pose, attachments)

        def points(t, pose=pose, rate=rate, acceleration=acceleration):
            moved = geometry.displaced(pose, rate * t + acceleration * t**2 / 2)
            return moved[: geometry.DIMENSION] + geometry.attachment_vectors(moved, attachments)

        h = 1e-4
        velocity = (points(h) - points(-h)) / (2 * h)
        accel = (points(h) - 2 * points(0.0) + points(-h)) / h**2
        np.testing.assert_allclose(geometry.point_velocities(r, rate), velocity, atol=1e-7)
        np.testing.assert_allclose(
            geometry.point_accelerations(r, rate, acceleration), accel, atol=1e-6
        )
