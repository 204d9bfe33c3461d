"""Compiled right-hand side of the massive-cable plant on a spatial (6-DOF) robot.

Same equations as ``cdpr.plants.massive_reference.accelerations`` for the spatial pattern
(the readable reference; a test holds them together to 1e-12): each cable's axial force at
the quadrature points from p'(σ) = q₀ + Σ_k kπ cos(kπσ) q_k (three coordinates, e_z up), its
modal accelerations A_k and end force G_i, then Newton–Euler about P with the end masses μ_i
as point masses at the attachment points, (M + Σ μ_i J_iᵀ J_i)(a, α) = w_g − b −
Σ (G_i + μ_i c_i; r_i × (G_i + μ_i c_i)), c_i = ω × (ω × r_i), solved as a 6 × 6 system
(``cdpr.kernels.linear``). M's columns and b − w_g are Newton–Euler's inverse
(``cdpr.kernels.spatial.inertial_wrench``) of unit accelerations and of the rate alone.
State: pose (x, y, z, q_x, q_y, q_z, q_w), rate (v, ω) in the fixed frame, q (n, m, 3),
q̇ (n, m, 3). Parameters: ``cdpr.kernels.massive.MassiveParams`` with (n, 3) anchors and
attachments, and the body's inertia tensor (3, 3) [kg·m²] in the EE frame about its centre
of mass and the centre of mass (3,) [m] from P, as arguments of their own.

The plant face (``cdpr.kernels.protocol``: ``rk4_tick``, ``evaluate``, ``shapes``) on
``SpatialMassiveTick`` and ``SpatialMassiveWork``: a tick by classical RK4 substeps, the
quaternion normalised after each (ETDRK4 is planar only so far).
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .linear import solve_linear
from .massive import MassiveParams, length_law
from .massive_rk4 import combine, stage_state
from .options import FAST, NO_REFCOUNTS
from .spatial import (
    DOF,
    POSE_SIZE,
    _matrix,
    _turned,
    inertial_wrench,
    normalise,
    pose_derivative,
)
from .status import Scheme, Status

D = 3
"""Coordinates of a point and of a modal vector."""


class SpatialRhsWork(NamedTuple):
    """Scratch of ``spatial_massive_rhs``; after a call ``ends[:, 7]`` holds the largest
    tension along each cable [N]."""

    modal: np.ndarray  # A_k (n, m, 3)
    line: np.ndarray  # values at the quadrature points (8, Q)
    ends: np.ndarray  # per-cable end data (n, 8): G (3), r (3), μ, largest tension
    matrix: np.ndarray  # the EE's mass matrix with the end masses (6, 6)
    lu: np.ndarray  # its factors (6, 6)
    total: np.ndarray  # the right-hand side (6,), then scratch
    acceleration: np.ndarray  # (a, α) (6,)
    unit: np.ndarray  # a unit acceleration (6,), then the rate at rest


def make_spatial_rhs_work(n: int, m: int, nq: int) -> SpatialRhsWork:
    """Scratch of ``spatial_massive_rhs`` for n cables, m modes and nq quadrature points."""
    return SpatialRhsWork(
        np.empty((n, m, D)), np.empty((8, nq)), np.empty((n, 8)), np.empty((DOF, DOF)),
        np.empty((DOF, DOF)), np.empty(DOF), np.empty(DOF), np.empty(DOF),
    )  # fmt: skip


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def spatial_massive_rhs(y, u, kind, params, inertia, com, out, forces, min_tension, slack,
                        work, failure):  # fmt: skip
    """Write ẏ into out. forces (n, 3) receives F_i (the EE feels −F_i), min_tension (n,)
    the smallest N at the quadrature points, slack (n,) whether some point has ν < 1.
    Returns a Status; failure.cable receives the cable index."""
    anchors, attachments = params.anchors, params.attachments
    mass, gravity = params.mass, params.gravity
    EA, rhoA, damping = params.EA, params.rhoA, params.damping
    weights, kpi_cos, w_cos = params.weights, params.kpi_cos, params.w_cos
    k_pi, kpi_end, b, g = params.k_pi, params.kpi_end, params.b, params.g
    end_mass_fraction, tension_only = params.end_mass_fraction, params.tension_only
    consistent, strain_stop = params.consistent, params.strain_stop
    modal, line, ends = work.modal, work.line, work.ends
    matrix, total, acc, unit = work.matrix, work.total, work.acceleration, work.unit
    n = anchors.shape[0]
    m = k_pi.shape[0]
    nq = weights.shape[0]
    e = POSE_SIZE + DOF  # the modes' offset in the state
    ks = D * n * m
    R = _matrix(y)
    v0, v1, v2 = y[POSE_SIZE], y[POSE_SIZE + 1], y[POSE_SIZE + 2]
    w0, w1, w2 = y[POSE_SIZE + 3], y[POSE_SIZE + 4], y[POSE_SIZE + 5]
    floor = 0.0 if tension_only else -np.inf

    for i in range(n):
        r0, r1, r2 = _turned(R, attachments[i, 0], attachments[i, 1], attachments[i, 2])
        q00 = y[0] + r0 - anchors[i, 0]
        q01 = y[1] + r1 - anchors[i, 1]
        q02 = y[2] + r2 - anchors[i, 2]
        qd0 = v0 + w1 * r2 - w2 * r1  # v + ω × r
        qd1 = v1 + w2 * r0 - w0 * r2
        qd2 = v2 + w0 * r1 - w1 * r0
        base = e + D * m * i
        chord = np.sqrt(q00 * q00 + q01 * q01 + q02 * q02)
        length, excess = length_law(chord, u[i], kind, EA)
        if not length > 0.0:
            failure.cable[0] = i
            return Status.NON_POSITIVE_LENGTH
        d0, d1, d2 = line[0], line[1], line[2]
        n0, n1, n2 = line[3], line[4], line[5]
        strains, stretches = line[6], line[7]
        for qd in range(nq):
            d0[qd] = 0.0
            d1[qd] = 0.0
            d2[qd] = 0.0
        for k in range(m):
            a0 = y[base + D * k]
            a1 = y[base + D * k + 1]
            a2 = y[base + D * k + 2]
            for qd in range(nq):
                d0[qd] += kpi_cos[k, qd] * a0
                d1[qd] += kpi_cos[k, qd] * a1
                d2[qd] += kpi_cos[k, qd] * a2
        for qd in range(nq):  # strain = (|q₀ + d| − |q₀| + (|q₀| − L)) / L
            p0, p1, p2 = q00 + d0[qd], q01 + d1[qd], q02 + d2[qd]
            stretches[qd] = np.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
            growth = (
                2.0 * (q00 * d0[qd] + q01 * d1[qd] + q02 * d2[qd])
                + d0[qd] * d0[qd] + d1[qd] * d1[qd] + d2[qd] * d2[qd]
            ) / (stretches[qd] + chord)  # fmt: skip
            strains[qd] = (growth + excess) / length
        lowest = strains[0]
        highest = strains[0]
        for qd in range(1, nq):
            lowest = min(lowest, strains[qd])
            highest = max(highest, strains[qd])
        if not highest <= strain_stop:  # also catches NaN
            failure.cable[0] = i
            return Status.STRAIN_LIMIT if highest == highest else Status.DEGENERATE_CABLE
        for qd in range(nq):
            scale = EA * max(strains[qd], floor) / stretches[qd]
            n0[qd] = scale * (q00 + d0[qd])
            n1[qd] = scale * (q01 + d1[qd])
            n2[qd] = scale * (q02 + d2[qd])
        min_tension[i] = max(EA * lowest, floor)
        slack[i] = lowest < 0.0
        int0 = 0.0
        int1 = 0.0
        int2 = 0.0
        for qd in range(nq):
            int0 += weights[qd] * n0[qd]
            int1 += weights[qd] * n1[qd]
            int2 += weights[qd] * n2[qd]

        # A_k and the force G_i on the cable end
        rho_l = rhoA * length
        sa0 = sa1 = sa2 = 0.0  # Σ b_k A_k
        sv0 = sv1 = sv2 = 0.0  # Σ b_k q̇_k
        for k in range(m):
            proj0 = 0.0
            proj1 = 0.0
            proj2 = 0.0
            for qd in range(nq):
                proj0 += w_cos[k, qd] * n0[qd]
                proj1 += w_cos[k, qd] * n1[qd]
                proj2 += w_cos[k, qd] * n2[qd]
            c0 = y[ks + base + D * k]
            c1 = y[ks + base + D * k + 1]
            c2 = y[ks + base + D * k + 2]
            f = k_pi[k] / rho_l
            a0 = -f * proj0 - (damping / rhoA) * (b[k] * qd0 + 0.5 * c0)
            a1 = -f * proj1 - (damping / rhoA) * (b[k] * qd1 + 0.5 * c1)
            a2 = -f * proj2 - gravity * g[k] - (damping / rhoA) * (b[k] * qd2 + 0.5 * c2)
            modal[i, k, 0] = a0
            modal[i, k, 1] = a1
            modal[i, k, 2] = a2
            sa0 += b[k] * a0
            sa1 += b[k] * a1
            sa2 += b[k] * a2
            sv0 += b[k] * c0
            sv1 += b[k] * c1
            sv2 += b[k] * c2
        if consistent:
            mu = rho_l * end_mass_fraction
            G0 = int0 + 2.0 * rho_l * sa0 + damping * length * (qd0 / 3.0 + sv0)
            G1 = int1 + 2.0 * rho_l * sa1 + damping * length * (qd1 / 3.0 + sv1)
            G2 = (
                int2
                + 2.0 * rho_l * sa2
                + 0.5 * rho_l * gravity
                + damping * length * (qd2 / 3.0 + sv2)
            )
        else:
            mu = 0.0
            e0 = e1 = e2 = 0.0
            for k in range(m):
                e0 += kpi_end[k] * y[base + D * k]
                e1 += kpi_end[k] * y[base + D * k + 1]
                e2 += kpi_end[k] * y[base + D * k + 2]
            p0, p1, p2 = q00 + e0, q01 + e1, q02 + e2
            stretch = np.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
            growth = (2.0 * (q00 * e0 + q01 * e1 + q02 * e2) + e0 * e0 + e1 * e1 + e2 * e2) / (
                stretch + chord
            )
            tension = EA * (growth + excess) / length
            if tension_only:
                tension = max(tension, 0.0)
            G0 = tension * p0 / stretch
            G1 = tension * p1 / stretch
            G2 = tension * p2 / stretch
        ends[i, 0], ends[i, 1], ends[i, 2] = G0, G1, G2
        ends[i, 3], ends[i, 4], ends[i, 5] = r0, r1, r2
        ends[i, 6] = mu
        ends[i, 7] = max(EA * highest, floor)

    # M: Newton–Euler's inverse of unit accelerations, at rest and without gravity
    for a in range(DOF):
        unit[a] = 0.0
        acc[a] = 0.0  # the rate at rest
    for j in range(DOF):
        unit[j] = 1.0
        inertial_wrench(y, acc, unit, mass, inertia, com, 0.0, total)
        unit[j] = 0.0
        for a in range(DOF):
            matrix[a, j] = total[a]
    # b − w_g: Newton–Euler's inverse of the rate alone (zero acceleration)
    inertial_wrench(y, y[POSE_SIZE : POSE_SIZE + DOF], acc, mass, inertia, com, gravity, unit)
    for a in range(DOF):
        total[a] = -unit[a]
    for i in range(n):
        r0, r1, r2, mu = ends[i, 3], ends[i, 4], ends[i, 5], ends[i, 6]
        # c_i = ω × (ω × r_i); the end mass's force G_i + μ c_i and its moment r_i × it
        s0 = w1 * r2 - w2 * r1
        s1 = w2 * r0 - w0 * r2
        s2 = w0 * r1 - w1 * r0
        f0 = ends[i, 0] + mu * (w1 * s2 - w2 * s1)
        f1 = ends[i, 1] + mu * (w2 * s0 - w0 * s2)
        f2 = ends[i, 2] + mu * (w0 * s1 - w1 * s0)
        total[0] -= f0
        total[1] -= f1
        total[2] -= f2
        total[3] -= r1 * f2 - r2 * f1
        total[4] -= r2 * f0 - r0 * f2
        total[5] -= r0 * f1 - r1 * f0
        # μ JᵀJ with J = [I, −[r]×]: [[μ I, −μ [r]×], [μ [r]×, μ (|r|² I − r rᵀ)]]
        rr = r0 * r0 + r1 * r1 + r2 * r2
        rv = (r0, r1, r2)
        cross = ((0.0, -r2, r1), (r2, 0.0, -r0), (-r1, r0, 0.0))  # [r]×
        for a in range(3):
            matrix[a, a] += mu
            for c in range(3):
                matrix[a, 3 + c] -= mu * cross[a][c]
                matrix[3 + a, c] += mu * cross[a][c]
                matrix[3 + a, 3 + c] += mu * ((rr if a == c else 0.0) - rv[a] * rv[c])
    if not solve_linear(matrix, total, acc, work.lu):
        failure.cable[0] = -1
        return Status.STATE_NOT_FINITE
    a0, a1, a2, al0, al1, al2 = acc[0], acc[1], acc[2], acc[3], acc[4], acc[5]

    pose_derivative(y, y[POSE_SIZE : POSE_SIZE + DOF], out)
    for a in range(DOF):
        out[POSE_SIZE + a] = acc[a]
    for j in range(ks):
        out[e + j] = y[e + ks + j]
    for i in range(n):
        r0, r1, r2, mu = ends[i, 3], ends[i, 4], ends[i, 5], ends[i, 6]
        s0 = w1 * r2 - w2 * r1
        s1 = w2 * r0 - w0 * r2
        s2 = w0 * r1 - w1 * r0
        # q̈₀ = a + α × r + ω × (ω × r)
        dd0 = a0 + al1 * r2 - al2 * r1 + w1 * s2 - w2 * s1
        dd1 = a1 + al2 * r0 - al0 * r2 + w2 * s0 - w0 * s2
        dd2 = a2 + al0 * r1 - al1 * r0 + w0 * s1 - w1 * s0
        base = e + ks + D * m * i
        for k in range(m):
            out[base + D * k] = 2.0 * (modal[i, k, 0] - b[k] * dd0)
            out[base + D * k + 1] = 2.0 * (modal[i, k, 1] - b[k] * dd1)
            out[base + D * k + 2] = 2.0 * (modal[i, k, 2] - b[k] * dd2)
        forces[i, 0] = mu * dd0 + ends[i, 0]
        forces[i, 1] = mu * dd1 + ends[i, 1]
        forces[i, 2] = mu * dd2 + ends[i, 2]
    return Status.OK


class SpatialMassiveTick(NamedTuple):
    """How the massive plant integrates one controller tick on a spatial robot (the fields of
    ``cdpr.kernels.massive_plant.MassiveTick`` and the body's inertia and centre of mass)."""

    model: MassiveParams
    inertia: np.ndarray  # (3, 3) [kg·m²], EE frame, about the centre of mass
    com: np.ndarray  # (3,) [m], the centre of mass from P, EE frame
    law: int  # what the input means: a CableInput
    tick: float  # controller sample time [s]
    use_etd: bool  # always False: ETDRK4 is planar only so far
    steps: int  # RK4 substeps per tick [-]
    rk4_steps: int  # the same [-]


class SpatialStepWork(NamedTuple):
    """Scratch of the spatial massive plant's RK4: stages and the right-hand side's outputs."""

    stages: np.ndarray  # k1…k4 and the stage state (5, state size)
    forces: np.ndarray  # F_i on the cable ends [N] (n, 3)
    lowest: np.ndarray  # smallest tension along each cable [N] (n,)
    slack: np.ndarray  # some point of the cable slack (n,) bool
    rhs: SpatialRhsWork


class SpatialMassiveWork(NamedTuple):
    """Scratch of the spatial massive plant face, and its counter of ETD's RK4 ticks (zero:
    the same field as the planar plant's)."""

    step: SpatialStepWork
    fallbacks: np.ndarray  # (1,) int64
    sigma: np.ndarray  # σ of the sampled cable points (P,)
    sines: np.ndarray  # sin(kπσ_p) (P, m)


def make_spatial_massive_work(params: SpatialMassiveTick, size: int, sigma) -> SpatialMassiveWork:
    """Fresh scratch for a state of ``size`` entries and shapes at σ."""
    model = params.model
    n, m, nq = model.anchors.shape[0], model.k_pi.shape[0], model.weights.shape[0]
    sigma = np.ascontiguousarray(sigma, dtype=float)
    step = SpatialStepWork(
        np.empty((5, size)), np.empty((n, D)), np.empty(n), np.empty(n, dtype=np.bool_),
        make_spatial_rhs_work(n, m, nq),
    )  # fmt: skip
    return SpatialMassiveWork(
        step,
        np.zeros(1, dtype=np.int64),
        sigma,
        np.ascontiguousarray(np.sin(np.outer(sigma, model.k_pi))),
    )


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def _stage(params, y, u, law, work, out, failure):
    """One right-hand side into ``out`` with the step work's outputs."""
    return spatial_massive_rhs(
        y, u, law, params.model, params.inertia, params.com, out, work.forces, work.lowest,
        work.slack, work.rhs, failure,
    )  # fmt: skip


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _keep(work, outputs):
    """The stage just evaluated into ``outputs`` (``Outputs``), marked ready."""
    forces = work.forces
    for i in range(forces.shape[0]):
        outputs.end[i] = np.sqrt(forces[i, 0] ** 2 + forces[i, 1] ** 2 + forces[i, 2] ** 2)
        outputs.lowest[i] = work.lowest[i]
        outputs.highest[i] = work.rhs.ends[i, 7]
        outputs.slack[i] = work.slack[i]
    outputs.ready[0] = True


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def rk4_tick(params, y, u, work, outputs, failure):
    """One tick in place by ``params.steps`` RK4 substeps with the input u held, the
    quaternion normalised after each; the outputs of the first stage kept in ``outputs``."""
    step_work = work.step
    stages = step_work.stages
    trial = stages[4]
    steps = params.steps
    h = params.tick / steps
    outputs.ready[0] = False
    for step in range(steps):
        failure.substep[0] = step
        failure.scheme[0] = Scheme.RK4
        for stage in range(4):
            source = y
            if stage > 0:
                stage_state(y, stages, stage, h, trial)
                source = trial
            status = _stage(params, source, u, params.law, step_work, stages[stage], failure)
            if status != Status.OK:
                return status
            if step == 0 and stage == 0:
                _keep(step_work, outputs)
        if not combine(y, stages, h):
            failure.cable[0] = -1
            return Status.STATE_NOT_FINITE
        normalise(y)
    return Status.OK


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def evaluate(params, y, u, work, outputs, failure):
    """Outputs at y under the input u, without stepping (failure.substep = −1)."""
    failure.substep[0] = -1
    step_work = work.step
    status = _stage(params, y, u, params.law, step_work, step_work.stages[0], failure)
    if status != Status.OK:
        return status
    _keep(step_work, outputs)
    return Status.OK


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def shapes(params, y, work, out):
    """Cable shapes anchor → EE at ``work.sigma`` into out (n, P, 3) [m]."""
    model = params.model
    anchors, attachments, sigma, sines = model.anchors, model.attachments, work.sigma, work.sines
    m = sines.shape[1]
    R = _matrix(y)
    for i in range(anchors.shape[0]):
        r0, r1, r2 = _turned(R, attachments[i, 0], attachments[i, 1], attachments[i, 2])
        q0 = (y[0] + r0 - anchors[i, 0], y[1] + r1 - anchors[i, 1], y[2] + r2 - anchors[i, 2])
        base = POSE_SIZE + DOF + D * m * i
        for p in range(sigma.shape[0]):
            for a in range(D):
                point = anchors[i, a] + sigma[p] * q0[a]
                for k in range(m):
                    point += sines[p, k] * y[base + D * k + a]
                out[i, p, a] = point


# No marker (``protocol.direct``): the loop calls these three through first-class pointers,
# as the planar massive plant's (a tick costs tens of microseconds).
