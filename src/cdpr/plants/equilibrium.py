"""Static initialisation of the massive-cable plant (zero velocities and accelerations).

Per cable, for a given unstretched length L and fixed ends, the modal statics A_k(q) = 0 are
solved by Newton's method with the analytic tangent stiffness. The end tension is set by
choosing L (secant iteration, starting from Irvine's elastic catenary). The n − 3 free
tensions are chosen as close as possible to the force distribution of the static wrench:
τ = τ* + W_eff⁺ (w − W_eff τ*), with W_eff built from the actual end-force directions,
iterated until the directions stop changing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cable import unstretched_length
from ..distribution import improved_closed_form
from ..robot import cross2
from .massive_model import MassiveModel

NEWTON_TOLERANCE = 1e-12
"""Modal residual [m/s²] below which Newton may stop; it also stops once round-off stalls it."""


class EquilibriumError(RuntimeError):
    """No static equilibrium could be found at the requested pose."""


@dataclass(frozen=True)
class CableStatics:
    """One cable at rest: modal residual A_k (m, 2) [m/s²], its Jacobian (2m, 2m) [1/s²],
    the force F on the cable end [N] (the EE feels −F)."""

    residual: np.ndarray
    jacobian: np.ndarray
    end_force: np.ndarray


@dataclass(frozen=True)
class Equilibrium:
    """A static equilibrium of the massive plant at ``pose``.

    unstretched_lengths [m] (n,); end_forces [N] (n, 2): force of each cable on the EE;
    tensions [N] (n,): their magnitudes; modes [m] (n, m, 2); shapes [m] (n, points, 2) in the
    fixed frame; residual [SI]: largest acceleration of the state (m/s², rad/s²).
    """

    pose: np.ndarray
    unstretched_lengths: np.ndarray
    end_forces: np.ndarray
    tensions: np.ndarray
    modes: np.ndarray
    shapes: np.ndarray
    residual: float
    state: np.ndarray


def cable_statics(model: MassiveModel, q0: np.ndarray, q: np.ndarray, length: float):
    """Modal statics of one cable with end vector q0 [m], modes q (m, 2) [m], length L [m]."""
    from .massive_reference import axial_force

    b, cab, g = model.basis, model.cable, model.gravity
    excess = np.array([np.linalg.norm(q0) - length])
    bend = np.einsum("k,kq,kc->qc", b.k_pi, b.cos_table, q)[None]
    tension, force = axial_force(model, q0[None], bend, np.array([length]), excess)
    tension, force = tension[0], force[0]
    slope = q0 + bend[0]  # (Q, 2)
    stretch = np.linalg.norm(slope, axis=1)
    tangent = slope / stretch[:, None]
    taut = tension > 0 if model.tension_only else np.ones_like(tension, dtype=bool)
    modal = np.einsum("q,kq,qc->kc", b.weights, b.cos_table, force)
    scale = b.k_pi / (cab.rhoA * length)
    residual = -scale[:, None] * modal - g * b.g[:, None] * np.array([0.0, 1.0])
    # tangent stiffness dn/dp' = (EA/L) t tᵀ + (N/|p'|)(I − t tᵀ), zero where slack
    outer = tangent[:, :, None] * tangent[:, None, :]
    stiff = (cab.EA / length) * outer + (tension / stretch)[:, None, None] * (np.eye(2) - outer)
    stiff[~taut] = 0.0
    weight = b.weights[None, None, :] * b.cos_table[:, None, :] * b.cos_table[None, :, :]
    block = np.einsum("kjq,qcd->kcjd", weight * b.k_pi[None, :, None], stiff)
    jacobian = -(scale[:, None, None, None] * block).reshape(2 * model.m, 2 * model.m)
    if model.consistent:
        end = np.einsum("q,qc->c", b.weights, force) + np.array([0.0, cab.rhoA * length * g / 2])
    else:
        end_bend = np.einsum("k,k,kc->c", b.k_pi, b.end_sign, q)[None, None]
        end = axial_force(model, q0[None], end_bend, np.array([length]), excess)[1][0, 0]
    return CableStatics(residual, jacobian, end)


def solve_cable(model: MassiveModel, q0: np.ndarray, length: float, q: np.ndarray):
    """Newton iteration for the modes of a cable at rest; returns (q, statics)."""
    q = np.array(q, dtype=float)
    st = cable_statics(model, q0, q, length)
    error = np.abs(st.residual).max()
    for _ in range(60):
        if error <= NEWTON_TOLERANCE:
            return q, st
        trial = q - np.linalg.solve(st.jacobian, st.residual.ravel()).reshape(q.shape)
        trial_st = cable_statics(model, q0, trial, length)
        trial_error = np.abs(trial_st.residual).max()
        if trial_error > 0.5 * error and error < 1e-6:  # stalled at round-off
            return (trial, trial_st) if trial_error < error else (q, st)
        q, st, error = trial, trial_st, trial_error
    raise EquilibriumError(f"cable statics did not converge (modal residual {error:.3g} m/s²)")


def cable_for_tension(model: MassiveModel, q0: np.ndarray, tension: float, q=None, length=None):
    """Unstretched length and modes of a cable at rest whose end force has magnitude ``tension``.

    Starts from Irvine's elastic catenary (exact for the continuum); secant iteration on L.
    Returns (L, q, statics).
    """
    basis, cab = model.basis, model.cable
    if length is None or q is None:
        try:
            cat = unstretched_length(q0, tension, cab.EA, cab.rhoA, model.gravity)
            length = cat.unstretched_length
            q = basis.project(lambda s: cat.positions(s * length) - np.outer(s, q0))
        except ValueError:
            length = float(np.linalg.norm(q0)) / (1 + tension / cab.EA)
            q = np.zeros((model.m, 2))
    q, st = solve_cable(model, q0, length, q)
    f = np.linalg.norm(st.end_force) - tension
    other = length * (1 + 1e-6)
    q2, st2 = solve_cable(model, q0, other, q)
    f2 = np.linalg.norm(st2.end_force) - tension
    for _ in range(60):
        if abs(f2) <= 1e-13 * max(tension, 1.0) or f2 == f:
            return other, q2, st2
        new = other - f2 * (other - length) / (f2 - f)
        length, f, q = other, f2, q2
        other = new
        q2, st2 = solve_cable(model, q0, other, q)
        f2 = np.linalg.norm(st2.end_force) - tension
    raise EquilibriumError(f"no unstretched length gives an end tension of {tension:.6g} N")


def static_equilibrium(
    model: MassiveModel, pose: np.ndarray, f_min: float, f_max: float, shape_points: int = 21
) -> Equilibrium:
    """Equilibrium at ``pose`` [m, m, rad] with end tensions nearest the static ICF forces."""
    from ..kernels.massive import make_work, massive_rhs

    robot = model.robot
    pose = np.asarray(pose, dtype=float)
    wrench = np.array([0.0, robot.mass * model.gravity, 0.0])
    target = improved_closed_form(robot.structure_matrix(pose), wrench, f_min, f_max)
    if not target.feasible:
        raise EquilibriumError(
            f"the static wrench at pose {np.round(pose, 4)} is infeasible within "
            f"[{f_min:g}, {f_max:g}] N; no initial equilibrium"
        )
    q0 = model.chords(pose)
    r = robot.attachment_vectors(pose)
    tau = target.forces.copy()
    lengths = np.zeros(model.n)
    modes = np.zeros((model.n, model.m, 2))
    ends = np.zeros((model.n, 2))
    warm = [None] * model.n
    for _ in range(100):
        for i in range(model.n):
            prior = warm[i]
            lengths[i], modes[i], st = cable_for_tension(
                model, q0[i], tau[i], *(prior if prior else (None, None))
            )
            warm[i] = (modes[i].copy(), lengths[i])
            ends[i] = st.end_force
        direction = -ends / np.linalg.norm(ends, axis=1)[:, None]  # force on the EE, unit
        W = np.vstack([direction.T, cross2(r, direction)])
        new = target.forces + W.T @ np.linalg.solve(W @ W.T, wrench - W @ target.forces)
        change = np.abs(new - tau).max()
        tau = new
        if change <= 1e-12 * f_max:
            break
    else:
        raise EquilibriumError("the end-force directions did not settle")
    for i in range(model.n):
        lengths[i], modes[i], st = cable_for_tension(model, q0[i], tau[i], modes[i], lengths[i])
        ends[i] = st.end_force
    state = model.join(pose, np.zeros(3), modes, np.zeros_like(modes))
    out = np.empty_like(state)
    forces, lowest = np.empty((model.n, 2)), np.empty(model.n)
    slack = np.empty(model.n, dtype=bool)
    work = make_work(model.n, model.m, model.basis.quadrature)
    massive_rhs(
        state,
        lengths,
        2,
        model.kernel_args(),
        out,
        forces,
        lowest,
        slack,
        work,
        np.zeros(2, dtype=np.int64),
    )
    sigma = np.linspace(0.0, 1.0, shape_points)
    shapes = np.array(
        [robot.anchors[i] + model.basis.shape(q0[i], modes[i], sigma) for i in range(model.n)]
    )
    return Equilibrium(
        pose=pose,
        unstretched_lengths=lengths.copy(),
        end_forces=-forces,
        tensions=np.linalg.norm(forces, axis=1),
        modes=modes.copy(),
        shapes=shapes,
        residual=float(np.abs(out[3:]).max()),
        state=state,
    )
