"""Compiled massless-cable plant: right-hand side, tick integrator and its plant face.

State y = (y, z, θ, ẏ, ż, θ̇). Reference implementation: ``cdpr.plants.massless.rhs_reference``.
The integrator keeps the state in scalars and inlines the accelerations: passing arrays
between compiled functions cost twice the arithmetic of a step.

Plant face (see ``cdpr.kernels.loop``): ``advance``, ``evaluate`` and ``shapes`` with the
parameters ``MasslessParams`` and the work ``MasslessWork``.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .options import FAST, NO_REFCOUNTS
from .planar import straight_cables
from .protocol import direct
from .status import Status


class MasslessParams(NamedTuple):
    """Robot and integration settings of the massless plant."""

    anchors: np.ndarray  # (n, 2) [m]
    attachments: np.ndarray  # (n, 2) [m], EE frame
    mass: float  # [kg]
    inertia: float  # [kg·m²]
    gravity: float  # [m/s²]
    step: float  # RK4 step [s]
    substeps: int  # RK4 steps per controller tick [-]


class MasslessWork(NamedTuple):
    """Work of the massless plant face: σ of the sampled cable points (P,) [-]."""

    sigma: np.ndarray


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def accelerations(py, pz, theta, tensions, params):
    """(ÿ, z̈, θ̈) at the pose (py, pz, θ): M p̈ = Σ T_i u_i − M g e_z, J θ̈ = Σ T_i r_i × u_i."""
    anchors, attachments = params.anchors, params.attachments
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
    return fy / params.mass, fz / params.mass - params.gravity, torque / params.inertia


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def massless_rhs(y, tensions, params, out):
    """Write ẏ into out."""
    out[0], out[1], out[2] = y[3], y[4], y[5]
    out[3], out[4], out[5] = accelerations(y[0], y[1], y[2], tensions, params)


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def massless_step(y, tensions, params):
    """Classical RK4 in place over ``params.substeps`` steps of ``params.step`` [s] with the
    tensions held."""
    h = params.step
    p0, p1, p2, v0, v1, v2 = y[0], y[1], y[2], y[3], y[4], y[5]
    half = 0.5 * h
    for _ in range(params.substeps):
        # stage k: velocities (w_k) and accelerations (a_k)
        a10, a11, a12 = accelerations(p0, p1, p2, tensions, params)
        w20, w21, w22 = v0 + half * a10, v1 + half * a11, v2 + half * a12
        a20, a21, a22 = accelerations(
            p0 + half * v0, p1 + half * v1, p2 + half * v2, tensions, params
        )
        w30, w31, w32 = v0 + half * a20, v1 + half * a21, v2 + half * a22
        a30, a31, a32 = accelerations(
            p0 + half * w20, p1 + half * w21, p2 + half * w22, tensions, params
        )
        w40, w41, w42 = v0 + h * a30, v1 + h * a31, v2 + h * a32
        a40, a41, a42 = accelerations(p0 + h * w30, p1 + h * w31, p2 + h * w32, tensions, params)
        sixth = h / 6.0
        p0 += sixth * (v0 + 2.0 * w20 + 2.0 * w30 + w40)
        p1 += sixth * (v1 + 2.0 * w21 + 2.0 * w31 + w41)
        p2 += sixth * (v2 + 2.0 * w22 + 2.0 * w32 + w42)
        v0 += sixth * (a10 + 2.0 * a20 + 2.0 * a30 + a40)
        v1 += sixth * (a11 + 2.0 * a21 + 2.0 * a31 + a41)
        v2 += sixth * (a12 + 2.0 * a22 + 2.0 * a32 + a42)
    y[0], y[1], y[2], y[3], y[4], y[5] = p0, p1, p2, v0, v1, v2


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def evaluate(params, y, u, work, outputs, failure):
    """Plant outputs at y under the forces u [N]: the cables apply exactly u."""
    for i in range(u.shape[0]):
        outputs.end[i] = u[i]
        outputs.lowest[i] = u[i]
        outputs.highest[i] = u[i]
        outputs.slack[i] = False
    outputs.ready[0] = True
    return Status.OK


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def advance(params, y, u, work, outputs, failure):
    """One controller tick in place with the forces u [N] held; outputs at the tick's start."""
    evaluate(params, y, u, work, outputs, failure)
    massless_step(y, u, params)
    return Status.OK


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def shapes(params, y, work, out):
    """Straight cables anchor → attachment at ``work.sigma`` into out (n, P, 2) [m]."""
    straight_cables(y, params.anchors, params.attachments, work.sigma, out)


class MasslessAdvance(NamedTuple):
    """Marker: the loop calls ``advance`` directly."""


class MasslessEvaluate(NamedTuple):
    """Marker: the loop calls ``evaluate`` directly."""


class MasslessShapes(NamedTuple):
    """Marker: the loop calls ``shapes`` directly."""


direct(MasslessAdvance, advance)
direct(MasslessEvaluate, evaluate)
direct(MasslessShapes, shapes)
