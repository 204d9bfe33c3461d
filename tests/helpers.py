"""Scenario transformations shared by the tests."""

from typing import NamedTuple

import numpy as np
import pytest

import cdpr


class Importable(NamedTuple):
    """A NamedTuple in an importable module that is not cdpr's (``test_examples``)."""

    a: float


REPRODUCTION = pytest.mark.xdist_group("reproduction")
"""Mark of the tests that read the session's ``fast_reproduction`` (conftest): under
pytest-xdist one worker runs them all, and the reproduction once."""

RESULT_ARRAYS = (
    "t",
    "pose",
    "velocity",
    "reference",
    "tensions_commanded",
    "tensions_end",
    "tensions_min",
    "tensions_max",
    "feasible",
    "slack",
    "shape_time",
    "shapes",
)
"""The array fields of a cdpr.Result."""


def mirrored(scenario: cdpr.Scenario, axis_y: float) -> cdpr.Scenario:
    """The scenario mirrored about the vertical line y = axis_y (cable order kept)."""
    tr = scenario.trajectory
    anchors = [[2 * axis_y - y, z] for y, z in scenario.robot.anchors]
    attachments = [[-y, z] for y, z in scenario.robot.attachments]
    return scenario.override(
        {
            "robot.anchors": anchors,
            "robot.attachments": attachments,
            "trajectory.center": [2 * axis_y - tr.center[0], tr.center[1]],
            "trajectory.start_angle": np.pi - tr.start_angle,
            "trajectory.direction": "cw" if tr.direction == "ccw" else "ccw",
            "trajectory.orientation": -tr.orientation,
        }
    )


def permuted(scenario: cdpr.Scenario, order) -> cdpr.Scenario:
    """The scenario with cables renumbered: new cable k is old cable order[k]."""
    return scenario.override(
        {
            "robot.anchors": [scenario.robot.anchors[i] for i in order],
            "robot.attachments": [scenario.robot.attachments[i] for i in order],
        }
    )


def invoke(*args: str):
    """``cdpr ARGS`` in this process (Typer's runner; exceptions propagate)."""
    from typer.testing import CliRunner

    from cdpr.cli import app

    return CliRunner().invoke(app, list(args), catch_exceptions=False)
