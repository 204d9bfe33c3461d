"""Axis labels of scenario keys (``cables.rhoA`` → "cables.rhoA: mass per length [kg/m]") and
whether a key's values belong on a log axis.

The unit and description of a key come from its field in the scenario schema when the field
declares them (``Field(description=..., json_schema_extra={"unit": ...})``), otherwise from
``KEY_UNITS``, the keys a sweep commonly varies.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

KEY_UNITS = {
    "robot.mass": ("EE mass", "kg"),
    "robot.inertia": ("EE inertia", "kg·m²"),
    "robot.scale": ("robot scale", "-"),
    "cables.EA": ("axial stiffness", "N"),
    "cables.rhoA": ("mass per length", "kg/m"),
    "cables.damping": ("cable damping", "N·s/m²"),
    "cables.f_min": ("lowest tension", "N"),
    "cables.f_max": ("highest tension", "N"),
    "trajectory.radius": ("circle radius", "m"),
    "trajectory.v_max": ("largest speed", "m/s"),
    "trajectory.a_max": ("largest acceleration", "m/s²"),
    "trajectory.j_max": ("largest jerk", "m/s³"),
    "trajectory.hold": ("hold after the motion", "s"),
    "trajectory.revolutions": ("revolutions", "-"),
    "controller.sample_time": ("controller sample time", "s"),
    "controller.natural_frequency": ("controller bandwidth ωn", "rad/s"),
    "controller.damping_ratio": ("damping ratio", "-"),
    "controller.integral_factor": ("integral factor", "-"),
    "controller.integral_limit": ("integral limit", "m·s"),
    "controller.model.EA": ("model's axial stiffness", "N"),
    "controller.model.rhoA": ("model's mass per length", "kg/m"),
    "controller.model.modes": ("model's modes per cable", "-"),
    "massive.modes": ("modes per cable", "-"),
    "simulation.duration": ("simulated time", "s"),
    "simulation.gravity": ("gravity", "m/s²"),
}
"""(description, unit) of the keys a sweep commonly varies, for fields of the schema that do
not declare their own."""


LONGEST_DESCRIPTION = 40
"""A field's description longer than this [characters] stays out of its axis label."""


def field_unit(key: str) -> tuple[str, str] | None:
    """(description, unit) declared by the scenario schema's field for ``key``, if any."""
    from pydantic import BaseModel

    from ..scenario import Scenario

    model, info = Scenario, None
    for part in key.split("."):
        fields = model.model_fields if isinstance(model, type) else {}
        if part not in fields:
            return None
        info = fields[part]
        model = next(
            (
                t
                for t in (info.annotation, *getattr(info.annotation, "__args__", ()))
                if isinstance(t, type) and issubclass(t, BaseModel)
            ),
            None,
        )
    extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
    unit = extra.get("unit")
    return (info.description or "", str(unit)) if unit is not None else None


def axis_label(key: str) -> str:
    """An axis label for a scenario key: the key, what it is and its unit in brackets."""
    description, unit = field_unit(key) or KEY_UNITS.get(key, ("", ""))
    short = description and len(description) <= LONGEST_DESCRIPTION
    text = f"{key}: {description}" if short else key
    return f"{text} [{unit}]" if unit else text


def wants_log_axis(values: Sequence) -> bool:
    """Whether numbers belong on a log axis: all positive and geometric (three or more with
    one ratio between neighbours, to 1e-6) or spanning more than a decade."""
    x = np.sort(np.asarray(values, dtype=float))
    if x.size < 2 or not np.all(np.isfinite(x)) or x[0] <= 0:
        return False
    if x[-1] / x[0] > 10:
        return True
    ratios = x[1:] / x[:-1]
    return bool(x.size >= 3 and np.all(ratios > 1) and np.ptp(ratios) <= 1e-6 * ratios.mean())
