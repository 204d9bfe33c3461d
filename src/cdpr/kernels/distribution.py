"""Compiled improved closed form (Pott); reference: ``cdpr.distribution.improved_closed_form``."""

import numpy as np
from numba import njit

from .massive import FAST

SINGULAR = 1e-12  # same test as cdpr.distribution.SINGULAR
RESIDUAL_TOLERANCE = 1e-9  # same as cdpr.distribution.RESIDUAL_TOLERANCE


@njit(cache=True, fastmath=FAST, error_model="numpy")
def _solve3(g, r, x):
    """Solve the 3×3 system g x = r by the adjugate; returns False when g is singular."""
    c00 = g[1, 1] * g[2, 2] - g[1, 2] * g[2, 1]
    c01 = g[1, 2] * g[2, 0] - g[1, 0] * g[2, 2]
    c02 = g[1, 0] * g[2, 1] - g[1, 1] * g[2, 0]
    det = g[0, 0] * c00 + g[0, 1] * c01 + g[0, 2] * c02
    trace = (g[0, 0] + g[1, 1] + g[2, 2]) / 3.0
    if not det > SINGULAR * trace * trace * trace:
        return False
    c10 = g[0, 2] * g[2, 1] - g[0, 1] * g[2, 2]
    c11 = g[0, 0] * g[2, 2] - g[0, 2] * g[2, 0]
    c12 = g[0, 1] * g[2, 0] - g[0, 0] * g[2, 1]
    c20 = g[0, 1] * g[1, 2] - g[0, 2] * g[1, 1]
    c21 = g[0, 2] * g[1, 0] - g[0, 0] * g[1, 2]
    c22 = g[0, 0] * g[1, 1] - g[0, 1] * g[1, 0]
    x[0] = (c00 * r[0] + c10 * r[1] + c20 * r[2]) / det
    x[1] = (c01 * r[0] + c11 * r[1] + c21 * r[2]) / det
    x[2] = (c02 * r[0] + c12 * r[1] + c22 * r[2]) / det
    return True


@njit(cache=True, fastmath=FAST, error_model="numpy")
def improved_closed_form(W, w, f_min, f_max, forces, free, scratch):
    """Write the ICF forces [N] into ``forces``; ``free`` (n,) bool and ``scratch`` (6, 3)
    float are work arrays. Returns True when the distribution is feasible (W T = w within
    the limits)."""
    n = W.shape[1]
    f_mean = 0.5 * (f_min + f_max)
    rhs, shifted, x, gram = scratch[0], scratch[1], scratch[2], scratch[3:6]
    for j in range(n):
        free[j] = True
        forces[j] = f_mean
    for c in range(3):
        rhs[c] = w[c]
    remaining = n
    while True:
        for a in range(3):
            for b in range(a, 3):
                total = 0.0
                for j in range(n):
                    if free[j]:
                        total += W[a, j] * W[b, j]
                gram[a, b] = total
                gram[b, a] = total
        for a in range(3):
            total = 0.0
            for j in range(n):
                if free[j]:
                    total += W[a, j]
            shifted[a] = rhs[a] - total * f_mean
        if not _solve3(gram, shifted, x):
            for j in range(n):
                if free[j]:
                    forces[j] = min(max(f_mean, f_min), f_max)
            return False
        worst = -1
        worst_violation = -np.inf
        for j in range(n):
            if free[j]:
                forces[j] = f_mean + W[0, j] * x[0] + W[1, j] * x[1] + W[2, j] * x[2]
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
        for c in range(3):
            rhs[c] -= W[c, worst] * value
    # feasible only if W T = w to round-off
    scale = 1.0
    for c in range(3):
        scale = max(scale, abs(w[c]))
    largest_w = 0.0
    largest_t = 0.0
    for j in range(n):
        largest_t = max(largest_t, abs(forces[j]))
        for c in range(3):
            largest_w = max(largest_w, abs(W[c, j]))
    scale = max(scale, largest_w * largest_t)
    for c in range(3):
        total = 0.0
        for j in range(n):
            total += W[c, j] * forces[j]
        if abs(total - w[c]) > RESIDUAL_TOLERANCE * scale:
            return False
    return True
