"""Compiled exponential integrator (ETDRK4) for the massive-cable plant.

The stiff part of the plant is linear and nearly diagonal in the sine modes: for each cable
and mode, the modal vector's components along the chord t̂ and its normal n̂ oscillate at the
axial frequency kπ√(EA/ρA)/L and the transverse one kπ√(N/(ρA L l)). With these frozen at
the start of each step, Cox & Matthews' ETDRK4 integrates them exactly and the rest (the
coupling to the end-effector, sag, nonlinearity, damping, gravity) with fourth-order
accuracy. For a 2×2 oscillator block A (A² = −ω² I) every matrix function is
f(A) = Re f(iω) I + (Im f(iω)/ω) A, so the ETD coefficients are complex scalars.

Reference: ``cdpr.plants.massive_reference.etd_step`` (NumPy); tests check both agree.
A tick in which a cable is slack at its start is integrated with classical RK4 instead
(the frozen stiffness does not hold there).
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .massive import length_law, massive_rhs_call
from .massive_rk4 import keep_first_stage, massive_step
from .options import FAST, NO_REFCOUNTS
from .status import Scheme, Status


class EtdWork(NamedTuple):
    """Scratch of etd_step for n cables and m modes."""

    axes: np.ndarray  # chord direction t̂ and normal n̂ per cable (n, 4)
    omega: np.ndarray  # frozen modal frequencies [rad/s] (n, m, 2)
    coef: np.ndarray  # ETD coefficients α, β of E, E½, Q, f1, f2, f3 (6, 2, n, m, 2)
    modal: np.ndarray  # modal vectors in axis coordinates (7, 2, n, m, 2)
    ee: np.ndarray  # EE parts of the stages (5, 6)
    states: np.ndarray  # stage state and stage EE (2, state size)


def make_etd_work(size: int, n: int, m: int) -> EtdWork:
    return EtdWork(
        np.empty((n, 4)),
        np.empty((n, m, 2)),
        np.empty((6, 2, n, m, 2)),
        np.empty((7, 2, n, m, 2)),
        np.empty((5, 6)),
        np.empty((2, size)),
    )


SERIES = 0.015
"""|ωh| below which the ETD coefficients are evaluated from their Taylor series [-]."""


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def oscillators(y, u, kind, params, axes, omega):
    """Freeze the modal oscillators at y: axes (n, 4) = (t̂, n̂), omega (n, m, 2) [rad/s]."""
    anchors, attachments = params.anchors, params.attachments
    EA, rhoA, k_pi = params.EA, params.rhoA, params.k_pi
    n = anchors.shape[0]
    m = k_pi.shape[0]
    c, s = np.cos(y[2]), np.sin(y[2])
    wave = np.sqrt(EA / rhoA)
    for i in range(n):
        ry = c * attachments[i, 0] - s * attachments[i, 1]
        rz = s * attachments[i, 0] + c * attachments[i, 1]
        q0y = y[0] + ry - anchors[i, 0]
        q0z = y[1] + rz - anchors[i, 1]
        chord = np.sqrt(q0y * q0y + q0z * q0z)
        length, excess = length_law(chord, u[i], kind, EA)
        tension = max(EA * excess / length, 0.0)
        axes[i, 0], axes[i, 1] = q0y / chord, q0z / chord
        axes[i, 2], axes[i, 3] = -q0z / chord, q0y / chord
        axial = wave / length
        transverse = np.sqrt(tension / (rhoA * length * chord))
        for k in range(m):
            omega[i, k, 0] = k_pi[k] * axial
            omega[i, k, 1] = k_pi[k] * transverse


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _entry(theta, c, s, c2, s2, h, coef, i, k, d):
    """α = Re f(iθ) and β = Im f(iθ)/ω for E, E½, Q, f1, f2, f3 at θ = ωh, from cos and sin
    of θ and θ/2 (closed forms with 1/(iθ)³ = i/θ³; Taylor series below SERIES)."""
    coef[0, 0, i, k, d], coef[1, 0, i, k, d] = c, c2
    if theta < SERIES:
        t2 = theta * theta
        coef[0, 1, i, k, d] = h * (1.0 - t2 / 6.0)  # sin θ / ω
        coef[1, 1, i, k, d] = h * 0.5 * (1.0 - t2 / 24.0)
        re = (
            0.5 - t2 / 48.0,
            1.0 / 6.0 - 3.0 * t2 / 40.0,
            1.0 / 6.0 - t2 / 40.0,
            1.0 / 6.0 + t2 / 120.0,
        )
        im = (
            1.0 / 8.0 - t2 / 384.0,
            1.0 / 6.0 - t2 / 45.0,
            1.0 / 12.0 - t2 / 180.0,
            t2 / 360.0,
        )  # Im f / θ
        for a in range(4):
            coef[2 + a, 0, i, k, d] = h * re[a]
            coef[2 + a, 1, i, k, d] = h * h * im[a]
        return
    w = theta / h
    inv = 1.0 / (theta * theta * theta)
    coef[0, 1, i, k, d] = s / w
    coef[1, 1, i, k, d] = s2 / w
    coef[2, 0, i, k, d] = h * s2 / theta
    coef[2, 1, i, k, d] = h * (1.0 - c2) / theta / w
    coef[3, 0, i, k, d] = h * (theta - s * (4.0 - theta * theta) + 3.0 * theta * c) * inv
    coef[3, 1, i, k, d] = h * (-4.0 + c * (4.0 - theta * theta) + 3.0 * theta * s) * inv / w
    coef[4, 0, i, k, d] = -h * (theta + theta * c - 2.0 * s) * inv
    coef[4, 1, i, k, d] = h * (2.0 - 2.0 * c - theta * s) * inv / w
    coef[5, 0, i, k, d] = h * (3.0 * theta - 4.0 * s + theta * c) * inv
    coef[5, 1, i, k, d] = h * (-4.0 + theta * theta + 4.0 * c + theta * s) * inv / w


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def coefficients(omega, h, coef):
    """ETDRK4 coefficients of z = iωh into coef (6, 2, n, m, 2): for E, E½, Q, f1, f2, f3
    (Kassam & Trefethen, h included) the α and β of f(A) = α I + β A. The mode frequencies
    are k times a fundamental, so cos and sin of kθ come from a Chebyshev recurrence."""
    n, m = omega.shape[0], omega.shape[1]
    for i in range(n):
        for d in range(2):
            base = omega[i, 0, d] * h  # the fundamental's θ (k = 1)
            c1, s1 = np.cos(base), np.sin(base)
            h1, g1 = np.cos(0.5 * base), np.sin(0.5 * base)
            c, s, cp, sp = c1, s1, 1.0, 0.0
            ch, sh, chp, shp = h1, g1, 1.0, 0.0
            for k in range(m):
                _entry((k + 1) * base, c, s, ch, sh, h, coef, i, k, d)
                c, cp = 2.0 * c1 * c - cp, c
                s, sp = 2.0 * c1 * s - sp, s
                ch, chp = 2.0 * h1 * ch - chp, ch
                sh, shp = 2.0 * h1 * sh - shp, sh


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def to_axes(v, axes, m, out):
    """Modal part of a state-like vector in axis coordinates: out (2, n, m, 2) holds the
    positions and the rates of the components along t̂ (d = 0) and n̂ (d = 1)."""
    n = axes.shape[0]
    ks = 2 * n * m
    for i in range(n):
        for k in range(m):
            j = 6 + 2 * (m * i + k)
            for d in range(2):
                ay, az = axes[i, 2 * d], axes[i, 2 * d + 1]
                out[0, i, k, d] = ay * v[j] + az * v[j + 1]
                out[1, i, k, d] = ay * v[ks + j] + az * v[ks + j + 1]


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def from_axes(modal, ee, axes, m, out):
    """A state-like vector from axis coordinates (modal) and its six EE entries (ee)."""
    n = axes.shape[0]
    ks = 2 * n * m
    for a in range(6):
        out[a] = ee[a]
    for i in range(n):
        ty, tz, ny, nz = axes[i, 0], axes[i, 1], axes[i, 2], axes[i, 3]
        for k in range(m):
            j = 6 + 2 * (m * i + k)
            out[j] = modal[0, i, k, 0] * ty + modal[0, i, k, 1] * ny
            out[j + 1] = modal[0, i, k, 0] * tz + modal[0, i, k, 1] * nz
            out[ks + j] = modal[1, i, k, 0] * ty + modal[1, i, k, 1] * ny
            out[ks + j + 1] = modal[1, i, k, 0] * tz + modal[1, i, k, 1] * nz


STAGE_A = np.array([[1.0, 0.0, 1.0], [2.0, 1.0, 1.0]])
"""a = E½ y + Q Nn, as rows (coefficient, modal vector, scale) of ``combine``."""
STAGE_B = np.array([[1.0, 0.0, 1.0], [2.0, 2.0, 1.0]])
"""b = E½ y + Q Na."""
STAGE_C = np.array([[1.0, 5.0, 1.0], [2.0, 3.0, 2.0], [2.0, 1.0, -1.0]])
"""c = E½ a + Q (2 Nb − Nn)."""
STEP = np.array(
    [[0.0, 0.0, 1.0], [3.0, 1.0, 1.0], [4.0, 2.0, 2.0], [4.0, 3.0, 2.0], [5.0, 4.0, 1.0]]
)
"""y ← E y + f1 Nn + 2 f2 (Na + Nb) + f3 Nc."""


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def combine(out, coef, omega, modal, terms):
    """out = Σ scale · f_c(A) modal[j] over the rows (c, j, scale) of ``terms``, term after
    term, with f_c(A) = α I + β A on each (position, rate) pair; coef (6, 2, n, m, 2) holds α
    and β of E, E½, Q, f1, f2, f3. One loop over the terms: twelve inlined sums of one term
    each compiled for 8 s of a cold start. ``out`` is zeroed first: no row may read it
    (its modal slot is never one of the terms'; ``STAGE_C`` reads slot 5 into slot 6)."""
    n, m = omega.shape[0], omega.shape[1]
    out[:] = 0.0
    for row in range(terms.shape[0]):
        c, j, scale = int(terms[row, 0]), int(terms[row, 1]), terms[row, 2]
        for i in range(n):
            for k in range(m):
                for d in range(2):
                    w2 = omega[i, k, d] ** 2
                    alpha, beta = coef[c, 0, i, k, d], coef[c, 1, i, k, d]
                    x, v = modal[j, 0, i, k, d], modal[j, 1, i, k, d]
                    out[0, i, k, d] += scale * (alpha * x + beta * v)
                    out[1, i, k, d] += scale * (alpha * v - beta * w2 * x)


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _remainder(state, u, kind, params, axes, omega, m, rhs, modal_out, ee_out):
    """N(state) = f(state) − Λ state in axis coordinates (positions are zero: Λ holds q̇).
    rhs = (f, step work, failure): massive_rhs's output and scratch. The right-hand side is
    called, not inlined: four inlined copies doubled the compile time (~20 s) and saved no
    measurable run time (case 2: 18.9 against 18.6–19.0 ms per run)."""
    f, work, failure = rhs
    status = massive_rhs_call(
        state, u, kind, params, f, work.forces, work.lowest, work.slack, work.rhs, failure
    )
    if status != Status.OK:
        return status
    to_axes(f, axes, m, modal_out)
    for i in range(axes.shape[0]):
        for k in range(m):
            j = 6 + 2 * (m * i + k)
            for d in range(2):
                ay, az = axes[i, 2 * d], axes[i, 2 * d + 1]
                position = ay * state[j] + az * state[j + 1]
                modal_out[0, i, k, d] = 0.0
                modal_out[1, i, k, d] += omega[i, k, d] ** 2 * position
    for a in range(6):
        ee_out[a] = f[a]
    return Status.OK


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _stage(modal_in, ee_in, axes, omega, m, state, u, kind, params, rhs, modal_out, ee_out):
    """Build the stage state from axis coordinates and evaluate N there."""
    from_axes(modal_in, ee_in, axes, m, state)
    return _remainder(state, u, kind, params, axes, omega, m, rhs, modal_out, ee_out)


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def etd_step(y, u, kind, h, params, failure, work, etd, outputs, record):
    """One ETDRK4 step of h [s] in place; work a ``StepWork``, etd an ``EtdWork``; with
    ``record`` (the first step of a tick) the outputs at the start go to ``outputs``. Returns a
    Status (SLACK, with nothing changed, when a cable is slack at the start)."""
    axes, omega, coef, modal, ee, states = etd
    m = params.k_pi.shape[0]
    slack = work.slack
    rhs = (work.stages[0], work, failure)
    state, stage_ee = states[0], states[1]
    oscillators(y, u, kind, params, axes, omega)
    coefficients(omega, h, coef)
    # modal[0]: y; [1] Nn; [2] Na; [3] Nb; [4] Nc; [5] a; [6] the stage being built.
    # ee rows: Nn, Na, Nb, Nc and the EE part of a.
    to_axes(y, axes, m, modal[0])
    status = _remainder(y, u, kind, params, axes, omega, m, rhs, modal[1], ee[0])
    if status != Status.OK:
        return status
    if record:
        keep_first_stage(work, outputs)
    for i in range(slack.shape[0]):
        if slack[i]:
            return Status.SLACK
    combine(modal[5], coef, omega, modal, STAGE_A)
    for a in range(6):
        ee[4, a] = y[a] + 0.5 * h * ee[0, a]
    status = _stage(modal[5], ee[4], axes, omega, m, state, u, kind, params, rhs, modal[2], ee[1])
    if status != Status.OK:
        return status
    combine(modal[6], coef, omega, modal, STAGE_B)
    for a in range(6):
        stage_ee[a] = y[a] + 0.5 * h * ee[1, a]
    status = _stage(
        modal[6], stage_ee, axes, omega, m, state, u, kind, params, rhs, modal[3], ee[2]
    )
    if status != Status.OK:
        return status
    combine(modal[6], coef, omega, modal, STAGE_C)
    for a in range(6):
        stage_ee[a] = ee[4, a] + 0.5 * h * (2.0 * ee[2, a] - ee[0, a])
    status = _stage(
        modal[6], stage_ee, axes, omega, m, state, u, kind, params, rhs, modal[4], ee[3]
    )
    if status != Status.OK:
        return status
    combine(modal[6], coef, omega, modal, STEP)
    for a in range(6):
        stage_ee[a] = y[a] + h / 6.0 * (ee[0, a] + 2.0 * ee[1, a] + 2.0 * ee[2, a] + ee[3, a])
    from_axes(modal[6], stage_ee, axes, m, y)
    for j in range(y.shape[0]):
        if not np.isfinite(y[j]):
            failure.cable[0] = -1
            return Status.STATE_NOT_FINITE
    return Status.OK


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def etd_tick(y, u, kind, tick, steps, rk4_steps, params, failure, work, etd, outputs, counts):
    """One controller tick of ``tick`` [s] in place with ``steps`` ETDRK4 steps; a step that
    starts with a slack cable hands the rest of the tick to RK4 (``rk4_steps`` per tick).
    counts[0] counts the ticks that fell back. The outputs at the tick's start go to
    ``outputs``. Returns a Status."""
    h = tick / steps
    for step in range(steps):
        failure.substep[0] = step
        failure.scheme[0] = Scheme.ETDRK4
        status = etd_step(y, u, kind, h, params, failure, work, etd, outputs, step == 0)
        if status == Status.SLACK:
            remaining = max(1, int(np.ceil(rk4_steps * (steps - step) / steps)))
            counts[0] += 1
            # the record of this tick keeps the outputs at its start (step 0)
            h_rk4 = tick * (steps - step) / steps / remaining
            return massive_step(
                y, u, kind, h_rk4, remaining, params, failure, work, outputs, step == 0
            )
        if status != Status.OK:
            return status
    return Status.OK
