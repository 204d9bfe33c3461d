"""Independent references the tests hold cdpr to: a linear program solved by scipy's HiGHS,
and the roots of Irvine and Caughey's frequency equation."""

import numpy as np
from scipy.optimize import brentq, linprog


def lp_margin(W, w, lower, upper, alpha=1.0, beta=1.0):
    """max s subject to W T = w, lower + α s ≤ T ≤ upper − β s, by scipy's HiGHS."""
    n = W.shape[1]
    alpha, beta = np.broadcast_to(alpha, n), np.broadcast_to(beta, n)
    cost = np.zeros(n + 1)
    cost[-1] = -1.0
    bounds_matrix = np.vstack(
        [np.hstack([-np.eye(n), alpha[:, None]]), np.hstack([np.eye(n), beta[:, None]])]
    )
    limits = np.concatenate([-np.broadcast_to(lower, n), np.broadcast_to(upper, n)])
    solved = linprog(
        cost,
        A_ub=bounds_matrix,
        b_ub=limits,
        A_eq=np.hstack([W, np.zeros((W.shape[0], 1))]),
        b_eq=w,
        bounds=[(None, None)] * (n + 1),
        method="highs",
    )
    assert solved.status == 0, solved.message
    return -solved.fun


def irvine_symmetric_roots(lambda2, count):
    """Roots β of tan(β/2) = β/2 − (4/λ²)(β/2)³ (in-plane symmetric modes of a sagging cable)."""
    f = lambda b: np.tan(b / 2) - b / 2 + 4 / lambda2 * (b / 2) ** 3  # noqa: E731
    return [
        brentq(f, (2 * k + 1) * np.pi * (1 + 1e-12), (2 * k + 3) * np.pi * (1 - 1e-12))
        for k in range(count)
    ]


def spectrum_peaks(signal, dt):
    """Frequencies [Hz] of the local maxima of a Hann-windowed, zero-padded spectrum, with a
    parabolic fit of the log amplitude, and their amplitudes."""
    x = (signal - signal.mean()) * np.hanning(signal.size)
    pad = 16 * signal.size
    amplitude = np.abs(np.fft.rfft(x, pad))
    df = 1.0 / (pad * dt)
    top = np.where((amplitude[1:-1] > amplitude[:-2]) & (amplitude[1:-1] > amplitude[2:]))[0] + 1
    a, b, c = (np.log(amplitude[top + k]) for k in (-1, 0, 1))
    return (top + 0.5 * (a - c) / (a - 2 * b + c)) * df, amplitude[top]
