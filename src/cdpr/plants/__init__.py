"""Plant models, chosen by name from one registry.

A factory takes a validated Scenario and returns an object implementing ``plants.base.Plant``.
New plants plug in with ``register``.
"""

from __future__ import annotations

from collections.abc import Callable

from .base import IntegrationInfo, Plant, PlantOutputs
from .massless import MasslessPlant

PlantFactory = Callable[..., Plant]
_REGISTRY: dict[str, PlantFactory] = {}


def register(name: str, factory: PlantFactory) -> None:
    """Make ``factory(scenario)`` available as plant ``name``."""
    _REGISTRY[name] = factory


def plant_names() -> list[str]:
    return sorted(_REGISTRY)


def make_plant(scenario, name: str = "massless") -> Plant:
    """Build the plant ``name`` for ``scenario``."""
    try:
        factory = _REGISTRY[name]
    except KeyError:
        raise ValueError(
            f"plant = {name!r}: unknown plant; choose one of {', '.join(plant_names())}"
        ) from None
    return factory(scenario)


def _massless(scenario) -> MasslessPlant:
    substeps = scenario.simulation.substeps
    return MasslessPlant(
        scenario.make_robot(),
        scenario.controller.sample_time,
        1 if substeps == "auto" else substeps,
        scenario.simulation.gravity,
    )


def _massive(scenario):
    import numpy as np

    from ..cable import CableProperties
    from .massive import MassivePlant

    robot = scenario.make_robot()
    trajectory = scenario.make_trajectory()
    poses = trajectory(np.linspace(0.0, trajectory.law.duration, 400))[0]
    path_chords = np.min([robot.chord_lengths(p) for p in poses], axis=0)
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
    )


register("massless", _massless)
register("massive", _massive)

__all__ = ["IntegrationInfo", "Plant", "PlantOutputs", "make_plant", "plant_names", "register"]
