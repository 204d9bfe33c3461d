"""Scenarios: built-ins as in the paper, overrides, TOML round trip, the bad-input corpus."""

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers import DOCS, flat_text, in_words

import cdpr
from cdpr.scenario import ScenarioError, from_toml, parse_assignment

BAD = sorted((Path(__file__).parent / "data" / "bad").glob("*.toml"))


def expected_fragment(path: Path) -> str:
    first = path.read_text().splitlines()[0]
    assert first.startswith("# expect: "), path
    return first.removeprefix("# expect: ")


def test_corpus_is_large_enough():
    assert len(BAD) >= 30


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_scenario_gives_one_line_error_naming_the_field(path):
    """One line a problem, the expected one first (not-a-table.toml has two)."""
    with pytest.raises(ScenarioError) as info:
        cdpr.load(path)
    lines = str(info.value).splitlines()
    assert expected_fragment(path) in lines[0]
    assert len(lines) == (2 if path.stem == "not-a-table" else 1)


def test_builtin_case1_is_the_papers():
    s = cdpr.load("paper-case1")
    assert s.robot.anchors == [[0, 0], [40, 0], [40, 10], [0, 10]]
    assert s.robot.mass == 20.0 and s.robot.inertia == 0.833
    assert (s.cables.EA, s.cables.rhoA, s.cables.f_min, s.cables.f_max) == (
        150360.0,
        4.19e-2,
        500.0,
        4000.0,
    )
    assert (s.trajectory.v_max, s.trajectory.a_max, s.trajectory.j_max) == (12.0, 27.0, 122.0)
    assert s.trajectory.radius == 2.5 and s.trajectory.center == [20.0, 5.0]
    assert s.make_trajectory().law.duration == pytest.approx(1.9748, abs=5e-5)


def test_builtin_case2_is_case1_scaled_by_a_quarter():
    one, two = cdpr.load("paper-case1"), cdpr.load("paper-case2")
    np.testing.assert_allclose(np.array(two.robot.anchors), np.array(one.robot.anchors) / 4)
    np.testing.assert_allclose(np.array(two.robot.attachments), np.array(one.robot.attachments) / 4)
    assert two.trajectory.radius == one.trajectory.radius / 4
    assert (two.trajectory.v_max, two.trajectory.a_max, two.trajectory.j_max) == (3.0, 6.9, 30.6)
    assert two.robot.mass == one.robot.mass and two.robot.inertia == one.robot.inertia


def test_toml_round_trip_and_immutability():
    s = cdpr.load("paper-case1")
    assert from_toml(s.to_toml()) == s
    with pytest.raises(Exception, match="frozen"):
        s.robot.mass = 3.0


def test_override_is_validated_like_the_file():
    s = cdpr.load("paper-case1")
    changed = s.override({"controller.natural_frequency": 5.0})
    assert changed.controller.natural_frequency == 5.0
    assert s.controller.natural_frequency != 5.0
    assert changed.controller_settings().gains.kp == (25.0, 25.0, 25.0)
    with pytest.raises(ScenarioError, match="controller.natural_frequency = -1"):
        s.override({"controller.natural_frequency": -1})
    with pytest.raises(ScenarioError, match="controller.bogus"):
        s.override({"controller.bogus": 1})
    with pytest.raises(ScenarioError, match="unknown section 'nothere'"):
        s.override({"nothere.x": 1})
    explicit = s.override(
        {"controller.kp": [1, 2, 3], "controller.kd": [1, 1, 1], "controller.ki": [0, 0, 0]}
    )
    assert explicit.controller_settings().gains.kp == (1, 2, 3)


def test_command_line_assignments_parse_as_toml():
    assert parse_assignment("controller.natural_frequency=5") == ("controller.natural_frequency", 5)
    assert parse_assignment("trajectory.direction=cw") == ("trajectory.direction", "cw")
    assert parse_assignment("trajectory.center=[1, 2]") == ("trajectory.center", [1, 2])
    assert parse_assignment("controller.feedforward=false") == ("controller.feedforward", False)
    with pytest.raises(ScenarioError, match="key=value"):
        parse_assignment("nonsense")


def test_keys_that_moved_section_are_still_read_once():
    """Shape sampling moved from [massive] to [simulation] (it is recorded for every plant):
    old files and --set keys still work; a key under both names is an error."""
    s = cdpr.load("paper-case1")
    moved = s.override({"massive.shape_every": 5, "massive.shape_points": 7})
    assert (moved.simulation.shape_every, moved.simulation.shape_points) == (5, 7)
    data = s.to_dict()
    data["massive"]["shape_every"] = 3
    del data["simulation"]["shape_every"]
    assert cdpr.scenario.from_dict(data).simulation.shape_every == 3
    data["simulation"]["shape_every"] = 4
    with pytest.raises(ScenarioError, match="massive.shape_every = 3: moved to simulation"):
        cdpr.scenario.from_dict(data)


def test_controller_kind_is_a_registered_one():
    assert cdpr.load("paper-case1").controller.kind == "pid"
    with pytest.raises(
        ScenarioError, match="controller.kind = 'lqr': choose one of compensated, model-based, pid"
    ):
        cdpr.load("paper-case1").override({"controller.kind": "lqr"})


def test_errors_give_a_missing_keys_meaning_and_a_bounds_unit():
    """The message reads the key's field (sections.key): a missing EA says what EA is and
    its unit; a value out of bounds gets its unit; a unitless one [-] none."""
    data = cdpr.load("paper-case1").to_dict()
    del data["cables"]["EA"]
    with pytest.raises(ScenarioError) as info:
        cdpr.scenario.from_dict(data)
    assert str(info.value) == (
        "cables.EA: required field is missing: axial stiffness: Young's modulus times "
        "cross-section [N]"
    )
    base = cdpr.load("paper-case1")
    for key, value, expected in [
        (
            "cables.f_min",
            -1.0,
            "cables.f_min = -1.0: Input should be greater than or equal to 0 [N]",
        ),
        ("controller.sample_time", 2.0, "less than or equal to 1 [s]"),
        (
            "controller.model.rhoA",
            0.0,
            "controller.model.rhoA = 0.0: Input should be greater than 0 [kg/m]",
        ),
        (
            "massive.strain_limit",
            0.9,
            "massive.strain_limit = 0.9: Input should be less than or equal to 0.5",
        ),
    ]:
        with pytest.raises(ScenarioError) as info:
            base.override({key: value})
        assert str(info.value).endswith(expected), key


@pytest.mark.parametrize(
    "key, message",
    [
        (
            "trajectory.points[1]",
            "trajectory.points[1]: an item of a list cannot be unset; unset the whole key "
            "trajectory.points, or --set it",
        ),
        (
            "robot.anchors[0]",
            "robot.anchors[0]: an item of a list cannot be unset; --set robot.anchors (the "
            "whole list)",
        ),
    ],
)
def test_an_item_of_a_list_cannot_be_unset(key, message):
    """Not "unknown key; did you mean `anchors`?": the key is known, its item is not a key."""
    with pytest.raises(ScenarioError) as raised:
        cdpr.load("paper-case2").override({}, unset=[key])
    assert str(raised.value) == message


def ring(n: int, radii, centre=(0.0, 0.0)) -> list[list[float]]:
    """n points on an ellipse of half-axes ``radii`` [m] about ``centre`` [m]."""
    angle = np.linspace(0.0, 2 * np.pi, n, endpoint=False) + 0.1
    return [[centre[0] + radii[0] * np.cos(a), centre[1] + radii[1] * np.sin(a)] for a in angle]


CIRCLE_KEYS = ("trajectory.center", "trajectory.radius", "trajectory.start_angle")
EDGES = {
    "massive.modes": ({"massive.modes": 64}, {"massive.modes": 65}, "less than or equal to 64"),
    "controller.model.modes": (
        {"controller.kind": "model-based", "controller.model.modes": 64},
        {"controller.kind": "model-based", "controller.model.modes": 65},
        "less than or equal to 64",
    ),
    "simulation.substeps": (
        {"simulation.substeps": 10_000},
        {"simulation.substeps": 10_001},
        "'auto' or less than or equal to 10000",
    ),
    "robot.anchors": (
        {
            "robot.anchors": ring(64, (19.0, 4.9), (20.0, 5.0)),
            "robot.attachments": ring(64, (0.2, 0.2)),
        },
        {
            "robot.anchors": ring(65, (19.0, 4.9), (20.0, 5.0)),
            "robot.attachments": ring(65, (0.2, 0.2)),
        },
        "65 given; need 3 to 64 cables",
    ),
    "trajectory.points": (
        {"trajectory.path": "waypoints", "trajectory.points": ring(1000, (2.0, 2.0), (20.0, 5.0))},
        {"trajectory.path": "waypoints", "trajectory.points": ring(1001, (2.0, 2.0), (20.0, 5.0))},
        "at most 1000 items",
    ),
}


@pytest.mark.parametrize("field", EDGES)
def test_each_documented_limit_runs_at_its_edge_and_is_refused_past_it(field):
    """docs/scenario.md's limits: 64 modes (the plant's and the model-based controller's), 10 000
    substeps, 64 cables, 1000 waypoints. At the limit a scenario loads and runs three ticks on
    the plant the key is for; one past it is a one-line error naming the key and the limit."""
    at, past, message = EDGES[field]
    unset = CIRCLE_KEYS if "trajectory.points" in at else ()
    base = cdpr.load("paper-case1")
    scenario = base.override(at | {"simulation.duration": 0.003}, unset=unset)
    plant = "massive" if "modes" in field else "massless"
    with warnings.catch_warnings():  # 10 000 substeps: the warning that the run will be slow
        warnings.filterwarnings("ignore", "plant step .* is below simulation.min_step")
        result = cdpr.simulate(scenario, plant)
    assert result.status == "ok" and len(result.t) == 4
    with pytest.raises(cdpr.ScenarioError, match=re.escape(message)) as info:
        base.override(past, unset=unset)
    assert str(info.value).startswith(field) and "\n" not in str(info.value)


def test_the_docs_describe_the_built_in_spatial_robots_as_their_files_are():
    """README.md, docs/model.md and docs/tutorial.md describe CoGiRo and IPAnema 3 by their
    pattern, cables, mass, path and tension limits: each figure from the built-in file (the
    circles lie in the default horizontal plane; IPAnema 3 turns in yaw by its end
    orientation), and the map's default slices."""

    from cdpr.orientation import DEFAULT_ANGLES
    from cdpr.workspace.spatial import LEVELS

    readme = flat_text(DOCS.parent / "README.md")
    model, tutorial = flat_text(DOCS / "model.md"), flat_text(DOCS / "tutorial.md")
    described = {}
    for name in ("cogiro", "ipanema3"):
        s = cdpr.load(name)
        kind = "suspended" if s.robot.suspended else "fully constrained"
        t = s.trajectory
        assert t.path == "circle" and t.normal is None and t.angles in (None, DEFAULT_ANGLES)
        turn = t.end_orientation[2] if t.end_orientation else 0.0
        path = f"horizontal circle r = {t.radius:g} m at {t.v_max:g} m/s"
        path += f", {turn:g}° of yaw" if turn else ""
        limits = f"in [{s.cables.f_min:.0f}, {s.cables.f_max:.0f}]"
        described[name] = (f"{len(s.robot.anchors)} cables, {s.robot.mass:.0f} kg", kind)
        row = f"| {name} ({kind}, {described[name][0]}) | {path} |"
        assert row in model and limits in model.split(row)[1].split("|")[2], row
    cables_mass, _ = described["cogiro"]
    assert f"a spatial robot: CoGiRo, {cables_mass}" in readme
    assert f"(the suspended CoGiRo, {cables_mass})" in tutorial
    assert f"its workspace with sagging cables, at {in_words(LEVELS)} heights" in readme


def test_a_name_of_80_characters_is_a_label_and_81_are_not():
    """docs/scenario.md: "a label of 1 to 80 letters, digits, ..." (both ends of the range)."""
    case = cdpr.load("paper-case1")
    assert case.override({"name": "a" * 80}).name == "a" * 80
    assert case.override({"name": "7"}).name == "7"
    for bad in ("a" * 81, ""):
        with pytest.raises(ScenarioError, match="a label of 1 to 80"):
            case.override({"name": bad})
