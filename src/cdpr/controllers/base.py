"""The controller protocol: a Python face for the Python loop, a compiled face for the fast one.

Every controller has ``name``, ``reference_offsets`` (fractions of the tick at which the loop
samples the reference for it; the first is 0), ``stop_on_infeasible``, ``reset()`` and

    command(t, pose, velocity, reference) -> Command        (the Python loop calls this)
    compiled() -> CompiledController                        (optional: the compiled loop)

with t [s], pose and velocity (3,) [m, m, rad] and rates, reference (offsets, 3, 3) the pose,
rate and acceleration references at the offsets. ``CompiledController`` wraps a compiled step
(``cdpr.kernels.protocol``) and serves both loops.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, Protocol

import numpy as np

from ..kernels.protocol import ControllerFace, controller_signature, first_class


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


@dataclass
class CompiledController:
    """A controller given by a compiled step (numba ``@njit``) with the protocol of
    ``cdpr.kernels.protocol``: ``step(params, state, t, pose, velocity, reference, forces)
    -> feasible``.

    params: a NamedTuple of what the step needs (gains, robot, scratch arrays); state: the
    initial memory (k,) float64, copied at the start of every run; reference_offsets: tick
    fractions at which the step wants the reference (the first must be 0); stop_on_infeasible:
    stop the run when the step reports infeasible forces; cables: how many forces the step
    writes (default: the rows of ``params.anchors``). Runs in the compiled loop and, step by
    step from Python, in the Python loop (``command``, which a loop outside cdpr can call too:
    it has no trajectory of its own, so it takes the reference rows).
    """

    step: Any
    params: Any
    state: np.ndarray = field(default_factory=lambda: np.zeros(0))
    name: str = "compiled"
    reference_offsets: tuple[float, ...] = (0.0,)
    stop_on_infeasible: bool = False
    cables: int | None = None

    def __post_init__(self) -> None:
        self.state = np.ascontiguousarray(self.state, dtype=float)
        offsets = tuple(float(o) for o in self.reference_offsets)
        if not offsets or offsets[0] != 0.0:
            raise ValueError(f"reference_offsets = {offsets}: the first offset must be 0.0")
        self.reference_offsets = offsets
        self.reset()

    def reset(self) -> None:
        self.current = self.state.copy()

    def compiled(self) -> CompiledController:
        return self

    def face(self) -> ControllerFace:
        """The compiled face with a fresh copy of the initial state."""
        self.reset()
        params = self.params
        step = first_class(
            self.step, lambda: controller_signature(params), f"controller {self.name}"
        )
        return ControllerFace(step, self.params, self.current)

    def command(self, t, pose, velocity, reference) -> Command:
        """One step from Python (the Python loop)."""
        n = self.forces_size()
        forces = np.zeros(n)
        feasible = self.step(
            self.params,
            self.current,
            float(t),
            np.ascontiguousarray(pose, dtype=float),
            np.ascontiguousarray(velocity, dtype=float),
            np.ascontiguousarray(reference, dtype=float),
            forces,
        )
        return Command(forces, bool(feasible))

    def forces_size(self) -> int:
        """Number of cable forces the step writes."""
        if self.cables is not None:
            return int(self.cables)
        return int(np.shape(self.params.anchors)[0])

    def infeasible_message(self, t: float, pose: np.ndarray, state=None) -> str:
        """Why the run stopped at an infeasible tick; state: the controller's state then
        (default: the Python loop's)."""
        return (
            f"controller {self.name}: infeasible cable forces at t = {t:.4f} s: pose = "
            f"{np.array2string(pose, precision=4)}"
        )
