"""Compiled right-hand side and tick integrator of the massless-cable plant.

State y = (y, z, θ, ẏ, ż, θ̇). Reference implementation: ``cdpr.plants.massless.rhs_reference``.
The integrator keeps the state in scalars and inlines the accelerations: passing arrays
between compiled functions cost twice the arithmetic of a step.
"""

import numpy as np
from numba import njit

from .massive import FAST, NO_REFCOUNTS


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def accelerations(py, pz, theta, loads):
    """(ÿ, z̈, θ̈) at the pose (py, pz, θ): M p̈ = Σ T_i u_i − M g e_z, J θ̈ = Σ T_i r_i × u_i.

    loads = (tensions [N], anchors, attachments, mass, inertia, gravity)."""
    tensions, anchors, attachments, mass, inertia, gravity = loads
    c, s = np.cos(theta), np.sin(theta)
    fy = 0.0
    fz = 0.0
    torque = 0.0
    for i in range(anchors.shape[0]):
        ry = c * attachments[i, 0] - s * attachments[i, 1]
        rz = s * attachments[i, 0] + c * attachments[i, 1]
        dy = anchors[i, 0] - py - ry
        dz = anchors[i, 1] - pz - rz
        inv = tensions[i] / np.sqrt(dy * dy + dz * dz)
        fy += inv * dy
        fz += inv * dz
        torque += inv * (ry * dz - rz * dy)
    return fy / mass, fz / mass - gravity, torque / inertia


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def massless_rhs(y, tensions, anchors, attachments, mass, inertia, gravity, out):
    """Write ẏ into out."""
    loads = (tensions, anchors, attachments, mass, inertia, gravity)
    out[0], out[1], out[2] = y[3], y[4], y[5]
    out[3], out[4], out[5] = accelerations(y[0], y[1], y[2], loads)


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def massless_step(y, tensions, h, steps, anchors, attachments, mass, inertia, gravity):
    """Classical RK4 in place over ``steps`` steps of h [s] with the tensions held."""
    loads = (tensions, anchors, attachments, mass, inertia, gravity)
    p0, p1, p2, v0, v1, v2 = y[0], y[1], y[2], y[3], y[4], y[5]
    half = 0.5 * h
    for _ in range(steps):
        # stage k: velocities (w_k) and accelerations (a_k)
        a10, a11, a12 = accelerations(p0, p1, p2, loads)
        w20, w21, w22 = v0 + half * a10, v1 + half * a11, v2 + half * a12
        a20, a21, a22 = accelerations(p0 + half * v0, p1 + half * v1, p2 + half * v2, loads)
        w30, w31, w32 = v0 + half * a20, v1 + half * a21, v2 + half * a22
        a30, a31, a32 = accelerations(p0 + half * w20, p1 + half * w21, p2 + half * w22, loads)
        w40, w41, w42 = v0 + h * a30, v1 + h * a31, v2 + h * a32
        a40, a41, a42 = accelerations(p0 + h * w30, p1 + h * w31, p2 + h * w32, loads)
        sixth = h / 6.0
        p0 += sixth * (v0 + 2.0 * w20 + 2.0 * w30 + w40)
        p1 += sixth * (v1 + 2.0 * w21 + 2.0 * w31 + w41)
        p2 += sixth * (v2 + 2.0 * w22 + 2.0 * w32 + w42)
        v0 += sixth * (a10 + 2.0 * a20 + 2.0 * a30 + a40)
        v1 += sixth * (a11 + 2.0 * a21 + 2.0 * a31 + a41)
        v2 += sixth * (a12 + 2.0 * a22 + 2.0 * a32 + a42)
    y[0], y[1], y[2], y[3], y[4], y[5] = p0, p1, p2, v0, v1, v2


@njit(cache=True, fastmath=FAST, error_model="numpy")
def massless_advance(y, tensions, h, steps, anchors, attachments, mass, inertia, gravity):
    """Classical RK4 over ``steps`` steps of h [s] with the tensions held; returns the new state."""
    y = y.copy()
    massless_step(y, tensions, h, steps, anchors, attachments, mass, inertia, gravity)
    return y
