"""Discrete Cartesian PID controller with force distribution (zero-order hold).

At each tick the controller reads the pose and pose rate, forms the desired acceleration
a = [a_ref] + Kp e + Kd ė + Ki ∫e (per axis; e the motion pattern's pose error: planar
(y, z, θ) differences, spatial the position difference and the rotation vector of R_d Rᵀ),
the wrench the cables must supply (planar w = (M a_y, M (a_z + g), J α); the pattern's
``inertial_wrench``), and distributes it with Pott's improved closed form.
``CartesianPID.command`` is the readable NumPy implementation (the Python loop);
``CartesianPID.compiled`` the compiled step (the compiled loop): ``cdpr.kernels.pid.pid_step``
for a planar robot, ``pid_step_any`` for any other pattern.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..distribution import ForceDistribution, improved_closed_form
from ..geometry import planar
from ..kernels import pid as kernel
from ..kernels.pattern import MARKERS
from ..robot import GRAVITY, Robot
from ..trajectory import Trajectory
from .base import Command, CompiledController, InfeasiblePolicy, InfeasibleWrenchError
from .stepwise import Stepwise


@dataclass(frozen=True)
class PIDGains:
    """Gains per axis (planar y, z, θ; spatial x, y, z and the rotation vector's three):
    kp [1/s²], kd [1/s], ki [1/s³]."""

    kp: tuple[float, ...]
    kd: tuple[float, ...]
    ki: tuple[float, ...]

    @classmethod
    def from_bandwidth(
        cls,
        natural_frequency: float,
        damping_ratio: float = 1.0,
        integral_factor: float = 0.1,
        dof: int = 3,
    ) -> PIDGains:
        """Kp = ωn², Kd = 2ζωn, Ki = κ ωn³ on each of ``dof`` axes (ωn [rad/s], ζ [-],
        κ [-])."""
        wn = natural_frequency
        return cls(
            kp=(wn**2,) * dof,
            kd=(2 * damping_ratio * wn,) * dof,
            ki=(integral_factor * wn**3,) * dof,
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


def infeasible_message(t, pose, wrench, f_min: float, f_max: float) -> str:
    return (
        f"infeasible wrench at t = {t:.4f} s: pose = {np.array2string(pose, precision=4)}, "
        f"wrench = {np.array2string(wrench, precision=2)} N, N·m, "
        f"limits [{f_min:g}, {f_max:g}] N"
    )


class CompiledPID(CompiledController):
    """The compiled face of the Cartesian PID; its state keeps the last wrench."""

    def infeasible_message(self, t: float, pose: np.ndarray, state=None) -> str:
        state = self.current if state is None else state
        dof = len(self.params.gains.kp)
        wrench = state[kernel.wrench_index(dof) : kernel.wrench_index(dof) + dof]
        return infeasible_message(t, pose, wrench, self.params.f_min, self.params.f_max)


class CartesianPID(Stepwise):
    """The controller with its integral state; ``reset`` before a run, ``command`` (or, with
    checked inputs, ``step``) every tick."""

    name = "pid"
    reference_offsets = (0.0,)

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
        self.pattern, self._body = robot.pattern, robot.body  # asked once, not every tick
        dof = self.pattern.DOF
        for name in ("kp", "kd", "ki"):
            given = len(getattr(settings.gains, name))
            if given != dof:
                raise ValueError(
                    f"controller gains {name}: {given} values for a {self.pattern.NAME} "
                    f"robot, which needs {dof} (one per axis)"
                )
        self._kp = np.asarray(settings.gains.kp, dtype=float)
        self._kd = np.asarray(settings.gains.kd, dtype=float)
        self._ki = np.asarray(settings.gains.ki, dtype=float)
        self.reset()

    @property
    def stop_on_infeasible(self) -> bool:
        return self.settings.infeasible is InfeasiblePolicy.ERROR

    def reset(self) -> None:
        dof = self.pattern.DOF
        self.integral = np.zeros(dof)
        self._last_feasible = True
        self._last_wrench = np.zeros(dof)

    def desired_acceleration(
        self, t: float, pose: np.ndarray, velocity: np.ndarray, reference=None
    ) -> np.ndarray:
        """PID output [m/s², rad/s²]; updates the integral of the error. reference:
        (offsets, 3, size) as the loop samples it, or None to evaluate the trajectory at t."""
        if reference is None:
            ref, ref_rate, ref_acc = self.trajectory(t)
        else:
            ref, ref_rate, ref_acc = reference[0]
        dof = self.pattern.DOF
        ref_rate, ref_acc = ref_rate[:dof], ref_acc[:dof]
        error = self.pattern.pose_error(ref, pose)
        if self._last_feasible:
            limit = self.settings.integral_limit
            step = error * self.settings.sample_time
            self.integral = np.clip(self.integral + step, -limit, limit)
        acc = self._kp * error + self._kd * (ref_rate - velocity) + self._ki * self.integral
        if self.settings.feedforward:
            acc = acc + ref_acc
        return acc

    def wrench(self, acceleration: np.ndarray, pose=None, velocity=None) -> np.ndarray:
        """Wrench the cables must supply for a desired acceleration, at the pose and rate
        (their velocity terms; the plane has none, and needs neither) [N, N·m]."""
        if (pose is None or velocity is None) and self.pattern is not planar:
            raise ValueError(f"wrench: a {self.pattern.NAME} robot's needs the pose and rate")
        return self.pattern.inertial_wrench(self._body, pose, velocity, acceleration, self.gravity)

    def command(self, t: float, pose: np.ndarray, velocity: np.ndarray, reference=None) -> Command:
        """Cable forces to hold over the next sample time (reference as in
        ``desired_acceleration``)."""
        acceleration = self.desired_acceleration(t, pose, velocity, reference)
        w = self.wrench(acceleration, pose, velocity)
        dist: ForceDistribution = improved_closed_form(
            self.robot.structure_matrix(pose), w, self.f_min, self.f_max
        )
        self._last_feasible = dist.feasible
        self._last_wrench = w
        if not dist.feasible and self.stop_on_infeasible:
            raise InfeasibleWrenchError(self.infeasible_message(t, pose))
        return Command(dist.forces, dist.feasible, w, dist.clamped)

    def infeasible_message(self, t: float, pose: np.ndarray, state=None) -> str:
        return infeasible_message(t, pose, self._last_wrench, self.f_min, self.f_max)

    def compiled(self) -> CompiledPID:
        """The same controller as a compiled step (``cdpr.kernels.pid``)."""
        s, r = self.settings, self.robot
        dof = r.pattern.DOF
        gains = kernel.Gains(
            pattern=MARKERS[r.pattern.NAME],
            kp=np.asarray(s.gains.kp, dtype=float),
            kd=np.asarray(s.gains.kd, dtype=float),
            ki=np.asarray(s.gains.ki, dtype=float),
            feedforward=bool(s.feedforward),
            integral_limit=float(s.integral_limit),
            sample_time=float(s.sample_time),
        )
        if r.pattern is planar:
            params = kernel.PlanarPIDParams(
                gains, r.anchors, r.attachments, float(r.mass), float(r.inertia),
                float(self.gravity), float(self.f_min), float(self.f_max),
                np.empty((3, r.n_cables)), np.empty(r.n_cables, dtype=np.bool_),
            )  # fmt: skip
        else:
            params = kernel.PIDParams(
                gains=gains,
                anchors=r.anchors,
                attachments=r.attachments,
                mass=float(r.mass),
                inertia=np.ascontiguousarray(r.inertia),
                com=r.com,
                gravity=float(self.gravity),
                f_min=float(self.f_min),
                f_max=float(self.f_max),
                **kernel.scratch(r.n_cables, dof),
            )
        return CompiledPID(
            kernel.pid_step if r.pattern is planar else kernel.pid_step_any,
            params,
            kernel.initial_state(dof),
            name=self.name,
            stop_on_infeasible=self.stop_on_infeasible,
            checked=False,  # cdpr's own step: unchecked, at full speed
        )


def make(scenario, robot: Robot, trajectory: Trajectory) -> CartesianPID:
    """The scenario's Cartesian PID."""
    c = scenario.cables
    return CartesianPID(
        robot,
        trajectory,
        scenario.controller_settings(),
        c.f_min,
        c.f_max,
        scenario.simulation.gravity,
    )
