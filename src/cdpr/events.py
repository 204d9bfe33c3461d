"""Guards of a run that every plant shares, found in its recorded arrays: each with its time
and cable. A plant adds its own (``Plant.events``, e.g. the massive plant's ``overstretch``).

Kinds: ``infeasible`` (the force distribution failed; cables at a limit at that tick),
``slack`` (some part of a cable carried no tension), ``small-step`` (the plant step is below
``simulation.min_step``). A run that had to stop (non-finite or runaway state) raises instead;
its message names time and cable.
"""

from __future__ import annotations

from typing import Any

import numpy as np

Event = dict[str, Any]


def _first(mask: np.ndarray) -> int:
    return int(np.argmax(mask))


def detect(result, limits) -> list[Event]:
    """Events of a finished (or partial) run, in time order within each kind; ``limits``
    has the tension limits f_min, f_max [N] (``cdpr.system.Limits``)."""
    events: list[Event] = []
    t = result.t
    if not len(t):
        return events
    infeasible = ~result.feasible
    if infeasible.any():
        k = _first(infeasible)
        tol = 1e-6 * limits.f_max
        at_limit = np.flatnonzero(
            (result.tensions_commanded[k] <= limits.f_min + tol)
            | (result.tensions_commanded[k] >= limits.f_max - tol)
        )
        events.append(
            {
                "kind": "infeasible",
                "time": float(t[k]),
                "cable": [int(c) + 1 for c in at_limit],
                "count": int(infeasible.sum()),
                "message": f"infeasible wrench from t = {t[k]:.3f} s ({int(infeasible.sum())} "
                f"recorded ticks); cables at a limit then: "
                f"{', '.join(str(c + 1) for c in at_limit) or 'none'}",
            }
        )
    for cable in range(result.slack.shape[1]):
        slack = result.slack[:, cable]
        if slack.any():
            onsets = int(slack[0]) + int(np.sum(slack[1:] & ~slack[:-1]))
            k = _first(slack)
            events.append(
                {
                    "kind": "slack",
                    "time": float(t[k]),
                    "cable": cable + 1,
                    "count": onsets,
                    "message": f"cable {cable + 1} went slack at t = {t[k]:.3f} s ({onsets} times)",
                }
            )
    return events


def step_events(integration, limits) -> list[Event]:
    """A plant step (``IntegrationInfo``) below ``limits.min_step`` [s]: the run will be slow."""
    if integration.step >= limits.min_step:
        return []
    return [
        {
            "kind": "small-step",
            "time": 0.0,
            "cable": None,
            "value": integration.step,
            "message": f"plant step {integration.step:.3g} s ({integration.substeps} substeps "
            f"per tick) is below simulation.min_step = {limits.min_step:g} s: the run will be "
            "slow",
        }
    ]
