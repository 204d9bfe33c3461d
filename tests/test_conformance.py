"""Every registered motion pattern, plant and controller kind together: each combination
either runs on both loops, which agree, or is refused in one line that says why. A pattern,
plant or controller added to its registry joins these tests by itself."""

import numpy as np
import pytest

import cdpr
from cdpr.controllers import controller_kinds
from cdpr.geometry import PATTERNS
from cdpr.plants import pattern_problem, plant_names
from cdpr.scenario import ScenarioError

ROBOTS = {"planar": "paper-case1", "spatial": "ipanema3"}
"""A built-in robot of each pattern."""
SHORT = {"simulation.duration": 0.03}
AGREE = 1e-10
"""Largest difference between the loops' poses [m, -] and rates [m/s, rad/s]."""
AGREE_TENSIONS = 1e-12
"""Largest difference between the loops' tensions, relative (measured 7e-14: the
model-based controller's inversion)."""


def test_every_pattern_has_a_built_in_robot():
    assert set(ROBOTS) == set(PATTERNS)
    for name, scenario in ROBOTS.items():
        assert cdpr.load(scenario).make_robot().pattern.NAME == name


@pytest.mark.parametrize("kind", controller_kinds())
@pytest.mark.parametrize("plant", plant_names())
@pytest.mark.parametrize("pattern", sorted(PATTERNS))
def test_each_pattern_plant_and_controller_runs_alike_on_both_loops_or_says_why(
    pattern, plant, kind
):
    base = cdpr.load(ROBOTS[pattern]).override(SHORT)
    try:
        scenario = base.override({"controller.kind": kind})
    except ScenarioError as refused:  # a controller the pattern does not have yet
        text = str(refused)
        assert "controller.kind" in text and "only so far" in text and "\n" not in text
        return
    problem = pattern_problem(plant, pattern)
    if problem is not None:
        with pytest.raises(ValueError, match="only so far") as refused:
            cdpr.simulate(scenario, plant)
        assert "\n" not in str(refused.value)
        return
    python = cdpr.simulate(scenario, plant, engine="python")
    fast = cdpr.simulate(scenario, plant, engine="compiled")
    assert python.status == fast.status == "ok"
    geometry = PATTERNS[pattern]
    assert fast.pose.shape[1] == geometry.POSE_SIZE
    assert fast.velocity.shape[1] == geometry.DOF
    assert fast.shapes.shape[-1] == geometry.DIMENSION
    for name in ("pose", "velocity"):
        np.testing.assert_allclose(
            getattr(fast, name), getattr(python, name), rtol=0, atol=AGREE, err_msg=name
        )
    for name in ("tensions_commanded", "tensions_end"):
        np.testing.assert_allclose(
            getattr(fast, name), getattr(python, name), rtol=AGREE_TENSIONS, err_msg=name
        )
