"""The planar 3-DOF motion pattern: the end-effector moves in the (y, z) plane, z up, and
turns about x.

Pose (y, z, θ) [m, m, rad]; rate (ẏ, ż, θ̇) [m/s, m/s, rad/s]; a wrench (F_y, F_z, M_x)
[N, N, N·m]; the 2D cross product a × b = a_y b_z − a_z b_y. The body's inertia is its
moment J [kg·m²] about x through its centre of mass, which is the pose's point (``Body.com``
zero).
"""

from __future__ import annotations

import numpy as np

NAME = "planar"
DOF = 3
"""Degrees of freedom: the size of a rate, a wrench and a pose error."""
DIMENSION = 2
"""Coordinates of a point (y, z)."""
POSE_SIZE = 3
"""Entries of a pose (y, z, θ)."""


def rotation(pose: np.ndarray) -> np.ndarray:
    """R(θ) of the pose, (2, 2) [-]."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return np.array([[c, -s], [s, c]])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The 2D cross product ``a_y b_z − a_z b_y`` along the last axis."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def perp(a: np.ndarray) -> np.ndarray:
    """Rotation by +90°, ``E a = (−a_z, a_y)``, along the last axis (θ̇ × a = θ̇ E a)."""
    return np.stack([-a[..., 1], a[..., 0]], axis=-1)


def attachment_vectors(pose: np.ndarray, attachments: np.ndarray) -> np.ndarray:
    """r_i = R(θ) r_i⁰: the attachment points (n, 2) of the EE frame in the fixed frame,
    relative to the pose's point [m]."""
    return attachments @ rotation(pose).T


def structure_matrix(pose: np.ndarray, anchors: np.ndarray, attachments: np.ndarray):
    """W (3, n): column i is (u_i; r_i × u_i), u_i the unit vector from attachment i to its
    anchor; the cables' tensions T apply the wrench W T."""
    r = attachment_vectors(pose, attachments)
    d = anchors - pose[:2] - r
    u = d / np.linalg.norm(d, axis=1)[:, None]
    return force_wrenches(r, u)


def force_wrenches(r: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """(3, n) [N, N, N·m]: column i is the wrench (F_i; r_i × F_i) about the pose's point of
    the force F_i (n, 2) [N] applied at r_i (n, 2) [m] from it."""
    return np.vstack([forces.T, cross(r, forces)])


def cable_planes(chords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The vertical plane each cable hangs in, for its chord (n, 2) [m] from the winch exit
    to the attachment point: in the plane, the plane itself. Returns the chords in their
    planes (n, 2) (horizontal, vertical) [m] and the planes' axes (n, 2, 2) [-] (rows: the
    horizontal and the vertical axis, in the fixed frame)."""
    return chords, np.broadcast_to(np.eye(2), (len(chords), 2, 2))


def point_velocities(r: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """v + θ̇ E r_i (n, 2) [m/s]: the velocities of the EE's points at r (n, 2) [m] from the
    pose's point."""
    return rate[:2] + rate[2] * perp(r)


def point_accelerations(r: np.ndarray, rate: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
    """a + θ̈ E r_i − θ̇² r_i (n, 2) [m/s²]: the accelerations of the EE's points at r (n, 2)
    [m] for the rate and its derivative ``acceleration``."""
    return acceleration[:2] + acceleration[2] * perp(r) - rate[2] ** 2 * r


def mass_matrix(body, pose: np.ndarray) -> np.ndarray:
    """M (3, 3) of the body's kinetic energy ½ ṗᵀ M ṗ: diag(m, m, J) [kg, kg·m²]."""
    return np.diag([body.mass, body.mass, float(body.inertia)])


def bias_wrench(body, pose: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """The velocity terms of the body's inertial wrench: none in the plane [N, N·m]."""
    return np.zeros(3)


def gravity_wrench(body, pose: np.ndarray, gravity: float) -> np.ndarray:
    """Gravity's wrench on the body, g [m/s²] along −z [N, N, N·m]."""
    return np.array([0.0, -body.mass * gravity, 0.0])


def accelerations(body, pose, rate, wrench, gravity: float) -> np.ndarray:
    """Newton–Euler: the accelerations (3,) of the body under ``wrench`` and gravity."""
    return np.array(
        [
            wrench[0] / body.mass,
            wrench[1] / body.mass - gravity,
            wrench[2] / float(body.inertia),
        ]
    )


def inertial_wrench(body, pose, rate, acceleration, gravity: float) -> np.ndarray:
    """The wrench (3,) the cables must supply for the accelerations, gravity included:
    (M a_y, M (a_z + g), J α) [N, N, N·m]."""
    m, j = body.mass, body.inertia
    return np.array([m * acceleration[0], m * (acceleration[1] + gravity), j * acceleration[2]])


def inertial_wrenches(body, poses, rates, accelerations, gravity: float) -> np.ndarray:
    """``inertial_wrench`` at many rows at once (accelerations (k, 3)) (k, 3) [N, N, N·m]."""
    a = np.asarray(accelerations)
    m, j = body.mass, body.inertia
    return np.column_stack([m * a[:, 0], m * (a[:, 1] + gravity), j * a[:, 2]])


def pose_error(target: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """target − pose (3,). θ_d − θ is R_d Rᵀ's angle, not wrapped to [−π, π] (the spatial
    pattern's error takes the shorter way round; the plane's keeps the planar runs' numbers,
    whose angles stay far from ±π)."""
    return np.asarray(target, dtype=float) - pose


def pose_derivative(pose: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """dpose/dt (3,): the rate itself."""
    return np.asarray(rate, dtype=float).copy()


def normalised(pose: np.ndarray) -> np.ndarray:
    """The pose on its manifold: every (y, z, θ) is one."""
    return np.asarray(pose, dtype=float).copy()


def displaced(pose: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """The pose moved by ``offset`` (δy, δz, δθ) [m, m, rad]."""
    return np.asarray(pose, dtype=float) + np.asarray(offset, dtype=float)


def rest_pose(position: np.ndarray) -> np.ndarray:
    """The pose at ``position`` (2,) with the EE frame along the fixed frame."""
    return np.array([position[0], position[1], 0.0])
