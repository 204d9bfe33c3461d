"""The step-wise face of cdpr's controllers: driven tick by tick from outside cdpr (another
simulator, a hardware loop), as the engines drive them.

    controller = cdpr.make_controller(scenario)   # no plant is built
    controller.reset()                             # the start of a run (a new one is ready)
    command = controller.step(t, pose, velocity)   # command.forces [N]: hold for one tick

``step`` checks its inputs (one-line ``StepInputError`` naming the argument, its value and
what is allowed) and samples the reference itself from the controller's trajectory, at the
fractions of the tick it wants (``reference_offsets``: the compensating controllers take the
middle and the end of the tick too); ``reference(t)`` gives that block, (offsets, 3,
POSE_SIZE): pose, rate and acceleration (sizes of the robot's motion pattern). ``command(t,
pose, velocity, reference)`` is what the engines call, unchecked. A plant that sets
unstretched lengths turns the forces into lengths by its length law:
``cdpr.cable.commanded_length``.
"""

from __future__ import annotations

from numbers import Real

import numpy as np

from ..geometry import planar
from ..step_inputs import StepInputError, kernel_array, vector


class Stepwise:
    """``step`` and ``reference`` for a controller with ``name``, ``reference_offsets``,
    ``trajectory`` (or None), ``settings.sample_time``, ``command`` and its own ``reset``."""

    def _geometry(self):
        """The motion pattern of the controller's robot (planar without one)."""
        robot = getattr(self, "robot", None)
        return planar if robot is None else robot.pattern

    def _reference_shape(self) -> tuple[int, int, int]:
        return (len(self.reference_offsets), 3, self._geometry().POSE_SIZE)

    def reference(self, t: float) -> np.ndarray:
        """The reference at the tick starting at t [s], at the controller's offsets:
        (offsets, 3, POSE_SIZE) pose, rate and acceleration [m, rad and their rates]."""
        trajectory = getattr(self, "trajectory", None)
        if trajectory is None:
            raise StepInputError(
                f"controller {self.name}: it has no trajectory of its own; give step() the "
                f"reference, shape {self._reference_shape()}"
            )
        ts = self.settings.sample_time
        return trajectory.sample(float(t) + ts * np.asarray(self.reference_offsets, float))

    def step(self, t: float, pose, velocity, reference=None):
        """The ``Command`` for the tick starting at t [s] at the measured pose and velocity
        (the robot's pattern: (y, z, θ) and rates in the plane; (x, y, z, q) and (v, ω) in
        space); reference (offsets, 3, POSE_SIZE), default ``reference(t)``."""
        given = t
        number = np.asarray(t) if isinstance(t, Real | np.ndarray) else np.asarray(None)
        t = float(number) if number.ndim == 0 and number.dtype.kind in "iuf" else np.nan
        if not np.isfinite(t):
            raise StepInputError(f"t = {given!r}: give the tick's time in seconds, a finite number")
        geometry = self._geometry()
        if geometry.NAME == "planar":
            pose = vector("pose", pose, 3, "y, z [m], θ [rad]")
            velocity = vector("velocity", velocity, 3, "their rates [m/s, m/s, rad/s]")
        else:
            pose = vector("pose", pose, 7, "x, y, z [m], a quaternion qx, qy, qz, qw")
            velocity = vector("velocity", velocity, 6, "v [m/s] and ω [rad/s]")
        shape = self._reference_shape()
        if reference is None:
            reference = self.reference(t)
        else:
            try:
                reference = kernel_array(reference)
            except (TypeError, ValueError):
                reference = np.full((), np.nan)
            if reference.shape != shape or not np.all(np.isfinite(reference)):
                raise StepInputError(
                    f"reference has shape {reference.shape}: controller {self.name} wants "
                    f"{shape} finite numbers, the pose, rate and acceleration at the tick "
                    f"fractions {self.reference_offsets} (controller.reference(t) makes it)"
                )
        return self.command(float(t), pose, velocity, reference)
