"""Compiled Cartesian PID with Pott's force distribution: a controller face (``protocol``).

Reference: ``cdpr.controllers.pid.CartesianPID.command`` (NumPy); tests check that the compiled
and Python loops agree. State (``STATE_SIZE``,): the integrated error (3), whether the previous
tick was feasible (1), the wrench of the last tick [N, N, N·m] (3).
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .distribution import improved_closed_form
from .options import NO_REFCOUNTS
from .planar import structure_matrix
from .protocol import direct

INTEGRAL = 0
"""State index of the integrated error (3 entries) [m·s, m·s, rad·s]."""
FEASIBLE = 3
"""State index of the previous tick's feasibility (1.0 or 0.0)."""
WRENCH = 4
"""State index of the last tick's wrench (3 entries) [N, N, N·m]."""
STATE_SIZE = 7


class PIDParams(NamedTuple):
    """Gains, robot, limits and scratch of the compiled PID."""

    kp: np.ndarray  # (3,) [1/s²]
    kd: np.ndarray  # (3,) [1/s]
    ki: np.ndarray  # (3,) [1/s³]
    feedforward: bool
    integral_limit: float  # [m·s, rad·s]
    sample_time: float  # [s]
    anchors: np.ndarray  # (n, 2) [m]
    attachments: np.ndarray  # (n, 2) [m], EE frame
    mass: float  # [kg]
    inertia: float  # [kg·m²]
    gravity: float  # [m/s²]
    f_min: float  # [N]
    f_max: float  # [N]
    structure: np.ndarray  # scratch for W (3, n)
    free: np.ndarray  # scratch for the ICF (n,) bool


def initial_state() -> np.ndarray:
    state = np.zeros(STATE_SIZE)
    state[FEASIBLE] = 1.0
    return state


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def pid_step(params, state, t, pose, velocity, reference, forces):
    """Forces [N] for the pose error at t [s]: a = [a*] + Kp e + Kd ė + Ki ∫e, wrench
    w = (M a_y, M (a_z + g), J α), ICF. reference (offsets, 3, 3): pose, rate, acceleration
    references at the tick's offsets (the first at t). Returns whether the ICF was feasible."""
    ref, rate, acc = reference[0, 0], reference[0, 1], reference[0, 2]
    limit, ts = params.integral_limit, params.sample_time
    for a in range(3):
        error = ref[a] - pose[a]
        if state[FEASIBLE] > 0.5:
            state[INTEGRAL + a] = min(max(state[INTEGRAL + a] + error * ts, -limit), limit)
        desired = (
            params.kp[a] * error
            + params.kd[a] * (rate[a] - velocity[a])
            + params.ki[a] * state[INTEGRAL + a]
        )
        if params.feedforward:
            desired += acc[a]
        state[WRENCH + a] = desired
    state[WRENCH] = params.mass * state[WRENCH]
    state[WRENCH + 1] = params.mass * (state[WRENCH + 1] + params.gravity)
    state[WRENCH + 2] = params.inertia * state[WRENCH + 2]
    structure_matrix(pose, params.anchors, params.attachments, params.structure)
    feasible = improved_closed_form(
        params.structure,
        state[WRENCH : WRENCH + 3],
        params.f_min,
        params.f_max,
        forces,
        params.free,
    )
    state[FEASIBLE] = 1.0 if feasible else 0.0
    return feasible


class PIDStep(NamedTuple):
    """Marker: the loop calls ``pid_step`` directly."""


direct(PIDStep, pid_step)
