"""Plant models, chosen by name from one registry.

A plant registers a factory ``factory(scenario, robot, trajectory) -> Plant`` and, if it has
options, the section class of its ``[name]`` table in scenario files (it joins the schema when
``cdpr.scenario`` is imported). Groups name several plants at once (``both``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .base import IntegrationInfo, Plant, PlantError, PlantOutputs
from .massive import MassivePlant
from .massive_options import MassiveOptions
from .massless import MasslessPlant

PlantFactory = Callable[..., Plant]
DEFAULT_PLANT = "massless"
"""The plant a run uses when none is named."""
DEFAULT_COMPARISON = "both"
"""The plants a sweep compares when none are named (a group)."""


@dataclass(frozen=True)
class Entry:
    factory: PlantFactory
    options: type | None
    label: str
    color: str | None
    patterns: tuple[str, ...] | None = None
    """The motion patterns it simulates (``cdpr.geometry.PATTERNS``); None: every one."""


_REGISTRY: dict[str, Entry] = {}
_GROUPS: dict[str, tuple[str, ...]] = {}


def register(
    name: str,
    factory: PlantFactory,
    options: type | None = None,
    label: str | None = None,
    color: str | None = None,
    patterns: tuple[str, ...] | None = None,
) -> None:
    """Make ``factory(scenario, robot, trajectory)`` available as plant ``name``; ``options``
    is the pydantic section of its ``[name]`` table, ``label`` and ``color`` its figure style,
    ``patterns`` the motion patterns it simulates (None: every one). Each argument is checked
    (``cdpr.plugins``: one-line ``PluginArgumentError``)."""
    from .. import plugins

    who = "plants.register"
    plugins.label(who, "name", name)
    plugins.function(who, "factory", factory, "(scenario, robot, trajectory) -> Plant")
    if options is not None and not isinstance(options, type):
        raise plugins.PluginArgumentError(
            f"{who}: options = {plugins.shown(options)}: give the section class of the "
            f"[{name}] table (a pydantic model) or None"
        )
    plugins.text_or_none(who, "label", label)
    plugins.text_or_none(who, "color", color)
    plugins.patterns(who, patterns)
    _REGISTRY[name] = Entry(factory, options, label or name, color, patterns)


def pattern_problem(name: str, pattern: str) -> str | None:
    """Why plant ``name`` cannot simulate a robot of the motion pattern ``pattern``; None if
    it can (or is not registered: ``expand`` says so)."""
    from ..plugins import serves

    entry = _REGISTRY.get(name)
    if entry is None or serves(entry.patterns, pattern):
        return None
    only = " and ".join(entry.patterns)
    others = [n for n, e in sorted(_REGISTRY.items()) if serves(e.patterns, pattern)]
    runs_on = " or ".join(map(repr, others)) if others else "no plant registered yet"
    return (
        f"plant = {name!r}: it simulates {only} robots only so far; a {pattern} robot runs on "
        + runs_on
    )


def register_group(name: str, members: tuple[str, ...]) -> None:
    """A name for several plants run side by side (e.g. ``both``)."""
    _GROUPS[name] = tuple(members)


def plant_names() -> list[str]:
    return sorted(_REGISTRY)


def option_sections() -> dict[str, type]:
    """{plant name: section class} of the plants that have options."""
    return {name: e.options for name, e in sorted(_REGISTRY.items()) if e.options is not None}


def style(name: str) -> dict[str, str | None]:
    """Label and colour of a plant in figures (its name and no colour if not registered)."""
    entry = _REGISTRY.get(name)
    return {"label": entry.label if entry else name, "color": entry.color if entry else None}


def choices() -> list[str]:
    """Everything ``expand`` accepts: plant names, then group names."""
    return plant_names() + sorted(_GROUPS)


def expand(choice: str) -> tuple[str, ...]:
    """The plants a choice names: a plant, a group, or a comma-separated list of either."""
    names: list[str] = []
    for part in (p.strip() for p in choice.split(",")):
        members = _GROUPS.get(part, (part,))
        for member in members:
            if member not in _REGISTRY:
                raise ValueError(
                    f"plant = {part!r}: unknown plant; choose one of {', '.join(choices())}"
                )
            if member not in names:
                names.append(member)
    return tuple(names)


def make_plant(scenario, name: str = DEFAULT_PLANT, robot=None, trajectory=None) -> Plant:
    """Build the plant ``name`` for ``scenario`` (robot and trajectory built if not given)."""
    try:
        entry = _REGISTRY[name]
    except KeyError:
        raise ValueError(
            f"plant = {name!r}: unknown plant; choose one of {', '.join(plant_names())}"
        ) from None
    robot = scenario.make_robot() if robot is None else robot
    problem = pattern_problem(name, robot.pattern.NAME)
    if problem is not None:
        raise ValueError(problem)
    trajectory = scenario.make_trajectory() if trajectory is None else trajectory
    return entry.factory(scenario, robot, trajectory)


def _massless(scenario, robot, trajectory) -> MasslessPlant:
    substeps = scenario.simulation.substeps
    return MasslessPlant(
        robot,
        scenario.controller.sample_time,
        1 if substeps == "auto" else substeps,
        scenario.simulation.gravity,
    )


def _massive(scenario, robot, trajectory) -> MassivePlant:
    from ..cable import CableProperties

    poses = trajectory(np.linspace(0.0, trajectory.law.duration, 400))[0]
    path_chords = robot.chord_lengths_along(poses).min(axis=0)
    c, opts, sim = scenario.cables, scenario.massive, scenario.simulation
    return MassivePlant(
        robot,
        CableProperties(c.EA, c.rhoA, c.damping),
        scenario.controller.sample_time,
        modes=opts.modes,
        quadrature=opts.quadrature,
        tension_only=opts.tension_only,
        length_law=opts.length_law,
        end_force=opts.end_force,
        f_min=c.f_min,
        f_max=c.f_max,
        substeps=None if sim.substeps == "auto" else sim.substeps,
        integrator=opts.integrator,
        path_chords=path_chords,
        gravity=sim.gravity,
        strain_limit=opts.strain_limit,
    )


register("massless", _massless, label=MasslessPlant.label, color=MasslessPlant.color)
register(
    "massive",
    _massive,
    MassiveOptions,
    label=MassivePlant.label,
    color=MassivePlant.color,
)
register_group("both", ("massless", "massive"))

__all__ = [
    "DEFAULT_COMPARISON",
    "DEFAULT_PLANT",
    "IntegrationInfo",
    "Plant",
    "PlantError",
    "PlantOutputs",
    "choices",
    "expand",
    "make_plant",
    "pattern_problem",
    "option_sections",
    "plant_names",
    "register",
    "register_group",
    "style",
]
