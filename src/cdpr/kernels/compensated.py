"""Compiled compensated controller (a controller face, ``protocol``); reference:
``cdpr.controllers.compensated.CompensatedController.command``.

State (``state_size(n)``): the integrated error (3), the previous tick's feasibility (1), the
acceleration demanded at the previous tick (3), the straight-cable tension (n) and the
unstretched length (n) of the previous tick (lengths 0: none yet)."""

from typing import NamedTuple

import numpy as np
from numba import njit

from .inversion import (
    FEASIBLE,
    Feedback,
    Limits,
    Scratch,
    attachment_accelerations,
    feedback,
    geometry,
    solve_lengths,
    static_parts,
)
from .options import NO_REFCOUNTS
from .protocol import direct

ACCELERATION = 4
"""State index of the previous tick's demanded acceleration (3 entries)."""
TENSIONS = 7
"""State index of the previous tick's tensions (n entries); the lengths follow them."""


def state_size(n: int) -> int:
    return TENSIONS + 2 * n


class CompensatedParams(NamedTuple):
    gains: Feedback
    limits: Limits
    anchors: np.ndarray  # (n, 2) [m]
    attachments: np.ndarray  # (n, 2) [m]
    mass: float  # [kg]
    inertia: float  # [kg·m²]
    gravity: float  # [m/s²]
    EA: float  # the controller's model [N]
    rhoA: float  # the controller's model [kg/m]
    k_pi: np.ndarray  # sag modes: kπ (m,)
    end_sign: np.ndarray  # (−1)^k (m,)
    kpi_cos: np.ndarray  # kπ cos(kπσ_q) (m, Q)
    weights: np.ndarray  # (Q,)
    end_force: bool
    end_mass: bool
    midpoint: bool
    scratch: Scratch
    pose: np.ndarray  # scratch: the evaluation point (3,)
    velocity: np.ndarray  # scratch (3,)
    feedforward: np.ndarray  # scratch: the reference acceleration used (3,)


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def compensated_step(params, state, t, pose, velocity, reference, forces):
    """Forces [N] for the tick at t [s] (the protocol of ``cdpr.kernels.protocol``)."""
    n = params.anchors.shape[0]
    dt = params.gains.sample_time
    pe, ve, ff = params.pose, params.velocity, params.feedforward
    row = 1 if params.midpoint else 0
    for a in range(3):
        if params.midpoint:
            previous = state[ACCELERATION + a]
            pe[a] = pose[a] + 0.5 * dt * velocity[a] + 0.125 * dt * dt * previous
            ve[a] = velocity[a] + 0.5 * dt * previous
            ff[a] = (reference[2, 1, a] - reference[0, 1, a]) / dt
        else:
            pe[a], ve[a] = pose[a], velocity[a]
            ff[a] = reference[0, 2, a]
    sc = params.scratch
    feedback(params.gains, state, reference[row, 0], reference[row, 1], ff, pe, ve, sc.demand)
    geometry(pe, params.anchors, params.attachments, sc)
    tension = state[TENSIONS : TENSIONS + n]
    lengths = state[TENSIONS + n : TENSIONS + 2 * n]
    if lengths[0] == 0.0:
        for i in range(n):
            lengths[i] = sc.chord[i] / (1.0 + tension[i] / params.EA)
    static_parts(
        params.EA,
        params.rhoA,
        params.gravity,
        params.k_pi,
        params.end_sign,
        params.kpi_cos,
        params.weights,
        lengths,
        tension,
        params.end_force,
        sc,
    )
    attachment_accelerations(sc.demand, ve[2], sc)
    end_mass = params.rhoA / 3.0 if params.end_mass else 0.0
    feasible = solve_lengths(
        sc, end_mass, lengths, params.mass, params.inertia, params.gravity, params.limits, forces
    )
    state[FEASIBLE] = 1.0 if feasible else 0.0
    for a in range(3):
        state[ACCELERATION + a] = sc.demand[a]
    for i in range(n):
        tension[i] = params.EA * (sc.chord[i] / lengths[i] - 1.0)
    return feasible


class CompensatedStep(NamedTuple):
    """Marker: the loop calls ``compensated_step`` directly (inlined: a loop with it compiles
    in about 1 s more, where a call through a pointer cost 6 % of a massless run)."""


direct(CompensatedStep, compensated_step)
