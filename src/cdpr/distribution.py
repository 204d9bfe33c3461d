"""Cable force distribution: solve W T = w with f_min ≤ T ≤ f_max.

``closed_form`` is the feasible-equality point nearest the mean force f_m; ``improved_closed_form``
is Pott's improved closed form (ICF): while a force violates its limits, fix the cable with the
largest violation at that limit and solve again with the remaining cables. The wrench has
the motion pattern's DOF entries (W's rows: 3 planar, 6 spatial). When only DOF free cables
are left and one still violates a limit, the wrench is declared infeasible, and the forces
returned are those of that square system clipped to the limits (what a saturating drive
would apply); n = DOF cables is the exactly determined case.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kernels.distribution import RESIDUAL_TOLERANCE, SINGULAR

DOFS = (3, 6)
"""The wrench sizes of the motion patterns (``cdpr.geometry``): planar, spatial."""


@dataclass(frozen=True)
class ForceDistribution:
    """Result of a force distribution.

    forces [N]: (n,) cable forces. feasible: True when W T = w holds within the limits.
    clamped: indices of the cables fixed at a limit, in the order they were fixed.
    """

    forces: np.ndarray
    feasible: bool
    clamped: tuple[int, ...] = ()


def _check(W: np.ndarray, w: np.ndarray, f_min: float, f_max: float) -> tuple[np.ndarray, ...]:
    W = np.asarray(W, dtype=float)
    w = np.asarray(w, dtype=float)
    if W.ndim != 2 or W.shape[0] not in DOFS or W.shape[1] < W.shape[0]:
        raise ValueError(
            f"W must have shape (dof, n) with dof in {DOFS} and n ≥ dof, got {W.shape}"
        )
    if w.shape != (W.shape[0],):
        raise ValueError(f"w must have shape ({W.shape[0]},), got {w.shape}")
    if not (0.0 <= f_min < f_max):
        raise ValueError(f"tension limits need 0 ≤ f_min < f_max, got [{f_min}, {f_max}]")
    return W, w


def _nearest(W: np.ndarray, w: np.ndarray, f_mean: float) -> np.ndarray | None:
    """T = f_m + W⁺ (w − W f_m), or None when W is (nearly) rank deficient."""
    gram = W @ W.T
    dof = len(gram)
    if np.linalg.det(gram) <= SINGULAR * (np.trace(gram) / dof) ** dof:
        return None
    return f_mean + W.T @ np.linalg.solve(gram, w - W.sum(axis=1) * f_mean)


def _satisfies(W: np.ndarray, w: np.ndarray, forces: np.ndarray) -> bool:
    scale = max(np.abs(w).max(), np.abs(W).max() * np.abs(forces).max(), 1.0)
    return bool(np.abs(W @ forces - w).max() <= RESIDUAL_TOLERANCE * scale)


def closed_form(W: np.ndarray, w: np.ndarray, f_min: float, f_max: float) -> ForceDistribution:
    """Closed-form force distribution T = f_m + W⁺ (w − W f_m), feasible if within the limits.

    W [-, m]: (dof, n) structure matrix. w [N, N·m]: wrench the cables must supply.
    f_min, f_max [N]: tension limits.
    """
    W, w = _check(W, w, f_min, f_max)
    forces = _nearest(W, w, 0.5 * (f_min + f_max))
    if forces is None:
        return ForceDistribution(np.full(W.shape[1], f_min), False)
    feasible = bool(np.all(forces >= f_min) and np.all(forces <= f_max))
    return ForceDistribution(forces, feasible and _satisfies(W, w, forces))


def improved_closed_form(
    W: np.ndarray, w: np.ndarray, f_min: float, f_max: float
) -> ForceDistribution:
    """Pott's improved closed form (ICF) with the largest violation clamped first.

    W [-, m]: (dof, n) structure matrix. w [N, N·m]: wrench the cables must supply.
    f_min, f_max [N]: tension limits. Infeasible wrenches return clipped forces, feasible=False.
    """
    W, w = _check(W, w, f_min, f_max)
    n = W.shape[1]
    f_mean = 0.5 * (f_min + f_max)
    forces = np.full(n, f_mean)
    free = list(range(n))
    clamped: list[int] = []
    rhs = w.copy()
    while True:
        sub = _nearest(W[:, free], rhs, f_mean)
        if sub is None:
            forces[free] = np.clip(f_mean, f_min, f_max)
            return ForceDistribution(forces, False, tuple(clamped))
        violation = np.maximum(sub - f_max, f_min - sub)
        worst = int(np.argmax(violation))
        if violation[worst] <= 0.0:
            forces[free] = sub
            return ForceDistribution(forces, _satisfies(W, w, forces), tuple(clamped))
        if len(free) == len(W):
            forces[free] = np.clip(sub, f_min, f_max)
            return ForceDistribution(forces, False, tuple(clamped))
        cable = free.pop(worst)
        forces[cable] = f_max if sub[worst] > f_max else f_min
        rhs = rhs - W[:, cable] * forces[cable]
        clamped.append(cable)
