"""The interface every plant model implements, and the per-tick outputs it reports."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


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

    State layout shared by all plants: ``state[:3]`` is the pose (y, z, θ) [m, m, rad],
    ``state[3:6]`` the pose rate [m/s, m/s, rad/s]; the rest is the plant's own.
    """

    name: str
    integration: IntegrationInfo

    def initial_state(self, pose: np.ndarray) -> np.ndarray:
        """State at rest at ``pose`` [m, m, rad] (a static equilibrium where that applies)."""

    def advance(self, state: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        """State after one controller tick with the cable forces ``tensions`` [N] held."""

    def pose_velocity(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End-effector pose [m, m, rad] and pose rate [m/s, m/s, rad/s]."""

    def outputs(self, state: np.ndarray, tensions: np.ndarray) -> PlantOutputs:
        """Cable tensions and slack at ``state`` under the held ``tensions`` [N]."""

    def cable_shapes(self, state: np.ndarray, points: int) -> np.ndarray:
        """Positions of ``points`` points along each cable, anchor to EE [m], (n, points, 2)."""
