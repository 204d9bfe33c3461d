"""The closed loop: a controller tick every sample time (zero-order hold), the plant in between.

``simulate`` also runs the plants open loop (direct dynamics): prescribed cable forces, or, for
plants that have them, unstretched lengths held at their initial values. Failures (infeasible
wrench under the ``error`` policy, a diverging plant) raise ``SimulationError`` carrying the
partial result up to the failure.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

import numpy as np

from .control import CartesianPID, InfeasibleWrenchError
from .plants import Plant, make_plant
from .plants.base import PlantError
from .provenance import versions
from .results import Result
from .scenario import Scenario

OpenLoop = str | Callable[[float], np.ndarray] | None
Progress = Callable[[int, int], None]


class SimulationError(RuntimeError):
    """A run that stopped early; ``result`` holds everything computed up to the failure."""

    def __init__(self, message: str, result: Result) -> None:
        super().__init__(message)
        self.result = result


class _Recorder:
    """Preallocated arrays for the recorded ticks (time along axis 0)."""

    def __init__(self, size: int, n: int, shape_size: int, shape_points: int) -> None:
        self.k = 0
        self.t = np.zeros(size)
        self.pose = np.zeros((size, 3))
        self.velocity = np.zeros((size, 3))
        self.reference = np.zeros((size, 3))
        self.commanded = np.zeros((size, n))
        self.end = np.zeros((size, n))
        self.min = np.zeros((size, n))
        self.feasible = np.ones(size, dtype=bool)
        self.slack = np.zeros((size, n), dtype=bool)
        self.ks = 0
        self.shape_time = np.zeros(shape_size)
        self.shapes = np.zeros((shape_size, n, shape_points, 2))

    def add(self, t, pose, velocity, reference, commanded, feasible, outputs) -> None:
        k = self.k
        self.t[k], self.pose[k], self.velocity[k], self.reference[k] = t, pose, velocity, reference
        self.commanded[k], self.feasible[k] = commanded, feasible
        self.end[k], self.min[k], self.slack[k] = (
            outputs.end_tensions,
            outputs.min_tensions,
            outputs.slack,
        )
        self.k += 1

    def add_shape(self, t: float, shape: np.ndarray) -> None:
        self.shape_time[self.ks], self.shapes[self.ks] = t, shape
        self.ks += 1

    def result(self, metadata: dict[str, Any]) -> Result:
        k, ks = self.k, self.ks
        return Result(
            self.t[:k],
            self.pose[:k],
            self.velocity[:k],
            self.reference[:k],
            self.commanded[:k],
            self.end[:k],
            self.min[:k],
            self.feasible[:k],
            self.slack[:k],
            self.shape_time[:ks],
            self.shapes[:ks],
            metadata,
        )


def simulate(
    scenario: Scenario,
    plant: str | Plant = "massless",
    *,
    open_loop: OpenLoop = None,
    initial_offset: tuple[float, float, float] | None = None,
    progress: Progress | None = None,
) -> Result:
    """Run ``scenario`` against ``plant`` for ``scenario.duration``.

    open_loop: None (closed loop with the scenario's controller), ``"lengths"`` (unstretched
    lengths held at their initial values; massive plant), or a callable t [s] ↦ tensions [N].
    initial_offset [m, m, rad]: displacement of the EE from the start pose at t = 0.
    progress: called as ``progress(done_ticks, total_ticks)`` during the run.
    """
    model = make_plant(scenario, plant) if isinstance(plant, str) else plant
    robot = scenario.make_robot()
    trajectory = scenario.make_trajectory()
    ts = scenario.controller.sample_time
    ticks = max(1, int(np.ceil(scenario.duration / ts - 1e-9)))
    every = scenario.simulation.record_every
    shape_every = scenario.massive.shape_every
    points = scenario.massive.shape_points

    start = trajectory(0.0)[0]
    state = model.initial_state(start)
    if initial_offset is not None:
        state = state.copy()
        state[:3] += np.asarray(initial_offset, dtype=float)

    controller = None
    if open_loop is None:
        controller = CartesianPID(
            robot,
            trajectory,
            scenario.controller_settings(),
            scenario.cables.f_min,
            scenario.cables.f_max,
            scenario.simulation.gravity,
        )
    elif isinstance(open_loop, str):
        if open_loop != "lengths" or not hasattr(model, "advance_lengths"):
            raise ValueError(
                f"open_loop = {open_loop!r}: use 'lengths' (plants with unstretched lengths: "
                "massive) or a callable t ↦ tensions [N]"
            )
        lengths = model.initial_lengths.copy()
    elif not callable(open_loop):
        raise ValueError(f"open_loop = {open_loop!r}: must be None, 'lengths' or a callable")

    recorder = _Recorder(ticks // every + 1, robot.n_cables, ticks // shape_every + 1, points)
    metadata: dict[str, Any] = {
        "scenario_name": scenario.name,
        "scenario": scenario.to_toml(),
        "plant": model.name,
        "integration": asdict(model.integration),
        "open_loop": _describe(open_loop),
        "initial_offset": list(initial_offset) if initial_offset is not None else None,
        "sample_time": ts,
        "versions": versions(),
    }
    span = np.ptp(robot.anchors, axis=0)
    box_low = robot.anchors.min(axis=0) - 0.5 * span
    box_high = robot.anchors.max(axis=0) + 0.5 * span
    began = _time.perf_counter()
    t = 0.0
    try:
        for k in range(ticks + 1):  # the last pass records the final state only
            t = k * ts
            pose, velocity = model.pose_velocity(state)
            if controller is not None:
                command = controller.command(t, pose, velocity)
                forces, feasible = command.forces, command.feasible
                reference = trajectory(t)[0]
            else:
                reference = start
                feasible = True
                forces = (
                    model.tensions_for_lengths(state, lengths)
                    if isinstance(open_loop, str)
                    else np.asarray(open_loop(t), dtype=float)
                )
            if k % every == 0 or k == ticks:
                outputs = (
                    model.outputs_lengths(state, lengths)
                    if isinstance(open_loop, str)
                    else model.outputs(state, forces)
                )
                recorder.add(t, pose, velocity, reference, forces, feasible, outputs)
            if k % shape_every == 0:
                recorder.add_shape(t, model.cable_shapes(state, points))
            if k == ticks:
                break
            state = (
                model.advance_lengths(state, lengths)
                if isinstance(open_loop, str)
                else model.advance(state, forces)
            )
            if not np.all(np.isfinite(state[:6])):
                raise PlantError("the end-effector state is not finite")
            if np.any(state[:2] < box_low) or np.any(state[:2] > box_high):
                raise PlantError(
                    f"the end-effector left the frame (runaway): at ({state[0]:.4g}, "
                    f"{state[1]:.4g}) m"
                )
            if progress is not None and (k % 100 == 0 or k == ticks - 1):
                progress(k + 1, ticks)
    except (InfeasibleWrenchError, PlantError) as exc:
        message = str(exc)
        if isinstance(exc, PlantError):
            message = f"plant {model.name} failed during the tick at t = {t:.4f} s: {message}"
        metadata.update(status="failed", message=message, wall_time=_time.perf_counter() - began)
        raise SimulationError(message, recorder.result(metadata)) from exc
    metadata.update(status="ok", message="", wall_time=_time.perf_counter() - began)
    return recorder.result(metadata)


def _describe(open_loop: OpenLoop) -> str:
    if open_loop is None:
        return "closed loop"
    if isinstance(open_loop, str):
        return open_loop
    return f"prescribed tensions: {getattr(open_loop, '__name__', type(open_loop).__name__)}"
