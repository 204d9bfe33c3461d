"""The compiled closed loop: controller, plant and recording, ticks [first, last) per call.

Any controller and plant with a compiled face (``cdpr.kernels.protocol``) run here; the loop
never knows which. The reference trajectory arrives as arrays, sampled by the trajectory
object for the chunk of ticks. Reference: the Python loop (``cdpr.engine.python``); tests check
both agree. The driver (``cdpr.engine.compiled``) calls ``run`` chunk by chunk for progress
reports and explains a stop.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from . import pattern as laws
from .options import NO_REFCOUNTS
from .protocol import call, failed
from .status import Status


class LoopSettings(NamedTuple):
    ticks: int  # the last tick index (its state is recorded, no step follows)
    sample_time: float  # controller tick [s]
    record_every: int  # record one tick in this many
    shape_every: int  # sample cable shapes every this many ticks
    stop_infeasible: bool  # stop when the controller reports infeasible forces
    box: np.ndarray  # (lowest corner, highest corner) (2 d,) of the runaway check [m]
    pattern: object  # the motion pattern's marker (cdpr.kernels.pattern.MARKERS)


class Steps(NamedTuple):
    """The functions the loop calls: markers of cdpr's kernels or first-class pointers (apart
    from the data, so that the data's types are found by numba's fast path at each call)."""

    controller: object
    advance: object
    evaluate: object
    shapes: object


class ControllerData(NamedTuple):
    """checks: the flags of a checked step (a user's, ``cdpr.controllers.checked``), which
    the loop reads after each call; None for an unchecked one (cdpr's: no check compiled)."""

    params: object
    state: np.ndarray
    checks: object = None


class PlantData(NamedTuple):
    params: object
    work: object
    outputs: object
    failure: object


class Records(NamedTuple):
    """Preallocated recorded arrays (time along axis 0), as ``cdpr.engine.recorder``."""

    t: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray
    reference: np.ndarray
    commanded: np.ndarray
    end: np.ndarray
    lowest: np.ndarray
    highest: np.ndarray
    feasible: np.ndarray
    slack: np.ndarray
    shape_time: np.ndarray
    shapes: np.ndarray


class LoopState(NamedTuple):
    """Counters kept across chunks: recorded rows, shape rows, the tick at a stop; scratch."""

    rows: np.ndarray  # (1,) int64
    shape_rows: np.ndarray  # (1,) int64
    tick: np.ndarray  # (1,) int64
    forces: np.ndarray  # (n,) [N]


@njit(cache=True, error_model="numpy", inline="always")
def _store_outputs(records, row, outputs):
    for i in range(outputs.end.shape[0]):
        records.end[row, i] = outputs.end[i]
        records.lowest[row, i] = outputs.lowest[i]
        records.highest[row, i] = outputs.highest[i]
        records.slack[row, i] = outputs.slack[i]


@njit(cache=True, error_model="numpy", nogil=True, **NO_REFCOUNTS)
def run(first, last, y, references, steps, controller, plant, settings, records, state):
    """Run ticks first ≤ k < last (k = settings.ticks records the final state); returns a
    Status: OK when the chunk ended, DONE after the final tick, else why it stopped.

    references (last − first, offsets, 3, POSE_SIZE): the reference rows of these ticks. y
    (pose, rate, the plant's own entries) is updated in place; state.tick holds the tick of a
    stop. The loop allocates nothing (it is compiled without reference counts); the pattern's
    sizes are constants in it."""
    pose_size, dof = laws.pose_size(settings.pattern), laws.dof(settings.pattern)
    dimension = laws.dimension(settings.pattern)
    body = pose_size + dof
    ts = settings.sample_time
    forces = state.forces
    outputs, failure = plant.outputs, plant.failure
    # phases instead of k % every: an integer division per tick cost as much as the rest
    record_phase = first % settings.record_every
    shape_phase = first % settings.shape_every
    for k in range(first, last):
        t = k * ts
        reference = references[k - first]
        feasible = call(
            steps.controller,
            controller.params,
            controller.state,
            t,
            y[0:pose_size],
            y[pose_size:body],
            reference,
            forces,
        )
        if failed(controller.checks):  # it raised or wrote a non-finite force
            state.tick[0] = k
            return Status.CONTROLLER_FAILED
        if not feasible and settings.stop_infeasible:
            state.tick[0] = k
            return Status.INFEASIBLE
        record = record_phase == 0 or k == settings.ticks
        row = state.rows[0]
        if record:
            if row >= records.t.shape[0]:
                state.tick[0] = k
                return Status.OVERFLOW
            records.t[row] = t
            for a in range(pose_size):
                records.pose[row, a] = y[a]
                records.reference[row, a] = reference[0, 0, a]
            for a in range(dof):
                records.velocity[row, a] = y[pose_size + a]
            records.feasible[row] = feasible
            for i in range(forces.shape[0]):
                records.commanded[row, i] = forces[i]
        final = k == settings.ticks
        if final:  # no step follows: evaluate the outputs here
            status = call(steps.evaluate, plant.params, y, forces, plant.work, outputs, failure)
            if status != Status.OK:
                state.tick[0] = k
                return status
            _store_outputs(records, row, outputs)
            state.rows[0] = row + 1
        if shape_phase == 0:
            shape_row = state.shape_rows[0]
            if shape_row >= records.shape_time.shape[0]:
                state.tick[0] = k
                return Status.OVERFLOW
            records.shape_time[shape_row] = t
            call(steps.shapes, plant.params, y, plant.work, records.shapes[shape_row])
            state.shape_rows[0] = shape_row + 1
        if final:
            return Status.DONE
        # the plant over one tick with the forces held; its outputs are those at the start
        status = call(steps.advance, plant.params, y, forces, plant.work, outputs, failure)
        if record:
            if outputs.ready[0]:
                _store_outputs(records, row, outputs)
                state.rows[0] = row + 1
            else:  # evaluating them failed, as the Python loop's recording would
                failure.substep[0] = -1
        if status != Status.OK:
            state.tick[0] = k
            return status
        for a in range(body):
            if not np.isfinite(y[a]):
                state.tick[0] = k
                return Status.EE_NOT_FINITE
        box = settings.box
        for a in range(dimension):
            if y[a] < box[a] or y[a] > box[dimension + a]:
                state.tick[0] = k
                return Status.RUNAWAY
        record_phase += 1
        if record_phase == settings.record_every:
            record_phase = 0
        shape_phase += 1
        if shape_phase == settings.shape_every:
            shape_phase = 0
    return Status.OK


run_uncached = njit(error_model="numpy", nogil=True, **NO_REFCOUNTS)(run.py_func)
"""``run`` without numba's on-disk cache, for loops whose types hold a user's classes
(``cdpr.engine.compiled.cacheable``): compiled once in each process that needs it, and not
stored."""
