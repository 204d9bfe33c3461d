"""Discrete Cartesian PID controller with force distribution (zero-order hold).

At each tick the controller reads the pose and pose rate, forms the desired acceleration
a = [a_ref] + Kp e + Kd ė + Ki ∫e (per axis y, z, θ), the wrench the cables must supply
w = (M a_y, M (a_z + g), J α), and distributes it with Pott's improved closed form.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from .distribution import ForceDistribution, improved_closed_form
from .robot import GRAVITY, Robot
from .trajectory import Trajectory


class InfeasiblePolicy(StrEnum):
    """What the controller does when no force distribution satisfies the limits."""

    ERROR = "error"  # stop the run with InfeasibleWrenchError
    CLAMP = "clamp"  # apply the clipped forces of the last square system and count the tick


class InfeasibleWrenchError(RuntimeError):
    """The controller asked for a wrench the cables cannot supply within their limits."""


@dataclass(frozen=True)
class PIDGains:
    """Gains per axis (y, z, θ): kp [1/s²], kd [1/s], ki [1/s³]."""

    kp: tuple[float, float, float]
    kd: tuple[float, float, float]
    ki: tuple[float, float, float]

    @classmethod
    def from_bandwidth(
        cls, natural_frequency: float, damping_ratio: float = 1.0, integral_factor: float = 0.1
    ) -> PIDGains:
        """Kp = ωn², Kd = 2ζωn, Ki = κ ωn³ on every axis (ωn [rad/s], ζ [-], κ [-])."""
        wn = natural_frequency
        return cls(
            kp=(wn**2,) * 3,
            kd=(2 * damping_ratio * wn,) * 3,
            ki=(integral_factor * wn**3,) * 3,
        )


@dataclass(frozen=True)
class ControllerSettings:
    """Settings of the Cartesian PID.

    sample_time [s]; feedforward: add the reference acceleration; integral_limit [m·s, rad·s]:
    bound on each integrated error (anti-windup; the integral also pauses on infeasible ticks).
    """

    gains: PIDGains
    sample_time: float = 1e-3
    feedforward: bool = True
    integral_limit: float = 0.05
    infeasible: InfeasiblePolicy = InfeasiblePolicy.CLAMP


@dataclass(frozen=True)
class Command:
    """One controller output: wrench [N, N, N·m], cable forces [N], feasibility, clamped set."""

    wrench: np.ndarray
    forces: np.ndarray
    feasible: bool
    clamped: tuple[int, ...]


class CartesianPID:
    """The controller with its integral state; ``reset`` before a run, ``command`` every tick."""

    def __init__(
        self,
        robot: Robot,
        trajectory: Trajectory,
        settings: ControllerSettings,
        f_min: float,
        f_max: float,
        gravity: float = GRAVITY,
    ) -> None:
        self.robot = robot
        self.trajectory = trajectory
        self.settings = settings
        self.f_min = f_min
        self.f_max = f_max
        self.gravity = gravity
        self._kp = np.asarray(settings.gains.kp, dtype=float)
        self._kd = np.asarray(settings.gains.kd, dtype=float)
        self._ki = np.asarray(settings.gains.ki, dtype=float)
        self.reset()

    def reset(self) -> None:
        self.integral = np.zeros(3)
        self._last_feasible = True

    def desired_acceleration(self, t: float, pose: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """PID output [m/s², m/s², rad/s²]; updates the integral of the error."""
        ref, ref_rate, ref_acc = self.trajectory(t)
        error = ref - pose
        if self._last_feasible:
            limit = self.settings.integral_limit
            step = error * self.settings.sample_time
            self.integral = np.clip(self.integral + step, -limit, limit)
        acc = self._kp * error + self._kd * (ref_rate - velocity) + self._ki * self.integral
        if self.settings.feedforward:
            acc = acc + ref_acc
        return acc

    def wrench(self, acceleration: np.ndarray) -> np.ndarray:
        """Wrench the cables must supply for a desired acceleration [N, N, N·m]."""
        m, j = self.robot.mass, self.robot.inertia
        return np.array(
            [m * acceleration[0], m * (acceleration[1] + self.gravity), j * acceleration[2]]
        )

    def command(self, t: float, pose: np.ndarray, velocity: np.ndarray) -> Command:
        """Cable forces to hold over the next sample time."""
        w = self.wrench(self.desired_acceleration(t, pose, velocity))
        dist: ForceDistribution = improved_closed_form(
            self.robot.structure_matrix(pose), w, self.f_min, self.f_max
        )
        self._last_feasible = dist.feasible
        if not dist.feasible and self.settings.infeasible is InfeasiblePolicy.ERROR:
            raise InfeasibleWrenchError(
                f"infeasible wrench at t = {t:.4f} s: pose = {np.array2string(pose, precision=4)}, "
                f"wrench = {np.array2string(w, precision=2)} N, N·m, "
                f"limits [{self.f_min:g}, {self.f_max:g}] N"
            )
        return Command(w, dist.forces, dist.feasible, dist.clamped)
