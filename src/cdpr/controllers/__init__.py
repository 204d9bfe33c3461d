"""Controllers, chosen by ``controller.kind`` from one registry; the protocol is in ``base``.

A kind registers ``factory(scenario, robot, trajectory) -> Controller``. A user's own
controller is passed to ``cdpr.simulate(controller=...)``, or named by its factory as
``controller.kind = "python:MODULE:FACTORY"`` (``controllers.user``): a ``CompiledController``
(a compiled step, runs in the compiled loop; checked by default: ``controllers.checked``) or
any object with ``command`` (the Python loop).
"""

from __future__ import annotations

from collections.abc import Callable

from ..step_inputs import StepInputError
from . import compensated, model_based, pid, user
from .base import (
    Command,
    CompiledController,
    Controller,
    ControllerError,
    InfeasiblePolicy,
    InfeasibleWrenchError,
)

ControllerFactory = Callable[..., Controller]
_REGISTRY: dict[str, ControllerFactory] = {}


def register(kind: str, factory: ControllerFactory) -> None:
    """Make ``factory(scenario, robot, trajectory)`` available as ``controller.kind`` (both
    checked: ``cdpr.plugins``, one-line ``PluginArgumentError``)."""
    from .. import plugins

    plugins.label("controllers.register", "kind", kind)
    plugins.function(
        "controllers.register", "factory", factory, "(scenario, robot, trajectory) -> Controller"
    )
    _REGISTRY[kind] = factory


def controller_kinds() -> list[str]:
    return sorted(_REGISTRY)


def make_controller(scenario, robot=None, trajectory=None) -> Controller:
    """The controller of ``scenario.controller.kind`` for the scenario's robot and trajectory
    (made from it unless given), ready to run: no plant is built (``controllers.stepwise``)."""
    robot = scenario.make_robot() if robot is None else robot
    trajectory = scenario.make_trajectory() if trajectory is None else trajectory
    kind = scenario.controller.kind
    factory = user.make if user.is_user_kind(kind) else _REGISTRY[kind]
    return factory(scenario, robot, trajectory)


register("pid", pid.make)
register("compensated", compensated.make)
register("model-based", model_based.make)

__all__ = [
    "Command",
    "CompiledController",
    "Controller",
    "ControllerError",
    "InfeasiblePolicy",
    "InfeasibleWrenchError",
    "StepInputError",
    "controller_kinds",
    "make_controller",
    "register",
]
