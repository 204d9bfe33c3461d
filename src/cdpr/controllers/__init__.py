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
_PATTERNS: dict[str, tuple[str, ...] | None] = {}
"""Kind → the motion patterns it controls (None: every one)."""


def register(
    kind: str, factory: ControllerFactory, patterns: tuple[str, ...] | None = None
) -> None:
    """Make ``factory(scenario, robot, trajectory)`` available as ``controller.kind`` for
    robots of the motion ``patterns`` (None: every one); each checked (``cdpr.plugins``,
    one-line ``PluginArgumentError``)."""
    from .. import plugins

    who = "controllers.register"
    plugins.label(who, "kind", kind)
    plugins.function(who, "factory", factory, "(scenario, robot, trajectory) -> Controller")
    _PATTERNS[kind] = plugins.patterns(who, patterns)
    _REGISTRY[kind] = factory


def controller_kinds() -> list[str]:
    return sorted(_REGISTRY)


def pattern_problem(kind: str, pattern: str) -> str | None:
    """Why the registered ``kind`` cannot control a robot of the motion pattern ``pattern``;
    None if it can (or is not registered)."""
    from ..plugins import serves

    declared = _PATTERNS.get(kind)
    if serves(declared, pattern):
        return None
    others = [k for k in controller_kinds() if serves(_PATTERNS[k], pattern)]
    kinds = " or ".join(f'"{k}"' for k in others) if others else "none of cdpr's"
    return (
        f"the {kind} controller is {' and '.join(declared)} only so far; a {pattern} robot "
        f"runs kind = {kinds} (or a controller of your own)"
    )


def make_controller(scenario, robot=None, trajectory=None) -> Controller:
    """The controller of ``scenario.controller.kind`` for the scenario's robot and trajectory
    (made from it unless given), ready to run: no plant is built (``controllers.stepwise``)."""
    robot = scenario.make_robot() if robot is None else robot
    trajectory = scenario.make_trajectory() if trajectory is None else trajectory
    kind = scenario.controller.kind
    factory = user.make if user.is_user_kind(kind) else _REGISTRY[kind]
    return factory(scenario, robot, trajectory)


register("pid", pid.make)
register("compensated", compensated.make, ("planar",))  # they compensate massive cables,
register("model-based", model_based.make, ("planar",))  # which are planar only so far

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
    "pattern_problem",
    "register",
]
