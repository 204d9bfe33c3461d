"""Compiled statics of one cable with its derivatives (the start equilibrium, the sag margins
of the maps and the check).

Reference: ``cdpr.plants.equilibrium.cable_statics`` (NumPy). For end vector q₀, modes q (m, 2)
and unstretched length L, with the cable at rest:

    A_k = −(kπ/(ρA L)) Σ_q w_q cos(kπσ_q) n_q − g g_k e_z          (m, 2)   [m/s²]
    F   = Σ_q w_q n_q + ρA L g e_z / 2   (consistent)  or  n(1)  (paper)     [N]

and their derivatives with respect to q and L, using the tangent stiffness
dn/dp' = (EA/L) t tᵀ + (N/|p'|)(I − t tᵀ) and dn/dL = −(EA |p'|/L²) t (zero where slack).
Parameters: ``cdpr.kernels.massive.MassiveParams``.

``cable_response`` solves a cable at rest for a given end tension by Newton's method on
(q, L) and gives the derivatives of the solved statics with the tension (reference: the
readable ``cdpr.plants.equilibrium.cable_response``, whose Newton's method with step halving
it follows step for step up to round-off: where the error is at the stopping test's
threshold the two may take one evaluation more or less, and agree to ~1e-13), its linear
solves ``cdpr.kernels.linear.solve_linear``.
"""

import numpy as np
from numba import njit

from .linear import solve_linear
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


SOLVED = 0
"""``cable_response``: the statics converged (or stalled at round-off)."""
SINGULAR = 1
"""``cable_response``: the Newton matrix is singular (a slack cable)."""
DIVERGED = 2
"""``cable_response``: a Newton step is not finite."""
UNCONVERGED = 3
"""``cable_response``: no convergence in ``NEWTON_STEPS`` steps."""
NEWTON_STEPS = 60
"""Most Newton steps of one solve [-]."""


@njit(cache=True, fastmath=FAST, error_model="numpy")
def _tension_system(q0, tension, x, weight, params, residual, jacobian, d_length, force,
                    d_force, r, full):  # fmt: skip
    """The Newton system of a cable at end tension ``tension`` [N] at x = (q, L): fills
    r = (A, weight (|F| − tension)) and its Jacobian ``full``; returns max |r| (NaN if any)."""
    size = residual.shape[0]
    m = size // 2
    cable_statics(q0, x[:size].reshape((m, 2)), x[size], params, residual, jacobian, d_length,
                  force, d_force)  # fmt: skip
    magnitude = np.sqrt(force[0] * force[0] + force[1] * force[1])
    ey, ez = force[0] / magnitude, force[1] / magnitude
    error = 0.0
    for a in range(size):
        r[a] = residual[a]
        for b in range(size):
            full[a, b] = jacobian[a, b]
        full[a, size] = d_length[a]
    r[size] = weight * (magnitude - tension)
    for b in range(size + 1):
        full[size, b] = weight * (ey * d_force[0, b] + ez * d_force[1, b])
    for a in range(size + 1):
        v = abs(r[a])
        if v != v:  # NaN: as NumPy's max, whatever follows
            return v
        error = max(error, v)
    return error


@njit(cache=True, fastmath=FAST, error_model="numpy")
def cable_response(q0, tension, x, params, stop):
    """The cable with end vector q₀ (2,) [m] at rest with end tension ``tension`` [N], from
    x = (q (2m,) [m], L [m]) (updated in place to the solution). Newton's method stops at
    max |r| ≤ ``stop``, or, near round-off (≤ max(1e6 stop, ε EA kπ_m/(ρA L))), where a full
    step no longer halves it; the tension row is weighed by kπ_1/(ρA L) of the start.
    Returns (status, evaluations of the statics, final max |r|, F_y, F_z [N], dF_y/dτ,
    dF_z/dτ [-], anchor tension |F − ρA L g e_z| [N], its derivative [-])."""
    size = x.shape[0] - 1
    m = size // 2
    EA, rhoA, gravity = params.EA, params.rhoA, params.gravity
    residual, d_length = np.empty(size), np.empty(size)
    jacobian = np.empty((size, size))
    force, d_force = np.empty(2), np.empty((2, size + 1))
    r, r_trial = np.empty(size + 1), np.empty(size + 1)
    full, full_trial = np.empty((size + 1, size + 1)), np.empty((size + 1, size + 1))
    step, trial, lu = np.empty(size + 1), np.empty(size + 1), np.empty((size + 1, size + 1))
    nan = np.nan
    weight = params.k_pi[0] / (rhoA * x[size])
    floor = np.finfo(np.float64).eps * EA * params.k_pi[m - 1] / (rhoA * x[size])
    stalled = max(1e6 * stop, floor)
    error = _tension_system(q0, tension, x, weight, params, residual, jacobian, d_length,
                            force, d_force, r, full)  # fmt: skip
    evaluations = 1
    status = UNCONVERGED
    for _ in range(NEWTON_STEPS):
        if error <= stop:
            status = SOLVED
            break
        if not solve_linear(full, r, step, lu):
            return SINGULAR, evaluations, error, nan, nan, nan, nan, nan, nan
        if not np.all(np.isfinite(step)):
            return DIVERGED, evaluations, error, nan, nan, nan, nan, nan, nan
        factor = 1.0  # a full step, halved while it does not lower the error
        while True:
            for a in range(size + 1):
                trial[a] = x[a] - factor * step[a]
            t_error = _tension_system(q0, tension, trial, weight, params, residual, jacobian,
                                      d_length, force, d_force, r_trial, full_trial)  # fmt: skip
            evaluations += 1
            if factor == 1.0:
                if not t_error > 0.5 * error:
                    break
                if error <= stalled:  # stalled at round-off
                    break
                factor = 0.5
            else:
                factor /= 2
            if not (t_error >= error and factor > 1e-3):
                break
        if factor == 1.0 and t_error > 0.5 * error:  # stalled: the better of x and the step
            if t_error < error:
                x[:] = trial
            status = SOLVED
            break
        x[:] = trial
        r, r_trial = r_trial, r
        full, full_trial = full_trial, full
        error = t_error
    if status != SOLVED:
        return status, evaluations, error, nan, nan, nan, nan, nan, nan
    # the derivatives of the solved statics: the Newton system unweighed, d|F|/dτ = 1
    _tension_system(q0, tension, x, 1.0, params, residual, jacobian, d_length, force, d_force,
                    r_trial, full)  # fmt: skip
    for a in range(size + 1):
        r_trial[a] = 0.0
    r_trial[size] = 1.0
    if not solve_linear(full, r_trial, step, lu):
        return SINGULAR, evaluations, error, nan, nan, nan, nan, nan, nan
    dfy, dfz = 0.0, 0.0
    for b in range(size + 1):
        dfy += d_force[0, b] * step[b]
        dfz += d_force[1, b] * step[b]
    weight_length = rhoA * gravity
    ay, az = force[0], force[1] - weight_length * x[size]
    day, daz = dfy, dfz - weight_length * step[size]
    anchor = np.sqrt(ay * ay + az * az)
    return (
        SOLVED,
        evaluations,
        error,
        force[0],
        force[1],
        dfy,
        dfz,
        anchor,
        (ay * day + az * daz) / anchor,
    )
