"""The gallery's robots (examples/gallery): each validates, passes its pre-flight check and
runs against both plants, with the figures its README section quotes; a suspended robot may
hang below its anchors."""

import re
from pathlib import Path

import numpy as np
import pytest
from helpers import flat_text, spaced
from map_checks import lowest_at, massless_map, sagging_feasible

import cdpr
from cdpr.controllers.options import DEFAULT_NATURAL_FREQUENCY
from cdpr.preflight import check
from cdpr.scenario import ScenarioError
from cdpr.workspace.grid import STATICS_MODES, statics_model
from cdpr.workspace.sag import sagging_margin

GALLERY = Path(__file__).parents[1] / "examples" / "gallery"
ROBOTS = sorted(GALLERY.glob("*.toml"))
MAPS = {
    "three-cables-suspended": (0.25, None),
    "six-cables": (0.2, 50.0),
    "eight-cables": (0.2, 20.0),
}
"""Each robot's map step [m], as its README section says it was made, and the band of
massless margins [N] where sag may change the verdict, at least twice what sag moves them there
(measured 23 N on the six-cable robot, 7 N on the eight-cable one). None: the rig's sagging
areas are left to its map (sag moves its margins by up to 102 N, and a band wide enough
holds 2 000 poses, 30 s of statics)."""


def test_the_gallery_has_its_three_robots_and_their_figures():
    assert {p.stem for p in ROBOTS} >= {"three-cables-suspended", "six-cables", "eight-cables"}
    text = (GALLERY / "README.md").read_text()
    for robot in ROBOTS:
        for figure in ("feasible", "frequency"):
            name = f"figures/{robot.stem}-workspace-{figure}.png"
            assert (GALLERY / name).is_file() and name in text, name


def section(robot: str) -> str:
    """The README's section on ``robot`` (a file stem), its line breaks as spaces."""
    text = flat_text(GALLERY / "README.md")
    return text.split(f"## `{robot}.toml`")[1].split(" ## ")[0]


@pytest.mark.parametrize("path", ROBOTS, ids=lambda p: p.stem)
def test_a_gallery_robot_is_sound_and_runs(path):
    """Sound, with the PID error its README section says the check estimates, the smallest
    massless margin and the lowest EE mode along the path against the loop's bandwidth (to
    their digits); and 0.3 s of each plant."""
    scenario = cdpr.load(path)
    report = check(scenario)
    assert report.sound
    (advice,) = [f for f in report.findings if f.kind == "controller"]
    told = section(path.stem)
    assert f"the check estimates {1e3 * advice.value:.2g} mm" in told
    (margin,) = [v for k, v, _ in report.table if k.startswith("smallest tension margin")]
    assert f"margin {float(margin):.0f} N with massless" in told
    ee = [f for f in report.findings if f.kind == "resonance" and "the EE" in f.message]
    bandwidth = (scenario.controller.natural_frequency or DEFAULT_NATURAL_FREQUENCY) / (2 * np.pi)
    assert f"the loop's bandwidth, {bandwidth:.2f} Hz" in told
    assert f"along the path it is {ee[0].value:.2f} Hz" in told
    cables = [f for f in report.findings if f.kind == "resonance" and "the cables" in f.message]
    if "(the cables' " in told:  # the cables' lowest mode along the path, where it is near
        assert f"(the cables' {cables[0].value:.2f} Hz)" in told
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
    plant = cdpr.make_plant(rig, "massive")  # the middle rope at the start pose
    plant.initial_state(rig.make_trajectory()(0.0)[0])
    carries = np.linalg.norm(plant.start.end_forces[1])
    told = f"the middle rope carries {carries:.0f} N at the start pose for a command of "
    assert told + f"{needed[0, 1]:.0f} N" in workspace
    model = statics_model(rig, rig.make_robot(), STATICS_MODES)  # the map's statics
    weight = [0.0, rig.robot.mass * rig.simulation.gravity, 0.0]
    margins = [
        sagging_margin(model, rig.make_trajectory()(t)[0], weight, 100.0, 20000.0).margin
        for t in np.linspace(0.0, rig.duration, 50)
    ]
    assert f"with {min(margins):.0f}–{max(margins):.0f} N of margin all along the path" in workspace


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


@pytest.mark.slow
@pytest.mark.parametrize(("robot", "step", "band"), [(k, *v) for k, v in MAPS.items()])
def test_the_map_figures_each_section_quotes(robot, step, band):
    """The map's areas, poses and lowest frequencies as the robot's README section quotes them
    (to their digits), recomputed as ``tests/test_workspace_table.py`` does for the paper's
    maps: the massless verdict at every pose, the sagging one afresh where sag can change it,
    and each lowest frequency at the pose the section names against its neighbours."""
    scenario, poses, margin = massless_map(GALLERY / f"{robot}.toml", step)
    massless = margin >= 0
    cell, told = step**2, section(robot)
    count = spaced(len(poses))
    assert f"{massless.sum() * cell:.0f} m² feasible with massless cables, " in told
    assert "m² with sagging ones (" in told and f"{step:g} m grid, {count} poses" in told
    if band is not None:
        sagging, _ = sagging_feasible(scenario, poses, margin, band)
        assert f"cables, {sagging.sum() * cell:.0f} m² with sagging ones" in told
        lose, gain = (massless & ~sagging).sum() * cell, (sagging & ~massless).sum() * cell
        assert f"Sagging cables lose {lose:.1f} m²" in told and f"gain {gain:.1f} m²" in told
    for phrase, name in (
        ("The EE's lowest frequency", "ee_frequency"),
        ("the cables' own lowest", "cable_frequency"),
    ):
        hertz, y, z = re.search(
            rf"{phrase}, ([0-9.]+) Hz, at \(([0-9.]+), ([0-9.]+)\) m", told
        ).groups()
        value = lowest_at(scenario, step, float(y), float(z), name)
        assert f"{value:.{len(hertz.partition('.')[2])}f}" == hertz, (name, value)


def test_each_section_describes_its_robot_as_its_file_is():
    """The robots' descriptions in examples/gallery/README.md (and docs/control.md's of the
    six-cable one) from their scenario files: cables, masts, span, mass, frame, path."""
    rig = cdpr.load(GALLERY / "three-cables-suspended.toml")
    anchors = rig.make_robot().anchors
    told = section("three-cables-suspended")
    masts = sorted({f"{z:g}" for z in anchors[:, 1]})
    assert (
        f"(EA = {rig.cables.EA / 1e6:g} MN, {rig.cables.rhoA:g} kg/m) from masts {masts[0]} m "
        f"and {masts[1]} m tall on a {np.ptp(anchors[:, 0]):g} m span hold a "
        f"{rig.robot.mass:g} kg rig" in told
    )
    assert rig.robot.suspended and f"through the middle mast, y = {anchors[1, 0]:g} m" in told
    assert f"(the {rig.trajectory.radius:g} m circle)" in told
    assert f"(ωn = {rig.controller.natural_frequency:g} rad/s)" in told
    for robot in ("six-cables", "eight-cables"):
        frame = np.ptp(cdpr.load(GALLERY / f"{robot}.toml").make_robot().anchors, axis=0)
        assert f"{frame[0]:g} × {frame[1]:g} m frame" in section(robot)
    eight = cdpr.load(GALLERY / "eight-cables.toml")
    assert f"stiffens the {eight.robot.mass:g} kg EE" in section("eight-cables")
    six = cdpr.load(GALLERY / "six-cables.toml")
    frame = np.ptp(six.make_robot().anchors, axis=0)
    control = flat_text(GALLERY.parents[1] / "docs" / "control.md")
    assert (
        f"{frame[0]:g} × {frame[1]:g} m, a {six.trajectory.radius:g} m circle, "
        "`examples/gallery/six-cables.toml`" in control
    )
