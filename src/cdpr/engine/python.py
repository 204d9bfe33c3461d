"""The readable reference loop: one controller tick per iteration, in Python.

It runs any system, including open-loop runs (held lengths or prescribed tensions) and
controllers that have only a Python face; the compiled loop (``compiled``) is tested against it.
A controller gets read-only views of the pose, velocity and reference (a write raises
numpy's ValueError in the controller, and the state and the record stay true), and its forces
are checked: not one finite force per cable, or an exception from a user's controller, ends
the run (``ControllerError``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..controllers import ControllerError, InfeasibleWrenchError
from ..controllers.checked import forces_message, raised_message
from ..plants.base import PlantError
from ..step_inputs import StepInputError
from .reference import References


class PythonLoop:
    """Runs a System's ticks into a Recorder; ``t`` is the time of the tick being run. The
    controller is reset before (``simulate.run``)."""

    def __init__(self, system, recorder, progress: Callable[[int, int], None] | None) -> None:
        self.system, self.recorder, self.progress = system, recorder, progress
        self.t = 0.0

    def run(self, state: np.ndarray, open_loop=None) -> np.ndarray:
        system, rec = self.system, self.recorder
        plant, controller, recording = system.plant, system.controller, system.recording
        ts, ticks = recording.sample_time, recording.ticks
        offsets = getattr(controller, "reference_offsets", (0.0,))
        references = References(system.trajectory, ts, offsets, ticks)
        lengths = plant.initial_lengths.copy() if isinstance(open_loop, str) else None
        start = system.start
        geometry = system.robot.pattern
        d, body = geometry.DIMENSION, geometry.POSE_SIZE + geometry.DOF
        low, high = system.limits.box[:d], system.limits.box[d:]
        stop_infeasible = getattr(controller, "stop_on_infeasible", False)
        n = system.robot.n_cables
        name = getattr(controller, "name", type(controller).__name__)
        users = controller is not None and not type(controller).__module__.startswith("cdpr.")
        for k in range(ticks + 1):  # the last pass records the final state only
            self.t = t = k * ts
            pose, velocity = map(_read_only, plant.pose_velocity(state))
            if controller is not None:
                row = references.row(k)
                try:
                    command = controller.command(t, pose, velocity, row)
                except Exception as exc:
                    if not users:  # cdpr's own controllers raise what simulate handles
                        raise
                    raise ControllerError(raised_message(name, t, exc)) from exc
                forces, feasible = np.asarray(command.forces, dtype=float), command.feasible
                wrong = forces_message(name, t, forces, n)
                if wrong is not None:
                    raise ControllerError(wrong)
                if not feasible and stop_infeasible:
                    raise InfeasibleWrenchError(controller.infeasible_message(t, pose))
                reference = row[0, 0]
            else:
                reference, feasible = start, True
                forces = (
                    plant.tensions_for_lengths(state, lengths)
                    if lengths is not None
                    else np.asarray(open_loop(t), dtype=float)
                )
            if k % recording.every == 0 or k == ticks:
                outputs = (
                    taken(plant.outputs_lengths, state, lengths)
                    if lengths is not None
                    else taken(plant.outputs, state, forces)
                )
                rec.add(t, pose, velocity, reference, forces, feasible, outputs)
            if k % recording.shape_every == 0:
                rec.add_shape(t, plant.cable_shapes(state, recording.shape_points))
            if k == ticks:
                break
            state = (
                taken(plant.advance_lengths, state, lengths)
                if lengths is not None
                else taken(plant.advance, state, forces)
            )
            if not np.all(np.isfinite(state[:body])):
                raise PlantError("the end-effector state is not finite")
            if np.any(state[:d] < low) or np.any(state[:d] > high):
                raise PlantError(runaway_message(state[:d]))
            if self.progress is not None and (k % 100 == 0 or k == ticks - 1):
                self.progress(k + 1, ticks)
        return state


def runaway_message(position: np.ndarray) -> str:
    """The message of an EE that left the frame at ``position`` [m]."""
    where = ", ".join(f"{x:.4g}" for x in position)
    return f"the end-effector left the frame (runaway): at ({where}) m"


def _read_only(array) -> np.ndarray:
    """A read-only view of ``array`` (the array itself stays writable)."""
    view = np.asarray(array, dtype=float).view()
    view.flags.writeable = False
    return view


def taken(step, state: np.ndarray, u: np.ndarray):
    """A plant's ``step(state, u)`` (advance or outputs), a ``StepInputError`` (an input it
    cannot take: an open-loop input of the wrong size, non-finite forces) as a PlantError."""
    try:
        return step(state, u)
    except StepInputError as exc:
        raise PlantError(f"the plant cannot take the command: {exc}") from None
