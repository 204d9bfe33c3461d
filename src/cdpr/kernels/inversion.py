"""Compiled pieces the compensating controllers share; reference: ``cdpr.controllers.inversion``
(the PID demand, the attachment accelerations, the inversion of F_i = P_i/L + Q_i + L (R_i +
ρ_i q̈₀ᵢ) for the lengths) and the two end-force models: the static one of the compensated
controller (``static_parts``; reference ``controllers.compensated.static_parts``) and the
consistent one of a Galerkin state (``end_force_parts``; reference
``plants.massive_reference.end_force_parts``)."""

from typing import NamedTuple

import numpy as np
from numba import njit

from .distribution import improved_closed_form
from .options import FAST, NO_REFCOUNTS

ITERATIONS = 2
"""Passes over the L-linear terms (as ``cdpr.controllers.inversion.ITERATIONS``)."""
INTEGRAL = 0
"""State index of the integrated error (3 entries), as in the PID."""
FEASIBLE = 3
"""State index of the previous tick's feasibility (1.0 or 0.0)."""


class Feedback(NamedTuple):
    kp: np.ndarray  # (3,) [1/s²]
    kd: np.ndarray  # (3,) [1/s]
    ki: np.ndarray  # (3,) [1/s³]
    feedforward: bool
    integral_limit: float  # [m·s, rad·s]
    sample_time: float  # [s]


class Limits(NamedTuple):
    f_min: float  # [N]
    f_max: float  # [N]
    EA: float  # [N]
    paper_law: bool  # the command is inverted through L = l (1 − T/EA), else L = l / (1 + T/EA)


class Scratch(NamedTuple):
    """Work arrays of ``solve_lengths`` and the end-force models for n cables."""

    P: np.ndarray  # (n, 2)
    Q: np.ndarray  # (n, 2)
    R: np.ndarray  # (n, 2)
    q0: np.ndarray  # anchor → attachment (n, 2)
    r: np.ndarray  # attachment vectors (n, 2)
    q0dd: np.ndarray  # attachment accelerations (n, 2)
    chord: np.ndarray  # (n,)
    s_lo: np.ndarray  # (n,)
    span: np.ndarray  # (n,)
    matrix: np.ndarray  # (3, n)
    x: np.ndarray  # (n,)
    free: np.ndarray  # (n,) bool
    wrench: np.ndarray  # (3,)
    demand: np.ndarray  # (3,)


def make_scratch(n: int) -> Scratch:
    return Scratch(
        *(np.zeros((n, 2)) for _ in range(6)),
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        np.zeros((3, n)),
        np.zeros(n),
        np.zeros(n, dtype=np.bool_),
        np.zeros(3),
        np.zeros(3),
    )


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def feedback(gains, state, target, rate, acceleration, pose, velocity, out):
    """The PID's demanded acceleration into out (3,); updates the integral in ``state``."""
    limit, ts = gains.integral_limit, gains.sample_time
    for a in range(3):
        error = target[a] - pose[a]
        if state[FEASIBLE] > 0.5:
            state[INTEGRAL + a] = min(max(state[INTEGRAL + a] + error * ts, -limit), limit)
        demand = (
            gains.kp[a] * error
            + gains.kd[a] * (rate[a] - velocity[a])
            + gains.ki[a] * state[INTEGRAL + a]
        )
        if gains.feedforward:
            demand += acceleration[a]
        out[a] = demand


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def geometry(pose, anchors, attachments, scratch):
    """q₀ (anchor → attachment), r and the chords at the pose into ``scratch``."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    for i in range(anchors.shape[0]):
        ry = c * attachments[i, 0] - s * attachments[i, 1]
        rz = s * attachments[i, 0] + c * attachments[i, 1]
        scratch.r[i, 0], scratch.r[i, 1] = ry, rz
        qy = pose[0] + ry - anchors[i, 0]
        qz = pose[1] + rz - anchors[i, 1]
        scratch.q0[i, 0], scratch.q0[i, 1] = qy, qz
        scratch.chord[i] = np.sqrt(qy * qy + qz * qz)


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def attachment_accelerations(demand, rate, scratch):
    """q̈₀ᵢ = p̈ + θ̈ E r_i − θ̇² r_i into scratch.q0dd."""
    r = scratch.r
    for i in range(r.shape[0]):
        scratch.q0dd[i, 0] = demand[0] - demand[2] * r[i, 1] - rate * rate * r[i, 0]
        scratch.q0dd[i, 1] = demand[1] + demand[2] * r[i, 0] - rate * rate * r[i, 1]


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def static_parts(EA, rhoA, gravity, k_pi, end_sign, kpi_cos, weights, lengths, tension, sag, sc):
    """(P, Q, R) of a cable at rest into the scratch: P = EA q₀, and Q = −EA ∫ t̂ dσ,
    R = ρA g e_z/2 with the linearised static sag for the tension (``sag``), else the
    straight cable Q = −EA q₀/l, R = 0."""
    m, nq = k_pi.shape[0], weights.shape[0]
    for i in range(sc.q0.shape[0]):
        qy, qz, chord = sc.q0[i, 0], sc.q0[i, 1], sc.chord[i]
        sc.P[i, 0], sc.P[i, 1] = EA * qy, EA * qz
        sc.R[i, 0], sc.R[i, 1] = 0.0, 0.0
        if not sag:
            sc.Q[i, 0], sc.Q[i, 1] = -EA * qy / chord, -EA * qz / chord
            continue
        ay, az = qy / chord, qz / chord
        cy, cz = az * ay, -1.0 + az * az  # gravity's direction minus its part along the chord
        size = np.sqrt(cy * cy + cz * cz)
        dy, dz = cy / max(size, 1e-300), cz / max(size, 1e-300)
        load = rhoA * gravity * size
        scale = 2.0 * load * lengths[i] * chord / tension[i]
        ty = 0.0
        tz = 0.0
        for p in range(nq):
            sy, sz = qy, qz
            for k in range(m):
                amplitude = scale * (1.0 - end_sign[k]) / (k_pi[k] * k_pi[k] * k_pi[k])
                sy += kpi_cos[k, p] * amplitude * dy
                sz += kpi_cos[k, p] * amplitude * dz
            inv = weights[p] / np.sqrt(sy * sy + sz * sz)
            ty += inv * sy
            tz += inv * sz
        sc.Q[i, 0], sc.Q[i, 1] = -EA * ty, -EA * tz
        sc.R[i, 1] = 0.5 * rhoA * gravity


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def end_force_parts(y, params, sc):
    """(P, Q, R) of the consistent end force of the Galerkin state y (``MassiveParams``) into
    the scratch, with q₀, r and the chords already there (``geometry``)."""
    n, m = params.anchors.shape[0], params.k_pi.shape[0]
    nq = params.weights.shape[0]
    ks = 2 * n * m
    EA, rhoA, damping, gravity = params.EA, params.rhoA, params.damping, params.gravity
    b, g = params.b, params.g
    weight = 0.5
    bb = 0.0
    for k in range(m):
        weight -= 2.0 * b[k] * g[k]
        bb += b[k] * b[k]
    vy, vz, w = y[3], y[4], y[5]
    for i in range(n):
        ry, rz = sc.r[i, 0], sc.r[i, 1]
        qy, qz = sc.q0[i, 0], sc.q0[i, 1]
        base = 6 + 2 * m * i
        py = 0.0
        pz = 0.0
        uy = 0.0
        uz = 0.0
        for p in range(nq):
            sy, sz = qy, qz
            for k in range(m):
                sy += params.kpi_cos[k, p] * y[base + 2 * k]
                sz += params.kpi_cos[k, p] * y[base + 2 * k + 1]
            norm = np.sqrt(sy * sy + sz * sz)
            factor = params.weights[p]
            for k in range(m):
                factor -= 2.0 * b[k] * params.k_pi[k] * params.w_cos[k, p]
            py += factor * sy
            pz += factor * sz
            uy += factor * sy / norm
            uz += factor * sz / norm
        sc.P[i, 0], sc.P[i, 1] = EA * py, EA * pz
        sc.Q[i, 0], sc.Q[i, 1] = -EA * uy, -EA * uz
        q0dy = vy - w * rz
        q0dz = vz + w * ry
        mry = 0.0
        mrz = 0.0
        for k in range(m):
            mry += b[k] * y[ks + base + 2 * k]
            mrz += b[k] * y[ks + base + 2 * k + 1]
        sc.R[i, 0] = damping * (q0dy / 3.0 + mry) - 2.0 * damping * (bb * q0dy + 0.5 * mry)
        sc.R[i, 1] = (
            rhoA * gravity * weight
            + damping * (q0dz / 3.0 + mrz)
            - 2.0 * damping * (bb * q0dz + 0.5 * mrz)
        )


@njit(cache=True, error_model="numpy", **NO_REFCOUNTS)
def solve_lengths(sc, end_mass_rate, lengths, mass, inertia, gravity, limits, forces):
    """Lengths (in place, the guess on entry) and commanded tensions ``forces`` for the demand
    in sc.demand; returns the feasibility of the force distribution. end_mass_rate: ρ_i
    [kg/m], the same for every cable."""
    n = lengths.shape[0]
    EA, f_min, f_max = limits.EA, limits.f_min, limits.f_max
    for i in range(n):
        if limits.paper_law:
            lo = 1.0 / (sc.chord[i] * (1.0 - f_min / EA))
            hi = 1.0 / (sc.chord[i] * (1.0 - f_max / EA))
        else:
            lo = (1.0 + f_min / EA) / sc.chord[i]
            hi = (1.0 + f_max / EA) / sc.chord[i]
        sc.s_lo[i] = lo
        sc.span[i] = hi - lo
    feasible = False
    a = sc.demand
    for _ in range(ITERATIONS):
        fy = -mass * a[0]
        fz = -mass * (a[1] + gravity)
        torque = -inertia * a[2]
        for i in range(n):
            ry, rz = sc.r[i, 0], sc.r[i, 1]
            cy = sc.Q[i, 0] + lengths[i] * (sc.R[i, 0] + end_mass_rate * sc.q0dd[i, 0])
            cz = sc.Q[i, 1] + lengths[i] * (sc.R[i, 1] + end_mass_rate * sc.q0dd[i, 1])
            Py, Pz = sc.P[i, 0], sc.P[i, 1]
            torque_P = ry * Pz - rz * Py
            fy -= cy + Py * sc.s_lo[i]
            fz -= cz + Pz * sc.s_lo[i]
            torque -= (ry * cz - rz * cy) + torque_P * sc.s_lo[i]
            sc.matrix[0, i] = Py * sc.span[i]
            sc.matrix[1, i] = Pz * sc.span[i]
            sc.matrix[2, i] = torque_P * sc.span[i]
        sc.wrench[0], sc.wrench[1], sc.wrench[2] = fy, fz, torque
        feasible = improved_closed_form(sc.matrix, sc.wrench, 0.0, 1.0, sc.x, sc.free)
        for i in range(n):
            lengths[i] = 1.0 / (sc.s_lo[i] + sc.span[i] * sc.x[i])
    for i in range(n):
        if limits.paper_law:
            forces[i] = EA * (1.0 - lengths[i] / sc.chord[i])
        else:
            forces[i] = EA * (sc.chord[i] / lengths[i] - 1.0)
    return feasible
