"""Compiled right-hand side and tick integrator of the massless-cable plant.

State y = (y, z, θ, ẏ, ż, θ̇). Reference implementation: ``cdpr.plants.massless.rhs_reference``.
"""

import numpy as np
from numba import njit

from .massive import FAST


@njit(cache=True, fastmath=FAST, error_model="numpy")
def massless_rhs(y, tensions, anchors, attachments, mass, inertia, gravity, out):
    """Write ẏ into out: M p̈ = Σ T_i u_i − M g e_z, J θ̈ = Σ T_i r_i × u_i."""
    c, s = np.cos(y[2]), np.sin(y[2])
    fy = 0.0
    fz = 0.0
    torque = 0.0
    for i in range(anchors.shape[0]):
        ry = c * attachments[i, 0] - s * attachments[i, 1]
        rz = s * attachments[i, 0] + c * attachments[i, 1]
        dy = anchors[i, 0] - y[0] - ry
        dz = anchors[i, 1] - y[1] - rz
        inv = tensions[i] / np.sqrt(dy * dy + dz * dz)
        fy += inv * dy
        fz += inv * dz
        torque += inv * (ry * dz - rz * dy)
    out[0] = y[3]
    out[1] = y[4]
    out[2] = y[5]
    out[3] = fy / mass
    out[4] = fz / mass - gravity
    out[5] = torque / inertia


@njit(cache=True, fastmath=FAST, error_model="numpy")
def massless_step(y, tensions, h, steps, anchors, attachments, mass, inertia, gravity, buffers):
    """Classical RK4 in place over ``steps`` steps of h [s]; buffers (5, 6) from the caller."""
    k1, k2, k3, k4, tmp = buffers[0], buffers[1], buffers[2], buffers[3], buffers[4]
    for _ in range(steps):
        massless_rhs(y, tensions, anchors, attachments, mass, inertia, gravity, k1)
        for j in range(6):
            tmp[j] = y[j] + 0.5 * h * k1[j]
        massless_rhs(tmp, tensions, anchors, attachments, mass, inertia, gravity, k2)
        for j in range(6):
            tmp[j] = y[j] + 0.5 * h * k2[j]
        massless_rhs(tmp, tensions, anchors, attachments, mass, inertia, gravity, k3)
        for j in range(6):
            tmp[j] = y[j] + h * k3[j]
        massless_rhs(tmp, tensions, anchors, attachments, mass, inertia, gravity, k4)
        for j in range(6):
            y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@njit(cache=True, fastmath=FAST, error_model="numpy")
def massless_advance(y, tensions, h, steps, anchors, attachments, mass, inertia, gravity):
    """Classical RK4 over ``steps`` steps of h [s] with the tensions held; returns the new state."""
    y = y.copy()
    massless_step(
        y, tensions, h, steps, anchors, attachments, mass, inertia, gravity, np.empty((5, 6))
    )
    return y
