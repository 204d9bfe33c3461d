"""cdpr: planar cable-driven parallel robots with massive, elastic cables.

The public API, re-exported explicitly.
"""

from .control import (
    CartesianPID,
    ControllerSettings,
    InfeasiblePolicy,
    InfeasibleWrenchError,
    PIDGains,
)
from .distribution import ForceDistribution, closed_form, improved_closed_form
from .plants import make_plant, plant_names
from .results import Result, ResultFileError
from .robot import GRAVITY, Robot
from .scenario import Scenario, ScenarioError, builtin_names, load
from .simulate import SimulationError, simulate
from .sweep import SweepResult, sweep
from .trajectory import CirclePath, DoubleS, LinePath, Trajectory

__version__ = "0.1.0"

__all__ = [
    "GRAVITY",
    "CartesianPID",
    "CirclePath",
    "ControllerSettings",
    "DoubleS",
    "ForceDistribution",
    "InfeasiblePolicy",
    "InfeasibleWrenchError",
    "LinePath",
    "PIDGains",
    "Result",
    "ResultFileError",
    "Robot",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "Trajectory",
    "builtin_names",
    "closed_form",
    "improved_closed_form",
    "load",
    "make_plant",
    "plant_names",
    "simulate",
    "sweep",
    "SweepResult",
]
