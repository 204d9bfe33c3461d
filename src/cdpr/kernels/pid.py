"""Compiled Cartesian PID with Pott's force distribution: a controller face (``protocol``).
``pid_step_any`` serves any motion pattern through its laws (``cdpr.kernels.pattern``);
``pid_step`` is the plane's, its three axes written out on parameters of its own
(``PlanarPIDParams``: the robot's fields, W and the ICF's flags, no pattern scratch): with the
generic parameters (their ICF work a nested tuple, more arrays) the planar loops on the massive
plant ran 6-13 % slower (measured with ``benchmarks/compare.py``), and so did the
model-based loop by 3-6 % when it shared ``feedback``. The compensating controllers keep
their own copy (``kernels.inversion.feedback``) until that is understood.

Reference: ``cdpr.controllers.pid.CartesianPID.command`` (NumPy); tests check that the compiled
and Python loops agree. State (``state_size(dof)``,): the integrated error (dof), whether the
previous tick was feasible (1), the wrench of the last tick (dof) [N, N·m].
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from . import pattern as laws
from .distribution import distribution_work, improved_closed_form
from .options import NO_REFCOUNTS
from .planar import structure_matrix
from .protocol import direct

INTEGRAL = 0
"""State index of the integrated error (dof entries) [m·s, rad·s]."""


def feasible_index(dof: int) -> int:
    """State index of the previous tick's feasibility (1.0 or 0.0)."""
    return INTEGRAL + dof


def wrench_index(dof: int) -> int:
    """State index of the last tick's wrench (dof entries) [N, N·m]."""
    return feasible_index(dof) + 1


def state_size(dof: int) -> int:
    return wrench_index(dof) + dof


class Gains(NamedTuple):
    """The PID's gains per axis and settings, for the motion pattern of its marker."""

    pattern: object  # the motion pattern's marker (cdpr.kernels.pattern.MARKERS)
    kp: np.ndarray  # (dof,) [1/s²]
    kd: np.ndarray  # (dof,) [1/s]
    ki: np.ndarray  # (dof,) [1/s³]
    feedforward: bool
    integral_limit: float  # [m·s, rad·s]
    sample_time: float  # [s]


class PIDParams(NamedTuple):
    """Gains, robot, limits and scratch of the compiled PID."""

    gains: Gains
    anchors: np.ndarray  # (n, d) [m]
    attachments: np.ndarray  # (n, d) [m], EE frame
    mass: float  # [kg]
    inertia: object  # [kg·m²]: J (planar) or the (3, 3) tensor about the centre of mass
    com: np.ndarray  # (d,) [m]: the centre of mass from P, EE frame
    gravity: float  # [m/s²]
    f_min: float  # [N]
    f_max: float  # [N]
    structure: np.ndarray  # scratch for W (dof, n)
    work: object  # scratch of the ICF (cdpr.kernels.distribution.DistributionWork)
    error: np.ndarray  # scratch for the pose error (dof,)
    demand: np.ndarray  # scratch for the demanded acceleration (dof,)


class PlanarPIDParams(NamedTuple):
    """Gains, robot, limits and scratch of the plane's compiled PID (``pid_step``)."""

    gains: Gains
    anchors: np.ndarray  # (n, 2) [m]
    attachments: np.ndarray  # (n, 2) [m], EE frame
    mass: float  # [kg]
    inertia: float  # [kg·m²]
    gravity: float  # [m/s²]
    f_min: float  # [N]
    f_max: float  # [N]
    structure: np.ndarray  # scratch for W (3, n)
    free: np.ndarray  # scratch for the ICF (n,) bool


def scratch(n: int, dof: int) -> dict:
    """PIDParams' scratch arrays for n cables and ``dof`` degrees of freedom."""
    return {
        "structure": np.empty((dof, n)),
        "work": distribution_work(n, dof),
        "error": np.empty(dof),
        "demand": np.empty(dof),
    }


def initial_state(dof: int = 3) -> np.ndarray:
    state = np.zeros(state_size(dof))
    state[feasible_index(dof)] = 1.0
    return state


@njit(cache=True, error_model="numpy", inline="always")
def feedback(gains, state, error, rate, acceleration, velocity, out):
    """The PID's demanded acceleration a = [a*] + Kp e + Kd ė + Ki ∫e into out (dof,), for
    the pose error ``error`` (the pattern's); updates the integral in ``state`` (paused after
    an infeasible tick, bounded by the integral limit)."""
    dof = laws.dof(gains.pattern)
    limit, ts = gains.integral_limit, gains.sample_time
    for a in range(dof):
        if state[INTEGRAL + dof] > 0.5:
            state[INTEGRAL + a] = min(max(state[INTEGRAL + a] + error[a] * ts, -limit), limit)
        demand = (
            gains.kp[a] * error[a]
            + gains.kd[a] * (rate[a] - velocity[a])
            + gains.ki[a] * state[INTEGRAL + a]
        )
        if gains.feedforward:
            demand += acceleration[a]
        out[a] = demand


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def pid_step(params, state, t, pose, velocity, reference, forces):
    """The plane's PID step on ``PlanarPIDParams``: ``pid_step_any``'s law with its three
    axes written out (the module docstring says why); a test holds the two to agree."""
    gains = params.gains
    ref, rate, acc = reference[0, 0], reference[0, 1], reference[0, 2]
    limit, ts = gains.integral_limit, gains.sample_time
    for a in range(3):
        error = ref[a] - pose[a]
        if state[INTEGRAL + 3] > 0.5:
            state[INTEGRAL + a] = min(max(state[INTEGRAL + a] + error * ts, -limit), limit)
        desired = (
            gains.kp[a] * error
            + gains.kd[a] * (rate[a] - velocity[a])
            + gains.ki[a] * state[INTEGRAL + a]
        )
        if gains.feedforward:
            desired += acc[a]
        state[INTEGRAL + 4 + a] = desired
    state[INTEGRAL + 4] = params.mass * state[INTEGRAL + 4]
    state[INTEGRAL + 5] = params.mass * (state[INTEGRAL + 5] + params.gravity)
    state[INTEGRAL + 6] = params.inertia * state[INTEGRAL + 6]
    structure_matrix(pose, params.anchors, params.attachments, params.structure)
    feasible = improved_closed_form(
        params.structure,
        state[INTEGRAL + 4 : INTEGRAL + 7],
        params.f_min,
        params.f_max,
        forces,
        params.free,
    )
    state[INTEGRAL + 3] = 1.0 if feasible else 0.0
    return feasible


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def pid_step_any(params, state, t, pose, velocity, reference, forces):
    """Forces [N] for the pose error at t [s], on any motion pattern: the PID's acceleration,
    the wrench the cables must supply for it (Newton–Euler, gravity included: planar
    (M a_y, M (a_z + g), J α)), and the ICF. reference (offsets, 3, size): pose, rate,
    acceleration references at the tick's offsets (the first at t). Returns whether the ICF
    was feasible."""
    pattern = params.gains.pattern
    dof = laws.dof(pattern)
    ref, rate, acc = reference[0, 0], reference[0, 1], reference[0, 2]
    laws.pose_error(pattern, ref, pose, params.error)
    feedback(params.gains, state, params.error, rate, acc, velocity, params.demand)
    wrench = state[INTEGRAL + dof + 1 : INTEGRAL + 2 * dof + 1]
    laws.inertial_wrench(
        pattern, pose, velocity, params.demand, params.mass, params.inertia,
        params.com, params.gravity, wrench,
    )  # fmt: skip
    W = params.structure
    laws.structure_matrix(pattern, pose, params.anchors, params.attachments, W)
    feasible = laws.distribute(pattern, W, wrench, params.f_min, params.f_max, forces, params.work)
    state[INTEGRAL + dof] = 1.0 if feasible else 0.0
    return feasible


class PIDStep(NamedTuple):
    """Marker: the loop calls ``pid_step`` directly."""


class PIDStepAny(NamedTuple):
    """Marker: the loop calls ``pid_step_any`` directly."""


direct(PIDStep, pid_step)
direct(PIDStepAny, pid_step_any)
