"""Readable NumPy right-hand side of the massive-cable plant: the reference for the kernel.

Per cable i, with p'(σ) = q₀ + Σ_k kπ cos(kπσ) q_k, ν = |p'|/L, N = EA (ν − 1), n = N p'/|p'|:
  modal:  q̈_k = 2 (A_k − b_k q̈₀),
          A_k = −(kπ/(ρA L)) ∫ n cos(kπσ) dσ − g g_k e_z − (c/ρA)(b_k q̇₀ + q̇_k/2)
  EE:     M p̈ = −Σ F_i − M g e_z,  J θ̈ = −Σ r_i × F_i
  paper:       F_i = n_i(1)
  consistent:  F_i = μ_i q̈₀ + G_i,  μ_i = ρA L (1/3 − 2 Σ b_k²),
               G_i = ∫ n dσ + 2 ρA L Σ b_k A_k + ρA L g e_z / 2 + c L (q̇₀/3 + Σ b_k q̇_k)
with q̈₀ = p̈ + θ̈ E r_i − θ̇² r_i. See docs/model.md for the derivation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..robot import cross2, perp
from .massive_model import CableInput, MassiveModel


@dataclass(frozen=True)
class CableForces:
    """Internal-force integrals of every cable at one state (arrays over cables)."""

    lengths: np.ndarray  # L_i [m]
    tension: np.ndarray  # N at the quadrature points [N], (n, Q)
    integral: np.ndarray  # ∫ n dσ [N], (n, 2)
    modal: np.ndarray  # ∫ n cos(kπσ) dσ [N], (n, m, 2)
    end: np.ndarray  # n(1) of the truncated series [N], (n, 2)


def cable_forces(model: MassiveModel, y: np.ndarray, u: np.ndarray, kind: CableInput):
    """Axial forces of every cable from positions only (no velocities)."""
    pose, _, q, _ = model.split(y)
    b = model.basis
    lengths = model.lengths(pose, u, kind)
    excess = model.excess(pose, u, kind)
    q0 = model.chords(pose)
    # p'(σ_q) − q₀ for every cable: (n, Q, 2)
    bend = np.einsum("k,kq,nkc->nqc", b.k_pi, b.cos_table, q)
    tension, n_vec = axial_force(model, q0, bend, lengths, excess)
    integral = np.einsum("q,nqc->nc", b.weights, n_vec)
    modal = np.einsum("q,kq,nqc->nkc", b.weights, b.cos_table, n_vec)
    end_bend = np.einsum("k,k,nkc->nc", b.k_pi, b.end_sign, q)
    _, end = axial_force(model, q0, end_bend[:, None, :], lengths, excess)
    return CableForces(lengths, tension, integral, modal, end[:, 0, :])


def axial_force(model: MassiveModel, q0, bend, lengths, excess):
    """Tension N [N] and force vector n [N] where p' = q₀ + bend, bend (n, Q, 2).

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


def accelerations(model: MassiveModel, y: np.ndarray, u: np.ndarray, kind: CableInput):
    """(ẏ, F) with F (n, 2) the force on the cable end, so that the EE feels −F_i [N]."""
    pose, rate, _, qdot = model.split(y)
    b, cab, g = model.basis, model.cable, model.gravity
    robot = model.robot
    forces = cable_forces(model, y, u, kind)
    L = forces.lengths
    r = robot.attachment_vectors(pose)
    q0dot = rate[:2] + rate[2] * perp(r)
    e_z = np.array([0.0, 1.0])

    A = (
        -(b.k_pi[None, :, None] / (cab.rhoA * L[:, None, None])) * forces.modal
        - g * b.g[None, :, None] * e_z
        - (cab.damping / cab.rhoA) * (b.b[None, :, None] * q0dot[:, None, :] + qdot / 2)
    )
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

    # (M + Σμ) p̈ + (Σ μ E r) θ̈ = −M g e_z − Σ G + θ̇² Σ μ r
    # (Σ μ E r)·p̈ + (J + Σ μ |r|²) θ̈ = −Σ r × G
    er = perp(r)
    matrix = np.zeros((3, 3))
    matrix[:2, :2] = (robot.mass + mu.sum()) * np.eye(2)
    matrix[:2, 2] = matrix[2, :2] = (mu[:, None] * er).sum(axis=0)
    matrix[2, 2] = robot.inertia + (mu * (r**2).sum(axis=1)).sum()
    rhs = np.concatenate(
        [
            -robot.mass * g * e_z - G.sum(axis=0) + rate[2] ** 2 * (mu[:, None] * r).sum(axis=0),
            [-cross2(r, G).sum()],
        ]
    )
    acc = np.linalg.solve(matrix, rhs)
    q0ddot = acc[:2] + acc[2] * er - rate[2] ** 2 * r
    qddot = 2 * (A - b.b[None, :, None] * q0ddot[:, None, :])
    F = mu[:, None] * q0ddot + G
    return model.join(rate, acc, qdot, qddot), F


def energy(model: MassiveModel, y: np.ndarray, lengths: np.ndarray) -> dict[str, float]:
    """Kinetic, elastic and gravitational energy [J] with held unstretched lengths.

    Gravity is measured from the lowest anchor. The elastic energy uses the model's quadrature,
    so it is the exact potential of the discrete model's internal forces.
    """
    pose, rate, q, qdot = model.split(y)
    b, cab, robot, g = model.basis, model.cable, model.robot, model.gravity
    r = robot.attachment_vectors(pose)
    q0 = model.chords(pose)
    q0dot = rate[:2] + rate[2] * perp(r)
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
    kinetic = 0.5 * robot.mass * rate[:2] @ rate[:2] + 0.5 * robot.inertia * rate[2] ** 2
    slope = q0[:, None, :] + np.einsum("k,kq,nkc->nqc", b.k_pi, b.cos_table, q)
    strain = np.linalg.norm(slope, axis=-1) / lengths[:, None] - 1.0
    if model.tension_only:
        strain = np.maximum(strain, 0.0)
    elastic = 0.5 * cab.EA * lengths * (b.weights * strain**2).sum(axis=1)
    base = robot.anchors[:, 1].min()
    mean_height = robot.anchors[:, 1] + q0[:, 1] / 2 + q[:, :, 1] @ b.g
    gravity = robot.mass * g * (pose[1] - base) + (rho_l * g * (mean_height - base)).sum()
    return {
        "kinetic": float(kinetic + cable_kinetic.sum()),
        "elastic": float(elastic.sum()),
        "gravity": float(gravity),
    }
