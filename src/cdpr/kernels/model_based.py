"""Compiled model-based controller (a controller face, ``protocol``); reference:
``cdpr.controllers.model_based.ModelBasedController.command``.

State (``state_size(n, size)``): the integrated error (3), the previous tick's feasibility
(1), the previous command (n) and unstretched lengths (n), and the controller's own model
state (size: its EE and cable modes)."""

from typing import NamedTuple

import numpy as np
from numba import njit

from .inversion import (
    FEASIBLE,
    Feedback,
    Limits,
    Scratch,
    attachment_accelerations,
    end_force_parts,
    feedback,
    geometry,
    solve_lengths,
)
from .massive_plant import MassiveTick, MassiveWork, advance
from .options import NO_REFCOUNTS
from .protocol import Failure, Outputs
from .status import Status

TENSIONS = 4
"""State index of the previous command (n entries); the lengths and the model follow."""


def state_size(n: int, size: int) -> int:
    return TENSIONS + 2 * n + size


class ModelBasedParams(NamedTuple):
    gains: Feedback
    limits: Limits
    anchors: np.ndarray  # (n, 2) [m]
    attachments: np.ndarray  # (n, 2) [m]
    mass: float  # [kg]
    inertia: float  # [kg·m²]
    gravity: float  # [m/s²]
    end_mass_rate: float  # ρA (1/3 − 2 Σ b_k²) of the model [kg/m]
    full: MassiveTick  # the model over a tick
    half: MassiveTick  # the model over half a tick
    work: MassiveWork
    outputs: Outputs
    failure: Failure
    scratch: Scratch
    measured: np.ndarray  # scratch: the model with the measured EE state (size,)
    middle: np.ndarray  # scratch: the model half a tick ahead (size,)
    feedforward: np.ndarray  # scratch (3,)


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def model_based_step(params, state, t, pose, velocity, reference, forces):
    """Forces [N] for the tick at t [s] (the protocol of ``cdpr.kernels.protocol``)."""
    n = params.anchors.shape[0]
    measured, middle = params.measured, params.middle
    size = measured.shape[0]
    model = TENSIONS + 2 * n
    tensions = state[TENSIONS : TENSIONS + n]
    lengths = state[TENSIONS + n : TENSIONS + 2 * n]
    for j in range(size):
        measured[j] = state[model + j]
    for a in range(3):
        measured[a], measured[3 + a] = pose[a], velocity[a]
    for j in range(size):
        middle[j] = measured[j]
    status = advance(params.half, middle, tensions, params.work, params.outputs, params.failure)
    if status != Status.OK:  # no prediction: evaluate at the measured state
        for j in range(size):
            middle[j] = measured[j]
    dt = params.gains.sample_time
    ff = params.feedforward
    for a in range(3):
        ff[a] = (reference[2, 1, a] - reference[0, 1, a]) / dt
    sc = params.scratch
    feedback(
        params.gains,
        state,
        reference[1, 0],
        reference[1, 1],
        ff,
        middle[0:3],
        middle[3:6],
        sc.demand,
    )
    geometry(middle[0:3], params.anchors, params.attachments, sc)
    end_force_parts(middle, params.full.model, sc)
    attachment_accelerations(sc.demand, middle[5], sc)
    feasible = solve_lengths(
        sc,
        params.end_mass_rate,
        lengths,
        params.mass,
        params.inertia,
        params.gravity,
        params.limits,
        forces,
    )
    state[FEASIBLE] = 1.0 if feasible else 0.0
    status = advance(params.full, measured, forces, params.work, params.outputs, params.failure)
    if status == Status.OK:  # else the model keeps its modes of the last tick
        for j in range(size):
            state[model + j] = measured[j]
    for i in range(n):
        tensions[i] = forces[i]
    return feasible


# No marker (``protocol.direct``): the loop calls this step through a first-class pointer (a
# step costs 5–12 µs with its own cable model, the pointer ~0.1 µs; inlined, every loop running
# it recompiled that model).
