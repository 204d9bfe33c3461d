"""The interface every plant model implements, and the per-tick outputs it reports."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from ..kernels.protocol import Failure


@dataclass(frozen=True)
class PlantOutputs:
    """What a plant reports at a recorded instant, beyond its pose.

    end_tensions [N]: (n,) force each cable applies to the end-effector.
    min_tensions [N]: (n,) smallest tension along each cable.
    slack: (n,) True where some part of the cable carries no tension.
    max_tensions [N]: (n,) largest tension along each cable.
    """

    end_tensions: np.ndarray
    min_tensions: np.ndarray
    slack: np.ndarray
    max_tensions: np.ndarray


@dataclass(frozen=True)
class IntegrationInfo:
    """How a plant integrates one controller tick: scheme, substeps, plant step [s]."""

    scheme: str
    substeps: int
    step: float
    notes: dict[str, float | str] = field(default_factory=dict)


class PlantError(RuntimeError):
    """The plant cannot continue (non-finite or runaway state); names the cable and quantity."""


class Plant(Protocol):
    """A plant: a state vector that advances over a controller tick with cable forces held.

    State layout shared by all plants: the robot's motion pattern's pose (``POSE_SIZE``
    entries: planar (y, z, θ) [m, m, rad], spatial (x, y, z, q_x, q_y, q_z, q_w)), then its
    rate (``DOF`` entries: planar [m/s, m/s, rad/s], spatial (v, ω) in the fixed frame); the
    rest is the plant's own.
    ``label`` and ``color`` are how figures show it. The Python loop uses the methods below;
    the compiled loop uses ``compiled`` (the face of ``cdpr.kernels.protocol``). Required:
    ``name``, ``integration``, ``initial_state``, ``advance``, ``pose_velocity``, ``outputs``,
    ``cable_shapes``; the rest is optional (a plant without ``compiled`` runs on the Python
    loop only, one without ``events`` has no guards of its own).
    """

    name: str
    label: str
    color: str
    integration: IntegrationInfo

    def initial_state(self, pose: np.ndarray) -> np.ndarray:
        """State at rest at ``pose`` (the pattern's; a static equilibrium where that applies);
        resets the plant's per-run counters."""

    def advance(self, state: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        """State after one controller tick with the cable forces ``tensions`` [N] held."""

    def pose_velocity(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End-effector pose and pose rate (the pattern's, as in the state)."""

    def outputs(self, state: np.ndarray, tensions: np.ndarray) -> PlantOutputs:
        """Cable tensions and slack at ``state`` under the held ``tensions`` [N]."""

    def cable_shapes(self, state: np.ndarray, points: int) -> np.ndarray:
        """Positions of ``points`` points along each cable, anchor to EE [m], (n, points, 2)."""

    def compiled(self, sigma: np.ndarray):
        """The plant's compiled face with fresh work for cable shapes at σ (``PlantFace``),
        or None; call after ``initial_state``."""

    def failure(self, status: int, where: Failure) -> PlantError:
        """The error for a kernel status and where it happened (``kernels.protocol.Failure``:
        the cable, the substep and its scheme), in words."""

    def setup_events(self) -> list[dict]:
        """Events about the plant's set-up (e.g. its step), found by ``initial_state``."""

    def events(self, result) -> list[dict]:
        """The plant's own guards in a finished (or partial) run, with time and cable."""

    def notes(self) -> dict[str, float | str]:
        """Counters of the last run for the result's integration notes."""


def checked_step(plant: str, state, size: int, u, n: int, what: str = "tensions [N]"):
    """(state, u) of a plant's step as float arrays: a state of ``size`` entries (as
    ``initial_state`` makes) and ``n`` finite inputs (``what``: their name and unit), else a
    one-line ``StepInputError`` naming the plant (its name) and the argument (the compiled
    kernels check no sizes). Both as the kernels take them (``step_inputs.kernel_array``)."""
    from ..step_inputs import StepInputError, kernel_array, vector

    state = kernel_array(state)
    if state.shape != (size,):
        raise StepInputError(
            f"{plant} plant: the state has shape {state.shape}, not ({size},): pose, rate "
            "and the plant's own entries, as initial_state(pose) makes it"
        )
    name, _, unit = what.partition(" ")
    return state, vector(name, u, n, f"one per cable, {name} {unit}".strip())


def compiled_face(kernels, params, work, outputs, failure, role: str):
    """The ``PlantFace`` of a plant's kernels (advance, evaluate, shapes) with ``params`` and
    ``work``; their signatures are typed (a few milliseconds) only where one of them goes
    through a pointer (a kernel without a ``protocol.direct`` marker, as the massive plant's,
    or a user's). ``role`` ("massive") names them in errors."""
    from ..kernels.protocol import PlantFace, first_class, plant_signatures

    signatures = functools.cache(lambda: plant_signatures(params, work, outputs, failure))
    names = ("advance", "evaluate", "shapes")
    advance, evaluate, shapes = (
        first_class(kernel, lambda k=k: signatures()[k], f"{role} {name}")
        for k, (kernel, name) in enumerate(zip(kernels, names, strict=True))
    )
    return PlantFace(advance, evaluate, shapes, params, work, outputs, failure)
