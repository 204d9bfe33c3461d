"""The planar motion pattern's compiled face; reference: ``cdpr.geometry.planar`` (pose
(y, z, θ), rate (ẏ, ż, θ̇), wrench (F_y, F_z, M_x); every output written into an array the
caller owns)."""

import numpy as np
from numba import njit

from ..geometry.planar import DIMENSION, DOF, POSE_SIZE  # noqa: F401 (the pattern's sizes)
from .distribution import improved_closed_form
from .options import FAST, NO_REFCOUNTS


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def structure_matrix(pose, anchors, attachments, W):
    """Structure matrix at the pose (y, z, θ) into W (3, n): columns [u_i; r_i × u_i]."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    for i in range(anchors.shape[0]):
        ry = c * attachments[i, 0] - s * attachments[i, 1]
        rz = s * attachments[i, 0] + c * attachments[i, 1]
        dy = anchors[i, 0] - pose[0] - ry
        dz = anchors[i, 1] - pose[1] - rz
        length = np.sqrt(dy * dy + dz * dz)
        W[0, i] = dy / length
        W[1, i] = dz / length
        W[2, i] = (ry * dz - rz * dy) / length


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def cable_wrench(pose, anchors, attachments, tensions, out):
    """W T into out (3,): the wrench of the tensions, W's columns summed as they are formed
    (``structure_matrix``), none stored."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    fy = fz = moment = 0.0
    for i in range(anchors.shape[0]):
        ry = c * attachments[i, 0] - s * attachments[i, 1]
        rz = s * attachments[i, 0] + c * attachments[i, 1]
        dy = anchors[i, 0] - pose[0] - ry
        dz = anchors[i, 1] - pose[1] - rz
        scale = tensions[i] / np.sqrt(dy * dy + dz * dz)
        fy += dy * scale
        fz += dz * scale
        moment += (ry * dz - rz * dy) * scale
    out[0], out[1], out[2] = fy, fz, moment


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def straight_cables(pose, anchors, attachments, sigma, out):
    """Points anchor + σ (attachment − anchor) of straight cables into out (n, P, 2) [m]."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    for i in range(anchors.shape[0]):
        ry = c * attachments[i, 0] - s * attachments[i, 1]
        rz = s * attachments[i, 0] + c * attachments[i, 1]
        q0y = pose[0] + ry - anchors[i, 0]
        q0z = pose[1] + rz - anchors[i, 1]
        for p in range(sigma.shape[0]):
            out[i, p, 0] = anchors[i, 0] + sigma[p] * q0y
            out[i, p, 1] = anchors[i, 1] + sigma[p] * q0z


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def accelerations(pose, rate, wrench, mass, inertia, com, gravity, out):
    """Newton–Euler into out (3,): (F_y/m, F_z/m − g, M_x/J); ``com`` is zero in the plane."""
    out[0] = wrench[0] / mass
    out[1] = wrench[1] / mass - gravity
    out[2] = wrench[2] / inertia


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def pose_error(target, pose, out):
    """target − pose into out (3,), θ not wrapped (``cdpr.geometry.planar.pose_error``)."""
    for a in range(3):
        out[a] = target[a] - pose[a]


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def pose_derivative(pose, rate, out):
    """dpose/dt into out (3,): the rate."""
    for a in range(3):
        out[a] = rate[a]


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def normalise(pose):
    """Every (y, z, θ) is a pose: nothing to do."""


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def distribute(W, w, f_min, f_max, forces, work):
    """Pott's ICF for the plane's 3×3 system (unrolled) into forces; True when feasible."""
    return improved_closed_form(W, w, f_min, f_max, forces, work.free)


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def attachment_points(pose, attachments, out):
    """The attachment points p + R(θ) r_i⁰ into out (n, 2) [m]."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    for i in range(attachments.shape[0]):
        out[i, 0] = pose[0] + c * attachments[i, 0] - s * attachments[i, 1]
        out[i, 1] = pose[1] + s * attachments[i, 0] + c * attachments[i, 1]


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def inertial_wrench(pose, rate, acceleration, mass, inertia, com, gravity, out):
    """The wrench (3,) the cables must supply for the accelerations: (M a_y, M (a_z + g),
    J α) [N, N, N·m]; ``out`` may not be ``acceleration``."""
    out[0] = mass * acceleration[0]
    out[1] = mass * (acceleration[1] + gravity)
    out[2] = inertia * acceleration[2]
