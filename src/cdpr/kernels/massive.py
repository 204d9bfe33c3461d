"""Compiled right-hand side and tick integrator of the massive-cable plant.

Same equations as ``cdpr.plants.massive_reference`` (the readable reference; tests check that
both agree to 1e-12), written as explicit loops whose innermost index runs over contiguous
quadrature points so that LLVM vectorises them. ``fastmath`` allows reassociation and
contraction only (NaN and infinity keep their meaning, so the finiteness checks hold).
Kernels report problems through a status code (``cdpr.kernels.status``) and the index of
the cable concerned; ``cdpr.plants.massive`` turns them into exceptions.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .options import FAST, NO_REFCOUNTS
from .protocol import Failure
from .status import Status


class MassiveParams(NamedTuple):
    """Robot, cables and Galerkin tables of the massive plant (``MassiveModel.kernel_params``)."""

    anchors: np.ndarray  # (n, 2) [m]; (n, 3) for a spatial robot's cable statics
    attachments: np.ndarray  # (n, 2) [m], EE frame; (n, 3) likewise
    mass: float  # [kg]
    inertia: float  # [kg·m²]; nan for a spatial robot (no plant kernel takes one yet)
    gravity: float  # [m/s²]
    EA: float  # [N]
    rhoA: float  # [kg/m]
    damping: float  # [N·s/m²]
    weights: np.ndarray  # Gauss–Legendre weights w_q on [0, 1] (Q,)
    kpi_cos: np.ndarray  # kπ cos(kπσ_q) (m, Q)
    w_cos: np.ndarray  # w_q cos(kπσ_q) (m, Q)
    k_pi: np.ndarray  # kπ (m,)
    kpi_end: np.ndarray  # kπ (−1)^k (m,)
    b: np.ndarray  # ∫ σ sin(kπσ) dσ (m,)
    g: np.ndarray  # ∫ sin(kπσ) dσ (m,)
    end_mass_fraction: float  # share of ρA L felt at the EE end [-]
    tension_only: bool
    consistent: bool  # EE coupled through the q₀ Galerkin equation (else n(1))
    strain_stop: float  # strain at which the plant stops as a runaway [-]


class RhsWork(NamedTuple):
    """Scratch of ``massive_rhs``; after a call ``ends[:, 5]`` holds the largest tension along
    each cable [N]."""

    modal: np.ndarray  # A_k (n, m, 2)
    line: np.ndarray  # values at the quadrature points (6, Q)
    ends: np.ndarray  # per-cable end data (n, 6)


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def length_law(chord, u, kind, EA):
    """(L, chord − L) [m] for input u: tension T [N] under the paper's law L = l (1 − T/EA)
    (kind 0) or the exact law L = l / (1 + T/EA) (kind 1), or the length L [m] itself
    (kind 2); chord − L is formed without cancellation for the tension laws."""
    if kind == 2:
        return u, chord - u
    if kind == 1:
        length = chord / (1.0 + u / EA)
        return length, length * u / EA
    return chord * (1.0 - u / EA), chord * u / EA


def make_rhs_work(n: int, m: int, nq: int) -> RhsWork:
    """Scratch of massive_rhs for n cables, m modes and nq quadrature points."""
    return RhsWork(np.empty((n, m, 2)), np.empty((6, nq)), np.empty((n, 6)))


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always", **NO_REFCOUNTS)
def massive_rhs(y, u, kind, params, out, forces, min_tension, slack, work, failure):
    """Write ẏ into out for ``MassiveParams``.

    forces (n, 2) receives F_i (the EE feels −F_i), min_tension (n,) the smallest N at the
    quadrature points, slack (n,) whether some point has ν < 1; work a ``RhsWork``.
    Returns a Status; failure.cable receives the cable index."""
    anchors, attachments = params.anchors, params.attachments
    mass, inertia, gravity = params.mass, params.inertia, params.gravity
    EA, rhoA, damping = params.EA, params.rhoA, params.damping
    weights, kpi_cos, w_cos = params.weights, params.kpi_cos, params.w_cos
    k_pi, kpi_end, b, g = params.k_pi, params.kpi_end, params.b, params.g
    end_mass_fraction, tension_only = params.end_mass_fraction, params.tension_only
    consistent, strain_stop = params.consistent, params.strain_stop
    modal, line, ends = work.modal, work.line, work.ends
    n = anchors.shape[0]
    m = k_pi.shape[0]
    nq = weights.shape[0]
    ks = 2 * n * m
    c, s = np.cos(y[2]), np.sin(y[2])
    vy, vz, w = y[3], y[4], y[5]
    dy, dz, ny, nz, strains, stretches = line[0], line[1], line[2], line[3], line[4], line[5]

    m_total = mass
    c_y = 0.0
    c_z = 0.0
    j_total = inertia
    rhs_y = 0.0
    rhs_z = -mass * gravity
    rhs_t = 0.0

    for i in range(n):
        ry = c * attachments[i, 0] - s * attachments[i, 1]
        rz = s * attachments[i, 0] + c * attachments[i, 1]
        q0y = y[0] + ry - anchors[i, 0]
        q0z = y[1] + rz - anchors[i, 1]
        q0dy = vy - w * rz
        q0dz = vz + w * ry
        base = 6 + 2 * m * i
        chord = np.sqrt(q0y * q0y + q0z * q0z)
        length, excess = length_law(chord, u[i], kind, EA)
        if not length > 0.0:
            failure.cable[0] = i
            return Status.NON_POSITIVE_LENGTH

        # d(σ_q) = Σ_k kπ cos(kπσ_q) q_k
        for qd in range(nq):
            dy[qd] = 0.0
            dz[qd] = 0.0
        for k in range(m):
            qy = y[base + 2 * k]
            qz = y[base + 2 * k + 1]
            for qd in range(nq):
                dy[qd] += kpi_cos[k, qd] * qy
                dz[qd] += kpi_cos[k, qd] * qz
        # tension at the quadrature points: strain = (|q₀ + d| − |q₀| + (|q₀| − L)) / L
        for qd in range(nq):  # vectorised: no reductions here
            py = q0y + dy[qd]
            pz = q0z + dz[qd]
            stretches[qd] = np.sqrt(py * py + pz * pz)
            growth = (2.0 * (q0y * dy[qd] + q0z * dz[qd]) + dy[qd] * dy[qd] + dz[qd] * dz[qd]) / (
                stretches[qd] + chord
            )
            strains[qd] = (growth + excess) / length
        lowest = strains[0]
        highest = strains[0]
        for qd in range(1, nq):
            lowest = min(lowest, strains[qd])
            highest = max(highest, strains[qd])
        if not highest <= strain_stop:  # also catches NaN
            failure.cable[0] = i
            return Status.STRAIN_LIMIT if highest == highest else Status.DEGENERATE_CABLE
        floor = 0.0 if tension_only else -np.inf
        for qd in range(nq):  # vectorised
            scale = EA * max(strains[qd], floor) / stretches[qd]
            ny[qd] = scale * (q0y + dy[qd])
            nz[qd] = scale * (q0z + dz[qd])
        min_tension[i] = max(EA * lowest, floor)
        slack[i] = lowest < 0.0
        int_y = 0.0
        int_z = 0.0
        for qd in range(nq):
            int_y += weights[qd] * ny[qd]
            int_z += weights[qd] * nz[qd]

        # A_k and the force G_i on the cable end
        rho_l = rhoA * length
        sum_ay = 0.0
        sum_az = 0.0
        sum_vy = 0.0
        sum_vz = 0.0
        for k in range(m):
            proj_y = 0.0
            proj_z = 0.0
            for qd in range(nq):
                proj_y += w_cos[k, qd] * ny[qd]
                proj_z += w_cos[k, qd] * nz[qd]
            qdy = y[ks + base + 2 * k]
            qdz = y[ks + base + 2 * k + 1]
            f = k_pi[k] / rho_l
            ay = -f * proj_y - (damping / rhoA) * (b[k] * q0dy + 0.5 * qdy)
            az = -f * proj_z - gravity * g[k] - (damping / rhoA) * (b[k] * q0dz + 0.5 * qdz)
            modal[i, k, 0] = ay
            modal[i, k, 1] = az
            sum_ay += b[k] * ay
            sum_az += b[k] * az
            sum_vy += b[k] * qdy
            sum_vz += b[k] * qdz
        if consistent:
            mu = rho_l * end_mass_fraction
            gy = int_y + 2.0 * rho_l * sum_ay + damping * length * (q0dy / 3.0 + sum_vy)
            gz = (
                int_z
                + 2.0 * rho_l * sum_az
                + 0.5 * rho_l * gravity
                + damping * length * (q0dz / 3.0 + sum_vz)
            )
        else:
            mu = 0.0
            ey = 0.0
            ez = 0.0
            for k in range(m):
                ey += kpi_end[k] * y[base + 2 * k]
                ez += kpi_end[k] * y[base + 2 * k + 1]
            py = q0y + ey
            pz = q0z + ez
            stretch = np.sqrt(py * py + pz * pz)
            growth = (2.0 * (q0y * ey + q0z * ez) + ey * ey + ez * ez) / (stretch + chord)
            tension = EA * (growth + excess) / length
            if tension_only:
                tension = max(tension, 0.0)
            gy = tension * py / stretch
            gz = tension * pz / stretch
        ends[i, 0] = gy
        ends[i, 1] = gz
        ends[i, 2] = ry
        ends[i, 3] = rz
        ends[i, 4] = mu
        ends[i, 5] = max(EA * highest, floor)
        m_total += mu
        c_y -= mu * rz
        c_z += mu * ry
        j_total += mu * (ry * ry + rz * rz)
        rhs_y += -gy + w * w * mu * ry
        rhs_z += -gz + w * w * mu * rz
        rhs_t -= ry * gz - rz * gy

    # solve [[M, 0, c_y], [0, M, c_z], [c_y, c_z, J]] (p̈_y, p̈_z, θ̈) = rhs
    alpha = (rhs_t - (c_y * rhs_y + c_z * rhs_z) / m_total) / (
        j_total - (c_y * c_y + c_z * c_z) / m_total
    )
    ay_ee = (rhs_y - c_y * alpha) / m_total
    az_ee = (rhs_z - c_z * alpha) / m_total
    out[0] = vy
    out[1] = vz
    out[2] = w
    out[3] = ay_ee
    out[4] = az_ee
    out[5] = alpha
    for j in range(ks):
        out[6 + j] = y[6 + ks + j]
    for i in range(n):
        ry = ends[i, 2]
        rz = ends[i, 3]
        mu = ends[i, 4]
        q0ddy = ay_ee - alpha * rz - w * w * ry
        q0ddz = az_ee + alpha * ry - w * w * rz
        base = 6 + ks + 2 * m * i
        for k in range(m):
            out[base + 2 * k] = 2.0 * (modal[i, k, 0] - b[k] * q0ddy)
            out[base + 2 * k + 1] = 2.0 * (modal[i, k, 1] - b[k] * q0ddz)
        forces[i, 0] = mu * q0ddy + ends[i, 0]
        forces[i, 1] = mu * q0ddz + ends[i, 1]
    return Status.OK


@njit(cache=True, error_model="numpy")
def jacobian(y, u, kind, params, out):
    """∂ẏ/∂y by central differences with relative steps 1e-7 (|y_j| ≥ 1e-3) into out; returns
    Status.OK or the first failure of the right-hand side."""
    n = params.anchors.shape[0]
    m = params.k_pi.shape[0]
    size = y.shape[0]
    up = np.empty(size)
    down = np.empty(size)
    plus = y.copy()
    forces = np.empty((n, 2))
    lowest = np.empty(n)
    slack = np.empty(n, dtype=np.bool_)
    work = RhsWork(np.empty((n, m, 2)), np.empty((6, params.weights.shape[0])), np.empty((n, 6)))
    failure = Failure(
        np.full(1, -1, dtype=np.int64), np.full(1, -1, dtype=np.int64), np.full(1, -1, np.int64)
    )
    for j in range(size):
        h = max(abs(y[j]), 1e-3) * 1e-7
        plus[j] = y[j] + h
        status = massive_rhs_call(plus, u, kind, params, up, forces, lowest, slack, work, failure)
        if status != Status.OK:
            return status
        plus[j] = y[j] - h
        status = massive_rhs_call(plus, u, kind, params, down, forces, lowest, slack, work, failure)
        if status != Status.OK:
            return status
        plus[j] = y[j]
        for i in range(size):
            out[i, j] = (up[i] - down[i]) / (2.0 * h)
    return Status.OK


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def massive_rhs_call(y, u, kind, params, out, forces, min_tension, slack, work, failure):
    """``massive_rhs`` as a function of its own, called rather than inlined: an inlined copy
    costs its caller 2–4 s of compilation, a call about 0.1 µs (its arguments are some 160
    machine words); RK4 inlines its one copy, the rest call this."""
    return massive_rhs(y, u, kind, params, out, forces, min_tension, slack, work, failure)
