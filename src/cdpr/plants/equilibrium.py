"""Static initialisation of the massive-cable plant (zero velocities and accelerations).

Per cable, the modal statics A_k(q) = 0 and the end-tension condition |F| = τ are solved
together for the modes q and the unstretched length L by Newton's method with the analytic
derivatives of the compiled statics kernel, from a taut-string start, in the vertical plane
through the cable's chord (in space; in the plane, the plane itself). The n − DOF free tensions
are chosen as close as possible to the force distribution of the static wrench:
τ = τ* + W_eff⁺ (w − W_eff τ*), with W_eff built from the actual end-force directions,
iterated until the directions stop changing. (Irvine's catenary is not used here: it is the
independent reference the tests compare with.)
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, fields

import numpy as np

from ..distribution import improved_closed_form
from ..geometry import in_space
from .massive_model import CableInput, MassiveModel

MEMO_SIZE = 32
"""Static equilibria remembered by ``memoised_equilibrium`` (a sweep over gains starts every
point from the same one) [-]."""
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

    unstretched_lengths [m] (n,); end_forces [N] (n, d): force of each cable on the EE;
    tensions [N] (n,): their magnitudes; modes [m] (n, m, d); shapes [m] (n, points, d) in the
    fixed frame (d the pattern's point coordinates); residual [SI]: largest acceleration of
    the state (m/s², rad/s²).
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


def compiled_statics(model: MassiveModel, q0: np.ndarray, q: np.ndarray, length: float):
    """The compiled statics of one cable: (A (2m,), dA/dq, dA/dL, F (2,), dF/d(q, L))."""
    from ..kernels.statics import cable_statics as kernel

    size = 2 * model.m
    out = (
        np.empty(size),
        np.empty((size, size)),
        np.empty(size),
        np.empty(2),
        np.empty((2, size + 1)),
    )
    kernel(  # writable copies: one signature whatever the caller holds (read-only too)
        np.array(q0, dtype=float),
        np.array(q, dtype=float, order="C"),
        float(length),
        model.params,
        *out,
    )
    return out


def round_off(model: MassiveModel, length: float) -> float:
    """The modal residual [m/s²] that round-off in the axial force alone leaves: ε EA times
    the largest modal factor kπ/(ρA L). Stiff, light cables put it far above the default
    cables' (≈ 1e-9 m/s² in the paper's cases)."""
    cab = model.cable
    return np.finfo(float).eps * cab.EA * model.basis.k_pi[-1] / (cab.rhoA * length)


def _newton(evaluate, x, stop, what, floor=0.0):
    """Newton's method with step halving: evaluate(x) -> (residual, jacobian, error).

    Stops at error ≤ stop, or when near round-off (error ≤ max(1e6 stop, floor), floor the
    round-off level of the residual) a full step no longer halves the error."""
    from ..kernels import statics

    stalled = max(1e6 * stop, floor)
    residual, jacobian, error = evaluate(x)
    for _ in range(statics.NEWTON_STEPS):
        if error <= stop:
            return x
        try:
            step = np.linalg.solve(jacobian, residual)
        except np.linalg.LinAlgError:
            raise _newton_failure(statics.SINGULAR, what, error) from None
        if not np.all(np.isfinite(step)):
            raise _newton_failure(statics.DIVERGED, what, error)
        trial = x - step
        t_residual, t_jacobian, t_error = evaluate(trial)
        if t_error > 0.5 * error:
            if error <= stalled:  # stalled at round-off
                return trial if t_error < error else x
            factor = 0.5
            while t_error >= error and factor > 1e-3:
                trial = x - factor * step
                t_residual, t_jacobian, t_error = evaluate(trial)
                factor /= 2
        x, residual, jacobian, error = trial, t_residual, t_jacobian, t_error
    raise _newton_failure(statics.UNCONVERGED, what, error)


def _newton_failure(status: int, what: str, error: float) -> EquilibriumError:
    """The error of a Newton solve of the statics that failed with ``status``
    (``cdpr.kernels.statics``), ``error`` its last max |residual|."""
    from ..kernels import statics

    if status == statics.SINGULAR:
        return EquilibriumError(
            f"{what} has no static shape the solver can reach (singular stiffness: the "
            f"cable is slack, e.g. too heavy for its tension; residual {error:.3g})"
        )
    if status == statics.DIVERGED:
        return EquilibriumError(f"{what}: the static solver diverged")
    return EquilibriumError(f"{what} did not converge (residual {error:.3g})")


def _statics_result(model, q0, q, length) -> CableStatics:
    residual, jacobian, _, force, _ = compiled_statics(model, q0, q, length)
    return CableStatics(residual.reshape(model.m, 2), jacobian, force)


def solve_cable(model: MassiveModel, q0: np.ndarray, length: float, q: np.ndarray):
    """Modes of a cable at rest with both ends fixed and length L [m]; returns (q, statics)."""

    def evaluate(x):
        residual, jacobian, _, _, _ = compiled_statics(model, q0, x.reshape(-1, 2), length)
        return residual, jacobian, np.abs(residual).max()

    x = _newton(
        evaluate,
        np.array(q, dtype=float).ravel(),
        NEWTON_TOLERANCE,
        "cable statics",
        round_off(model, length),
    )
    q = x.reshape(-1, 2)
    return q, _statics_result(model, q0, q, length)


def taut_string_guess(model: MassiveModel, q0: np.ndarray, tension: float):
    """Start for the cable statics: a straight elastic cable, L = l/(1 + T/EA), sagging like a
    taut string under the weight component across the chord, u = w⊥ l² σ(1 − σ)/(2T), whose
    sine coefficients are 2 w⊥ l² (1 − (−1)^k) / (T (kπ)³). Returns (L [m], q (m, 2) [m])."""
    chord = float(np.linalg.norm(q0))
    along = np.asarray(q0, dtype=float) / chord
    across = np.array([0.0, -1.0]) + along[1] * along  # gravity direction minus its axial part
    weight = model.cable.rhoA * model.gravity * np.linalg.norm(across)
    k_pi = model.basis.k_pi
    amplitude = 2 * weight * chord**2 * (1 - model.basis.end_sign) / (tension * k_pi**3)
    direction = across / max(np.linalg.norm(across), 1e-300)
    return chord / (1 + tension / model.cable.EA), np.outer(amplitude, direction)


def cable_for_tension(model: MassiveModel, q0: np.ndarray, tension: float, q=None, length=None):
    """Unstretched length and modes of a cable at rest whose end force has magnitude ``tension``.

    Newton's method on (q, L) for A_k = 0 and |F| = tension, from ``taut_string_guess``.
    Returns (L, q, statics).
    """
    cab = model.cable
    if length is None or q is None:
        length, q = taut_string_guess(model, q0, tension)
    size = 2 * model.m
    # the tension equation is weighed so that 1 N counts like the modal acceleration of 1 N
    weight = model.basis.k_pi[0] / (cab.rhoA * length)

    def evaluate(x):
        residual, jacobian, d_length, force, d_force = compiled_statics(
            model, q0, x[:size].reshape(-1, 2), x[size]
        )
        magnitude = np.linalg.norm(force)
        direction = force / magnitude
        full = np.empty((size + 1, size + 1))
        full[:size, :size], full[:size, size] = jacobian, d_length
        full[size] = weight * (direction @ d_force)
        r = np.append(residual, weight * (magnitude - tension))
        return r, full, np.abs(r).max()

    x = _newton(
        evaluate,
        np.append(np.asarray(q, dtype=float).ravel(), length),
        NEWTON_TOLERANCE,
        f"the cable at {tension:.6g} N",
        round_off(model, length),
    )
    q, length = x[:size].reshape(-1, 2), float(x[size])
    return length, q, _statics_result(model, q0, q, length)


@dataclass(frozen=True)
class CableResponse:
    """A cable at rest between fixed ends whose end force has magnitude ``tension`` [N], and
    how it changes with that tension.

    length [m], modes [m] (m, 2): its unstretched length and shape. end_force [N] (2,): the
    force F on the cable at the EE end (the EE feels −F); d_end_force [N/N] (2,): dF/dτ.
    anchor_tension [N]: |F − ρA L g e_z|, the tension at the anchor (the winch) by the
    cable's balance of forces (exact for the consistent end force); d_anchor_tension [-]."""

    length: float
    modes: np.ndarray
    end_force: np.ndarray
    d_end_force: np.ndarray
    anchor_tension: float
    d_anchor_tension: float


def compiled_cable_response(
    model: MassiveModel, q0: np.ndarray, tension: float, q=None, length=None
) -> CableResponse:
    """``cable_response`` by the compiled kernel (``cdpr.kernels.statics.cable_response``,
    the same Newton's method step for step): what the equilibria and the maps use."""
    from ..kernels.statics import SOLVED
    from ..kernels.statics import cable_response as kernel

    if length is None or q is None:
        length, q = taut_string_guess(model, q0, tension)
    x = np.append(np.asarray(q, dtype=float).ravel(), float(length))
    status, _, error, *solved = _solve_for_tension(
        kernel, np.array(q0, dtype=float), float(tension), x, model.params
    )
    if status != SOLVED:
        raise _newton_failure(status, f"the cable at {tension:.6g} N", error)
    fy, fz, dfy, dfz, anchor, d_anchor = solved
    return CableResponse(
        float(x[-1]), x[:-1].reshape(-1, 2), np.array([fy, fz]), np.array([dfy, dfz]),
        anchor, d_anchor,
    )  # fmt: skip


def _solve_for_tension(kernel, q0, tension, x, params):
    """One compiled solve (a seam where the tests count its statics evaluations)."""
    return kernel(q0, tension, x, params, NEWTON_TOLERANCE)


def cable_response(model: MassiveModel, q0: np.ndarray, tension: float, q=None, length=None):
    """``CableResponse`` of the cable with end vector q₀ [m] at end tension ``tension`` [N]
    (warm start from modes q and length L when given). The derivatives are those of the
    solved statics, dx/dτ = −J⁻¹ ∂r/∂τ with the Newton system r(q, L, τ) of
    ``cable_for_tension``. The readable face of ``compiled_cable_response``."""
    length, q, _ = cable_for_tension(model, q0, tension, q, length)
    size = 2 * model.m
    _, jacobian, d_length, force, d_force = compiled_statics(model, q0, q, length)
    magnitude = np.linalg.norm(force)
    full = np.zeros((size + 1, size + 1))
    full[:size, :size], full[:size, size] = jacobian, d_length
    full[size] = (force / magnitude) @ d_force
    try:
        dx = np.linalg.solve(full, np.eye(size + 1)[size])  # the tension row: d|F|/dτ = 1
    except np.linalg.LinAlgError:
        from ..kernels.statics import SINGULAR

        raise _newton_failure(SINGULAR, f"the cable at {tension:.6g} N", 0.0) from None
    d_force_dt = d_force @ dx
    weight = model.cable.rhoA * model.gravity
    anchor = force - np.array([0.0, weight * length])
    d_anchor = d_force_dt - np.array([0.0, weight * dx[size]])
    anchor_tension = float(np.linalg.norm(anchor))
    return CableResponse(
        length,
        q,
        force,
        d_force_dt,
        anchor_tension,
        float(anchor @ d_anchor) / anchor_tension,
    )


def static_equilibrium(
    model: MassiveModel,
    pose: np.ndarray,
    f_min: float,
    f_max: float,
    shape_points: int = 21,
    near: np.ndarray | None = None,
) -> Equilibrium:
    """Equilibrium at ``pose`` (the robot's pattern's) with end tensions nearest the static
    ICF forces (or nearest the tensions ``near`` [N], when given). Each cable is solved in the
    vertical plane through its chord (``cable_planes``: in the plane, the plane itself), where
    a cable at rest lies, and turned into the fixed frame."""
    robot = model.robot
    pattern = robot.pattern
    pose = np.asarray(pose, dtype=float)
    wrench = -pattern.gravity_wrench(robot.body, pose, model.gravity)  # the cables carry it
    if near is None:
        target = improved_closed_form(robot.structure_matrix(pose), wrench, f_min, f_max)
        if not target.feasible:
            raise EquilibriumError(
                f"the static wrench at pose {np.round(pose, 4)} is infeasible within "
                f"[{f_min:g}, {f_max:g}] N; no initial equilibrium"
            )
        near = target.forces
    near = np.asarray(near, dtype=float)
    q0 = model.chords(pose)
    in_plane, axes = pattern.cable_planes(q0)
    r = robot.attachment_vectors(pose)
    tau = near.copy()
    lengths = np.zeros(model.n)
    modes = np.zeros((model.n, model.m, 2))  # in each cable's plane
    ends = np.zeros((model.n, 2))
    warm = [None] * model.n
    for _ in range(100):
        for i in range(model.n):
            prior = warm[i]
            cable = compiled_cable_response(
                model, in_plane[i], tau[i], *(prior if prior else (None, None))
            )
            lengths[i], modes[i] = cable.length, cable.modes
            warm[i] = (modes[i].copy(), lengths[i])
            ends[i] = cable.end_force
        direction = -in_space(axes, ends)  # force on the EE
        W = pattern.force_wrenches(r, direction / np.linalg.norm(direction, axis=1)[:, None])
        try:
            new = near + W.T @ np.linalg.solve(W @ W.T, wrench - W @ near)
        except np.linalg.LinAlgError:
            raise EquilibriumError(
                f"the structure matrix of the sagging cables at pose {np.round(pose, 4)} is "
                "singular: no static equilibrium"
            ) from None
        if np.any(new <= 0):
            raise EquilibriumError(
                "no static equilibrium with every cable in tension: the sagging cables' end "
                f"forces need tensions {np.array2string(new, precision=1)} N"
            )
        change = np.abs(new - tau).max()
        tau = new
        if change <= 1e-12 * f_max:
            break
    else:
        raise EquilibriumError("the end-force directions did not settle")
    for i in range(model.n):
        cable = compiled_cable_response(model, in_plane[i], tau[i], modes[i], lengths[i])
        lengths[i], modes[i] = cable.length, cable.modes
    modes = np.einsum("nki,nid->nkd", modes, axes)
    rate = np.zeros(pattern.DOF)
    state = model.join(pose, rate, modes, np.zeros_like(modes))
    out, forces = _accelerations(model, state, lengths)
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
        residual=float(np.abs(out[pattern.POSE_SIZE :]).max()),
        state=state,
    )


def _accelerations(model: MassiveModel, state: np.ndarray, lengths: np.ndarray):
    """(ẏ, F): the state's derivative and the forces on the cables' ends [N] (n, d) for held
    unstretched lengths, by the pattern's compiled kernel."""
    from ..kernels.protocol import new_failure

    out = np.empty_like(state)
    forces = np.empty((model.n, model.dimension))
    lowest, slack = np.empty(model.n), np.empty(model.n, dtype=bool)
    model.compiled_rhs(state, lengths, CableInput.LENGTH, out, forces, lowest, slack,
                       model.rhs_work(), new_failure())  # fmt: skip
    return out, forces


_memo: OrderedDict[bytes, Equilibrium] = OrderedDict()
_memo_lock = threading.Lock()


def memoised_equilibrium(
    model: MassiveModel, pose: np.ndarray, f_min: float, f_max: float, shape_points: int = 21
) -> Equilibrium:
    """``static_equilibrium`` remembered by the exact bytes of everything it depends on (the
    model's kernel parameters, the pose, the limits): the same inputs give the same object,
    whose arrays are read-only. Thread-safe."""
    key = _memo_key(model, pose, f_min, f_max, shape_points)
    with _memo_lock:
        found = _memo.get(key)
        if found is not None:
            _memo.move_to_end(key)
            return found
    eq = static_equilibrium(model, pose, f_min, f_max, shape_points)
    for item in fields(eq):
        value = getattr(eq, item.name)
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    with _memo_lock:
        _memo[key] = eq
        while len(_memo) > MEMO_SIZE:
            _memo.popitem(last=False)
    return eq


def _memo_key(model, pose, f_min, f_max, shape_points) -> bytes:
    parts = [np.asarray(pose, dtype=float), np.array([f_min, f_max, shape_points], float)]
    parts += [np.asarray(value) for value in model.params]
    return b"|".join(f"{p.dtype}{p.shape}".encode() + p.tobytes() for p in parts)
