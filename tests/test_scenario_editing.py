"""Editing a scenario: ``--unset KEY`` (and ``override(..., unset=...)``) gives a key back its
default, so that a path kind can be switched; every problem of a scenario is reported at once,
one line each, a misspelt key with the known key it is closest to; ``validate`` takes ``--set``
and ``--unset``."""

import pickle
import tomllib
from pathlib import Path

import pytest
from helpers import invoke

import cdpr

EXAMPLES = Path(__file__).parents[1] / "examples"
WAYPOINTS = str(EXAMPLES / "waypoints.toml")
TO_CIRCLE = [
    "--set", "trajectory.path=circle", "--set", "trajectory.center=[20.0, 5.0]",
    "--set", "trajectory.radius=2.0",
    "--unset", "trajectory.points", "--unset", "trajectory.closed",
    "--unset", "trajectory.interpolation",
]  # fmt: skip


def error_lines(done) -> list[str]:
    lines = done.stderr.strip().splitlines()
    assert done.exit_code == 2 and all(line.startswith("error: ") for line in lines), done.stderr
    return [line.removeprefix("error: ") for line in lines]


def test_unset_switches_a_waypoint_path_to_a_circle():
    shown = invoke("show", WAYPOINTS, *TO_CIRCLE)
    assert shown.exit_code == 0, shown.stderr
    trajectory = tomllib.loads(shown.stdout)["trajectory"]
    assert trajectory["path"] == "circle" and "points" not in trajectory
    assert (trajectory["center"], trajectory["radius"], trajectory["closed"]) == (
        [20.0, 5.0],
        2.0,
        False,
    )
    left = invoke("show", WAYPOINTS, *TO_CIRCLE[:6])  # the waypoints' keys kept: each named
    points, closed, interpolation = error_lines(left)
    assert points.startswith("trajectory.points = [[") and closed.startswith("trajectory.closed")
    assert interpolation.startswith("trajectory.interpolation = 'spline'")
    for line in (points, closed, interpolation):
        assert line.endswith(": not used by path = 'circle'; remove it (or --unset it)")
    same = cdpr.load(WAYPOINTS).override(
        {"trajectory.path": "circle", "trajectory.center": [20.0, 5.0], "trajectory.radius": 2.0},
        unset=["trajectory.points", "trajectory.closed", "trajectory.interpolation"],
    )
    assert same.trajectory.path == "circle" and same.trajectory.points is None
    assert same.make_trajectory().path.length == pytest.approx(
        2 * 3.141592653589793 * 2.0, rel=1e-12
    )


def test_unset_gives_a_key_or_a_section_its_default():
    case = cdpr.load("paper-case1").override(
        {"controller.natural_frequency": 4.0, "trajectory.hold": 0.25, "massive.modes": 3}
    )
    back = case.override({}, unset=["controller.natural_frequency", "trajectory.hold", "massive"])
    assert back.controller.natural_frequency is None and back.controller.bandwidth() == 10.0
    assert back.trajectory.hold == 1.0 and back.massive.modes == 8  # the documented defaults


@pytest.mark.parametrize("command", ["run", "check", "validate", "show", "sweep", "workspace"])
def test_every_command_that_takes_set_takes_unset(command):
    args = [command, "paper-case2", "--unset", "trajectory.pints"]
    args += ["--vary", "robot.scale=1,2"] if command == "sweep" else []
    (line,) = error_lines(invoke(*args))
    assert line == "trajectory.pints: unknown key; did you mean `points`?"


@pytest.mark.parametrize(
    "key, message",
    [
        (
            "trajectory.v_max",
            "trajectory.v_max: required: it cannot be unset (give it another value with --set)",
        ),
        ("robot", "robot: required: it cannot be unset (give it another value with --set)"),
        ("contrller.kind", "contrller.kind: unknown key; did you mean `controller`?"),
        ("robot.mass.x", "robot.mass.x: robot.mass is a value, not a section"),
        ("robot.", "robot.: keys look like section.field, e.g. trajectory.points"),
    ],
)
def test_unsetting_a_required_or_unknown_key_is_one_line(key, message):
    (line,) = error_lines(invoke("show", "paper-case2", "--unset", key))
    assert line == message
    with pytest.raises(cdpr.ScenarioError) as caught:
        cdpr.load("paper-case2").override({}, unset=[key])
    assert str(caught.value) == message


def test_a_key_both_set_and_unset_is_refused():
    done = invoke("show", "paper-case2", "--set", "trajectory.hold=2", "--unset", "trajectory.hold")
    assert error_lines(done) == ["trajectory.hold: both set and unset; give it once"]


BROKEN = """
name = "broken"
[robot]
anchors = [[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [0.0, 2.0]]
attachments = [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]
mass = 2.0
inertia = "heavy"
[cables]
EA = 1e5
rhoA = 0.01
f_min = -5.0
f_max = 500.0
[trajectory]
center = [2.0, 1.0]
radius = 0.2
v_max = 1.0
a_max = 2.0
j_max = 10.0
[controller]
natual_frequency = 5.0
[simulaton]
duration = 1.0
"""


def test_validate_lists_every_problem_on_its_own_line_with_did_you_mean(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text(BROKEN)
    done = invoke("validate", str(path))
    assert error_lines(done) == [  # pydantic's order: the sections as the schema lists them
        "robot.inertia = 'heavy': Input should be a valid number",
        "cables.f_min = -5.0: Input should be greater than or equal to 0 [N]",
        "controller.natual_frequency = 5.0: unknown key; did you mean `natural_frequency`?",
        "simulaton = {…}: unknown key; did you mean `simulation`?",
    ]
    with pytest.raises(cdpr.ScenarioError) as caught:
        cdpr.load(path)
    error = caught.value
    assert (error.field, error.value) == ("robot.inertia", "heavy")  # the first, as before
    assert [p.field for p in error.problems][1:] == [
        "cables.f_min", "controller.natual_frequency", "simulaton"
    ]  # fmt: skip
    again = pickle.loads(pickle.dumps(error))  # a sweep's worker sends it back whole
    assert str(again) == str(error) and [p.field for p in again.problems] == [
        p.field for p in error.problems
    ]


def test_one_problem_keeps_its_one_line_and_a_key_far_from_any_keeps_the_old_hint():
    (line,) = error_lines(invoke("validate", "paper-case2", "--set", "controller.zzz=1"))
    assert line == (
        "controller.zzz = 1: unknown key; compare with `cdpr show paper-case1` or docs/scenario.md"
    )


def test_validate_takes_set_and_unset(tmp_path):
    done = invoke("validate", "paper-case2", "--set", "simulation.duration=2.5")
    assert done.exit_code == 0
    assert done.stdout.splitlines()[0] == "ok: paper-case2 (4 cables, 2.500 s)"
    bad = invoke("validate", "paper-case2", "--set", "cables.f_min=-1", "--set", "robot.mass=0")
    assert error_lines(bad) == [
        "robot.mass = 0: Input should be greater than or equal to 0.001 [kg]",
        "cables.f_min = -1: Input should be greater than or equal to 0 [N]",
    ]
    back = invoke("validate", "paper-case2", "--set", "simulation.duration=2.5",
                  "--unset", "simulation.duration")  # fmt: skip
    assert error_lines(back) == ["simulation.duration: both set and unset; give it once"]
    timed = tmp_path / "timed.toml"
    timed.write_text(cdpr.load("paper-case2").override({"simulation.duration": 2.5}).to_toml())
    unset = invoke("validate", str(timed), "--unset", "simulation.duration")
    duration = cdpr.load("paper-case2").make_trajectory().duration  # the motion and its hold
    assert abs(duration - 2.5) > 0.01  # the key's default differs from the value removed
    assert unset.exit_code == 0 and unset.stdout.splitlines()[0].endswith(f"{duration:.3f} s)")


def test_a_key_with_control_characters_is_shown_escaped_in_every_line(tmp_path):
    """The user's text in the lines (a key, a value) reaches the terminal escaped, as all
    user text does (``cdpr.usertext.shown``)."""
    path = tmp_path / "odd.toml"
    text = cdpr.load("paper-case2").to_toml()
    path.write_text(text.replace("[controller]\n", '[controller]\n"natu\\u001b[2Jral" = 1\n', 1))
    done = invoke("validate", "paper-case2", "--unset", "robot.ma\x07ss")
    assert "\x1b" not in done.stderr and "\x07" not in done.stderr
    (line,) = error_lines(done)
    assert line == "robot.ma\\x07ss: unknown key; did you mean `mass`?"
    done = invoke("validate", str(path))
    (line,) = error_lines(done)
    assert "\x1b" not in line and line.startswith("controller.natu\\x1b[2Jral = 1: unknown key")
