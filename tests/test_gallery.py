"""The gallery's robots (examples/gallery): each validates, passes its pre-flight check and
runs against both plants; a suspended robot may hang below its anchors."""

from pathlib import Path

import numpy as np
import pytest
from helpers import flat_text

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
    """Sound, with the PID error its README section says the check estimates (to its
    digits); and 0.3 s of each plant."""
    scenario = cdpr.load(path)
    report = check(scenario, frequencies=False)
    assert report.sound
    (advice,) = [f for f in report.findings if f.kind == "controller"]
    section = (GALLERY / "README.md").read_text().split(f"## `{path.name}`")[1].split("\n## ")[0]
    assert f"the check estimates {1e3 * advice.value:.2g} mm" in section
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


@pytest.mark.slow
def test_the_steel_rig_needs_commands_below_f_min_as_its_readme_says():
    """The suspended rig made of steel wire: the ticks where the commands its massive plant
    needs leave the limits, the lowest of them, and the PID run's clamped ticks, as
    examples/gallery/README.md and docs/workspace.md quote them."""
    import re

    from cdpr.preflight import needed_commands
    from cdpr.recording import Recording

    rig = cdpr.load(GALLERY / "three-cables-suspended.toml").override(
        {"cables.EA": 4e6, "cables.rhoA": 0.25}
    )
    ticks = Recording.of(rig, rig.duration).ticks + 1
    needed, short = needed_commands(rig, np.arange(ticks) * rig.controller.sample_time)
    clamped = cdpr.simulate(rig, "massive").infeasible_ticks
    readme = flat_text(GALLERY / "README.md")
    workspace = flat_text(GALLERY.parents[1] / "docs" / "workspace.md")
    numbers = f"{short.sum()} of the run's {ticks} ticks (down to {needed.min():.0f} N"
    assert numbers.replace("-", "−") in readme
    assert f"{short.sum()} of the {ticks} ticks" in workspace
    assert f"down to {needed.min():.0f} N".replace("-", "−") in workspace
    for text in (readme, workspace):
        assert re.search(rf"the PID.s run clamps on {clamped} ticks", text)


@pytest.mark.slow
def test_the_run_figures_each_section_quotes():
    """Each robot's PID error on both plants and the compensating controllers' on massive
    cables, as its README section quotes them (to their digits)."""

    def errors(name):
        scenario = cdpr.load(GALLERY / f"{name}.toml")
        runs = {
            "massless": cdpr.simulate(scenario, "massless"),
            "massive": cdpr.simulate(scenario, "massive"),
        }
        for kind in ("compensated", "model-based"):
            runs[kind] = cdpr.simulate(scenario.override({"controller.kind": kind}), "massive")
        return {key: 1e3 * run.max_tracking_error for key, run in runs.items()}

    text = flat_text(GALLERY / "README.md")
    e = errors("three-cables-suspended")
    assert (
        f"The PID misses by {e['massive']:.2f} mm on the massive plant ({e['massless']:.2f} mm "
        f"with massless ropes; the check estimates 1.5 mm), `compensated` by "
        f"{e['compensated']:.2f} mm, `model-based` by {e['model-based']:.3f} mm." in text
    )
    e = errors("six-cables")
    assert (
        f"PID: {e['massless']:.1f} mm with massless cables, {e['massive']:.0f} mm with massive "
        f"ones (the check estimates 24 mm); `compensated` {e['compensated']:.2f} mm, "
        f"`model-based` {e['model-based']:.3f} mm." in text
    )
    e = errors("eight-cables")
    assert (
        f"PID: {e['massless']:.2f} mm with massless cables, {e['massive']:.1f} mm with massive "
        f"ones (the check estimates 6.3 mm); `compensated` {e['compensated']:.3f} mm, "
        f"`model-based` {e['model-based']:.3f} mm." in text
    )
