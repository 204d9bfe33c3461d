"""``simulate``: build the System of a scenario, run it on an engine, return the Result.

The closed loop has a controller tick every sample time (zero-order hold) and the plant in
between. ``simulate`` also runs the plants open loop (direct dynamics): prescribed cable
forces, or, for plants that have them, unstretched lengths held at their initial values.
Failures (infeasible wrench under the ``error`` policy, a diverging plant, a controller's step
that fails) raise ``SimulationError`` carrying the partial result up to the failure; a Ctrl-C
raises ``SimulationInterrupted`` (a KeyboardInterrupt) carrying what was computed.
"""

from __future__ import annotations

import hashlib
import inspect
import time as _time
import warnings as python_warnings
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

import numpy as np

from . import events
from .controllers import Controller, ControllerError, InfeasibleWrenchError, user
from .diagnosis import explain
from .engine import compiled
from .engine.python import PythonLoop
from .engine.recorder import Recorder
from .picklable import PicklableError
from .plants import DEFAULT_PLANT, Plant
from .plants.base import PlantError
from .plants.equilibrium import EquilibriumError
from .provenance import versions
from .results import Result
from .system import System, build
from .waypoints import WaypointPath

OpenLoop = str | Callable[[float], np.ndarray] | None
Progress = Callable[[int, int], None]
ENGINES = ("auto", "compiled", "python")


class SimulationError(PicklableError, RuntimeError):
    """A run that stopped early; ``result`` holds everything computed up to the failure."""

    def __init__(self, message: str, result: Result) -> None:
        super().__init__(message)
        self.result = result


class SimulationInterrupted(KeyboardInterrupt):
    """A run stopped by a Ctrl-C (a KeyboardInterrupt, so that it stops what called the run
    too); ``result`` holds what was computed (status "interrupted"), ``interrupt`` the
    KeyboardInterrupt that stopped it (a subclass for a SIGTERM, say)."""

    def __init__(self, message: str, result: Result, interrupt: BaseException | None = None):
        super().__init__(message)
        self.result = result
        self.interrupt = interrupt

    def __reduce__(self):
        return type(self), (str(self), self.result, self.interrupt)


def simulate(
    scenario,
    plant: str | Plant = DEFAULT_PLANT,
    *,
    open_loop: OpenLoop = None,
    initial_offset: tuple[float, ...] | None = None,
    progress: Progress | None = None,
    engine: str = "auto",
    controller: Controller | None = None,
) -> Result:
    """Run ``scenario`` against ``plant`` (a registered name or a plant object) for its
    duration.

    open_loop: None (closed loop), ``"lengths"`` (unstretched lengths held at their initial
    values; massive plant), or a callable t [s] ↦ tensions [N].
    initial_offset: displacement of the EE from the start pose at t = 0, one entry per degree
    of freedom: (δy, δz, δθ) [m, m, rad] in the plane, (δp, δφ) [m, rad] in space (δφ a
    rotation vector in the fixed frame).
    progress: called as ``progress(done_ticks, total_ticks)`` during the run.
    engine: "compiled" runs the whole loop compiled (controller and plant need compiled faces:
    the built-in ones, or a ``cdpr.CompiledController``); "python" runs the readable reference
    loop (any controller, plant or open loop); "auto" picks "compiled" when it applies.
    controller: a user controller (default: the scenario's ``controller.kind``): a
    ``cdpr.CompiledController``, or any object with ``command(t, pose, velocity, reference)``
    returning an object with ``forces`` [N] (n,) and ``feasible`` (Python loop).
    """
    if engine not in ENGINES:
        raise ValueError(f"engine = {engine!r}: choose 'auto', 'compiled' or 'python'")
    if controller is not None and open_loop is not None:
        raise ValueError("give either a controller or an open_loop input, not both")
    if controller is not None:
        _check_controller(controller)
    _check_open_loop(open_loop)
    system = build(scenario, plant, controller, closed_loop=open_loop is None)
    return run(system, open_loop, initial_offset, progress, engine)


def run(
    system: System,
    open_loop: OpenLoop = None,
    initial_offset: tuple[float, ...] | None = None,
    progress: Progress | None = None,
    engine: str = "auto",
) -> Result:
    """Run a built System (see ``simulate`` for the arguments)."""
    entered = _time.perf_counter()
    _check_open_loop(open_loop)
    _check_offset(initial_offset, system.robot.pattern)
    if isinstance(open_loop, str) and not hasattr(system.plant, "advance_lengths"):
        raise ValueError(
            f"open_loop = {open_loop!r}: plant {system.plant.name} has no unstretched lengths "
            "to hold; use a callable t ↦ tensions [N]"
        )
    can_compile = open_loop is None and compiled.supports(system)
    if engine == "compiled" and not can_compile:
        raise ValueError(
            "engine = 'compiled' needs a controller and a plant with compiled faces (the "
            "built-in ones or a cdpr.CompiledController); use engine='python' for open-loop "
            "runs and controllers or plants written in Python"
        )
    use_compiled = can_compile and engine != "python"
    _check_cables(system)
    plant, scenario = system.plant, system.scenario
    toml = scenario.to_toml()
    metadata: dict[str, Any] = {
        "scenario_name": scenario.name,
        "scenario": toml,
        "scenario_sha256": hashlib.sha256(toml.encode()).hexdigest(),
        "plant": plant.name,
        "plant_style": {
            "label": getattr(plant, "label", plant.name),
            "color": getattr(plant, "color", None),
        },
        "engine": "compiled" if use_compiled else "python",
        "open_loop": _describe(open_loop),
        "controller": _controller_name(system.controller),
        "controller_kind": system.controller_kind,
        "controller_source": user.source(system.controller_kind or ""),
        "controller_length_law": _inverted_law(system.controller),
        "waypoints": _waypoints(system.trajectory.path),
        "initial_offset": list(initial_offset) if initial_offset is not None else None,
        "sample_time": system.recording.sample_time,
        "limits": [system.limits.f_min, system.limits.f_max],
        "anchors": system.robot.anchors.tolist(),
        "attachments": system.robot.attachments.tolist(),
        "versions": versions(),
    }
    start = system.start
    try:
        state = plant.initial_state(start)
    except (PlantError, EquilibriumError) as exc:
        message = f"plant {plant.name} cannot start at the pose {np.round(start, 6)}: {exc}"
        metadata.update(status="failed", message=message, events=[])
        empty = Recorder(0, system.robot.n_cables, 0, 1, system.robot.pattern).result(metadata)
        raise SimulationError(message, empty) from exc
    if initial_offset is not None:
        state = state.copy()
        geometry = system.robot.pattern
        size = geometry.POSE_SIZE
        state[:size] = geometry.displaced(state[:size], np.asarray(initial_offset, dtype=float))
    metadata["integration"] = asdict(plant.integration)
    recorder = Recorder.for_system(system)
    setup = _setup_events(system)
    loop = PythonLoop(system, recorder, progress)
    controller = system.controller
    try:  # a controller may carry a model that must start (the model-based one's equilibrium)
        prepared = compiled.prepare(system) if use_compiled else None
        if prepared is None and hasattr(controller, "reset"):
            controller.reset()
    except (PlantError, EquilibriumError) as exc:
        name = _controller_name(controller)
        message = f"controller {name} cannot start at the pose {np.round(start, 6)}: {exc}"
        metadata.update(status="failed", message=message, events=[])
        empty = Recorder(0, system.robot.n_cables, 0, 1, system.robot.pattern).result(metadata)
        raise SimulationError(message, empty) from exc
    if prepared is not None:
        compiled.load_loop(prepared, state, recorder)
    began = _time.perf_counter()
    metadata["setup_time"] = began - entered  # the start state and the kernels' compilation
    try:
        if use_compiled:
            compiled.run(system, prepared, state, recorder, progress)
        else:
            loop.run(state, open_loop)
    except KeyboardInterrupt as interrupt:  # Ctrl-C: between two compiled slices, any tick
        metadata["integration"]["notes"].update(_optional(plant, "notes"))
        metadata.update(status="interrupted", wall_time=_time.perf_counter() - began)
        partial = recorder.result(metadata)
        reached = float(partial.t[-1]) if len(partial.t) else 0.0
        by = "Ctrl-C" if type(interrupt) is KeyboardInterrupt else type(interrupt).__name__
        message = f"interrupted ({by}) after t = {reached:.4f} s"
        partial.metadata["message"] = message
        partial.metadata["events"] = setup + _run_events(system, partial)
        raise SimulationInterrupted(message, partial, interrupt) from None
    except (InfeasibleWrenchError, PlantError, ControllerError) as exc:
        metadata["integration"]["notes"].update(_optional(plant, "notes"))
        t = getattr(exc, "time", loop.t)
        message = str(exc)
        if isinstance(exc, PlantError):
            message = f"plant {plant.name} failed during the tick at t = {t:.4f} s: {message}"
        metadata.update(status="failed", message=message, wall_time=_time.perf_counter() - began)
        partial = recorder.result(metadata)
        partial.metadata["events"] = setup + _run_events(system, partial)
        if isinstance(exc, PlantError):
            message += f"\n  why: {explain(system, partial, t, exc)}"
            partial.metadata["message"] = message
        partial.metadata["events"].append(
            {"kind": "failure", "time": float(t), "cable": None, "message": message}
        )
        raise SimulationError(message, partial) from exc
    metadata.update(status="ok", message="", wall_time=_time.perf_counter() - began)
    metadata["integration"]["notes"].update(_optional(plant, "notes"))
    result = recorder.result(metadata)
    result.metadata["events"] = setup + _run_events(system, result)
    return result


def _optional(plant, method: str, *args) -> Any:
    """A plant's optional method (``Plant`` protocol), or an empty answer where it has none."""
    found = getattr(plant, method, None)
    return found(*args) if callable(found) else ({} if method == "notes" else [])


def _run_events(system: System, result: Result) -> list[dict[str, Any]]:
    found = events.detect(result, system.limits, system.robot)
    return found + _optional(system.plant, "events", result)


def _setup_events(system: System) -> list[dict[str, Any]]:
    """Events about the plant's set-up (also issued as Python warnings)."""
    found = events.step_events(system.plant.integration, system.limits) + list(
        _optional(system.plant, "setup_events")
    )
    for event in found:
        python_warnings.warn(event["message"], RuntimeWarning, stacklevel=4)
    return found


def _check_controller(controller) -> None:
    command = getattr(controller, "command", None)
    if not callable(command):
        raise ValueError("controller: needs a command(t, pose, velocity, reference) method")
    try:
        inspect.signature(command).bind(0.0, None, None, None)
    except TypeError:
        raise ValueError(
            "controller: command must accept (t, pose, velocity, reference); the reference "
            "(offsets, 3, POSE_SIZE) holds the pose, rate and acceleration references"
        ) from None
    except ValueError:  # no signature to inspect (e.g. a builtin): let the call decide
        pass


def _check_cables(system: System) -> None:
    """A compiled controller writes as many forces as the robot has cables."""
    size = getattr(system.controller, "forces_size", None)
    n = system.robot.n_cables
    if callable(size) and size() != n:
        from .kernels.protocol import PluginArgumentError

        raise PluginArgumentError(
            f"controller {_controller_name(system.controller)}: cables = {size()}: the "
            f"scenario's robot has {n} cables; the step writes one force per cable"
        )


def _check_offset(offset, geometry) -> None:
    """A ValueError unless ``offset`` is None or one finite number per degree of freedom."""
    if offset is None:
        return
    values = np.asarray(offset, dtype=float)
    if values.shape != (geometry.DOF,) or not np.all(np.isfinite(values)):
        raise ValueError(
            f"initial_offset = {offset!r}: {geometry.DOF} finite numbers for a "
            f"{geometry.NAME} robot (a displacement of its pose, one per degree of freedom)"
        )


def _check_open_loop(open_loop: OpenLoop) -> None:
    if isinstance(open_loop, str):
        if open_loop != "lengths":
            raise ValueError(
                f"open_loop = {open_loop!r}: use 'lengths' (plants with unstretched lengths) "
                "or a callable t ↦ tensions [N]"
            )
    elif open_loop is not None and not callable(open_loop):
        raise ValueError(f"open_loop = {open_loop!r}: must be None, 'lengths' or a callable")


def _inverted_law(controller) -> str:
    """The length law a compensating controller inverts ("paper" or "exact"), else ""."""
    limits = getattr(controller, "limits", None)
    paper = getattr(limits, "paper_law", None)
    return "" if paper is None else ("paper" if paper else "exact")


def _waypoints(path) -> dict[str, Any] | None:
    """A waypoint path's points [m] (robot.scale applied) and how they were joined, else
    None (``Result.waypoints``; a result without the key predates the polyline)."""
    if not isinstance(path, WaypointPath):
        return None
    return {"points": [list(p) for p in path.points], "interpolation": path.interpolation}


def _controller_name(controller) -> str | None:
    if controller is None:
        return None
    return getattr(controller, "name", type(controller).__name__)


def _describe(open_loop: OpenLoop) -> str:
    if open_loop is None:
        return "closed loop"
    if isinstance(open_loop, str):
        return open_loop
    return f"prescribed tensions: {getattr(open_loop, '__name__', type(open_loop).__name__)}"
