"""Compiled improved closed form (Pott); reference: ``cdpr.distribution.improved_closed_form``.

The tolerances are defined here once; the NumPy reference imports them.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .options import FAST, NO_REFCOUNTS

SINGULAR = 1e-12
"""W Wᵀ (d × d) counts as singular when det(W Wᵀ) ≤ SINGULAR · (trace/d)^d [-]: free of
W's overall scale; its rows mix units (force rows [-], moment rows [m]), so with d = 6 it
depends on the platform's size (harmless above attachment radii of a few centimetres)."""
RESIDUAL_TOLERANCE = 1e-9
"""Relative wrench residual above which a solution counts as not satisfying W T = w [-]."""


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _solve3(g00, g01, g02, g11, g12, g22, r0, r1, r2):
    """Solve the symmetric 3×3 system g x = r by the adjugate: (solved, x0, x1, x2); not
    solved when g is singular."""
    c00 = g11 * g22 - g12 * g12
    c01 = g12 * g02 - g01 * g22
    c02 = g01 * g12 - g11 * g02
    det = g00 * c00 + g01 * c01 + g02 * c02
    trace = (g00 + g11 + g22) / 3.0
    if not det > SINGULAR * trace * trace * trace:
        return False, 0.0, 0.0, 0.0
    c11 = g00 * g22 - g02 * g02
    c12 = g01 * g02 - g00 * g12
    c22 = g00 * g11 - g01 * g01
    inv = 1.0 / det
    return (
        True,
        (c00 * r0 + c01 * r1 + c02 * r2) * inv,
        (c01 * r0 + c11 * r1 + c12 * r2) * inv,
        (c02 * r0 + c12 * r1 + c22 * r2) * inv,
    )


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def improved_closed_form(W, w, f_min, f_max, forces, free):
    """Write the ICF forces [N] into ``forces``; ``free`` (n,) bool is a work array. Returns
    True when the distribution is feasible (W T = w within the limits)."""
    n = W.shape[1]
    f_mean = 0.5 * (f_min + f_max)
    for j in range(n):
        free[j] = True
        forces[j] = f_mean
    r0, r1, r2 = w[0], w[1], w[2]  # the wrench left to the free cables
    remaining = n
    while True:
        # W_f W_fᵀ and r − W_f f_m over the free cables, in one pass
        g00 = g01 = g02 = g11 = g12 = g22 = 0.0
        s0 = s1 = s2 = 0.0
        for j in range(n):
            if free[j]:
                a, b, c = W[0, j], W[1, j], W[2, j]
                g00 += a * a
                g01 += a * b
                g02 += a * c
                g11 += b * b
                g12 += b * c
                g22 += c * c
                s0 += a
                s1 += b
                s2 += c
        solved, x0, x1, x2 = _solve3(
            g00, g01, g02, g11, g12, g22, r0 - s0 * f_mean, r1 - s1 * f_mean, r2 - s2 * f_mean
        )
        if not solved:
            for j in range(n):
                if free[j]:
                    forces[j] = min(max(f_mean, f_min), f_max)
            return False
        worst = -1
        worst_violation = -np.inf
        for j in range(n):
            if free[j]:
                forces[j] = f_mean + W[0, j] * x0 + W[1, j] * x1 + W[2, j] * x2
                violation = max(forces[j] - f_max, f_min - forces[j])
                if violation > worst_violation:
                    worst_violation = violation
                    worst = j
        if worst_violation <= 0.0:
            break
        if remaining == 3:
            for j in range(n):
                if free[j]:
                    forces[j] = min(max(forces[j], f_min), f_max)
            return False
        value = f_max if forces[worst] > f_max else f_min
        forces[worst] = value
        free[worst] = False
        remaining -= 1
        r0 -= W[0, worst] * value
        r1 -= W[1, worst] * value
        r2 -= W[2, worst] * value
    # feasible only if W T = w to round-off
    largest_w = 0.0
    largest_t = 0.0
    e0, e1, e2 = -w[0], -w[1], -w[2]
    for j in range(n):
        f = forces[j]
        largest_t = max(largest_t, abs(f))
        largest_w = max(largest_w, abs(W[0, j]), abs(W[1, j]), abs(W[2, j]))
        e0 += W[0, j] * f
        e1 += W[1, j] * f
        e2 += W[2, j] * f
    scale = max(1.0, abs(w[0]), abs(w[1]), abs(w[2]), largest_w * largest_t)
    return max(abs(e0), abs(e1), abs(e2)) <= RESIDUAL_TOLERANCE * scale


class DistributionWork(NamedTuple):
    """Scratch of ``improved_closed_form_any`` for n cables and a wrench of d entries."""

    free: np.ndarray  # (n,) bool
    gram: np.ndarray  # (d, d): W_f W_fᵀ
    factor: np.ndarray  # (d, d): its L D Lᵀ factors (``_ldl_solve``)
    left: np.ndarray  # (d,): the wrench left to the free cables
    solution: np.ndarray  # (d,)


def distribution_work(n: int, dof: int) -> DistributionWork:
    """Fresh scratch for n cables and a wrench of ``dof`` entries."""
    return DistributionWork(
        np.zeros(n, dtype=np.bool_), np.zeros((dof, dof)), np.zeros((dof, dof)),
        np.zeros(dof), np.zeros(dof),
    )  # fmt: skip


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always", **NO_REFCOUNTS)
def _ldl_solve(gram, factor, rhs, x, d) -> bool:
    """Solve the symmetric d×d system gram x = rhs by gram = L D Lᵀ (L unit lower); False
    when gram is singular: det = Π D ≤ SINGULAR · (trace/d)^d, as ``_solve3``. ``factor``
    holds L_ba D_a below its diagonal and 1/D_a on it: no square root and one division per
    column on the factorisation's dependent chain (measured: the 6-DOF ICF about a fifth
    faster than by Cholesky along the built-in robots' paths, a third at a pose where it
    clamps a cable). Inlined, so that a caller's constant d unrolls its loops."""
    trace = 0.0
    for a in range(d):
        trace += gram[a, a]
    trace /= d
    det = 1.0
    for a in range(d):
        diagonal = gram[a, a]
        for k in range(a):
            diagonal -= factor[a, k] * factor[a, k] * factor[k, k]
        if not diagonal > 0.0:
            return False
        det *= diagonal
        factor[a, a] = 1.0 / diagonal
        for b in range(a + 1, d):
            value = gram[a, b]
            for k in range(a):
                value -= factor[b, k] * factor[a, k] * factor[k, k]
            factor[b, a] = value
    if not det > SINGULAR * trace**d:
        return False
    for a in range(d):  # L y = rhs, with L_ak = factor[a, k] / D_k
        value = rhs[a]
        for k in range(a):
            value -= factor[a, k] * factor[k, k] * x[k]
        x[a] = value
    for a in range(d):  # D z = y
        x[a] *= factor[a, a]
    for a in range(d - 1, -1, -1):  # Lᵀ x = z
        value = x[a]
        for k in range(a + 1, d):
            value -= factor[k, a] * factor[a, a] * x[k]
        x[a] = value
    return True


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def improved_closed_form_any(W, w, f_min, f_max, forces, work):
    """Pott's ICF for a wrench of any size d = W.shape[0] (the spatial pattern's 6): the
    forces [N] into ``forces``; True when feasible (W T = w within the limits). The same
    steps as ``improved_closed_form`` (its 3×3 solve unrolled for the plane), with W_f W_fᵀ
    solved by L D Lᵀ (``icf_rows``: the same with d a constant of the caller)."""
    return icf_rows(W, w, f_min, f_max, forces, work, W.shape[0])


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always", **NO_REFCOUNTS)
def icf_rows(W, w, f_min, f_max, forces, work, d):
    """``improved_closed_form_any`` for W of d rows, inlined: a pattern that calls it with
    its DOF, a compile-time constant, has every loop over the rows unrolled (measured: the
    6-DOF ICF of 8 cables in about half the time)."""
    n = W.shape[1]
    f_mean = 0.5 * (f_min + f_max)
    free, gram, left, x = work.free, work.gram, work.left, work.solution
    for j in range(n):
        free[j] = True
        forces[j] = f_mean
    for a in range(d):
        left[a] = w[a]
    remaining = n
    while True:
        for a in range(d):
            x[a] = left[a]  # r − W_f f_m, built below
            for b in range(d):
                gram[a, b] = 0.0
        for j in range(n):
            if free[j]:
                for a in range(d):
                    x[a] -= W[a, j] * f_mean
                    for b in range(a, d):
                        gram[a, b] += W[a, j] * W[b, j]
        if not _ldl_solve(gram, work.factor, x, x, d):
            for j in range(n):
                if free[j]:
                    forces[j] = min(max(f_mean, f_min), f_max)
            return False
        worst = -1
        worst_violation = -np.inf
        for j in range(n):
            if free[j]:
                value = f_mean
                for a in range(d):
                    value += W[a, j] * x[a]
                forces[j] = value
                violation = max(value - f_max, f_min - value)
                if violation > worst_violation:
                    worst_violation = violation
                    worst = j
        if worst_violation <= 0.0:
            break
        if remaining == d:
            for j in range(n):
                if free[j]:
                    forces[j] = min(max(forces[j], f_min), f_max)
            return False
        value = f_max if forces[worst] > f_max else f_min
        forces[worst] = value
        free[worst] = False
        remaining -= 1
        for a in range(d):
            left[a] -= W[a, worst] * value
    # feasible only if W T = w to round-off
    largest_w = 0.0
    largest_t = 0.0
    residual = 0.0
    scale = 1.0
    for a in range(d):
        scale = max(scale, abs(w[a]))
    for j in range(n):
        largest_t = max(largest_t, abs(forces[j]))
        for a in range(d):
            largest_w = max(largest_w, abs(W[a, j]))
    for a in range(d):
        value = -w[a]
        for j in range(n):
            value += W[a, j] * forces[j]
        residual = max(residual, abs(value))
    return residual <= RESIDUAL_TOLERANCE * max(scale, largest_w * largest_t)
