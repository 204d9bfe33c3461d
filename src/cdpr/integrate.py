"""Fixed-step classical Runge–Kutta (RK4), the readable reference for the compiled integrators.

Each plant's compiled kernel integrates one controller tick with the same scheme; tests check
that kernel and reference agree.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

RK4_STABILITY_LIMIT = 2.0 * np.sqrt(2.0)
"""Largest |ω h| for which classical RK4 is stable on an undamped oscillation [-]."""


def rk4(
    rhs: Callable[[float, np.ndarray], np.ndarray], y: np.ndarray, t: float, h: float, steps: int
) -> np.ndarray:
    """Integrate y' = rhs(t, y) over ``steps`` steps of size h [s] from t [s]; returns y."""
    y = np.array(y, dtype=float)
    for _ in range(steps):
        k1 = rhs(t, y)
        k2 = rhs(t + h / 2, y + h / 2 * k1)
        k3 = rhs(t + h / 2, y + h / 2 * k2)
        k4 = rhs(t + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
    return y
