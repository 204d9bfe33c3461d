"""What the compensating controllers share (readable NumPy; compiled: ``cdpr.kernels.inversion``).

Both controllers ask for an EE acceleration (a PID with feed-forward, evaluated at the middle of
the tick) and invert a model of the cables' force on the EE for the unstretched lengths that
produce it. A cable's force on its end is modelled as

    F_i = P_i / L_i + Q_i + L_i (R_i + ρ_i q̈₀ᵢ)          (the EE feels −F_i)

with q̈₀ᵢ = p̈ + θ̈ E r_i − θ̇² r_i the acceleration of the attachment point: affine in 1/L, with
small terms linear in L (weight, end mass). ``solve_lengths`` finds the s_i = 1/L_i that give
the demanded wrench, within the tension limits, with Pott's improved closed form on the
normalised variable x_i ∈ [0, 1] (s = s_lo + (s_hi − s_lo) x), and the tension to command.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..distribution import improved_closed_form
from ..geometry.planar import cross, perp

ITERATIONS = 2
"""Passes over the L-linear terms (weight, end mass), which use the lengths of the pass before;
they are ~1e-3 of the tension, so two passes leave them converged to round-off [-]."""


@dataclass
class Feedback:
    """The PID on the pose error with feed-forward (gains per axis kp [1/s²], kd [1/s],
    ki [1/s³]); the integral pauses after an infeasible tick and is bounded by ``limit``."""

    kp: np.ndarray
    kd: np.ndarray
    ki: np.ndarray
    feedforward: bool
    limit: float
    sample_time: float

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.integral = np.zeros(3)
        self.last_feasible = True

    def acceleration(self, target, rate, acceleration, pose, velocity) -> np.ndarray:
        """Demanded EE acceleration [m/s², m/s², rad/s²] for the references (target, rate,
        acceleration) at the evaluation point and the state (pose, velocity) there."""
        error = target - pose
        if self.last_feasible:
            step = error * self.sample_time
            self.integral = np.clip(self.integral + step, -self.limit, self.limit)
        demand = self.kp * error + self.kd * (rate - velocity) + self.ki * self.integral
        return demand + acceleration if self.feedforward else demand


def midpoint_references(reference: np.ndarray, sample_time: float):
    """(target, rate, acceleration) for the middle of the tick from references sampled at the
    offsets (0, 0.5, 1): pose and rate at t + dt/2, the tick-average acceleration."""
    acceleration = (reference[2, 1] - reference[0, 1]) / sample_time
    return reference[1, 0], reference[1, 1], acceleration


def attachment_acceleration(acceleration: np.ndarray, rate: float, r: np.ndarray) -> np.ndarray:
    """q̈₀ᵢ = p̈ + θ̈ E r_i − θ̇² r_i [m/s²], (n, 2)."""
    return acceleration[:2] + acceleration[2] * perp(r) - rate**2 * r


@dataclass(frozen=True)
class Limits:
    """Tension limits [N] of the commanded force, EA [N] of the model, and the length law the
    command is inverted through: ``paper_law``, the paper's L = l (1 − T/EA); else Hooke's
    L = l / (1 + T/EA), under which the command is the tension of the straight cable (the
    plant's exact law, and what a design for massless cables assumes)."""

    f_min: float
    f_max: float
    EA: float
    paper_law: bool

    def bounds(self, chord: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(s_lo, s_hi) = 1/L for T = f_min and T = f_max at the chords l [1/m]."""
        if self.paper_law:
            return (
                1.0 / (chord * (1.0 - self.f_min / self.EA)),
                1.0 / (chord * (1.0 - self.f_max / self.EA)),
            )
        return (1.0 + self.f_min / self.EA) / chord, (1.0 + self.f_max / self.EA) / chord

    def command(self, lengths: np.ndarray, chord: np.ndarray) -> np.ndarray:
        """The tension to command for the unstretched lengths at the chords [N]."""
        if self.paper_law:
            return self.EA * (1.0 - lengths / chord)
        return self.EA * (chord / lengths - 1.0)


def solve_lengths(
    parts, end_mass_rate, q0dd, r, chord, lengths, mass, inertia, acceleration, gravity, limits
):
    """Unstretched lengths [m], commanded tensions [N] and feasibility for the demanded EE
    acceleration: −Σ F_i = M (a + g e_z), −Σ r_i × F_i = J α with F_i as in the module
    docstring. parts = (P, Q, R), each (n, 2); end_mass_rate ρ_i [kg/m] (n,) or scalar;
    lengths: the guess for the L-linear terms."""
    P, Q, R = parts
    s_lo, s_hi = limits.bounds(chord)
    span = s_hi - s_lo
    W = np.vstack([P.T, cross(r, P)])
    for _ in range(ITERATIONS):
        rest = Q + lengths[:, None] * (R + np.asarray(end_mass_rate, float)[..., None] * q0dd)
        wrench = np.array(
            [
                -mass * acceleration[0] - rest[:, 0].sum(),
                -mass * (acceleration[1] + gravity) - rest[:, 1].sum(),
                -inertia * acceleration[2] - cross(r, rest).sum(),
            ]
        )
        dist = improved_closed_form(W * span[None, :], wrench - W @ s_lo, 0.0, 1.0)
        lengths = 1.0 / (s_lo + span * dist.forces)
    return lengths, limits.command(lengths, chord), dist.feasible
