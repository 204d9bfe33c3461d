"""A small dense linear solve for the kernels.

Gaussian elimination with partial pivoting, written here because numba's
``np.linalg.solve`` raises on a singular matrix and a kernel returns a status instead.
Reference: any LAPACK ``gesv`` (the tests compare with ``numpy.linalg.solve``).
"""

from numba import njit

from .options import FAST


@njit(cache=True, fastmath=FAST, error_model="numpy")
def solve_linear(a, b, x, lu) -> bool:
    """x = a⁻¹ b by Gaussian elimination with partial pivoting on the copy ``lu``; False
    where a pivot is exactly zero (LAPACK's test for a singular matrix)."""
    n = b.shape[0]
    for i in range(n):
        x[i] = b[i]
        for j in range(n):
            lu[i, j] = a[i, j]
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(lu[i, k]) > abs(lu[p, k]):
                p = i
        if lu[p, k] == 0.0:
            return False
        if p != k:
            for j in range(n):
                lu[k, j], lu[p, j] = lu[p, j], lu[k, j]
            x[k], x[p] = x[p], x[k]
        for i in range(k + 1, n):
            f = lu[i, k] / lu[k, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    lu[i, j] -= f * lu[k, j]
                x[i] -= f * x[k]
    for k in range(n - 1, -1, -1):
        total = x[k]
        for j in range(k + 1, n):
            total -= lu[k, j] * x[j]
        x[k] = total / lu[k, k]
    return True
