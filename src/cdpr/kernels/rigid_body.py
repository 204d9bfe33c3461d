"""A rigid end-effector on straight, massless cables, for any motion pattern: the cables'
wrench, Newton–Euler and classical RK4 written once through the pattern's laws
(``cdpr.kernels.pattern``), the pose normalised after each step.

Reference: ``cdpr.plants.massless.rhs_reference``. The planar massless plant keeps its own
step (``cdpr.kernels.massless``: the plane's RK4 in scalars, about twice as fast as arrays);
a test holds the two to agree.

State y = (pose (POSE_SIZE,), rate (DOF,)); the plant face (``advance``, ``evaluate`` (the
massless plant's own), ``shapes``) as ``cdpr.kernels.massless``'s, on ``RigidParams`` and
``RigidWork``.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from . import pattern as laws
from .massless import evaluate  # the cables apply exactly u, whatever the pattern
from .options import FAST, NO_REFCOUNTS
from .status import Status


class RigidParams(NamedTuple):
    """Robot and integration settings of the rigid-body plant."""

    pattern: object  # the pattern's marker (cdpr.kernels.pattern.MARKERS)
    anchors: np.ndarray  # (n, d) [m]
    attachments: np.ndarray  # (n, d) [m], EE frame
    mass: float  # [kg]
    inertia: object  # [kg·m²]: J (planar) or the (3, 3) tensor about the centre of mass
    com: np.ndarray  # (d,) [m]: the centre of mass from P, EE frame
    gravity: float  # [m/s²]
    step: float  # RK4 step [s]
    substeps: int  # RK4 steps per controller tick [-]


class RigidWork(NamedTuple):
    """Scratch of the rigid-body plant: the cables' wrench (DOF,), RK4's stages
    (4, size) and trial state (size,), the attachment points (n, d) [m], and σ of the
    sampled cable points (P,) [-]."""

    wrench: np.ndarray
    stages: np.ndarray
    trial: np.ndarray
    ends: np.ndarray
    sigma: np.ndarray


def rigid_work(n: int, dof: int, pose_size: int, dimension: int, sigma) -> RigidWork:
    """Fresh scratch for n cables of a pattern of these sizes."""
    size = pose_size + dof
    return RigidWork(
        np.zeros(dof), np.zeros((4, size)), np.zeros(size),
        np.zeros((n, dimension)), np.ascontiguousarray(sigma, dtype=float),
    )  # fmt: skip


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def rigid_rhs(params, y, tensions, work, out):
    """ẏ into out: (dpose/dt, Newton–Euler under the cables' wrench W T and gravity)."""
    p = laws.pose_size(params.pattern)
    pose, rate = y[:p], y[p:]
    wrench = work.wrench
    laws.cable_wrench(params.pattern, pose, params.anchors, params.attachments, tensions, wrench)
    laws.pose_derivative(params.pattern, pose, rate, out[:p])
    laws.accelerations(
        params.pattern, pose, rate, wrench, params.mass, params.inertia, params.com,
        params.gravity, out[p:],
    )  # fmt: skip


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def rigid_step(y, tensions, params, work):
    """Classical RK4 in place over ``params.substeps`` steps of ``params.step`` [s] with the
    tensions held, the pose normalised after each step."""
    h = params.step
    k, trial = work.stages, work.trial
    size = y.shape[0]
    for _ in range(params.substeps):
        rigid_rhs(params, y, tensions, work, k[0])
        for j in range(size):
            trial[j] = y[j] + 0.5 * h * k[0, j]
        rigid_rhs(params, trial, tensions, work, k[1])
        for j in range(size):
            trial[j] = y[j] + 0.5 * h * k[1, j]
        rigid_rhs(params, trial, tensions, work, k[2])
        for j in range(size):
            trial[j] = y[j] + h * k[2, j]
        rigid_rhs(params, trial, tensions, work, k[3])
        for j in range(size):
            y[j] += h / 6.0 * (k[0, j] + 2.0 * k[1, j] + 2.0 * k[2, j] + k[3, j])
        laws.normalise(params.pattern, y[: laws.pose_size(params.pattern)])


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def advance(params, y, u, work, outputs, failure):
    """One controller tick in place with the forces u [N] held; outputs at the tick's start."""
    evaluate(params, y, u, work, outputs, failure)
    rigid_step(y, u, params, work)
    return Status.OK


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def shapes(params, y, work, out):
    """Straight cables anchor → attachment at ``work.sigma`` into out (n, P, d) [m]."""
    anchors, ends = params.anchors, work.ends
    laws.attachment_points(
        params.pattern, y[: laws.pose_size(params.pattern)], params.attachments, ends
    )
    for i in range(anchors.shape[0]):
        for p in range(work.sigma.shape[0]):
            for a in range(anchors.shape[1]):
                out[i, p, a] = anchors[i, a] + work.sigma[p] * (ends[i, a] - anchors[i, a])
