"""cdpr: planar cable-driven parallel robots with massive, elastic cables.

The public API, re-exported explicitly.
"""

from . import cable
from .controllers import (
    CompiledController,
    InfeasiblePolicy,
    InfeasibleWrenchError,
    StepInputError,
    make_controller,
)
from .controllers.pid import CartesianPID, ControllerSettings, PIDGains
from .distribution import ForceDistribution, closed_form, improved_closed_form
from .plants import make_plant, plant_names
from .results import Result, ResultFileError
from .robot import GRAVITY, Robot
from .scenario import Scenario, ScenarioError, builtin_names, load
from .simulate import SimulationError, simulate
from .sweep import SweepResult, open_sweep, sweep
from .system import System, build
from .trajectory import CirclePath, DoubleS, LinePath, Trajectory, WaypointPath
from .workspace import WorkspaceResult, load_workspace, workspace

__version__ = "0.1.0"

__all__ = [
    "GRAVITY",
    "CartesianPID",
    "CirclePath",
    "CompiledController",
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
    "StepInputError",
    "SweepResult",
    "System",
    "Trajectory",
    "WaypointPath",
    "WorkspaceResult",
    "build",
    "builtin_names",
    "cable",
    "closed_form",
    "improved_closed_form",
    "load",
    "load_workspace",
    "make_controller",
    "make_plant",
    "plant_names",
    "open_sweep",
    "simulate",
    "sweep",
    "workspace",
]
