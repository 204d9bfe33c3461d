"""Compiled face of the massive-cable plant: one controller tick, outputs, cable shapes.

The protocol of every plant face is in ``cdpr.kernels.protocol``. A tick integrates with RK4
substeps or ETDRK4 steps (``MassiveTick``), the cable input held: a tension under the length
law, or an unstretched length. The face's ``advance`` is the kernel of the plant's scheme
(``advance_kernel``: ``rk4_tick`` or ``etdrk4_tick``, which hands a slack tick to RK4), so
that a run integrated by RK4 never compiles ETDRK4, and the two compile apart (the warm-up
compiles them in two processes at once).
"""

from typing import Any, NamedTuple

import numpy as np
from numba import njit

from .etd import EtdWork, etd_tick, make_etd_work
from .massive import MassiveParams, massive_rhs_call
from .massive_rk4 import StepWork, keep_first_stage, make_step_work, massive_step
from .options import FAST, NO_REFCOUNTS
from .status import Status


class MassiveTick(NamedTuple):
    """How the massive plant integrates one controller tick."""

    model: MassiveParams
    law: int  # what the input means: a CableInput (tension under a length law, or a length)
    tick: float  # controller sample time [s]
    use_etd: bool  # ETDRK4 steps (else RK4 substeps): which kernel advances (advance_kernel)
    steps: int  # steps of the chosen scheme per tick [-]
    rk4_steps: int  # RK4 substeps per tick for ETD's slack ticks [-]


class MassiveWork(NamedTuple):
    """Scratch of the massive plant face, and its counters."""

    step: StepWork
    etd: EtdWork
    fallbacks: np.ndarray  # ticks that ETDRK4 handed to RK4 (1,) int64
    sigma: np.ndarray  # σ of the sampled cable points (P,)
    sines: np.ndarray  # sin(kπσ_p) (P, m)


def make_massive_work(params: MassiveTick, size: int, sigma: np.ndarray) -> MassiveWork:
    """Fresh scratch (counters at zero) for a state of ``size`` entries and shapes at σ."""
    model = params.model
    n, m, nq = model.anchors.shape[0], model.k_pi.shape[0], model.weights.shape[0]
    sigma = np.ascontiguousarray(sigma, dtype=float)
    return MassiveWork(
        make_step_work(size, n, m, nq),
        make_etd_work(size, n, m),
        np.zeros(1, dtype=np.int64),
        sigma,
        np.ascontiguousarray(np.sin(np.outer(sigma, model.k_pi))),
    )


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def advance(params, y, u, work, outputs, failure):
    """One tick of either scheme, chosen per call (``params.use_etd``): the model-based
    controller's own model links it into its step (through a pointer, the step was 12-20 %
    slower on case 1: the pointer passes the model's parameters and work by value)."""
    if params.use_etd:
        return etdrk4_tick(params, y, u, work, outputs, failure)
    return rk4_tick(params, y, u, work, outputs, failure)


def advance_kernel(params: MassiveTick) -> Any:
    """The kernel of one controller tick for ``params``' scheme: ``etdrk4_tick`` or
    ``rk4_tick``, ``advance(params, y, u, work, outputs, failure) -> Status`` in place with
    the input u held, outputs at the tick's start."""
    return etdrk4_tick if params.use_etd else rk4_tick


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def rk4_tick(params, y, u, work, outputs, failure):
    """One tick by RK4 substeps (``advance_kernel``)."""
    h = params.tick / params.steps
    record = params.steps > 0  # True, but not a literal: one massive_step for both callers
    return massive_step(
        y, u, params.law, h, params.steps, params.model, failure, work.step, outputs, record
    )


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def etdrk4_tick(params, y, u, work, outputs, failure):
    """One tick by ETDRK4 steps, a tick with a slack cable by RK4 substeps (``advance_kernel``)."""
    return etd_tick(
        y,
        u,
        params.law,
        params.tick,
        params.steps,
        params.rk4_steps,
        params.model,
        failure,
        work.step,
        work.etd,
        outputs,
        work.fallbacks,
    )


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def evaluate(params, y, u, work, outputs, failure):
    """Outputs at y under the input u, without stepping (failure.substep = −1)."""
    step = work.step
    failure.substep[0] = -1
    status = massive_rhs_call(
        y,
        u,
        params.law,
        params.model,
        step.stages[0],
        step.forces,
        step.lowest,
        step.slack,
        step.rhs,
        failure,
    )
    if status != Status.OK:
        return status
    keep_first_stage(step, outputs)
    return Status.OK


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def shapes(params, y, work, out):
    """Cable shapes anchor → EE at ``work.sigma`` into out (n, P, 2) [m]."""
    model = params.model
    anchors, attachments, sigma, sines = model.anchors, model.attachments, work.sigma, work.sines
    m = sines.shape[1]
    c, s = np.cos(y[2]), np.sin(y[2])
    for i in range(anchors.shape[0]):
        ry = c * attachments[i, 0] - s * attachments[i, 1]
        rz = s * attachments[i, 0] + c * attachments[i, 1]
        q0y = y[0] + ry - anchors[i, 0]
        q0z = y[1] + rz - anchors[i, 1]
        base = 6 + 2 * m * i
        for p in range(sigma.shape[0]):
            py = anchors[i, 0] + sigma[p] * q0y
            pz = anchors[i, 1] + sigma[p] * q0z
            for k in range(m):
                py += sines[p, k] * y[base + 2 * k]
                pz += sines[p, k] * y[base + 2 * k + 1]
            out[i, p, 0] = py
            out[i, p, 1] = pz


# No marker (``protocol.direct``): the loop calls these three through first-class pointers. A
# tick costs 4–8 µs and the pointer about 0.05–0.1 µs, while inlining them made every loop
# that runs this plant compile the whole plant again (5–8 s more per loop, once per controller).
