"""Compiled right-hand side and tick integrator of the massive-cable plant.

Same equations as ``cdpr.plants.massive_reference`` (the readable reference; tests check that
both agree to 1e-12), written as explicit loops. Kernels report problems through a status code
and the index of the cable concerned; ``cdpr.plants.massive`` turns them into exceptions.
"""

import numpy as np
from numba import njit

OK = 0
NON_POSITIVE_LENGTH = 1  # the length law gave L ≤ 0 (tension ≥ EA)
DEGENERATE_CABLE = 2  # |p'| = 0 somewhere: the cable folded onto a point
NOT_FINITE = 3  # a state entry became NaN or infinite
STRAIN_LIMIT = 4  # the strain somewhere along a cable exceeds the configured limit


@njit(cache=True)
def _growth(q0y, q0z, dy, dz, stretch, chord):
    """|q₀ + d| − |q₀| without cancellation: (2 q₀·d + |d|²) / (|q₀ + d| + |q₀|) [m]."""
    return (2.0 * (q0y * dy + q0z * dz) + dy * dy + dz * dz) / (stretch + chord)


@njit(cache=True)
def massive_rhs(y, u, kind, params, out, forces, min_tension, slack, work, info):
    """Write ẏ into out for the parameters ``MassiveModel.kernel_args()``.

    forces (n, 2) receives F_i (the EE feels −F_i), min_tension (n,) the
    smallest N at the quadrature points, slack (n,) whether some point has ν < 1.
    work: (n, m + 2, 2) scratch. Returns a status code; info[0] receives the cable index."""
    (
        anchors,
        attachments,
        mass,
        inertia,
        gravity,
        EA,
        rhoA,
        damping,
        weights,
        cos_table,
        k_pi,
        b,
        g,
        end_sign,
        end_mass_fraction,
        tension_only,
        consistent,
        strain_limit,
    ) = params
    n = anchors.shape[0]
    m = k_pi.shape[0]
    nq = weights.shape[0]
    ks = 2 * n * m
    c, s = np.cos(y[2]), np.sin(y[2])
    vy, vz, w = y[3], y[4], y[5]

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
        # excess = chord − L, formed without cancellation for the tension laws
        if kind == 2:
            length = u[i]
            excess = chord - length
        elif kind == 1:
            length = chord / (1.0 + u[i] / EA)
            excess = length * u[i] / EA
        else:
            length = chord * (1.0 - u[i] / EA)
            excess = chord * u[i] / EA
        if not length > 0.0:
            info[0] = i
            return NON_POSITIVE_LENGTH

        # axial force at the quadrature points and its projections
        for k in range(m):
            work[i, k, 0] = 0.0
            work[i, k, 1] = 0.0
        int_y = 0.0
        int_z = 0.0
        lowest = np.inf
        loose = False
        for qd in range(nq):
            dy = 0.0
            dz = 0.0
            for k in range(m):
                f = k_pi[k] * cos_table[k, qd]
                dy += f * y[base + 2 * k]
                dz += f * y[base + 2 * k + 1]
            py = q0y + dy
            pz = q0z + dz
            stretch = np.sqrt(py * py + pz * pz)
            if stretch == 0.0:
                info[0] = i
                return DEGENERATE_CABLE
            strain = (_growth(q0y, q0z, dy, dz, stretch, chord) + excess) / length
            if strain > strain_limit:
                info[0] = i
                return STRAIN_LIMIT
            tension = EA * strain
            if tension < 0.0:
                loose = True
                if tension_only:
                    tension = 0.0
            lowest = min(lowest, tension)
            scale = weights[qd] * tension / stretch
            int_y += scale * py
            int_z += scale * pz
            for k in range(m):
                work[i, k, 0] += scale * py * cos_table[k, qd]
                work[i, k, 1] += scale * pz * cos_table[k, qd]
        min_tension[i] = lowest
        slack[i] = loose

        # A_k (stored in work[i, k]) and the force G_i on the cable end
        rho_l = rhoA * length
        sum_ay = 0.0
        sum_az = 0.0
        sum_vy = 0.0
        sum_vz = 0.0
        for k in range(m):
            qdy = y[ks + base + 2 * k]
            qdz = y[ks + base + 2 * k + 1]
            f = k_pi[k] / rho_l
            ay = -f * work[i, k, 0] - (damping / rhoA) * (b[k] * q0dy + 0.5 * qdy)
            az = -f * work[i, k, 1] - gravity * g[k] - (damping / rhoA) * (b[k] * q0dz + 0.5 * qdz)
            work[i, k, 0] = ay
            work[i, k, 1] = az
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
            dy = 0.0
            dz = 0.0
            for k in range(m):
                f = k_pi[k] * end_sign[k]
                dy += f * y[base + 2 * k]
                dz += f * y[base + 2 * k + 1]
            py = q0y + dy
            pz = q0z + dz
            stretch = np.sqrt(py * py + pz * pz)
            tension = EA * (_growth(q0y, q0z, dy, dz, stretch, chord) + excess) / length
            if tension_only and tension < 0.0:
                tension = 0.0
            gy = tension * py / stretch
            gz = tension * pz / stretch
        work[i, m, 0] = gy
        work[i, m, 1] = gz
        work[i, m + 1, 0] = ry
        work[i, m + 1, 1] = rz
        forces[i, 0] = mu  # kept until the EE accelerations are known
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
        ry = work[i, m + 1, 0]
        rz = work[i, m + 1, 1]
        q0ddy = ay_ee - alpha * rz - w * w * ry
        q0ddz = az_ee + alpha * ry - w * w * rz
        base = 6 + ks + 2 * m * i
        for k in range(m):
            out[base + 2 * k] = 2.0 * (work[i, k, 0] - b[k] * q0ddy)
            out[base + 2 * k + 1] = 2.0 * (work[i, k, 1] - b[k] * q0ddz)
        mu = forces[i, 0]
        forces[i, 0] = mu * q0ddy + work[i, m, 0]
        forces[i, 1] = mu * q0ddz + work[i, m, 1]
    return OK


@njit(cache=True)
def massive_advance(y, u, kind, h, steps, params, info):
    """Classical RK4 over ``steps`` steps of h [s] with the input u held. Returns (y, status);
    info[0] is the cable and info[1] the step at which a non-OK status occurred."""
    n = params[0].shape[0]
    m = params[10].shape[0]
    y = y.copy()
    k1 = np.empty_like(y)
    k2 = np.empty_like(y)
    k3 = np.empty_like(y)
    k4 = np.empty_like(y)
    tmp = np.empty_like(y)
    forces = np.empty((n, 2))
    lowest = np.empty(n)
    slack = np.empty(n, dtype=np.bool_)
    work = np.empty((n, m + 2, 2))
    for step in range(steps):
        info[1] = step
        for stage in range(4):
            if stage == 0:
                tmp[:] = y
                dest = k1
            elif stage == 1:
                tmp[:] = y + 0.5 * h * k1
                dest = k2
            elif stage == 2:
                tmp[:] = y + 0.5 * h * k2
                dest = k3
            else:
                tmp[:] = y + h * k3
                dest = k4
            status = massive_rhs(tmp, u, kind, params, dest, forces, lowest, slack, work, info)
            if status != OK:
                return y, status
        y += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        for j in range(y.shape[0]):
            if not np.isfinite(y[j]):
                info[0] = -1
                return y, NOT_FINITE
    return y, OK
