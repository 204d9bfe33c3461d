"""Independent references used by the tests (not part of the package)."""

from __future__ import annotations

import numpy as np
from scipy.linalg import null_space


def bounded_optimum_redundancy_one(W, w, f_min, f_max):
    """Exact min |T − f_m| subject to W T = w and f_min ≤ T ≤ f_max for W of shape (3, 4).

    The solutions of W T = w form a line T = T_p + λ N; the bounds cut it to an interval of λ
    and the objective is a parabola in λ, so the optimum is its vertex clipped to the interval.
    Returns (T, feasible).
    """
    f_mean = 0.5 * (f_min + f_max)
    particular = np.linalg.lstsq(W, w, rcond=None)[0]
    direction = null_space(W)[:, 0]
    lo, hi = -np.inf, np.inf
    for tp, nd in zip(particular, direction, strict=True):
        if abs(nd) < 1e-14:
            if not f_min <= tp <= f_max:
                return np.clip(particular, f_min, f_max), False
            continue
        a, b = sorted(((f_min - tp) / nd, (f_max - tp) / nd))
        lo, hi = max(lo, a), min(hi, b)
    vertex = direction @ (f_mean - particular)  # direction is a unit vector
    if lo > hi:
        return np.clip(particular + vertex * direction, f_min, f_max), False
    lam = min(max(vertex, lo), hi)
    return particular + lam * direction, True
