"""The Cartesian PID on the spatial pattern (SE(3): the rotation vector of R_d Rᵀ as the
orientation error): its compiled step against its NumPy face, and its closed loop on the
massless plant against the linear recursion the PID designs."""

import numpy as np
from helpers import DOCS, flat_text, rounded_up
from scipy.spatial.transform import Rotation
from spatial_helpers import spatial_robot

from cdpr.controllers.pid import CartesianPID, ControllerSettings, PIDGains
from cdpr.kernels import pid as kernel
from cdpr.kernels.pid import pid_step_any
from cdpr.plants.massless import MasslessPlant

TS = 1e-3
GAINS = PIDGains.from_bandwidth(5.0, dof=6)


def designed_errors(start: np.ndarray, ticks: int) -> np.ndarray:
    """The pose error the PID designs, axis by axis: a double integrator under the held
    acceleration −(Kp e + Kd ė + Ki ∫e), ∫e updated first, stepped exactly over each tick."""
    kp, kd, ki = GAINS.kp[0], GAINS.kd[0], GAINS.ki[0]
    e, rate, integral, out = start.copy(), np.zeros(6), np.zeros(6), []
    for _ in range(ticks):
        out.append(e.copy())
        integral = integral + e * TS
        acc = -(kp * e + kd * rate + ki * integral)
        e, rate = e + TS * rate + 0.5 * TS * TS * acc, rate + TS * acc
    return np.array(out)


def test_a_spatial_robot_regulates_to_a_pose_as_the_pid_designs():
    """The 8-cable robot released 2.7 cm and 0.02 rad off its target pose (ωn = 5 rad/s,
    ζ = 1, tensions in [10, 1000] N): every tick feasible; the compiled step gives the NumPy
    face's forces to 1e-9 N and its integral to 1e-15; over 3 s the position error follows
    the designed recursion within 0.28 % of its start and the rotation vector within 0.58 %,
    docs/model.md's figures rounded up from the measured 0.278 % and 0.580 % (the tensions
    held over a tick while W turns, and the rotation vector's rate is −ω only to first
    order)."""
    robot = spatial_robot()
    target = np.r_[0.1, -0.05, 0.05, Rotation.from_rotvec([0.02, -0.01, 0.03]).as_quat()]
    turned = Rotation.from_rotvec([0.01, 0.015, -0.01]) * Rotation.from_quat(target[3:])
    start = np.r_[target[:3] + [0.02, -0.01, 0.015], turned.as_quat()]
    pid = CartesianPID(robot, None, ControllerSettings(GAINS, TS), 10.0, 1000.0, 9.81)
    face = pid.compiled()
    state, forces = face.state.copy(), np.zeros(robot.n_cables)
    plant = MasslessPlant(robot, TS)
    reference = np.zeros((1, 3, 7))
    reference[0, 0] = target
    y, errors = plant.initial_state(start), []
    for k in range(3000):
        pose, velocity = plant.pose_velocity(y)
        command = pid.command(k * TS, pose, velocity, reference)
        feasible = pid_step_any(face.params, state, k * TS, pose, velocity, reference, forces)
        assert command.feasible and feasible
        np.testing.assert_allclose(forces, command.forces, rtol=0, atol=1e-9)
        errors.append(robot.pattern.pose_error(target, pose))
        y = plant.advance(y, command.forces)
    np.testing.assert_allclose(state[:6], pid.integral, rtol=0, atol=1e-15)
    errors = np.array(errors)
    deviation = np.abs(errors - designed_errors(errors[0], 3000)).max(axis=0)
    share = 100 * deviation / np.abs(errors[0])  # [%] of each axis's start
    position, rotation = rounded_up(share[:3].max(), 2), rounded_up(share[3:].max(), 2)
    assert (
        f"within {position} % (position) and {rotation} % (rotation vector) of its start over 3 s"
    ) in flat_text(DOCS / "model.md")
    assert np.abs(errors[-1]).max() < 0.1 * np.abs(errors[0]).max()


def test_the_planes_own_step_is_the_generic_step_on_the_plane():
    """The paper's case 1 on the massless plant for 2 s: ``pid_step`` (the plane's, on flat
    parameters) and ``pid_step_any`` (the laws) give the same forces to 1e-9 N and the same
    state to 1e-12."""
    import cdpr
    from cdpr.kernels.pattern import MARKERS

    system = cdpr.build(cdpr.load("paper-case1"), "massless")
    face = system.controller.compiled()
    p, robot = face.params, system.robot
    generic = kernel.PIDParams(
        p.gains, p.anchors, p.attachments, p.mass, p.inertia, np.zeros(2), p.gravity,
        p.f_min, p.f_max, **kernel.scratch(robot.n_cables, 3),
    )  # fmt: skip
    assert p.gains.pattern == MARKERS["planar"]
    own, other = face.state.copy(), face.state.copy()
    forces, more = np.zeros(robot.n_cables), np.zeros(robot.n_cables)
    plant = system.plant
    y = plant.initial_state(system.trajectory(0.0)[0])
    for k in range(2000):
        pose, velocity = plant.pose_velocity(y)
        reference = np.array([system.trajectory(k * TS)])
        assert kernel.pid_step(p, own, k * TS, pose, velocity, reference, forces) == (
            pid_step_any(generic, other, k * TS, pose, velocity, reference, more)
        )
        np.testing.assert_allclose(more, forces, rtol=0, atol=1e-9)
        np.testing.assert_allclose(other, own, rtol=0, atol=1e-12)
        y = plant.advance(y, forces)


def test_gains_of_another_size_than_the_robots_axes_are_a_one_line_error():
    import pytest

    settings = ControllerSettings(PIDGains.from_bandwidth(5.0), TS)  # three axes
    with pytest.raises(ValueError, match="controller gains kp: 3 values for a spatial robot, "
                                         "which needs 6"):  # fmt: skip
        CartesianPID(spatial_robot(), None, settings, 10.0, 1000.0, 9.81)


def test_the_compiled_step_reads_the_reference_rows_as_the_numpy_face_does():
    """Moving references (rate and acceleration in the first 6 entries of 7-wide rows, the
    feed-forward on): 50 ticks of random references near the pose, the compiled step's forces
    and integral are the NumPy face's (1e-9 N, 1e-15)."""
    robot = spatial_robot()
    rng = np.random.default_rng(5)
    pid = CartesianPID(robot, None, ControllerSettings(GAINS, TS), 10.0, 1000.0, 9.81)
    face = pid.compiled()
    state, forces = face.state.copy(), np.zeros(robot.n_cables)
    pose = np.r_[0.1, -0.05, 0.05, Rotation.from_rotvec([0.02, -0.01, 0.03]).as_quat()]
    velocity = np.r_[0.05, -0.02, 0.01, 0.02, 0.01, -0.03]
    for k in range(50):
        reference = np.zeros((1, 3, 7))
        turn = Rotation.from_rotvec(rng.normal(scale=0.01, size=3)) * Rotation.from_quat(pose[3:])
        reference[0, 0] = np.r_[pose[:3] + rng.normal(scale=0.01, size=3), turn.as_quat()]
        reference[0, 1, :6] = rng.normal(scale=0.1, size=6)
        reference[0, 2, :6] = rng.normal(scale=0.5, size=6)
        command = pid.command(k * TS, pose, velocity, reference)
        feasible = pid_step_any(face.params, state, k * TS, pose, velocity, reference, forces)
        assert feasible == command.feasible
        np.testing.assert_allclose(forces, command.forces, rtol=0, atol=1e-9)
    np.testing.assert_allclose(state[:6], pid.integral, rtol=0, atol=1e-15)
