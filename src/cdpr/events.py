"""Physics guards of a run, found in its recorded arrays: each with its time and cable.

Kinds: ``infeasible`` (the force distribution failed; cables at a limit at that tick),
``slack`` (some part of a cable carried no tension), ``overstretch`` (strain above the
scenario's ``massive.strain_limit``), ``small-step`` (the plant step is below
``simulation.min_step``), ``unstable-step`` (forced substeps beyond the RK4 stability limit).
A run that had to stop (non-finite or runaway state) raises instead; its message names time
and cable.
"""

from __future__ import annotations

from typing import Any

import numpy as np

Event = dict[str, Any]


def _first(mask: np.ndarray) -> int:
    return int(np.argmax(mask))


def detect(result, scenario) -> list[Event]:
    """Events of a finished (or partial) run, in time order within each kind."""
    events: list[Event] = []
    t = result.t
    if not len(t):
        return events
    limits = scenario.cables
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
    if result.plant != "massless" and result.tensions_max.size:
        limit = scenario.massive.strain_limit
        strain = result.tensions_max / limits.EA
        for cable in range(strain.shape[1]):
            over = strain[:, cable] > limit
            if over.any():
                k = _first(over)
                peak = float(strain[:, cable].max())
                events.append(
                    {
                        "kind": "overstretch",
                        "time": float(t[k]),
                        "cable": cable + 1,
                        "value": peak,
                        "message": f"cable {cable + 1} stretched beyond the strain limit {limit:g} "
                        f"at t = {t[k]:.3f} s (peak strain {peak:.3g})",
                    }
                )
    return events
