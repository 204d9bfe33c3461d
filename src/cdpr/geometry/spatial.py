"""The spatial 6-DOF motion pattern: the end-effector moves and turns freely in space, z up.

Pose (x, y, z, q_x, q_y, q_z, q_w) [m, -]: the position of the EE frame's origin P and the
unit quaternion of its orientation, scalar last (scipy's ``Rotation`` order). Rate
(v, ω) (6,) [m/s, rad/s]: P's velocity and the angular velocity, both in the fixed frame. A
wrench (F, M_P) (6,) [N, N·m]: the force and its moment about P, fixed frame.

The body (``cdpr.geometry.Body``): mass m [kg], inertia tensor I_c (3, 3) about its centre
of mass in the EE frame [kg·m²], centre of mass at c (3,) from P in the EE frame [m]. In the
fixed frame, with c_w = R c and I_P = R I_c Rᵀ + m (|c_w|² 1 − c_w c_wᵀ) (parallel axes),
Newton–Euler about P:

    F   = m (a + α × c_w + ω × (ω × c_w))
    M_P = I_P α + ω × (I_P ω) + m c_w × a

(a P's acceleration, α = ω̇), i.e. M(pose) (a, α) + b(pose, rate) with
M = [m 1, −m [c_w]×; m [c_w]×, I_P] and b = (m ω × (ω × c_w), ω × I_P ω).

The readable face of rotations is scipy's ``Rotation`` (imported where it is used: it costs
~0.4 s, and ``import cdpr`` need not pay it); the compiled face
(``cdpr.kernels.spatial``) spells the same quaternion algebra out, as numba needs.
"""

from __future__ import annotations

import numpy as np

NAME = "spatial"
DOF = 6
"""Degrees of freedom: the size of a rate, a wrench and a pose error."""
DIMENSION = 3
"""Coordinates of a point (x, y, z)."""
POSE_SIZE = 7
"""Entries of a pose (x, y, z, q_x, q_y, q_z, q_w)."""


def rotation(pose: np.ndarray) -> np.ndarray:
    """R (3, 3) of the pose's quaternion [-]."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(pose[3:7]).as_matrix()


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of two 3-vectors (numpy's ``cross`` costs 30 µs at this size, this 2 µs)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def skew(a: np.ndarray) -> np.ndarray:
    """[a]× (3, 3): [a]× b = a × b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def attachment_vectors(pose: np.ndarray, attachments: np.ndarray) -> np.ndarray:
    """r_i = R r_i⁰: the attachment points (n, 3) of the EE frame in the fixed frame,
    relative to P [m]."""
    return attachments @ rotation(pose).T


def structure_matrix(pose: np.ndarray, anchors: np.ndarray, attachments: np.ndarray):
    """W (6, n): column i is (u_i; r_i × u_i), u_i the unit vector from attachment i to its
    anchor; the cables' tensions T apply the wrench W T about P."""
    r = attachment_vectors(pose, attachments)
    d = anchors - pose[:3] - r
    u = d / np.linalg.norm(d, axis=1)[:, None]
    return force_wrenches(r, u)


def force_wrenches(r: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """(6, n) [N, N·m]: column i is the wrench (F_i; r_i × F_i) about P of the force F_i
    (n, 3) [N] applied at r_i (n, 3) [m] from it."""
    return np.vstack([forces.T, np.cross(r, forces).T])


def cable_planes(chords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The vertical plane each cable hangs in, for its chord c (n, 3) [m] from the winch
    exit to the attachment point: a cable at rest under gravity lies in the vertical plane
    through its chord (its elastic catenary, Irvine), spanned by e_h = (c_x, c_y, 0)/h,
    h = |(c_x, c_y)|, and e_z (a vertical chord: e_h = e_x, any horizontal axis would do).
    Returns the chords in their planes (n, 2) (h, c_z) [m] and the planes' axes (n, 2, 3) [-]
    (rows e_h and e_z)."""
    chords = np.asarray(chords, dtype=float)
    h = np.hypot(chords[:, 0], chords[:, 1])
    across = np.zeros((len(chords), 3))
    across[:, 0] = 1.0
    level = h > 0.0
    across[level, :2] = chords[level, :2] / h[level, None]
    axes = np.stack([across, np.broadcast_to([0.0, 0.0, 1.0], across.shape)], axis=1)
    return np.column_stack([h, chords[:, 2]]), axes


def point_velocities(r: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """v + ω × r_i (n, 3) [m/s]: the velocities of the EE's points at r (n, 3) [m] from P."""
    return rate[:3] + np.cross(rate[3:6], r)


def point_accelerations(r: np.ndarray, rate: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
    """a + α × r_i + ω × (ω × r_i) (n, 3) [m/s²]: the accelerations of the EE's points at
    r (n, 3) [m] from P for the rate (v, ω) and its derivative ``acceleration`` (a, α)."""
    omega = rate[3:6]
    return acceleration[:3] + np.cross(acceleration[3:6], r) + np.cross(omega, np.cross(omega, r))


def _inertia_about_p(body, R: np.ndarray):
    """(c_w, I_P): the centre of mass from P and the inertia about P, fixed frame."""
    c = R @ np.asarray(body.com, dtype=float)
    about_c = R @ np.asarray(body.inertia, dtype=float) @ R.T
    return c, about_c + body.mass * (c @ c * np.eye(3) - np.outer(c, c))


def mass_matrix(body, pose: np.ndarray) -> np.ndarray:
    """M (6, 6) of the body's kinetic energy ½ (v, ω)ᵀ M (v, ω) [kg, kg·m, kg·m²]."""
    return _mass_matrix(body, *_inertia_about_p(body, rotation(pose)))


def _mass_matrix(body, c: np.ndarray, about_p: np.ndarray) -> np.ndarray:
    out = np.zeros((6, 6))
    out[:3, :3] = body.mass * np.eye(3)
    out[:3, 3:] = -body.mass * skew(c)
    out[3:, :3] = body.mass * skew(c)
    out[3:, 3:] = about_p
    return out


def bias_wrench(body, pose: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """b (6,): the velocity terms of the inertial wrench, (m ω × (ω × c_w), ω × I_P ω)."""
    return _bias_wrench(body, *_inertia_about_p(body, rotation(pose)), rate)


def _bias_wrench(body, c: np.ndarray, about_p: np.ndarray, rate) -> np.ndarray:
    omega = np.asarray(rate[3:6], dtype=float)
    return np.concatenate(
        [body.mass * cross(omega, cross(omega, c)), cross(omega, about_p @ omega)]
    )


def gravity_wrench(body, pose: np.ndarray, gravity: float) -> np.ndarray:
    """Gravity's wrench about P, g [m/s²] along −z: (m g, c_w × m g) [N, N·m]."""
    return _gravity_wrench(body, rotation(pose) @ np.asarray(body.com, dtype=float), gravity)


def _gravity_wrench(body, c: np.ndarray, gravity: float) -> np.ndarray:
    weight = np.array([0.0, 0.0, -body.mass * gravity])
    return np.concatenate([weight, cross(c, weight)])


def accelerations(body, pose, rate, wrench, gravity: float) -> np.ndarray:
    """Newton–Euler: (a, α) (6,) of the body under ``wrench`` (about P) and gravity,
    M (a, α) = wrench + gravity's − b."""
    c, about_p = _inertia_about_p(body, rotation(pose))
    total = (
        np.asarray(wrench, dtype=float)
        + _gravity_wrench(body, c, gravity)
        - _bias_wrench(body, c, about_p, rate)
    )
    return np.linalg.solve(_mass_matrix(body, c, about_p), total)


def inertial_wrench(body, pose, rate, acceleration, gravity: float) -> np.ndarray:
    """The wrench (6,) about P the cables must supply for the accelerations (a, α), gravity
    included: M (a, α) + b − gravity's wrench [N, N·m]."""
    c, about_p = _inertia_about_p(body, rotation(pose))
    return (
        _mass_matrix(body, c, about_p) @ np.asarray(acceleration, dtype=float)
        + _bias_wrench(body, c, about_p, rate)
        - _gravity_wrench(body, c, gravity)
    )


def inertial_wrenches(body, poses, rates, accelerations, gravity: float) -> np.ndarray:
    """``inertial_wrench`` at many rows at once (poses (k, 7), rates and accelerations (k, 6))
    (k, 6) [N, N·m]: F = m (a + α × c + ω × (ω × c)) + m g e_z and
    M_P = I_P α + ω × (I_P ω) + m c × a − c × (−m g e_z), the Newton–Euler of the module
    docstring, vectorised."""
    from scipy.spatial.transform import Rotation

    m = body.mass
    R = Rotation.from_quat(np.asarray(poses)[:, 3:7]).as_matrix()
    c = R @ np.asarray(body.com, dtype=float)
    about_c = R @ np.asarray(body.inertia, dtype=float) @ np.swapaxes(R, 1, 2)
    shift = np.einsum("ki,ki->k", c, c)[:, None, None] * np.eye(3) - np.einsum("ki,kj->kij", c, c)
    about_p = about_c + m * shift
    a, alpha = np.asarray(accelerations)[:, :3], np.asarray(accelerations)[:, 3:]
    omega = np.asarray(rates)[:, 3:]
    force = m * (a + np.cross(alpha, c) + np.cross(omega, np.cross(omega, c)))
    spin = np.einsum("kij,kj->ki", about_p, omega)
    moment = np.einsum("kij,kj->ki", about_p, alpha) + np.cross(omega, spin) + m * np.cross(c, a)
    weight = np.array([0.0, 0.0, -m * gravity])
    return np.column_stack([force - weight, moment - np.cross(c, weight)])


def pose_error(target: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """(p_d − p, the rotation vector of R_d Rᵀ) (6,) [m, rad]: the rotation, in the fixed
    frame, that takes the pose's orientation to the target's."""
    from scipy.spatial.transform import Rotation

    turn = Rotation.from_quat(target[3:7]) * Rotation.from_quat(pose[3:7]).inv()
    return np.concatenate([np.asarray(target[:3], dtype=float) - pose[:3], turn.as_rotvec()])


def pose_derivative(pose: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """dpose/dt (7,): (v, q̇) with q̇ = ½ (ω, 0) ⊗ q for ω in the fixed frame."""
    q = np.asarray(pose[3:7], dtype=float)
    omega = np.asarray(rate[3:6], dtype=float)
    vector = 0.5 * (q[3] * omega + cross(omega, q[:3]))
    return np.concatenate([rate[:3], vector, [-0.5 * omega @ q[:3]]])


def normalised(pose: np.ndarray) -> np.ndarray:
    """The pose with its quaternion of unit length."""
    out = np.asarray(pose, dtype=float).copy()
    out[3:7] /= np.linalg.norm(out[3:7])
    return out


def displaced(pose: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """The pose moved by ``offset`` (δp, δφ) [m, rad]: P by δp, the EE turned by the rotation
    vector δφ in the fixed frame."""
    from scipy.spatial.transform import Rotation

    turned = Rotation.from_rotvec(offset[3:6]) * Rotation.from_quat(pose[3:7])
    return np.concatenate([np.asarray(pose[:3], dtype=float) + offset[:3], turned.as_quat()])


def rest_pose(position: np.ndarray) -> np.ndarray:
    """The pose at ``position`` (3,) with the EE frame along the fixed frame."""
    return np.array([position[0], position[1], position[2], 0.0, 0.0, 0.0, 1.0])
