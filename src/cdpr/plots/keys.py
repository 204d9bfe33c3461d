"""Axis labels of scenario keys (``cables.rhoA`` → "cables.rhoA: mass per length [kg/m]") and
whether a key's values belong on a log axis.

The unit of a key is its field's in the scenario schema (``sections.key``: the one source of
units, as for ``cdpr show`` and docs/scenario.md); the name in the label is a short one from
``AXIS_NAMES`` for the keys a sweep commonly varies, else the field's description when it is
short enough for an axis.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

AXIS_NAMES = {
    "robot.mass": "EE mass",
    "robot.inertia": "EE inertia",
    "robot.scale": "robot scale",
    "cables.EA": "axial stiffness",
    "cables.rhoA": "mass per length",
    "cables.damping": "cable damping",
    "cables.f_min": "lowest tension",
    "cables.f_max": "highest tension",
    "trajectory.radius": "circle radius",
    "trajectory.v_max": "largest speed",
    "trajectory.a_max": "largest acceleration",
    "trajectory.j_max": "largest jerk",
    "trajectory.hold": "hold after the motion",
    "trajectory.revolutions": "revolutions",
    "controller.sample_time": "controller sample time",
    "controller.natural_frequency": "controller bandwidth ωn",
    "controller.damping_ratio": "damping ratio",
    "controller.integral_factor": "integral factor",
    "controller.integral_limit": "integral limit",
    "controller.model.EA": "model's axial stiffness",
    "controller.model.rhoA": "model's mass per length",
    "controller.model.modes": "model's modes per cable",
    "massive.modes": "modes per cable",
    "simulation.duration": "simulated time",
    "simulation.gravity": "gravity",
}
"""Short names for the axis labels of the keys a sweep commonly varies (their fields'
descriptions are sentences)."""

LONGEST_DESCRIPTION = 40
"""A field's description longer than this [characters] stays out of its axis label."""


def axis_label(key: str) -> str:
    """An axis label for a scenario key: the key, what it is and its unit in brackets."""
    from ..scenario import Scenario
    from ..sections import field_of, unit_of

    field = field_of(Scenario, key)
    description, unit = getattr(field, "description", None) or "", unit_of(field)
    name = AXIS_NAMES.get(key) or (description if len(description) <= LONGEST_DESCRIPTION else "")
    text = f"{key}: {name}" if name else key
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
