"""Compiled improved closed form (Pott); reference: ``cdpr.distribution.improved_closed_form``.

The tolerances are defined here once; the NumPy reference imports them.
"""

import numpy as np
from numba import njit

from .options import FAST, NO_REFCOUNTS

SINGULAR = 1e-12
"""W Wᵀ counts as singular when det(W Wᵀ) ≤ SINGULAR · (trace/3)³ (a scale-free test) [-]."""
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
