"""The spatial motion pattern's compiled face; reference: ``cdpr.geometry.spatial`` (pose
(x, y, z, q_x, q_y, q_z, q_w), rate (v, ω) in the fixed frame, wrench (F, M_P) about the EE
frame's origin P). The quaternion algebra is written out: numba has no rotation type."""

import numpy as np
from numba import njit

from ..geometry.spatial import DIMENSION, DOF, POSE_SIZE  # noqa: F401 (the pattern's sizes)
from .distribution import icf_rows
from .options import FAST, NO_REFCOUNTS


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _matrix(pose):
    """R of the pose's quaternion, row by row, as nine scalars (no array: the kernels that
    call it keep no reference counts); a quaternion off unit length gives the rotation of
    its direction (s = 2/|q|²), as scipy's ``Rotation.from_quat``."""
    x, y, z, w = pose[3], pose[4], pose[5], pose[6]
    s = 2.0 / (x * x + y * y + z * z + w * w)
    return (
        1.0 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w),
        s * (x * y + z * w), 1.0 - s * (x * x + z * z), s * (y * z - x * w),
        s * (x * z - y * w), s * (y * z + x * w), 1.0 - s * (x * x + y * y),
    )  # fmt: skip


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _turned(R, v0, v1, v2):
    """R v of the vector (v0, v1, v2), R as ``_matrix`` gives it."""
    return (
        R[0] * v0 + R[1] * v1 + R[2] * v2,
        R[3] * v0 + R[4] * v1 + R[5] * v2,
        R[6] * v0 + R[7] * v1 + R[8] * v2,
    )


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def structure_matrix(pose, anchors, attachments, W):
    """W (6, n) at the pose into W: columns (u_i; r_i × u_i)."""
    R = _matrix(pose)
    for i in range(anchors.shape[0]):
        rx, ry, rz = _turned(R, attachments[i, 0], attachments[i, 1], attachments[i, 2])
        dx = anchors[i, 0] - pose[0] - rx
        dy = anchors[i, 1] - pose[1] - ry
        dz = anchors[i, 2] - pose[2] - rz
        inv = 1.0 / np.sqrt(dx * dx + dy * dy + dz * dz)
        ux, uy, uz = dx * inv, dy * inv, dz * inv
        W[0, i], W[1, i], W[2, i] = ux, uy, uz
        W[3, i] = ry * uz - rz * uy
        W[4, i] = rz * ux - rx * uz
        W[5, i] = rx * uy - ry * ux


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def cable_wrench(pose, anchors, attachments, tensions, out):
    """W T into out (6,): the wrench of the tensions about P, W's columns summed as they are
    formed (``structure_matrix``), none stored."""
    R = _matrix(pose)
    fx = fy = fz = mx = my = mz = 0.0
    for i in range(anchors.shape[0]):
        rx, ry, rz = _turned(R, attachments[i, 0], attachments[i, 1], attachments[i, 2])
        dx = anchors[i, 0] - pose[0] - rx
        dy = anchors[i, 1] - pose[1] - ry
        dz = anchors[i, 2] - pose[2] - rz
        scale = tensions[i] / np.sqrt(dx * dx + dy * dy + dz * dz)
        ux, uy, uz = dx * scale, dy * scale, dz * scale
        fx += ux
        fy += uy
        fz += uz
        mx += ry * uz - rz * uy
        my += rz * ux - rx * uz
        mz += rx * uy - ry * ux
    out[0], out[1], out[2], out[3], out[4], out[5] = fx, fy, fz, mx, my, mz


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def accelerations(pose, rate, wrench, mass, inertia, com, gravity, out):
    """Newton–Euler about P into out (6,): with the centre of mass at c = R c⁰ and the net
    force F' and moment τ' about P (wrench, gravity, the velocity terms), the angular
    acceleration solves I_c α = τ' − c × F' (I_c = R I⁰ Rᵀ; the Schur complement of
    ``cdpr.geometry.spatial.mass_matrix``; Cramer's rule) and a = F'/m + c × α."""
    R = _matrix(pose)
    cx, cy, cz = _turned(R, com[0], com[1], com[2])
    c0, c1, c2 = _world_inertia(R, inertia)
    i00, i01, i02 = c0[0], c1[0], c2[0]
    i10, i11, i12 = c0[1], c1[1], c2[1]
    i20, i21, i22 = c0[2], c1[2], c2[2]
    c = (cx, cy, cz)
    w = (rate[3], rate[4], rate[5])
    h, v = _about_p((c0, c1, c2), c, mass, w)  # the spin about P, I_P ω; ω × c
    weight = -mass * gravity
    drift, gyro = _cross(w, v), _cross(w, h)
    fx = wrench[0] - mass * drift[0]
    fy = wrench[1] - mass * drift[1]
    fz = wrench[2] + weight - mass * drift[2]
    tx = wrench[3] + cy * weight - gyro[0]  # gravity's moment c × (0, 0, −m g)
    ty = wrench[4] - cx * weight - gyro[1]
    tz = wrench[5] - gyro[2]
    bx = tx - (cy * fz - cz * fy)  # τ' − c × F'
    by = ty - (cz * fx - cx * fz)
    bz = tz - (cx * fy - cy * fx)
    m00, m01, m02 = i11 * i22 - i12 * i21, i12 * i20 - i10 * i22, i10 * i21 - i11 * i20
    det = i00 * m00 + i01 * m01 + i02 * m02
    ax = (bx * m00 + i01 * (i12 * bz - by * i22) + i02 * (by * i21 - i11 * bz)) / det
    ay = (i00 * (by * i22 - i12 * bz) + bx * m01 + i02 * (i10 * bz - by * i20)) / det
    az = (i00 * (i11 * bz - by * i21) + i01 * (by * i20 - i10 * bz) + bx * m02) / det
    out[3], out[4], out[5] = ax, ay, az
    out[0] = fx / mass + (cy * az - cz * ay)
    out[1] = fy / mass + (cz * ax - cx * az)
    out[2] = fz / mass + (cx * ay - cy * ax)


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _cross(a, b):
    """a × b of two 3-tuples."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _about_p(columns, c, mass, v):
    """(I_P v, v × c): the inertia about P times v, I_P v = I_c v + m c × (v × c), with I_c
    by its columns (``_world_inertia``) and c the centre of mass from P."""
    c0, c1, c2 = columns
    vc = _cross(v, c)
    turn = _cross(c, vc)
    return (
        (
            c0[0] * v[0] + c1[0] * v[1] + c2[0] * v[2] + mass * turn[0],
            c0[1] * v[0] + c1[1] * v[1] + c2[1] * v[2] + mass * turn[1],
            c0[2] * v[0] + c1[2] * v[1] + c2[2] * v[2] + mass * turn[2],
        ),
        vc,
    )


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _world_inertia(R, inertia):
    """The columns of I_c = R I⁰ Rᵀ, each a 3-tuple: column b is R (I⁰ (row b of R))."""
    b0 = _body_times(inertia, R[0], R[1], R[2])
    b1 = _body_times(inertia, R[3], R[4], R[5])
    b2 = _body_times(inertia, R[6], R[7], R[8])
    return (
        _turned(R, b0[0], b0[1], b0[2]),
        _turned(R, b1[0], b1[1], b1[2]),
        _turned(R, b2[0], b2[1], b2[2]),
    )


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _body_times(inertia, v0, v1, v2):
    """I⁰ v of the EE-frame inertia (3, 3) and the vector (v0, v1, v2)."""
    return (
        inertia[0, 0] * v0 + inertia[0, 1] * v1 + inertia[0, 2] * v2,
        inertia[1, 0] * v0 + inertia[1, 1] * v1 + inertia[1, 2] * v2,
        inertia[2, 0] * v0 + inertia[2, 1] * v1 + inertia[2, 2] * v2,
    )


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def pose_error(target, pose, out):
    """(p_d − p, the rotation vector of q_d ⊗ q⁻¹) into out (6,), the shorter way round."""
    for a in range(3):
        out[a] = target[a] - pose[a]
    tx, ty, tz, tw = target[3], target[4], target[5], target[6]
    px, py, pz, pw = -pose[3], -pose[4], -pose[5], pose[6]  # q⁻¹ of a unit quaternion
    ex = tw * px + tx * pw + ty * pz - tz * py
    ey = tw * py + ty * pw + tz * px - tx * pz
    ez = tw * pz + tz * pw + tx * py - ty * px
    ew = tw * pw - tx * px - ty * py - tz * pz
    if ew < 0.0:  # q and −q are one rotation: take the one of angle ≤ π
        ex, ey, ez, ew = -ex, -ey, -ez, -ew
    sine = np.sqrt(ex * ex + ey * ey + ez * ez)
    # angle / sin(angle/2), with angle = 2 atan2(sin, cos); → 2 as the angle → 0
    scale = 2.0 * np.arctan2(sine, ew) / sine if sine > 1e-12 else 2.0 / ew
    out[3], out[4], out[5] = scale * ex, scale * ey, scale * ez


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def pose_derivative(pose, rate, out):
    """dpose/dt into out (7,): (v, ½ (ω, 0) ⊗ q), ω in the fixed frame."""
    x, y, z, w = pose[3], pose[4], pose[5], pose[6]
    wx, wy, wz = rate[3], rate[4], rate[5]
    out[0], out[1], out[2] = rate[0], rate[1], rate[2]
    out[3] = 0.5 * (w * wx + wy * z - wz * y)
    out[4] = 0.5 * (w * wy + wz * x - wx * z)
    out[5] = 0.5 * (w * wz + wx * y - wy * x)
    out[6] = -0.5 * (wx * x + wy * y + wz * z)


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def normalise(pose):
    """The pose's quaternion scaled to unit length, in place."""
    x, y, z, w = pose[3], pose[4], pose[5], pose[6]
    inv = 1.0 / np.sqrt(x * x + y * y + z * z + w * w)
    for a in range(3, 7):
        pose[a] *= inv


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def distribute(W, w, f_min, f_max, forces, work):
    """Pott's ICF for the 6-DOF wrench (L D Lᵀ) into forces; True when feasible."""
    return icf_rows(W, w, f_min, f_max, forces, work, DOF)


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def attachment_points(pose, attachments, out):
    """The attachment points p + R r_i⁰ into out (n, 3) [m]."""
    R = _matrix(pose)
    for i in range(attachments.shape[0]):
        rx, ry, rz = _turned(R, attachments[i, 0], attachments[i, 1], attachments[i, 2])
        out[i, 0], out[i, 1], out[i, 2] = pose[0] + rx, pose[1] + ry, pose[2] + rz


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def inertial_wrench(pose, rate, acceleration, mass, inertia, com, gravity, out):
    """The wrench (6,) about P the cables must supply for the accelerations (a, α):
    F = m (a + α × c + ω × (ω × c)) + m g e_z, M_P = I_P α + ω × I_P ω + m c × a + c × m g e_z
    (c = R c⁰, I_P about P) [N, N·m]; ``out`` may not be ``acceleration``."""
    R = _matrix(pose)
    cx, cy, cz = _turned(R, com[0], com[1], com[2])
    c0, c1, c2 = _world_inertia(R, inertia)
    c = (cx, cy, cz)
    w = (rate[3], rate[4], rate[5])
    a = (acceleration[0], acceleration[1], acceleration[2])
    alpha = (acceleration[3], acceleration[4], acceleration[5])
    p, v = _about_p((c0, c1, c2), c, mass, alpha)  # I_P α; α × c
    h, s = _about_p((c0, c1, c2), c, mass, w)  # I_P ω; ω × c
    drift, gyro, lever = _cross(w, s), _cross(w, h), _cross(c, a)
    lift = mass * gravity  # the cables carry the weight: F gains m g e_z, M_P gains c × m g e_z
    out[0] = mass * (a[0] + v[0] + drift[0])
    out[1] = mass * (a[1] + v[1] + drift[1])
    out[2] = mass * (a[2] + v[2] + drift[2]) + lift
    out[3] = p[0] + gyro[0] + mass * lever[0] + cy * lift
    out[4] = p[1] + gyro[1] + mass * lever[1] - cx * lift
    out[5] = p[2] + gyro[2] + mass * lever[2]
