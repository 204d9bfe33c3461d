"""Feasibility with sagging cables: an exact static equilibrium within the tension limits.

With massive cables a pose is feasible when some static equilibrium of the sagging, elastic
cables (the plant's Galerkin statics) holds the EE with every EE-end tension τ_i ≥ f_min and
every winch-end tension t_i ≤ f_max (the winch carries the cable's weight as well). The cable
forces depend on the tensions nonlinearly (the end direction turns as the sag changes), so
the exact tension margin (``feasibility``) is found by Newton's method on the tensions: the
EE-end force of each cable is linearised about the current tensions, F_i(τ') ≈ F_i + F_i'
(τ' − τ), the winch tension likewise, t_i' ≈ t_i + κ_i (τ' − τ), and the exact margin of
the linearised problem gives the next tensions. At the fixed point the statics are exact:
the returned equilibrium balances the wrench to ``residual`` and its margin is
min_i(τ_i − f_min, f_max − t_i) of the solved cables.

Any motion pattern: each cable at rest hangs in the vertical plane through its chord (the
pattern's ``cable_planes``; in the plane, the plane itself), where the plant's planar Galerkin
statics solve it (Irvine's elastic catenary, to the modes' truncation); its forces are turned
back into the fixed frame, and the wrench and its linearisation are the pattern's
(``force_wrenches``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import in_space
from ..plants.equilibrium import EquilibriumError, compiled_cable_response
from ..plants.massive_model import MassiveModel
from .feasibility import tension_margin

ITERATIONS = 8
"""Most linearisations per pose [-] (two or three are the rule)."""
SETTLED = 1e-9
"""Change of the tensions, relative to f_max, below which the iteration has settled [-]."""
MARGIN_SETTLED = 1e-6
"""Change of the margin, relative to f_max, below which the iteration has settled [-]: where
the best tensions are not unique, the iterates can alternate between two of them whose
linearisations differ by ~1e-8 f_max in margin (measured 6e-5 N on the six-cable robot)."""
BALANCE = 1e-6
"""Wrench residual of the solved statics, relative to f_max, up to which an equilibrium counts
as found [-] (4 mN for the paper's limits; where the best tensions are unique it is ~1e-12)."""


@dataclass(frozen=True)
class SagMargin:
    """The most margin-rich static equilibrium of the massive cables at one pose.

    margin [N]: min_i(τ_i − f_min, f_max − t_i), ≥ 0 when feasible (NaN: no statics; when
    not converged, the last linearisation's margin, an estimate).
    tensions [N] (n,): EE-end tensions τ_i; anchor_tensions [N] (n,): winch-end t_i.
    lengths [m] (n,), modes [m] (n, m, 2): the cables' unstretched lengths and shapes (in
    each cable's vertical plane: horizontal, vertical).
    residual [N]: largest error of the wrench balance of the solved statics.
    converged: the iteration settled with a balanced equilibrium (residual ≤ BALANCE f_max);
    otherwise the margin is the last iterate's, an estimate."""

    margin: float
    tensions: np.ndarray
    anchor_tensions: np.ndarray
    lengths: np.ndarray
    modes: np.ndarray
    residual: float
    converged: bool

    @property
    def feasible(self) -> bool:
        return bool(self.margin >= 0.0)


def sagging_margin(
    model: MassiveModel,
    pose: np.ndarray,
    wrench: np.ndarray,
    f_min: float,
    f_max: float,
    start: np.ndarray | None = None,
) -> SagMargin:
    """``SagMargin`` of the wrench [N, N·m] (DOF,) the cables must supply at ``pose``, from
    the tensions ``start`` [N] (default: the massless cables' best ones)."""
    robot = model.robot
    pattern = robot.pattern
    pose = np.asarray(pose, dtype=float)
    wrench = np.asarray(wrench, dtype=float)
    r = robot.attachment_vectors(pose)
    chords, axes = pattern.cable_planes(model.chords(pose))
    if start is None:
        start = tension_margin(robot.structure_matrix(pose), wrench, f_min, f_max).tensions
    floor = 0.5 * max(f_min, 0.01 * f_max)  # below it the sag, not the limits, decides
    tau = np.where(np.isfinite(start), start, 0.5 * (f_min + f_max))
    warm: list = [(None, None)] * model.n
    settled, previous = False, np.inf
    for _ in range(ITERATIONS):
        tau = np.maximum(tau, floor)
        cables = _respond(model, chords, tau, warm)
        if cables is None:
            return _no_statics(model)
        warm = [(c.modes, c.length) for c in cables]
        force = in_space(axes, [c.end_force for c in cables])
        slope = in_space(axes, [c.d_end_force for c in cables])
        anchor = np.array([c.anchor_tension for c in cables])
        kappa = np.array([c.d_anchor_tension for c in cables])
        generators = -pattern.force_wrenches(r, slope)  # the EE feels −F
        base = -pattern.force_wrenches(r, force).sum(axis=1)
        linear = tension_margin(
            generators,
            wrench - base + generators @ tau,
            f_min,
            tau + (f_max - anchor) / kappa,
            1.0,
            1.0 / kappa,
        )
        new = linear.tensions
        if not np.all(np.isfinite(new)):
            break
        change = np.abs(new - tau).max()
        tau = new
        # where the best tensions are not unique the iterates may move along their face:
        # the margin settles all the same
        settled = change <= SETTLED * f_max or abs(linear.margin - previous) <= (
            MARGIN_SETTLED * f_max
        )
        previous = float(linear.margin)
        if settled:
            break
    cables = _respond(model, chords, np.maximum(tau, floor), warm)
    if cables is None:
        return _no_statics(model)
    force = in_space(axes, [c.end_force for c in cables])
    supplied = -pattern.force_wrenches(r, force).sum(axis=1)
    tensions = np.linalg.norm(force, axis=1)
    anchor = np.array([c.anchor_tension for c in cables])
    margin = float(min((tensions - f_min).min(), (f_max - anchor).min()))
    residual = float(np.abs(supplied - wrench).max())
    converged = settled and tau.min() >= floor and residual <= BALANCE * f_max
    if not converged and np.isfinite(previous):
        margin = previous  # the linearised problem's: an estimate (the tensions hit the floor)
    return SagMargin(
        margin,
        tensions,
        anchor,
        np.array([c.length for c in cables]),
        np.array([c.modes for c in cables]),
        residual,
        bool(converged),
    )


def _respond(model, chords, tau, warm):
    try:
        return [
            compiled_cable_response(model, chords[i], float(tau[i]), *warm[i])
            for i in range(model.n)
        ]
    except EquilibriumError:
        return None


def _no_statics(model: MassiveModel) -> SagMargin:
    nan = np.full(model.n, np.nan)
    return SagMargin(np.nan, nan, nan, nan, np.full((model.n, model.m, 2), np.nan), np.nan, False)
