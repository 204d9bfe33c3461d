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
from typing import Any, Protocol

import numpy as np

from . import events
from .control import CartesianPID, InfeasibleWrenchError
from .plants import Plant, make_plant
from .plants.base import PlantError
from .plants.equilibrium import EquilibriumError
from .provenance import versions
from .results import Result
from .scenario import Scenario

OpenLoop = str | Callable[[float], np.ndarray] | None
Progress = Callable[[int, int], None]


class Controller(Protocol):
    """What the Python loop needs of a controller (``cdpr.CartesianPID`` is one)."""

    def command(self, t: float, pose: np.ndarray, velocity: np.ndarray) -> Any: ...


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
        self.max = np.zeros((size, n))
        self.feasible = np.ones(size, dtype=bool)
        self.slack = np.zeros((size, n), dtype=bool)
        self.ks = 0
        self.shape_time = np.zeros(shape_size)
        self.shapes = np.zeros((shape_size, n, shape_points, 2))

    def add(self, t, pose, velocity, reference, commanded, feasible, outputs) -> None:
        k = self.k
        self.t[k], self.pose[k], self.velocity[k], self.reference[k] = t, pose, velocity, reference
        self.commanded[k], self.feasible[k] = commanded, feasible
        self.end[k], self.min[k], self.slack[k], self.max[k] = (
            outputs.end_tensions,
            outputs.min_tensions,
            outputs.slack,
            outputs.max_tensions,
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
            self.max[:k],
        )


Engine = str  # "auto", "compiled" or "python"


def simulate(
    scenario: Scenario,
    plant: str | Plant = "massless",
    *,
    open_loop: OpenLoop = None,
    initial_offset: tuple[float, float, float] | None = None,
    progress: Progress | None = None,
    engine: Engine = "auto",
    controller: Controller | None = None,
) -> Result:
    """Run ``scenario`` against ``plant`` for ``scenario.duration``.

    open_loop: None (closed loop with the scenario's controller), ``"lengths"`` (unstretched
    lengths held at their initial values; massive plant), or a callable t [s] ↦ tensions [N].
    initial_offset [m, m, rad]: displacement of the EE from the start pose at t = 0.
    progress: called as ``progress(done_ticks, total_ticks)`` during the run.
    engine: "compiled" runs the closed loop of the built-in controller and plants as one
    compiled loop; "python" runs the readable reference loop (any plant, any open loop, any
    controller); "auto" picks "compiled" when it applies.
    controller: a user controller (default: the scenario's Cartesian PID), any object with
    ``command(t, pose, velocity)`` returning an object with ``forces`` [N] (n,) and
    ``feasible`` (like ``cdpr.CartesianPID``); it runs on the Python loop.
    """
    from . import compiled

    if engine not in ("auto", "compiled", "python"):
        raise ValueError(f"engine = {engine!r}: choose 'auto', 'compiled' or 'python'")
    model = make_plant(scenario, plant) if isinstance(plant, str) else plant
    if controller is not None and open_loop is not None:
        raise ValueError("give either a controller or an open_loop input, not both")
    if controller is not None and not callable(getattr(controller, "command", None)):
        raise ValueError("controller: needs a command(t, pose, velocity) method")
    can_compile = open_loop is None and controller is None and compiled.supports(model)
    if engine == "compiled" and not can_compile:
        raise ValueError(
            "engine = 'compiled' runs the built-in controller with the massless or massive "
            "plant only; use engine='python' for open-loop runs and user-supplied plants"
        )
    use_compiled = can_compile and engine != "python"
    robot = scenario.make_robot()
    trajectory = scenario.make_trajectory()
    ts = scenario.controller.sample_time
    ticks = max(1, int(np.ceil(scenario.duration / ts - 1e-9)))
    every = scenario.simulation.record_every
    shape_every = scenario.massive.shape_every
    points = scenario.massive.shape_points

    start = trajectory(0.0)[0]
    try:
        state = model.initial_state(start)
    except (PlantError, EquilibriumError) as exc:
        message = f"plant {model.name} cannot start at the pose {np.round(start, 6)}: {exc}"
        empty = _Recorder(0, robot.n_cables, 0, 1).result(
            {
                "scenario_name": scenario.name,
                "scenario": scenario.to_toml(),
                "plant": model.name,
                "status": "failed",
                "message": message,
                "versions": versions(),
                "events": [],
            }
        )
        raise SimulationError(message, empty) from exc
    if initial_offset is not None:
        state = state.copy()
        state[:3] += np.asarray(initial_offset, dtype=float)

    if isinstance(open_loop, str):
        if open_loop != "lengths" or not hasattr(model, "advance_lengths"):
            raise ValueError(
                f"open_loop = {open_loop!r}: use 'lengths' (plants with unstretched lengths: "
                "massive) or a callable t ↦ tensions [N]"
            )
    elif open_loop is not None and not callable(open_loop):
        raise ValueError(f"open_loop = {open_loop!r}: must be None, 'lengths' or a callable")

    records = ticks // every + 1 + (ticks % every != 0)  # multiples of every, and the last
    recorder = _Recorder(records, robot.n_cables, ticks // shape_every + 1, points)
    metadata: dict[str, Any] = {
        "scenario_name": scenario.name,
        "scenario": scenario.to_toml(),
        "plant": model.name,
        "engine": "compiled" if use_compiled else "python",
        "integration": asdict(model.integration),
        "open_loop": _describe(open_loop),
        "controller": type(controller).__name__ if controller is not None else "CartesianPID",
        "initial_offset": list(initial_offset) if initial_offset is not None else None,
        "sample_time": ts,
        "versions": versions(),
    }
    span = np.ptp(robot.anchors, axis=0)
    box = np.concatenate(
        [robot.anchors.min(axis=0) - 0.5 * span, robot.anchors.max(axis=0) + 0.5 * span]
    )
    loop = _Loop(
        model,
        scenario,
        trajectory,
        start,
        ticks,
        every,
        shape_every,
        points,
        recorder,
        box,
        progress,
    )
    warnings = _step_warnings(model, scenario)
    began = _time.perf_counter()
    try:
        if use_compiled:
            compiled.run_loop(
                model,
                state,
                trajectory,
                scenario.controller_settings(),
                scenario.cables.f_min,
                scenario.cables.f_max,
                ticks,
                every,
                shape_every,
                np.linspace(0.0, 1.0, points),
                recorder,
                box,
                progress,
            )
        else:
            loop.run(state, open_loop, controller)
    except (InfeasibleWrenchError, PlantError) as exc:
        _note_fallbacks(model, metadata)
        t = getattr(exc, "time", loop.t)
        message = str(exc)
        if isinstance(exc, PlantError):
            message = f"plant {model.name} failed during the tick at t = {t:.4f} s: {message}"
        metadata.update(status="failed", message=message, wall_time=_time.perf_counter() - began)
        partial = recorder.result(metadata)
        partial.metadata["events"] = (
            warnings
            + events.detect(partial, scenario)
            + [{"kind": "failure", "time": float(t), "cable": None, "message": message}]
        )
        raise SimulationError(message, partial) from exc
    metadata.update(status="ok", message="", wall_time=_time.perf_counter() - began)
    _note_fallbacks(model, metadata)
    result = recorder.result(metadata)
    result.metadata["events"] = warnings + events.detect(result, scenario)
    return result


def _note_fallbacks(model, metadata: dict[str, Any]) -> None:
    """Record how many ticks the exponential integrator handed to RK4 (slack cables)."""
    if hasattr(model, "fallback_ticks") and model.integration.scheme == "etdrk4":
        metadata["integration"]["notes"]["etd_fallback_ticks"] = model.fallback_ticks


def _step_warnings(model, scenario) -> list[dict[str, Any]]:
    """Events about the plant step chosen at set-up (also issued as Python warnings)."""
    import warnings as python_warnings

    from .integrate import RK4_STABILITY_LIMIT

    info = model.integration
    found = []
    if info.step < scenario.simulation.min_step:
        found.append(
            {
                "kind": "small-step",
                "time": 0.0,
                "cable": None,
                "value": info.step,
                "message": f"plant step {info.step:.3g} s ({info.substeps} substeps per "
                f"tick) is below simulation.min_step = "
                f"{scenario.simulation.min_step:g} s: the run will be slow",
            }
        )
    omega_step = float(info.notes.get("omega_step", 0.0))
    if info.scheme == "rk4" and omega_step > RK4_STABILITY_LIMIT:
        found.append(
            {
                "kind": "unstable-step",
                "time": 0.0,
                "cable": None,
                "value": omega_step,
                "message": f"|ω_max h| = {omega_step:.2f} exceeds RK4's stability limit "
                f"{RK4_STABILITY_LIMIT:.2f} with {info.substeps} substeps per "
                'tick: expect divergence (use simulation.substeps = "auto")',
            }
        )
    for event in found:
        python_warnings.warn(event["message"], RuntimeWarning, stacklevel=3)
    return found


class _Loop:
    """The readable reference loop: one controller tick per iteration, in Python."""

    def __init__(
        self,
        model,
        scenario,
        trajectory,
        start,
        ticks,
        every,
        shape_every,
        points,
        recorder,
        box,
        progress,
    ) -> None:
        self.model, self.scenario, self.trajectory = model, scenario, trajectory
        self.start, self.ticks, self.every = start, ticks, every
        self.shape_every, self.points, self.recorder = shape_every, points, recorder
        self.box, self.progress = box, progress
        self.t = 0.0

    def run(self, state: np.ndarray, open_loop: OpenLoop, controller=None) -> np.ndarray:
        model, scenario, rec = self.model, self.scenario, self.recorder
        ts = scenario.controller.sample_time
        lengths = None
        if open_loop is None and controller is None:
            controller = CartesianPID(
                scenario.make_robot(),
                self.trajectory,
                scenario.controller_settings(),
                scenario.cables.f_min,
                scenario.cables.f_max,
                scenario.simulation.gravity,
            )
        elif isinstance(open_loop, str):
            lengths = model.initial_lengths.copy()
        for k in range(self.ticks + 1):  # the last pass records the final state only
            self.t = t = k * ts
            pose, velocity = model.pose_velocity(state)
            if controller is not None:
                command = controller.command(t, pose, velocity)
                forces, feasible = command.forces, command.feasible
                reference = self.trajectory(t)[0]
            else:
                reference, feasible = self.start, True
                forces = (
                    model.tensions_for_lengths(state, lengths)
                    if lengths is not None
                    else np.asarray(open_loop(t), dtype=float)
                )
            if k % self.every == 0 or k == self.ticks:
                outputs = (
                    model.outputs_lengths(state, lengths)
                    if lengths is not None
                    else model.outputs(state, forces)
                )
                rec.add(t, pose, velocity, reference, forces, feasible, outputs)
            if k % self.shape_every == 0:
                rec.add_shape(t, model.cable_shapes(state, self.points))
            if k == self.ticks:
                break
            state = (
                model.advance_lengths(state, lengths)
                if lengths is not None
                else model.advance(state, forces)
            )
            if not np.all(np.isfinite(state[:6])):
                raise PlantError("the end-effector state is not finite")
            low, high = self.box[:2], self.box[2:]
            if np.any(state[:2] < low) or np.any(state[:2] > high):
                raise PlantError(
                    f"the end-effector left the frame (runaway): at ({state[0]:.4g}, "
                    f"{state[1]:.4g}) m"
                )
            if self.progress is not None and (k % 100 == 0 or k == self.ticks - 1):
                self.progress(k + 1, self.ticks)
        return state


def _describe(open_loop: OpenLoop) -> str:
    if open_loop is None:
        return "closed loop"
    if isinstance(open_loop, str):
        return open_loop
    return f"prescribed tensions: {getattr(open_loop, '__name__', type(open_loop).__name__)}"
