"""One assembled system: robot, trajectory, controller, plant, limits and recording.

``build(scenario, ...)`` makes every part once; both engines (``cdpr.engine``) run a System,
and nothing downstream reads the scenario's fields again (the scenario travels along only to be
stored with the result).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .controllers import Controller, make_controller
from .plants import DEFAULT_PLANT, Plant, make_plant
from .recording import Recording
from .robot import Robot
from .scenario.errors import ScenarioError, field_problems
from .sections import FieldProblem
from .trajectory import Trajectory


@dataclass(frozen=True)
class Limits:
    """What a run must respect: tension limits f_min, f_max [N]; the box (lowest corner,
    highest corner) (2 d,) [m] the EE must stay in (the frame enlarged by half its size;
    leaving it is a runaway); min_step [s], below which a plant step is reported."""

    f_min: float
    f_max: float
    box: np.ndarray
    min_step: float


@dataclass(frozen=True)
class System:
    """A run's parts, built once. controller None: an open-loop run. controller_kind: the
    scenario's ``controller.kind`` the controller was made from; None for a controller handed
    to ``build`` (and for an open-loop run)."""

    scenario: Any
    robot: Robot
    trajectory: Trajectory
    controller: Controller | None
    plant: Plant
    limits: Limits
    recording: Recording
    controller_kind: str | None = None

    @property
    def start(self) -> np.ndarray:
        """The reference pose at t = 0 (POSE_SIZE,) [m, rad or -]."""
        return self.trajectory(0.0)[0]


def frame_box(robot: Robot) -> np.ndarray:
    """The frame's bounding box (``Robot.frame``) enlarged by half its size on every side [m]."""
    frame = robot.frame()
    span = np.ptp(frame, axis=0)
    return np.concatenate([frame.min(axis=0) - 0.5 * span, frame.max(axis=0) + 0.5 * span])


def scenario_controller(scenario, robot=None, trajectory=None) -> Controller:
    """``make_controller``'s controller of the scenario; a user's controller that cannot be
    had (``controllers.user``) is a ScenarioError naming ``controller.kind``."""
    try:
        return make_controller(scenario, robot, trajectory)
    except FieldProblem as exc:
        raise ScenarioError.of(field_problems(exc)) from exc


def build(
    scenario,
    plant: str | Plant = DEFAULT_PLANT,
    controller: Controller | None = None,
    closed_loop: bool = True,
) -> System:
    """The System of ``scenario`` with the plant ``plant`` (a registered name or a plant
    object) and ``controller`` (default: the scenario's ``controller.kind``; none when
    ``closed_loop`` is False)."""
    robot = scenario.make_robot()
    trajectory = scenario.make_trajectory()
    model = make_plant(scenario, plant, robot, trajectory) if isinstance(plant, str) else plant
    made = closed_loop and controller is None
    if made:
        controller = scenario_controller(scenario, robot, trajectory)
    sim = scenario.simulation
    recording = Recording.of(scenario, sim.duration or trajectory.duration)
    limits = Limits(scenario.cables.f_min, scenario.cables.f_max, frame_box(robot), sim.min_step)
    return System(
        scenario,
        robot,
        trajectory,
        controller if closed_loop else None,
        model,
        limits,
        recording,
        scenario.controller.kind if made else None,
    )
