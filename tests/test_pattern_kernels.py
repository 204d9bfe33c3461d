"""Every registered motion pattern has a compiled face (``cdpr.kernels.pattern``) that agrees
with its readable one (``cdpr.geometry``): each law, called through the pattern's marker from
inside a compiled kernel, on random robots, poses (in space a quaternion 0.1 % off unit
length, which the rotations must not mind and ``normalise`` must mend), rates, wrenches and
bodies (a full inertia tensor and a centre of mass off P), to 1e-12 relative."""

import numpy as np
import pytest
from numba import njit
from scipy.spatial.transform import Rotation

from cdpr.distribution import improved_closed_form
from cdpr.geometry import PATTERNS, Body, planar
from cdpr.kernels import pattern as compiled
from cdpr.kernels.distribution import distribution_work

RNG = np.random.default_rng(11)


@njit  # not cached: numba would not see an edit of the kernels it calls
def every_law(marker, pose, rate, target, anchors, attachments, wrench, body, gravity, outs):
    """Each law of the marker's pattern into outs: W, the wrench W T⁰, the attachment points,
    accelerations, the inertial wrench of those accelerations, pose error, pose derivative,
    the pose normalised (a copy), and the ICF's tensions for the wrench W T⁰ (T⁰ =
    ``outs[8]`` on entry)."""
    W, pulled, ends, acc, inertial, error, derivative, pose_out, tensions, work = outs
    compiled.structure_matrix(marker, pose, anchors, attachments, W)
    compiled.cable_wrench(marker, pose, anchors, attachments, tensions, pulled)
    compiled.attachment_points(marker, pose, attachments, ends)
    compiled.accelerations(marker, pose, rate, wrench, body[0], body[1], body[2], gravity, acc)
    compiled.inertial_wrench(marker, pose, rate, acc, body[0], body[1], body[2], gravity, inertial)
    compiled.pose_error(marker, target, pose, error)
    compiled.pose_derivative(marker, pose, rate, derivative)
    pose_out[:] = pose
    compiled.normalise(marker, pose_out)
    demand = W @ tensions
    return compiled.distribute(marker, W, demand, 100.0, 3000.0, tensions, work)


def sample(geometry, n=8):
    """A random robot, pose, target, rate, wrench and body of the pattern."""
    d = geometry.DIMENSION
    anchors, attachments = RNG.uniform(-5, 5, (n, d)), RNG.uniform(-0.5, 0.5, (n, d))
    if geometry is planar:
        pose, target = RNG.uniform(-1, 1, 3), RNG.uniform(-1, 1, 3)
        body = Body(3.0, 0.4, np.zeros(2))
    else:
        turn = Rotation.random(2, random_state=RNG).as_quat() * 1.001  # not quite unit
        pose = np.concatenate([RNG.uniform(-1, 1, 3), turn[0]])
        target = np.concatenate([RNG.uniform(-1, 1, 3), turn[1] / np.linalg.norm(turn[1])])
        axes = Rotation.random(random_state=RNG).as_matrix()
        body = Body(3.0, axes @ np.diag([0.3, 0.5, 0.6]) @ axes.T, RNG.uniform(-0.2, 0.2, 3))
    rate, wrench = RNG.normal(size=geometry.DOF), RNG.normal(scale=50, size=geometry.DOF)
    return anchors, attachments, pose, target, rate, wrench, body


@pytest.mark.parametrize("name", PATTERNS)
def test_each_law_compiled_is_the_readable_one(name):
    geometry = PATTERNS[name]
    face = compiled.FACES[type(compiled.MARKERS[name])]
    assert set(compiled.LAWS) <= set(dir(face)) and face.DOF == geometry.DOF
    for _ in range(10):
        anchors, attachments, pose, target, rate, wrench, body = sample(geometry)
        outs = (
            np.zeros((geometry.DOF, len(anchors))),
            np.zeros(geometry.DOF),
            np.zeros(attachments.shape),
            np.zeros(geometry.DOF),
            np.zeros(geometry.DOF),
            np.zeros(geometry.DOF),
            np.zeros(geometry.POSE_SIZE),
            np.zeros(geometry.POSE_SIZE),
            RNG.uniform(200.0, 2900.0, len(anchors)),
            distribution_work(len(anchors), geometry.DOF),
        )
        W = geometry.structure_matrix(pose, anchors, attachments)
        demand = W @ outs[8]
        icf = improved_closed_form(W, demand, 100.0, 3000.0)
        inertia = np.atleast_2d(body.inertia) if geometry is not planar else float(body.inertia)
        feasible = every_law(
            compiled.MARKERS[name], pose, rate, target, anchors, attachments, wrench,
            (body.mass, inertia, body.com), 9.81, outs,
        )  # fmt: skip
        expected = (
            geometry.structure_matrix(pose, anchors, attachments),
            demand,
            pose[: geometry.DIMENSION] + geometry.attachment_vectors(pose, attachments),
            geometry.accelerations(body, pose, rate, wrench, 9.81),
            wrench,  # the inverse of the accelerations: the wrench itself
            geometry.pose_error(target, pose),
            geometry.pose_derivative(pose, rate),
            geometry.normalised(pose),
            icf.forces,
        )
        assert feasible == icf.feasible
        for got, want, law in zip(outs[:9], expected, compiled.LAWS, strict=True):
            scale = max(1.0, np.abs(want).max())
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale, err_msg=law)


def test_every_pattern_has_a_marker():
    assert set(compiled.MARKERS) == set(PATTERNS)


@pytest.mark.parametrize("angle", [1e-14, 1e-7, 1.0, np.pi - 1e-9, np.pi + 1e-3, 6.0])
def test_the_compiled_rotation_error_takes_the_shorter_way_at_any_angle(angle):
    """A turn by ``angle`` about a fixed axis, the quaternions' signs both ways round: the
    compiled error is the rotation vector of the turn the shorter way, |e| ≤ π (to 1e-15 rad
    near zero, 1e-12 elsewhere), as scipy's ``as_rotvec`` of R_d Rᵀ gives it."""
    axis = np.array([0.36, -0.48, 0.8])
    start = Rotation.from_rotvec([0.3, 0.2, -0.1])
    goal = Rotation.from_rotvec(angle * axis) * start
    expected = (goal * start.inv()).as_rotvec()
    out = np.zeros(6)
    for sign in (1.0, -1.0):
        pose = np.concatenate([np.zeros(3), start.as_quat()])
        target = np.concatenate([np.zeros(3), sign * goal.as_quat()])
        compiled.pose_error(compiled.MARKERS["spatial"], target, pose, out)
        np.testing.assert_allclose(out[3:], expected, rtol=0, atol=max(1e-15, 1e-12 * angle))
        assert np.linalg.norm(out[3:]) <= np.pi + 1e-12


def test_the_former_geometry_module_still_imports_with_a_warning():
    """Code written against cdpr 2 imported the planar W from cdpr.kernels.geometry."""
    import importlib
    import sys

    from cdpr.kernels import planar

    sys.modules.pop("cdpr.kernels.geometry", None)
    with pytest.warns(DeprecationWarning, match="moved to cdpr.kernels.planar"):
        former = importlib.import_module("cdpr.kernels.geometry")
    assert former.structure_matrix is planar.structure_matrix
    assert former.straight_cables is planar.straight_cables
