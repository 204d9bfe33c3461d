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


register("massless", _massless)

__all__ = ["IntegrationInfo", "Plant", "PlantOutputs", "make_plant", "plant_names", "register"]
