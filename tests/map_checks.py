"""Parts of the paper's workspace maps recomputed from the map's own functions on its own grid
(docs/workspace.md's table, the gallery's map figures): the massless margin everywhere, the
sagging verdict where sag can change it (``BAND``), the lowest frequencies near a pose."""

import numpy as np

import cdpr
from cdpr.workspace.grid import STATICS_MODES, evaluate_poses, make_grid, massless_margin

BAND = 50.0
"""Massless margins within BAND of zero [N] are evaluated with sagging cables: sag moves the
margin by at most 20 N there (``sagging_feasible`` asserts half the band)."""


def massless_map(case, step: float):
    """The map's grid, its poses and the massless tension margin at each [N] (NaN where a
    cable is too short to evaluate, or W singular: no pose there is feasible, as in the map);
    ``case`` a name or a scenario file."""
    scenario = cdpr.load(case)
    robot = scenario.make_robot()
    poses = make_grid(robot, step, 0.0).poses()
    _, reach, _, massless = massless_margin(scenario, robot, poses)
    return scenario, poses, np.where(reach & ~massless.singular, massless.margin, np.nan)


def sagging_feasible(scenario, poses, margin, width: float = BAND):
    """(feasible with sagging cables at each pose, the largest change sag makes to the margin
    in the band [N]): the massless verdict, evaluated afresh within ``width`` [N] of zero,
    after checking that 100 poses beyond the band keep their sign (and move by less than
    ``width``)."""
    band = np.abs(margin) < width
    sag = evaluate_poses(scenario, poses[band], STATICS_MODES, False)["margin_massive"]
    change = np.nanmax(np.abs(sag - margin[band]), initial=0.0)
    assert change < width / 2  # the band holds every change twice over
    outside = np.flatnonzero(np.isfinite(margin) & ~band)  # and 100 poses beyond it keep
    picked = np.random.default_rng(0).choice(outside, 100, replace=False)  # their sign
    far = evaluate_poses(scenario, poses[picked], STATICS_MODES, False)["margin_massive"]
    assert np.all((far >= 0) == (margin[picked] >= 0))
    assert np.abs(far - margin[picked]).max() < width
    sagging = margin >= 0
    sagging[band] = sag >= 0
    return sagging, change


def lowest_at(scenario, step: float, y: float, z: float, name: str) -> float:
    """The map's ``name`` frequency [Hz] at (y, z) [m] (θ = 0), asserting that it is feasible
    with sagging cables and no higher than at its feasible neighbours on the grid."""
    poses = make_grid(scenario.make_robot(), step, 0.0).poses()
    near = (np.abs(poses[:, 0] - y) < 1.01 * step) & (np.abs(poses[:, 1] - z) < 1.01 * step)
    found = evaluate_poses(scenario, poses[near], STATICS_MODES, True)
    values = found[name][:, 0] if name == "frequencies" else found[name]
    feasible = found["margin_massive"] >= 0
    (at,) = np.flatnonzero(
        np.isclose(poses[near][:, 0], y, rtol=0, atol=1e-9 * step)
        & np.isclose(poses[near][:, 1], z, rtol=0, atol=1e-9 * step)
    )
    assert feasible[at], (name, y, z)
    assert values[at] <= values[feasible].min(), (name, values[feasible])
    return float(values[at])
