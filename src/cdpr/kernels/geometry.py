"""Compiled robot geometry; reference: ``cdpr.robot.Robot``."""

import numpy as np
from numba import njit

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
