"""Classical RK4 for the massive-cable plant, with the outputs of its first stage.

Reference: ``cdpr.integrate.rk4`` on ``cdpr.plants.massive_reference.rhs_reference``; tests check
both agree.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .massive import RhsWork, make_rhs_work, massive_rhs
from .options import FAST, NO_REFCOUNTS
from .status import Scheme, Status


class StepWork(NamedTuple):
    """Scratch of the massive plant's steps: RK4 stages and the right-hand side's outputs."""

    stages: np.ndarray  # k1…k4 and the stage state (5, state size)
    forces: np.ndarray  # F_i on the cable ends [N] (n, 2)
    lowest: np.ndarray  # smallest tension along each cable [N] (n,)
    slack: np.ndarray  # some point of the cable slack (n,) bool
    rhs: RhsWork


def make_step_work(size: int, n: int, m: int, nq: int) -> StepWork:
    """StepWork for a state of ``size`` entries, n cables, m modes, nq quadrature points."""
    return StepWork(
        np.empty((5, size)),
        np.empty((n, 2)),
        np.empty(n),
        np.empty(n, dtype=np.bool_),
        make_rhs_work(n, m, nq),
    )


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def keep_first_stage(work, outputs):
    """The end-tension magnitudes, smallest and largest tensions and slack of the stage just
    evaluated into ``outputs`` (a ``cdpr.kernels.protocol.Outputs``), marked ready."""
    forces = work.forces
    for i in range(forces.shape[0]):
        outputs.end[i] = np.sqrt(forces[i, 0] ** 2 + forces[i, 1] ** 2)
        outputs.lowest[i] = work.lowest[i]
        outputs.highest[i] = work.rhs.ends[i, 5]
        outputs.slack[i] = work.slack[i]
    outputs.ready[0] = True


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def stage_state(y, stages, stage, h, out):
    """The state where RK4's ``stage`` (1–3) evaluates, y + c h k_(stage−1), into out
    (c = ½, ½, 1)."""
    fraction = 1.0 if stage == 3 else 0.5
    previous = stages[stage - 1]
    for j in range(y.shape[0]):
        out[j] = y[j] + fraction * h * previous[j]


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def combine(y, stages, h) -> bool:
    """y += h/6 (k1 + 2 k2 + 2 k3 + k4) in place; whether every entry stays finite."""
    k1, k2, k3, k4 = stages[0], stages[1], stages[2], stages[3]
    finite = True
    for j in range(y.shape[0]):
        y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        finite &= np.isfinite(y[j])
    return finite


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def massive_step(y, u, kind, h, steps, params, failure, work, outputs, record):
    """Classical RK4 in place over ``steps`` steps of h [s] with the input u held; returns a
    Status (failure.cable: cable, failure.substep: step of a failure). With ``record`` the
    outputs of the first stage are kept in ``outputs``.

    The four stages are one loop around a single inlined right-hand side: four inlined copies
    compiled for 14 s (of a cold start's 95 s) and ran no faster (benchmarks/compile.py)."""
    stages = work.stages
    tmp = stages[4]
    forces, lowest, slack, rhs = work.forces, work.lowest, work.slack, work.rhs
    if record:
        outputs.ready[0] = False
    for step in range(steps):
        failure.substep[0] = step
        failure.scheme[0] = Scheme.RK4
        for stage in range(4):
            source = y
            if stage > 0:
                stage_state(y, stages, stage, h, tmp)
                source = tmp
            status = massive_rhs(
                source, u, kind, params, stages[stage], forces, lowest, slack, rhs, failure
            )
            if status != Status.OK:
                return status
            if record and step == 0 and stage == 0:
                keep_first_stage(work, outputs)
        if not combine(y, stages, h):
            failure.cable[0] = -1
            return Status.STATE_NOT_FINITE
    return Status.OK
