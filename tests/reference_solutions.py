"""Independent references used by the tests (not part of the package)."""

from __future__ import annotations

import numpy as np


def bounded_optimum_redundancy_one(W, w, f_min, f_max):
    """Exact min |T − f_m| subject to W T = w and f_min ≤ T ≤ f_max for W of shape (3, 4),
    or for a stack of them, W (k, 3, 4) and w (k, 3).

    The solutions of W T = w form a line T = T_p + λ N; the bounds cut it to an interval of λ
    and the objective is a parabola in λ, so the optimum is its vertex clipped to the interval.
    Returns (T, feasible); where infeasible, T is the vertex's point clipped to the bounds.
    """
    W, w = np.asarray(W, dtype=float), np.asarray(w, dtype=float)
    if W.ndim == 2:
        T, feasible = bounded_optimum_redundancy_one(W[None], w[None], f_min, f_max)
        return T[0], bool(feasible[0])
    f_mean = 0.5 * (f_min + f_max)
    _, _, vt = np.linalg.svd(W)  # full: the last row spans W's null space (rank 3)
    direction = vt[:, 3, :]
    particular = np.einsum("kij,kj->ki", np.linalg.pinv(W), w)  # the least-norm solution
    along = np.abs(direction) >= 1e-14
    safe = np.where(along, direction, 1.0)
    ends = np.stack([(f_min - particular) / safe, (f_max - particular) / safe])
    lo = np.where(along, ends.min(axis=0), -np.inf).max(axis=1)
    hi = np.where(along, ends.max(axis=0), np.inf).min(axis=1)
    within = np.where(along, True, (particular >= f_min) & (particular <= f_max)).all(axis=1)
    vertex = np.einsum("ki,ki->k", direction, f_mean - particular)  # direction: a unit vector
    feasible = within & (lo <= hi)
    lam = np.where(feasible, np.clip(vertex, lo, hi), vertex)
    T = particular + lam[:, None] * direction
    return np.where(feasible[:, None], T, np.clip(T, f_min, f_max)), feasible
