"""Readable NumPy right-hand side of the massive-cable plant: the reference for the kernel.

Written once for every motion pattern (planar: points (y, z), spatial: (x, y, z)); e_z is the
last axis, up. Per cable i, with p'(σ) = q₀ + Σ_k kπ cos(kπσ) q_k, ν = |p'|/L,
N = EA (ν − 1), n = N p'/|p'|:
  modal:  q̈_k = 2 (A_k − b_k q̈₀),
          A_k = −(kπ/(ρA L)) ∫ n cos(kπσ) dσ − g g_k e_z − (c/ρA)(b_k q̇₀ + q̇_k/2)
  EE:     M(pose) a + b(pose, rate) = w_g − Σ_i (F_i; r_i × F_i)   (Newton–Euler about P)
  paper:       F_i = n_i(1)
  consistent:  F_i = μ_i q̈₀ + G_i,  μ_i = ρA L (1/3 − 2 Σ b_k²),
               G_i = ∫ n dσ + 2 ρA L Σ b_k A_k + ρA L g e_z / 2 + c L (q̇₀/3 + Σ b_k q̇_k)
with q̈₀ the acceleration of the attachment point, a + α × r_i + ω × (ω × r_i) (planar:
p̈ + θ̈ E r_i − θ̇² r_i). The end masses μ_i ride on the EE as point masses at its
attachment points: they add Σ μ_i J_iᵀ J_i to M (J_i the point's velocity Jacobian) and
their velocity terms to b. See docs/model.md for the derivation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .massive_model import CableInput, MassiveModel


@dataclass(frozen=True)
class CableForces:
    """Internal-force integrals of every cable at one state (arrays over cables)."""

    lengths: np.ndarray  # L_i [m]
    tension: np.ndarray  # N at the quadrature points [N], (n, Q)
    integral: np.ndarray  # ∫ n dσ [N], (n, d)
    modal: np.ndarray  # ∫ n cos(kπσ) dσ [N], (n, m, d)
    end: np.ndarray  # n(1) of the truncated series [N], (n, d)


def cable_forces(model: MassiveModel, y: np.ndarray, u: np.ndarray, kind: CableInput):
    """Axial forces of every cable from positions only (no velocities)."""
    pose, _, q, _ = model.split(y)
    b = model.basis
    lengths = model.lengths(pose, u, kind)
    excess = model.excess(pose, u, kind)
    q0 = model.chords(pose)
    # p'(σ_q) − q₀ for every cable: (n, Q, d)
    bend = np.einsum("k,kq,nkc->nqc", b.k_pi, b.cos_table, q)
    tension, n_vec = axial_force(model, q0, bend, lengths, excess)
    integral = np.einsum("q,nqc->nc", b.weights, n_vec)
    modal = np.einsum("q,kq,nqc->nkc", b.weights, b.cos_table, n_vec)
    end_bend = np.einsum("k,k,nkc->nc", b.k_pi, b.end_sign, q)
    _, end = axial_force(model, q0, end_bend[:, None, :], lengths, excess)
    return CableForces(lengths, tension, integral, modal, end[:, 0, :])


def axial_force(model: MassiveModel, q0, bend, lengths, excess):
    """Tension N [N] and force vector n [N] where p' = q₀ + bend, bend (n, Q, d).

    The strain (|p'| − L)/L is formed as [(|p'| − |q₀|) + (|q₀| − L)] / L, with
    |p'| − |q₀| = (2 q₀·d + |d|²)/(|p'| + |q₀|), to avoid cancelling two nearly equal lengths.
    """
    slope = q0[:, None, :] + bend
    stretch = np.linalg.norm(slope, axis=-1)
    chord = np.linalg.norm(q0, axis=-1)[:, None]
    growth = (2 * np.einsum("nc,nqc->nq", q0, bend) + (bend**2).sum(axis=-1)) / (stretch + chord)
    tension = model.cable.EA * (growth + excess[:, None]) / lengths[:, None]
    if model.tension_only:
        tension = np.maximum(tension, 0.0)
    return tension, tension[..., None] * slope / stretch[..., None]


def rhs_reference(model: MassiveModel, y: np.ndarray, u: np.ndarray, kind: CableInput):
    """ẏ of the massive plant for input u [N or m] of the given kind."""
    return accelerations(model, y, u, kind)[0]


def up(model: MassiveModel) -> np.ndarray:
    """e_z (d,): the unit vector up, the last axis of the robot's points."""
    e_z = np.zeros(model.dimension)
    e_z[-1] = 1.0
    return e_z


def points_mass_matrix(pattern, r: np.ndarray, masses: np.ndarray) -> np.ndarray:
    """Σ μ_i J_iᵀ J_i (DOF, DOF) [kg, kg·m, kg·m²]: the mass matrix of point masses μ_i [kg]
    carried at r_i (n, d) [m] from the pose's point, J_i the Jacobian of the point's
    velocity."""
    jacobians = np.stack([pattern.point_velocities(r, e) for e in np.eye(pattern.DOF)], axis=-1)
    return np.einsum("n,nda,ndb->ab", masses, jacobians, jacobians)


def modal_accelerations(model: MassiveModel, forces: CableForces, q0dot, qdot) -> np.ndarray:
    """A_k (n, m, d) [m/s²]: the modal accelerations q̈_k = 2 A_k of cables whose EE ends do
    not accelerate, for their forces, end velocities q̇₀ (n, d) and modal rates (n, m, d)."""
    b, cab = model.basis, model.cable
    return (
        -(b.k_pi[None, :, None] / (cab.rhoA * forces.lengths[:, None, None])) * forces.modal
        - model.gravity * b.g[None, :, None] * up(model)
        - (cab.damping / cab.rhoA) * (b.b[None, :, None] * q0dot[:, None, :] + qdot / 2)
    )


def accelerations(model: MassiveModel, y: np.ndarray, u: np.ndarray, kind: CableInput):
    """(ẏ, F) with F (n, d) the force on the cable end, so that the EE feels −F_i [N]."""
    pose, rate, _, qdot = model.split(y)
    b, cab, g = model.basis, model.cable, model.gravity
    robot = model.robot
    pattern, body = robot.pattern, robot.body
    forces = cable_forces(model, y, u, kind)
    L = forces.lengths
    r = robot.attachment_vectors(pose)
    q0dot = pattern.point_velocities(r, rate)
    e_z = up(model)
    A = modal_accelerations(model, forces, q0dot, qdot)
    if model.consistent:
        mu = cab.rhoA * L * b.end_mass_fraction
        G = (
            forces.integral
            + 2 * cab.rhoA * L[:, None] * np.einsum("k,nkc->nc", b.b, A)
            + cab.rhoA * L[:, None] * g * e_z / 2
            + cab.damping * L[:, None] * (q0dot / 3 + np.einsum("k,nkc->nc", b.b, qdot))
        )
    else:
        mu = np.zeros(model.n)
        G = forces.end

    # (M + Σ μ JᵀJ) a = w_g − b − Σ (G_i + μ_i c_i; r_i × (G_i + μ_i c_i)), with c_i the
    # attachment points' acceleration at a = 0 (their velocity terms)
    turning = pattern.point_accelerations(r, rate, np.zeros(pattern.DOF))
    matrix = pattern.mass_matrix(body, pose) + points_mass_matrix(pattern, r, mu)
    total = (
        pattern.gravity_wrench(body, pose, g)
        - pattern.bias_wrench(body, pose, rate)
        - pattern.force_wrenches(r, G + mu[:, None] * turning).sum(axis=1)
    )
    acc = np.linalg.solve(matrix, total)
    q0ddot = pattern.point_accelerations(r, rate, acc)
    qddot = 2 * (A - b.b[None, :, None] * q0ddot[:, None, :])
    F = mu[:, None] * q0ddot + G
    return model.join(pattern.pose_derivative(pose, rate), acc, qdot, qddot), F


def energy(model: MassiveModel, y: np.ndarray, lengths: np.ndarray) -> dict[str, float]:
    """Kinetic, elastic and gravitational energy [J] with held unstretched lengths.

    Gravity is measured from the lowest anchor. The elastic energy uses the model's quadrature,
    so it is the exact potential of the discrete model's internal forces.
    """
    pose, rate, q, qdot = model.split(y)
    b, cab, robot, g = model.basis, model.cable, model.robot, model.gravity
    pattern, top = robot.pattern, model.dimension - 1
    r = robot.attachment_vectors(pose)
    q0 = model.chords(pose)
    q0dot = pattern.point_velocities(r, rate)
    rho_l = cab.rhoA * lengths
    cable_kinetic = (
        0.5
        * rho_l
        * (
            (q0dot**2).sum(axis=1) / 3
            + 2 * np.einsum("k,nc,nkc->n", b.b, q0dot, qdot)
            + (qdot**2).sum(axis=(1, 2)) / 2
        )
    )
    kinetic = 0.5 * rate @ pattern.mass_matrix(robot.body, pose) @ rate
    slope = q0[:, None, :] + np.einsum("k,kq,nkc->nqc", b.k_pi, b.cos_table, q)
    strain = np.linalg.norm(slope, axis=-1) / lengths[:, None] - 1.0
    if model.tension_only:
        strain = np.maximum(strain, 0.0)
    elastic = 0.5 * cab.EA * lengths * (b.weights * strain**2).sum(axis=1)
    base = robot.anchors[:, top].min()
    mean_height = robot.anchors[:, top] + q0[:, top] / 2 + q[:, :, top] @ b.g
    centre = pose[top] + (pattern.rotation(pose) @ robot.com)[top]  # the EE's centre of mass
    gravity = robot.mass * g * (centre - base) + (rho_l * g * (mean_height - base)).sum()
    return {
        "kinetic": float(kinetic + cable_kinetic.sum()),
        "elastic": float(elastic.sum()),
        "gravity": float(gravity),
    }


def chord_axes(chords: np.ndarray) -> np.ndarray:
    """(n, d, d) [-]: for each chord c (n, d) the unit t̂ = c/|c| and normals completing it to an
    orthonormal frame (rows). In the plane the normal is E t̂; in space any two do (both
    transverse directions oscillate alike): e_i × t̂ normalised and t̂ × that, e_i the axis
    least aligned with t̂."""
    along = chords / np.linalg.norm(chords, axis=1)[:, None]
    if along.shape[1] == 2:
        return np.stack([along, np.stack([-along[:, 1], along[:, 0]], axis=1)], axis=1)
    helper = np.eye(3)[np.argmin(np.abs(along), axis=1)]
    first = np.cross(helper, along)
    first /= np.linalg.norm(first, axis=1)[:, None]
    return np.stack([along, first, np.cross(along, first)], axis=1)


def modal_oscillators(model: MassiveModel, y: np.ndarray, u: np.ndarray, kind: CableInput):
    """The stiff linear part Λ of the plant, frozen at state y.

    Returns (axes, omega): axes (n, d, d) holds for each cable the chord direction t̂ and its
    normals (``chord_axes``); omega (n, m, d) the frequencies [rad/s] of the modes along
    them: axial
    kπ √(EA/ρA) / L and transverse kπ √(N / (ρA L l)), with L the unstretched length, l the
    chord and N = EA (l − L)/L the tension of the straight cable (0 when slack)."""
    pose = model.split(y)[0]
    chords = model.chords(pose)
    chord = np.linalg.norm(chords, axis=1)
    axes = chord_axes(chords)
    lengths = model.lengths(pose, u, kind)
    tension = np.maximum(model.cable.EA * model.excess(pose, u, kind) / lengths, 0.0)
    k_pi = model.basis.k_pi[None, :]
    axial = k_pi * np.sqrt(model.cable.EA / model.cable.rhoA) / lengths[:, None]
    transverse = k_pi * np.sqrt(tension / (model.cable.rhoA * lengths * chord))[:, None]
    return axes, np.stack([axial] + [transverse] * (model.dimension - 1), axis=-1)


def _components(model: MassiveModel, axes, y):
    _, _, q, qdot = model.split(y)
    return q, qdot, np.einsum("ndc,nkc->nkd", axes, q), np.einsum("ndc,nkc->nkd", axes, qdot)


def modal_linear(model: MassiveModel, axes, omega, y: np.ndarray) -> np.ndarray:
    """Λ y: q̇ for the modal positions, −ω² (component) along each axis for the velocities
    (zero for the EE's pose and rate)."""
    out = np.zeros_like(y)
    _, _, dq, dqdot = model.split(out)
    q, qdot, position, _ = _components(model, axes, y)
    dq += qdot
    dqdot -= np.einsum("nkd,ndc->nkc", omega**2 * position, axes)
    return out


def modal_propagate(model: MassiveModel, axes, omega, y: np.ndarray, tau: float):
    """e^{Λτ} y: each modal pair (component, rate) along t̂ and n̂ turned by ωτ."""
    out = np.array(y, dtype=float)
    q, qdot, position, rate = _components(model, axes, out)
    c = np.cos(omega * tau)
    sinc = np.where(omega > 0, np.sin(omega * tau) / np.where(omega > 0, omega, 1), tau)
    new_position = c * position + sinc * rate
    new_rate = -(omega**2) * sinc * position + c * rate
    q += np.einsum("nkd,ndc->nkc", new_position - position, axes)
    qdot += np.einsum("nkd,ndc->nkc", new_rate - rate, axes)
    return out


def etd_coefficients(omega: np.ndarray, h: float):
    """Cox & Matthews' ETDRK4 scalars of z = iωh (Kassam & Trefethen's form, h included):
    (E, E½, Q, f1, f2, f3), each complex with the shape of omega."""
    z = 1j * omega * h
    e, e2 = np.exp(z), np.exp(z / 2)
    small = np.abs(z) < 0.015
    zs = np.where(small, 1.0, z)
    q = np.where(small, h / 2 * (1 + z / 4 + z**2 / 24 + z**3 / 192), h * (e2 - 1) / zs)
    f1 = np.where(
        small,
        h * (1 / 6 + z / 6 + 3 * z**2 / 40 + z**3 / 45),
        h * (-4 - zs + e * (4 - 3 * zs + zs**2)) / zs**3,
    )
    f2 = np.where(
        small, h * (1 / 6 + z / 12 + z**2 / 40 + z**3 / 180), h * (2 + zs + e * (zs - 2)) / zs**3
    )
    f3 = np.where(
        small,
        h * (1 / 6 - z**2 / 120 - z**3 / 360),
        h * (-4 - 3 * zs - zs**2 + e * (4 - zs)) / zs**3,
    )
    return e, e2, q, f1, f2, f3


def etd_step(model: MassiveModel, y: np.ndarray, u: np.ndarray, kind: CableInput, h: float):
    """One ETDRK4 step of h [s]: the modal oscillators frozen at y exactly, the rest (the
    end-effector, coupling, sag, nonlinearity, damping, gravity) to fourth order; a spatial
    pose's quaternion is normalised after the step."""
    axes, omega = modal_oscillators(model, y, u, kind)
    pattern = model.robot.pattern
    rigid = pattern.POSE_SIZE + pattern.DOF
    coefficients = etd_coefficients(omega, h)
    # Im f/ω at ω = 0 (a slack cable's transverse modes) is its limit, f'(0) h: taken at
    # z = 1e-6 i, where the series branch gives it to 1e-12
    tiny = 1e-6 / h
    slopes = [c.imag / tiny for c in etd_coefficients(np.array(tiny), h)]
    e, e2, q, f1, f2, f3 = (
        (c.real, np.where(omega > 0, c.imag / np.where(omega > 0, omega, 1.0), slope))
        for c, slope in zip(coefficients, slopes, strict=True)
    )

    def remainder(state):
        return rhs_reference(model, state, u, kind) - modal_linear(model, axes, omega, state)

    def op(coef, limit, vector):
        """f(A) on the modal pairs (f(A) = Re f I + Im f/ω A; coef = (Re f, Im f/ω)); the EE,
        where Λ = 0, gets the limit of f at z = 0."""
        out = np.array(vector, dtype=float)
        q_, qdot_, position, rate = _components(model, axes, out)
        alpha, beta = coef
        new_position = alpha * position + beta * rate
        new_rate = alpha * rate - beta * omega**2 * position
        q_ += np.einsum("nkd,ndc->nkc", new_position - position, axes)
        qdot_ += np.einsum("nkd,ndc->nkc", new_rate - rate, axes)
        out[:rigid] = limit * vector[:rigid]
        return out

    n_n = remainder(y)
    a = op(e2, 1.0, y) + op(q, h / 2, n_n)
    n_a = remainder(a)
    b = op(e2, 1.0, y) + op(q, h / 2, n_a)
    n_b = remainder(b)
    c = op(e2, 1.0, a) + op(q, h / 2, 2 * n_b - n_n)
    n_c = remainder(c)
    out = op(e, 1.0, y) + op(f1, h / 6, n_n) + 2 * op(f2, h / 6, n_a + n_b) + op(f3, h / 6, n_c)
    out[: pattern.POSE_SIZE] = pattern.normalised(out[: pattern.POSE_SIZE])
    return out


def end_force_parts(model: MassiveModel, y: np.ndarray):
    """The consistent force on each cable's end apart from its end mass, as a function of the
    unstretched length: G_i(L) = P_i / L + Q_i + R_i L at the positions and velocities of y
    (the cables taut). With n = EA p'/L − EA t̂ (t̂ = p'/|p'|) and the modal equations,

        P_i = EA [∫ p' dσ − 2 Σ_k b_k kπ ∫ p' cos(kπσ) dσ]
        Q_i = −EA [∫ t̂ dσ − 2 Σ_k b_k kπ ∫ t̂ cos(kπσ) dσ]
        R_i = ρA g e_z (1/2 − 2 Σ_k b_k g_k) + c (q̇₀/3 + Σ b_k q̇_k) − 2c (Σ b_k² q̇₀ + Σ b_k q̇_k/2)

    and F_i = μ_i q̈₀ + G_i with μ_i = ρA L (1/3 − 2 Σ b_k²). Returns (P, Q, R), each (n, d)."""
    pose, rate, q, qdot = model.split(y)
    b, cab, g = model.basis, model.cable, model.gravity
    q0 = model.chords(pose)
    r = model.robot.attachment_vectors(pose)
    q0dot = model.robot.pattern.point_velocities(r, rate)
    slope = q0[:, None, :] + np.einsum("k,kq,nkc->nqc", b.k_pi, b.cos_table, q)
    unit = slope / np.linalg.norm(slope, axis=-1)[..., None]
    weighted_cos = b.weights[None, :] * b.cos_table
    coupling = 2 * b.b * b.k_pi

    def project(field):
        return np.einsum("q,nqc->nc", b.weights, field) - np.einsum(
            "k,kq,nqc->nc", coupling, weighted_cos, field
        )

    P = cab.EA * project(slope)
    Q = -cab.EA * project(unit)
    weight = cab.rhoA * g * (0.5 - 2 * np.sum(b.b * b.g))
    R = np.zeros_like(q0)
    R[:, -1] = weight
    modal_rate = np.einsum("k,nkc->nc", b.b, qdot)
    R += cab.damping * (q0dot / 3 + modal_rate) - 2 * cab.damping * (
        np.sum(b.b**2) * q0dot + modal_rate / 2
    )
    return P, Q, R
