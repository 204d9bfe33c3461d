"""The whole closed loop compiled: trajectory, Cartesian PID, ICF and plant, no Python per tick.

Reference: the Python loop of ``cdpr.simulate`` (``engine="python"``); tests check both give
the same result. The loop runs ticks [first, last) and stops early with a status; the driver
(``cdpr.compiled``) calls it in chunks for progress reports and explains failures.

Controller tuple: kp (3,), kd (3,), ki (3,), feedforward, integral limit, sample time,
stop-on-infeasible, f_min, f_max. Memory (4,): the integral of the error (3) and whether the
previous tick was feasible. Records: t, pose, velocity, reference, commanded, end tensions,
minimum tensions, feasible, slack, shape time, shapes (as in ``cdpr.simulate._Recorder``).
"""

import numpy as np
from numba import njit

from .distribution import improved_closed_form
from .etd import make_etd_buffers, tick
from .massive import FAST, NO_REFCOUNTS, OK, keep_first_stage, make_buffers, massive_rhs
from .massless import massless_step
from .trajectory import reference

CONTINUE = 0  # the chunk ended; call again
DONE = 1  # the final tick is recorded
INFEASIBLE = 2  # infeasible wrench under the "error" policy
PLANT_FAILED = 3  # plant status info[1] for cable info[2] in substep info[0] (−1: recording)
NOT_FINITE = 4  # the end-effector state is not finite
RUNAWAY = 5  # the end-effector left the frame's box
OVERFLOW = 6  # the record arrays are too small (a driver bug; nothing is written past them)


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def _structure(y, anchors, attachments, W):
    """Structure matrix at the pose y[:3] into W (3, n)."""
    c, s = np.cos(y[2]), np.sin(y[2])
    for i in range(anchors.shape[0]):
        ry = c * attachments[i, 0] - s * attachments[i, 1]
        rz = s * attachments[i, 0] + c * attachments[i, 1]
        dy = anchors[i, 0] - y[0] - ry
        dz = anchors[i, 1] - y[1] - rz
        length = np.sqrt(dy * dy + dz * dz)
        W[0, i] = dy / length
        W[1, i] = dz / length
        W[2, i] = (ry * dz - rz * dy) / length


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def _store_outputs(buffers, row, out_end, out_low, out_high, out_slack):
    """End-tension magnitudes, smallest and largest tensions along each cable and slack of the
    first stage into record ``row``."""
    first_forces, first_tensions, first_slack = buffers[5], buffers[6], buffers[7]
    for i in range(out_end.shape[1]):
        out_end[row, i] = np.sqrt(first_forces[i, 0] ** 2 + first_forces[i, 1] ** 2)
        out_low[row, i] = first_tensions[i, 0]
        out_high[row, i] = first_tensions[i, 1]
        out_slack[row, i] = first_slack[i]


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def _shapes(y, anchors, attachments, sigma, sines, massless, out):
    """Cable shapes anchor → EE into out (n, P, 2)."""
    n = anchors.shape[0]
    m = sines.shape[1]
    c, s = np.cos(y[2]), np.sin(y[2])
    for i in range(n):
        ry = c * attachments[i, 0] - s * attachments[i, 1]
        rz = s * attachments[i, 0] + c * attachments[i, 1]
        q0y = y[0] + ry - anchors[i, 0]
        q0z = y[1] + rz - anchors[i, 1]
        for p in range(sigma.shape[0]):
            py = anchors[i, 0] + sigma[p] * q0y
            pz = anchors[i, 1] + sigma[p] * q0z
            if not massless:
                base = 6 + 2 * m * i
                for k in range(m):
                    py += sines[p, k] * y[base + 2 * k]
                    pz += sines[p, k] * y[base + 2 * k + 1]
            out[i, p, 0] = py
            out[i, p, 1] = pz


@njit(cache=True)
def make_loop_work(y, n, m, nq):
    """Scratch arrays of ``run`` for a state like y, n cables, m modes, nq quadrature points."""
    return (
        np.empty((5, 3)),
        np.empty((3, n)),
        np.empty(n),
        np.empty(n, dtype=np.bool_),
        np.empty_like(y),
        np.zeros(2, dtype=np.int64),
        make_etd_buffers(y.shape[0], n, m),
        make_buffers(y.shape[0], n, m, nq),
    )


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def run(
    first,
    last,
    ticks,
    y,
    memory,
    traj,
    ctrl,
    params,
    massless,
    kind,
    stepping,
    box,
    every,
    shape_every,
    sigma,
    sines,
    records,
    counters,
    info,
    failure,
    work,
):
    """Run ticks first ≤ k < last (k = ticks records the final state). Returns a status.

    stepping = (plant step [s], steps per tick, use ETDRK4, RK4 substeps for ETD's slack
    ticks, fallback counter (1,)). y is updated in place; counters (2,) count recorded ticks
    and shapes; info (4,) (substep, plant status, cable, tick) and failure (6,) (wrench,
    pose) describe a failure; work from ``make_loop_work`` (the loop is compiled without
    reference counts, so it allocates nothing itself)."""
    kp, kd, ki, feedforward, limit, ts, stop_infeasible, f_min, f_max = ctrl
    (
        out_t,
        out_pose,
        out_vel,
        out_ref,
        out_cmd,
        out_end,
        out_low,
        out_high,
        out_feas,
        out_slack,
        shape_t,
        shapes,
    ) = records
    anchors, attachments, mass, inertia, gravity = (
        params[0],
        params[1],
        params[2],
        params[3],
        params[4],
    )
    n = anchors.shape[0]
    vectors, W, forces, free, scratch, plant_info, etd_buffers, buffers = work
    ref, rate, acc, wrench, desired = vectors[0], vectors[1], vectors[2], vectors[3], vectors[4]
    h, substeps, use_etd, rk4_steps, fallbacks = stepping
    pending = -1
    for k in range(first, last):
        t = k * ts
        # controller: PID on the pose error, wrench, force distribution
        reference(t, traj, ref, rate, acc)
        for a in range(3):
            error = ref[a] - y[a]
            if memory[3] > 0.5:
                memory[a] = min(max(memory[a] + error * ts, -limit), limit)
            desired[a] = kp[a] * error + kd[a] * (rate[a] - y[3 + a]) + ki[a] * memory[a]
            if feedforward:
                desired[a] += acc[a]
        wrench[0] = mass * desired[0]
        wrench[1] = mass * (desired[1] + gravity)
        wrench[2] = inertia * desired[2]
        _structure(y, anchors, attachments, W)
        feasible = improved_closed_form(W, wrench, f_min, f_max, forces, free)
        memory[3] = 1.0 if feasible else 0.0
        if not feasible and stop_infeasible:
            info[3] = k
            for a in range(3):
                failure[a] = wrench[a]
                failure[3 + a] = y[a]
            return INFEASIBLE
        # records
        if k % every == 0 or k == ticks:
            r = counters[0]
            if r >= out_t.shape[0]:
                info[3] = k
                return OVERFLOW
            out_t[r] = t
            for a in range(3):
                out_pose[r, a] = y[a]
                out_vel[r, a] = y[3 + a]
                out_ref[r, a] = ref[a]
            out_feas[r] = feasible
            for i in range(n):
                out_cmd[r, i] = forces[i]
            if massless:
                for i in range(n):
                    out_end[r, i] = forces[i]
                    out_low[r, i] = forces[i]
                    out_high[r, i] = forces[i]
                    out_slack[r, i] = False
            elif k == ticks:  # no step follows: evaluate the outputs here
                status = massive_rhs(
                    y,
                    forces,
                    kind,
                    params,
                    scratch,
                    buffers[1],
                    buffers[2],
                    buffers[3],
                    buffers[4],
                    plant_info,
                )
                if status != OK:
                    info[0], info[1], info[2], info[3] = -1, status, plant_info[0], k
                    return PLANT_FAILED
                keep_first_stage(buffers)
                _store_outputs(buffers, r, out_end, out_low, out_high, out_slack)
            pending = r  # massive outputs come from the first stage of the step below
            counters[0] = r + 1
        if k % shape_every == 0:
            if counters[1] >= shape_t.shape[0]:
                info[3] = k
                return OVERFLOW
            shape_t[counters[1]] = t
            _shapes(y, anchors, attachments, sigma, sines, massless, shapes[counters[1]])
            counters[1] += 1
        if k == ticks:
            return DONE
        # plant over one tick with the forces held
        if massless:
            massless_step(y, forces, h, substeps, anchors, attachments, mass, inertia, gravity)
        else:
            status = tick(
                y,
                forces,
                kind,
                ts,
                use_etd,
                substeps,
                rk4_steps,
                params,
                plant_info,
                (buffers, etd_buffers),
                fallbacks,
            )
            if status != OK:
                info[1], info[2], info[3] = status, plant_info[0], k
                info[0] = plant_info[1]
                if pending >= 0:
                    if buffers[8][0]:  # the record's outputs were evaluated: keep the row
                        _store_outputs(buffers, pending, out_end, out_low, out_high, out_slack)
                    else:  # evaluating them failed, as the Python loop's recording would
                        counters[0] -= 1
                        info[0] = -1
                return PLANT_FAILED
            if pending >= 0:
                _store_outputs(buffers, pending, out_end, out_low, out_high, out_slack)
        pending = -1
        for a in range(6):
            if not np.isfinite(y[a]):
                info[3] = k
                return NOT_FINITE
        if y[0] < box[0] or y[1] < box[1] or y[0] > box[2] or y[1] > box[3]:
            info[3] = k
            return RUNAWAY
    return CONTINUE
