"""Guards of a run that every plant shares, found in its recorded arrays: each with its time
and cable. A plant adds its own (``Plant.events``, e.g. the massive plant's ``overstretch``).

Kinds: ``infeasible`` (the force distribution failed; cables at a limit at that tick),
``singular`` (of those, the ticks where the structure matrix was singular: no distribution
exists, the controller commanded mid-range tensions),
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


def detect(result, limits, robot=None) -> list[Event]:
    """Events of a finished (or partial) run, in time order within each kind; ``limits``
    has the tension limits f_min, f_max [N] (``cdpr.system.Limits``); with the ``robot`` the
    infeasible ticks at a singular structure matrix are told apart."""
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
        singular = _singular_ticks(robot, result.pose, infeasible) if robot else None
        if singular is not None and singular.any():
            k = _first(singular)
            events.append(
                {
                    "kind": "singular",
                    "time": float(t[k]),
                    "cable": None,
                    "count": int(singular.sum()),
                    "message": f"the structure matrix was singular at t = {t[k]:.3f} s "
                    f"({int(singular.sum())} recorded ticks; the cable lines met in a point): "
                    "no force distribution exists there and the controller commanded "
                    "mid-range tensions",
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


def _singular_ticks(robot, poses, candidates) -> np.ndarray:
    """Which of the ``candidates`` ticks have a singular W at their pose, by the force
    distribution's own test det(W Wᵀ) ≤ SINGULAR (tr/3)³."""
    from .kernels.distribution import SINGULAR

    out = np.zeros(candidates.shape, dtype=bool)
    ticks = np.flatnonzero(candidates)
    W = robot.structure_matrices_along(poses[ticks])
    gram = W @ np.swapaxes(W, 1, 2)
    trace = np.trace(gram, axis1=1, axis2=2)
    out[ticks] = np.linalg.det(gram) <= SINGULAR * (trace / 3) ** 3
    return out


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
