"""The controller protocol: a Python face for the Python loop, a compiled face for the fast one.

Every controller has ``name``, ``reference_offsets`` (fractions of the tick at which the loop
samples the reference for it; the first is 0), ``stop_on_infeasible``, ``reset()`` and

    command(t, pose, velocity, reference) -> Command        (the Python loop calls this)
    compiled() -> CompiledController                        (optional: the compiled loop)

with t [s], pose (POSE_SIZE,) and velocity (DOF,) of the robot's motion pattern ((y, z, θ)
[m, m, rad] and rates in the plane; (x, y, z, q) and (v, ω) in space), reference (offsets, 3,
POSE_SIZE) the pose, rate and acceleration references at the offsets.
``CompiledController`` wraps a compiled step (``cdpr.kernels.protocol``) and serves both
loops.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, Protocol

import numpy as np

from ..kernels.protocol import (
    ControllerFace,
    PluginArgumentError,
    PluginError,
    controller_signature,
    first_class,
)
from . import checked


class InfeasiblePolicy(StrEnum):
    """What the controller does when no force distribution satisfies the limits."""

    ERROR = "error"  # stop the run with InfeasibleWrenchError
    CLAMP = "clamp"  # apply the clipped forces of the last square system and count the tick


class InfeasibleWrenchError(RuntimeError):
    """The controller asked for a wrench the cables cannot supply within their limits."""


@dataclass(frozen=True)
class Command:
    """One controller output: cable forces [N], feasibility; the wrench [N, N, N·m] and the
    clamped cables where the controller knows them."""

    forces: np.ndarray
    feasible: bool
    wrench: np.ndarray | None = None
    clamped: tuple[int, ...] = ()


class Controller(Protocol):
    """What the engines need of a controller; a controller with a compiled face also has
    ``compiled() -> CompiledController`` (called once per run, before it starts)."""

    name: str
    reference_offsets: tuple[float, ...]
    stop_on_infeasible: bool

    def reset(self) -> None: ...

    def command(
        self, t: float, pose: np.ndarray, velocity: np.ndarray, reference: np.ndarray
    ) -> Command: ...

    def infeasible_message(self, t: float, pose: np.ndarray, state=None) -> str: ...


class ControllerError(RuntimeError):
    """A controller's step failed during a run: a checked step raised, or a controller
    commanded a non-finite force (or not one per cable). ``cdpr.simulate`` ends the run as
    failed, with the partial result; ``time`` is the tick's."""


MAX_OFFSETS = 64
"""Reference offsets a compiled step may ask for (each adds 8192 × 72 bytes to a chunk)."""


@dataclass
class CompiledController:
    """A controller given by a compiled step (numba ``@njit``) with the protocol of
    ``cdpr.kernels.protocol``: ``step(params, state, t, pose, velocity, reference, forces)
    -> feasible``.

    params: a NamedTuple of what the step needs (gains, robot, scratch arrays); state: the
    initial memory (k,) float64, copied at the start of every run; reference_offsets: tick
    fractions in [0, 1] at which the step wants the reference (the first must be 0);
    stop_on_infeasible: stop the run when the step reports infeasible forces; cables: how many
    forces the step writes, the robot's cable count (default: the rows of ``params.anchors``);
    checked: run the step in checked mode (``cdpr.controllers.checked``: bounds checks, pose,
    velocity and reference read-only, the forces checked finite every tick; a failure ends the
    run as failed, naming the tick), the default; ``checked=False`` runs it as cdpr's own
    controllers run, unchecked (``docs/performance.md`` has what the checks cost). Each
    argument is checked here (``PluginArgumentError``, one line). Runs in the compiled loop and,
    step by step from Python, in the Python loop (``command``, which a loop outside cdpr can
    call too: it has no trajectory of its own, so it takes the reference rows).
    """

    step: Any
    params: Any
    state: np.ndarray = field(default_factory=lambda: np.zeros(0))
    name: str = "compiled"
    reference_offsets: tuple[float, ...] = (0.0,)
    stop_on_infeasible: bool = False
    cables: int | None = None
    checked: bool = True

    def __post_init__(self) -> None:
        if not (hasattr(self.step, "get_compile_result") and hasattr(self.step, "py_func")):
            raise PluginError(
                f"CompiledController: step = {_shown(self.step)} is not a numba-compiled "
                "function (decorate it with @njit)"
            )
        if not isinstance(self.name, str) or not self.name:
            raise PluginArgumentError(
                f"CompiledController: name = {_shown(self.name)}: give a label, non-empty text"
            )
        for flag in ("stop_on_infeasible", "checked"):
            value = getattr(self, flag)
            if not isinstance(value, bool | np.bool_):
                raise PluginArgumentError(
                    f"CompiledController: {flag} = {_shown(value)}: give True or False"
                )
            setattr(self, flag, bool(value))
        self.state = _initial_state(self.state)
        self.reference_offsets = _offsets(self.reference_offsets)
        self.cables = _cables(self.cables, self.params)
        self.reset()

    def reset(self) -> None:
        self.current = self.state.copy()

    def compiled(self) -> CompiledController:
        return self

    def face(self) -> ControllerFace:
        """The compiled face with a fresh copy of the initial state (in checked mode: the
        step's checked wrapper, its parameters and flags)."""
        self.reset()
        role = f"controller {self.name}"
        params = self.params
        if not self.checked:
            step = first_class(self.step, lambda: controller_signature(params), role)
            return ControllerFace(step, params, self.current)
        wrapped = self._checked_step()[1]
        flags = checked.new_flags()
        outer = checked.CheckedParams(params, flags)
        step = first_class(wrapped, lambda: controller_signature(outer), role)
        return ControllerFace(step, outer, self.current, flags)

    def command(self, t, pose, velocity, reference) -> Command:
        """One step from Python (the Python loop), on copies of pose, velocity and reference
        (read-only in checked mode, where a failure raises ``ControllerError``)."""
        forces = np.zeros(self.forces_size())
        t = float(t)
        if not self.checked:
            feasible = self.step(
                self.params,
                self.current,
                t,
                np.array(pose, dtype=float),
                np.array(velocity, dtype=float),
                np.array(reference, dtype=float),
                forces,
            )
            return Command(forces, bool(feasible))
        inner = self._checked_step()[0]
        inputs = (checked.read_only(pose), checked.read_only(velocity))
        try:
            feasible = inner(
                self.params, self.current, t, *inputs, checked.read_only(reference), forces
            )
        except Exception as exc:  # noqa: BLE001 - whatever the user's step raises
            raise ControllerError(checked.raised_message(self.name, t, exc)) from exc
        message = checked.forces_message(self.name, t, forces)
        if message is not None:
            raise ControllerError(message)
        return Command(forces, bool(feasible))

    def forces_size(self) -> int:
        """Number of cable forces the step writes."""
        return self.cables

    def _checked_step(self) -> tuple:
        """The step compiled checked and its wrapper (``checked.checked_step``), for the
        current params (typing them costs tens of µs: once, not every tick)."""
        found = getattr(self, "_checked", None)
        if found is None or found[0] is not self.params:
            role = f"controller {self.name}"
            found = self._checked = (
                self.params,
                *checked.checked_step(self.step, self.params, role),
            )
        return found[1:]

    def infeasible_message(self, t: float, pose: np.ndarray, state=None) -> str:
        """Why the run stopped at an infeasible tick; state: the controller's state then
        (default: the Python loop's)."""
        return (
            f"controller {self.name}: infeasible cable forces at t = {t:.4f} s: pose = "
            f"{np.array2string(pose, precision=4)}"
        )


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else f"a {type(value).__name__}"


def _is_real(value) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


def _initial_state(state) -> np.ndarray:
    try:
        array = np.asarray(state, dtype=float)
    except (TypeError, ValueError):
        array = None
    if array is None or array.ndim != 1:
        what = _shown(state) if array is None else f"an array of shape {array.shape}"
        raise PluginArgumentError(
            f"CompiledController: state = {what}: give the step's initial memory, a 1-D "
            "array of numbers (k,)"
        )
    return np.ascontiguousarray(array)


def _offsets(offsets) -> tuple[float, ...]:
    allowed = f"give 1 to {MAX_OFFSETS} tick fractions in [0, 1], the first 0.0"
    if isinstance(offsets, str | bytes) or not isinstance(offsets, Sequence | np.ndarray):
        raise PluginArgumentError(
            f"CompiledController: reference_offsets = {_shown(offsets)}: {allowed}"
        )
    values = tuple(offsets)
    if not 1 <= len(values) <= MAX_OFFSETS:
        raise PluginArgumentError(
            f"CompiledController: reference_offsets has {len(values)} entries: {allowed}"
        )
    for i, value in enumerate(values):
        if not _is_real(value) or not 0.0 <= float(value) <= 1.0:
            raise PluginArgumentError(
                f"CompiledController: reference_offsets[{i}] = {_shown(value)}: {allowed}"
            )
    if float(values[0]) != 0.0:
        raise PluginArgumentError(
            f"CompiledController: reference_offsets = {values}: the first offset must be 0.0"
        )
    return tuple(float(v) for v in values)


def _cables(cables, params) -> int:
    if cables is not None:
        if not isinstance(cables, int | np.integer) or isinstance(cables, bool | np.bool_):
            cables = _shown(cables)
        elif cables >= 1:
            return int(cables)
        raise PluginArgumentError(
            f"CompiledController: cables = {cables}: give the number of forces the step "
            "writes, a positive integer (or None: the rows of params.anchors)"
        )
    try:
        shape = np.shape(params.anchors)
    except Exception:  # noqa: BLE001 - no anchors, or anchors numpy cannot measure
        shape = ()
    if len(shape) != 2 or shape[0] < 1:
        raise PluginArgumentError(
            "CompiledController: cables = None and params has no anchors (n, 2) to count the "
            "cables by: give cables=n, the number of forces the step writes"
        )
    return int(shape[0])
