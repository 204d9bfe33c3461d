"""The gallery's robots (examples/gallery): each validates, passes its pre-flight check and
runs against both plants; a suspended robot may hang below its anchors."""

from pathlib import Path

import pytest

import cdpr
from cdpr.preflight import check
from cdpr.scenario import ScenarioError

GALLERY = Path(__file__).parents[1] / "examples" / "gallery"
ROBOTS = sorted(GALLERY.glob("*.toml"))


def test_the_gallery_has_its_three_robots_and_their_figures():
    assert {p.stem for p in ROBOTS} >= {"three-cables-suspended", "six-cables", "eight-cables"}
    text = (GALLERY / "README.md").read_text()
    for robot in ROBOTS:
        for figure in ("feasible", "frequency"):
            name = f"figures/{robot.stem}-workspace-{figure}.png"
            assert (GALLERY / name).is_file() and name in text, name


@pytest.mark.parametrize("path", ROBOTS, ids=lambda p: p.stem)
def test_a_gallery_robot_is_sound_and_runs(path):
    scenario = cdpr.load(path)
    assert check(scenario, frequencies=False).sound
    short = scenario.override({"simulation.duration": 0.3})
    for plant in ("massless", "massive"):
        result = cdpr.simulate(short, plant)
        assert result.infeasible_ticks == 0 and result.max_tracking_error < 0.05


def test_a_suspended_robot_hangs_below_its_anchors_and_only_if_it_says_so():
    suspended = cdpr.load(GALLERY / "three-cables-suspended.toml")
    assert suspended.robot.suspended
    assert suspended.make_trajectory()(0.0)[0][1] < suspended.make_robot().anchors[:, 1].min()
    with pytest.raises(ScenarioError, match="must stay inside the anchors' polygon"):
        suspended.override({"robot.suspended": False})
    line = suspended.override({"robot.anchors": [[0.0, 20.0], [20.0, 20.0], [40.0, 20.0]]})
    assert line.make_robot().frame()[:, 1].min() == 0.0  # down to the ground
    with pytest.raises(ScenarioError, match="collinear.*robot.suspended"):
        line.override({"robot.suspended": False})
