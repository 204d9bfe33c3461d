"""Why a run failed, in physical terms, from what it recorded up to the failure.

A diverging plant reports a number (a strain, a non-finite state); what a user needs is the
story: whether the planned path crossed a singular pose, when the controller ran out of
feasible tensions, which cable went slack or overstretched first, how fast the error grew,
and whether the integration step or the closed loop is to blame. ``explain`` assembles it from
the partial result, its events and the failing step's stability (``PlantError.stability``).
"""

from __future__ import annotations

import numpy as np

from .robot import SINGULAR_CONDITION, condition_number

GROWTH = 10.0
"""The error growth reported: the time the tracking error took to grow this much before the
failure [-]."""
SUDDEN = 0.02
"""A failure whose error grew GROWTH-fold within this time [s] came within a few ticks."""


def explain(system, result, failed_at: float, error) -> str:
    """Sentences on the causes of a failure at ``failed_at`` [s] (``result``: the partial
    run; ``error``: the exception, whose optional ``stability`` is (|ω h|, limit))."""
    parts = []
    crossings = _singular_crossings(system, result)
    if crossings:
        listed = ", ".join(f"{t:.3f}" for t in crossings[:3])
        parts.append(
            f"the path crossed a singular pose of the structure matrix at t = {listed} s (the "
            "cable lines met in a point)"
        )
    events = {e["kind"]: e for e in reversed(result.events)}  # the first of each kind
    infeasible = [e for e in result.events if e["kind"] == "infeasible"]
    if infeasible:
        e = infeasible[0]
        parts.append(
            f"from t = {e['time']:.3f} s the controller found no feasible tensions "
            f"({e['count']} ticks)"
        )
    slack = sorted((e for e in result.events if e["kind"] == "slack"), key=lambda e: e["time"])
    if slack:
        first = slack[0]
        parts.append(f"cable {first['cable']} went slack first, at t = {first['time']:.3f} s")
    if "overstretch" in events:
        e = events["overstretch"]
        parts.append(f"cable {_cables(e)} passed the strain limit at t = {e['time']:.3f} s")
    growth = _growth(result)
    if growth is not None:
        low, start, high = growth
        parts.append(
            f"the tracking error grew from {_mm(low)} at t = {start:.3f} s to {_mm(high)} at "
            "the failure"
        )
    parts.append(_verdict(error, growth, failed_at))
    return "; ".join(parts) + "."


def _mm(metres: float) -> str:
    value = 1e3 * metres
    return f"{value:.0f} mm" if value >= 100 else f"{value:.3g} mm"


def _cables(event) -> str:
    cable = event.get("cable")
    if isinstance(cable, list):
        return ", ".join(str(c) for c in cable)
    return str(cable)


def _singular_crossings(system, result) -> list[float]:
    """Times where the recorded reference crosses a singular W (det W changes sign for three
    cables; the condition number passes ``SINGULAR_CONDITION`` otherwise)."""
    robot = system.robot
    if not len(result.t):
        return []
    W = robot.structure_matrices_along(result.reference[:, :3])
    if robot.n_cables == 3:
        sign = np.sign(np.linalg.det(W))
        return [float(result.t[k + 1]) for k in np.flatnonzero(sign[1:] != sign[:-1])]
    singular = condition_number(robot, W) > SINGULAR_CONDITION
    return [float(result.t[k + 1]) for k in np.flatnonzero(singular[1:] & ~singular[:-1])]


def _growth(result):
    """(error, time, error at the end): the last time the tracking error was GROWTH times
    smaller than at the end of the partial run, or None if it never was."""
    error = result.tracking_error
    if error.size < 2 or not np.isfinite(error[-1]):
        return None
    smaller = np.flatnonzero(error <= error[-1] / GROWTH)
    if not smaller.size:
        return None
    k = int(smaller[-1])
    return float(error[k]), float(result.t[k]), float(error[-1])


def _verdict(error, growth, failed_at: float) -> str:
    stability = getattr(error, "stability", None)
    if stability is not None and stability[0] > stability[1]:
        return (
            f"the plant step is at fault: |ω h| = {stability[0]:.2f} is beyond its scheme's "
            f"stability limit {stability[1]:.2f} (use more substeps: simulation.substeps)"
        )
    within = (
        f"the step is within its stability limit (|ω h| = {stability[0]:.2f} ≤ "
        f"{stability[1]:.2f}), so "
        if stability is not None
        else ""
    )
    if growth is not None and failed_at - growth[1] > SUDDEN:
        return (
            f"{within}the closed loop lost control: the error grew over "
            f"{failed_at - growth[1]:.3g} s before the plant gave way"
        )
    return (
        f"{within}the failure came within a few ticks of a small error: a sudden event "
        "(a cable snapping taut, a collision with a limit) rather than a slow loss of control"
    )
