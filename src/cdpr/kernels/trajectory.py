"""Compiled evaluation of the trajectory (double-S law on a circle or a line).

Reference: ``cdpr.trajectory`` (DoubleS, CirclePath, LinePath, Trajectory). Parameter tuple:
breaks (8,), segment start states (7, 3), jerks (7,), distance, path kind (0 circle, 1 line),
path data (5,) = (c_y, c_z, R, φ₀, direction) or (s_y, s_z, e_y, e_z, 0), orientation.
"""

import numpy as np
from numba import njit

from .massive import FAST, NO_REFCOUNTS

CIRCLE = 0
LINE = 1


@njit(cache=True, fastmath=FAST, error_model="numpy")
def law(t, breaks, start, jerks, distance):
    """(s, ṡ, s̈) of the double-S law at t [s]."""
    duration = breaks[7]
    if t >= duration:
        return distance, 0.0, 0.0
    t = max(t, 0.0)
    k = 0
    while k < 6 and breaks[k + 1] <= t:
        k += 1
    dt = t - breaks[k]
    s0, v0, a0 = start[k, 0], start[k, 1], start[k, 2]
    j = jerks[k]
    return (
        s0 + v0 * dt + a0 * dt * dt / 2 + j * dt * dt * dt / 6,
        v0 + a0 * dt + j * dt * dt / 2,
        a0 + j * dt,
    )


@njit(cache=True, fastmath=FAST, error_model="numpy", **NO_REFCOUNTS)
def reference(t, traj, pose, rate, acc):
    """Write the pose, pose-rate and pose-acceleration references at t [s]."""
    breaks, start, jerks, distance, kind, data, orientation = traj
    s, v, a = law(t, breaks, start, jerks, distance)
    if kind == CIRCLE:
        cy, cz, radius, phi0, direction = data[0], data[1], data[2], data[3], data[4]
        phi = phi0 + direction * s / radius
        c, sn = np.cos(phi), np.sin(phi)
        pose[0] = cy + radius * c
        pose[1] = cz + radius * sn
        ty, tz = -direction * sn, direction * c
        rate[0], rate[1] = v * ty, v * tz
        acc[0] = a * ty - v * v / radius * c
        acc[1] = a * tz - v * v / radius * sn
    else:
        dy, dz = data[2] - data[0], data[3] - data[1]
        length = np.sqrt(dy * dy + dz * dz)
        ty, tz = (dy / length, dz / length) if length > 0 else (0.0, 0.0)
        pose[0], pose[1] = data[0] + s * ty, data[1] + s * tz
        rate[0], rate[1] = v * ty, v * tz
        acc[0], acc[1] = a * ty, a * tz
    pose[2] = orientation
    rate[2] = 0.0
    acc[2] = 0.0
