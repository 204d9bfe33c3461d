"""Compiled statics of one cable with its derivatives (for the start equilibrium).

Reference: ``cdpr.plants.equilibrium.cable_statics`` (NumPy). For end vector q₀, modes q (m, 2)
and unstretched length L, with the cable at rest:

    A_k = −(kπ/(ρA L)) Σ_q w_q cos(kπσ_q) n_q − g g_k e_z          (m, 2)   [m/s²]
    F   = Σ_q w_q n_q + ρA L g e_z / 2   (consistent)  or  n(1)  (paper)     [N]

and their derivatives with respect to q and L, using the tangent stiffness
dn/dp' = (EA/L) t tᵀ + (N/|p'|)(I − t tᵀ) and dn/dL = −(EA |p'|/L²) t (zero where slack).
Parameters: ``cdpr.kernels.massive.MassiveParams``.
"""

import numpy as np
from numba import njit

from .options import FAST


@njit(cache=True, fastmath=FAST, error_model="numpy")
def _point(q0y, q0z, dy, dz, length, EA, tension_only):
    """(n_y, n_z, K (2×2 as 3 entries), dn/dL (2)) at one point of the cable."""
    py, pz = q0y + dy, q0z + dz
    stretch = np.sqrt(py * py + pz * pz)
    chord = np.sqrt(q0y * q0y + q0z * q0z)
    growth = (2.0 * (q0y * dy + q0z * dz) + dy * dy + dz * dz) / (stretch + chord)
    strain = (growth + chord - length) / length
    ty, tz = py / stretch, pz / stretch
    if tension_only and strain <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    tension = EA * strain
    axial = EA / length
    lateral = tension / stretch
    kyy = axial * ty * ty + lateral * (1.0 - ty * ty)
    kyz = (axial - lateral) * ty * tz
    kzz = axial * tz * tz + lateral * (1.0 - tz * tz)
    dl = -EA * stretch / (length * length)
    return tension * ty, tension * tz, kyy, kyz, kzz, dl * ty, dl * tz


@njit(cache=True, fastmath=FAST, error_model="numpy")
def cable_statics(q0, q, length, params, residual, jacobian, d_length, force, d_force):
    """Fill residual (2m,), jacobian dA/dq (2m, 2m), d_length dA/dL (2m,), force F (2,) and
    d_force dF/d(q, L) (2, 2m + 1); entries ordered (q_1y, q_1z, q_2y, ...)."""
    gravity, EA, rhoA = params.gravity, params.EA, params.rhoA
    weights, kpi_cos, w_cos = params.weights, params.kpi_cos, params.w_cos
    k_pi, kpi_end, g = params.k_pi, params.kpi_end, params.g
    tension_only, consistent = params.tension_only, params.consistent
    m = k_pi.shape[0]
    nq = weights.shape[0]
    size = 2 * m
    for a in range(size):
        residual[a] = 0.0
        d_length[a] = 0.0
        for b in range(size):
            jacobian[a, b] = 0.0
    for c in range(2):
        force[c] = 0.0
        for b in range(size + 1):
            d_force[c, b] = 0.0
    for qd in range(nq):
        dy = 0.0
        dz = 0.0
        for k in range(m):
            dy += kpi_cos[k, qd] * q[k, 0]
            dz += kpi_cos[k, qd] * q[k, 1]
        ny, nz, kyy, kyz, kzz, dly, dlz = _point(q0[0], q0[1], dy, dz, length, EA, tension_only)
        for k in range(m):
            wc = w_cos[k, qd]
            residual[2 * k] += wc * ny
            residual[2 * k + 1] += wc * nz
            d_length[2 * k] += wc * dly
            d_length[2 * k + 1] += wc * dlz
            for j in range(m):
                f = wc * kpi_cos[j, qd]
                jacobian[2 * k, 2 * j] += f * kyy
                jacobian[2 * k, 2 * j + 1] += f * kyz
                jacobian[2 * k + 1, 2 * j] += f * kyz
                jacobian[2 * k + 1, 2 * j + 1] += f * kzz
        if consistent:
            w = weights[qd]
            force[0] += w * ny
            force[1] += w * nz
            for j in range(m):
                f = w * kpi_cos[j, qd]
                d_force[0, 2 * j] += f * kyy
                d_force[0, 2 * j + 1] += f * kyz
                d_force[1, 2 * j] += f * kyz
                d_force[1, 2 * j + 1] += f * kzz
            d_force[0, size] += w * dly
            d_force[1, size] += w * dlz
    # so far: residual = P_k (projections), d_length = dP_k/dL, jacobian = dP/dq
    for k in range(m):
        scale = k_pi[k] / (rhoA * length)
        for c in range(2):
            a = 2 * k + c
            d_length[a] = scale / length * residual[a] - scale * d_length[a]
            residual[a] = -scale * residual[a]
            for b in range(size):
                jacobian[a, b] *= -scale
        residual[2 * k + 1] -= gravity * g[k]
    if consistent:
        force[1] += 0.5 * rhoA * length * gravity
        d_force[1, size] += 0.5 * rhoA * gravity
    else:
        dy = 0.0
        dz = 0.0
        for k in range(m):
            dy += kpi_end[k] * q[k, 0]
            dz += kpi_end[k] * q[k, 1]
        ny, nz, kyy, kyz, kzz, dly, dlz = _point(q0[0], q0[1], dy, dz, length, EA, tension_only)
        force[0], force[1] = ny, nz
        for j in range(m):
            d_force[0, 2 * j] = kpi_end[j] * kyy
            d_force[0, 2 * j + 1] = kpi_end[j] * kyz
            d_force[1, 2 * j] = kpi_end[j] * kyz
            d_force[1, 2 * j + 1] = kpi_end[j] * kzz
        d_force[0, size] = dly
        d_force[1, size] = dlz
