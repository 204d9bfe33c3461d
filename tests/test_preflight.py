"""The pre-flight check (cdpr check) and failures explained: the robot of issue 13, whose path
crosses a pose where its three cable lines meet, and the paper's cases."""

import itertools
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import flat_text, invoke, table_cells
from scipy.optimize import brentq
from typer.testing import CliRunner

import cdpr
from cdpr.cli import app
from cdpr.preflight import check

SINGULAR = Path(__file__).parent / "data" / "three-cables-singular.toml"
ROOT = Path(__file__).parents[1]
GALLERY = ROOT / "examples" / "gallery"
TUTORIAL = ROOT / "docs" / "tutorial.md"


def tutorial_robot(name: str) -> cdpr.Scenario:
    """The scenario file the tutorial saves as ``name`` (its TOML block of that first line)."""
    from cdpr.scenario import from_toml

    for text in re.findall(r"```toml\n(.*?)```", TUTORIAL.read_text(), flags=re.S):
        if text.splitlines()[0].lstrip("# ").strip() == name:
            return from_toml(text)
    raise LookupError(name)


def kinds(report) -> set[str]:
    return {f.kind for f in report.findings}


def test_the_check_finds_where_the_path_crosses_the_singular_line():
    """The three cable lines meet on y = 5 for θ = 0 (the robot is symmetric about it): the
    circle about (5, 3) crosses it twice. The check's crossing times are those where the
    reference's y passes 5 (found here by root finding on the trajectory), to a tick."""
    scenario = cdpr.load(SINGULAR)
    report = check(scenario)
    assert not report.sound and "singular" in kinds(report)
    trajectory = scenario.make_trajectory()
    times = np.linspace(0.0, trajectory.motion_duration, 2001)
    y = np.array([trajectory(t)[0][0] for t in times]) - 5.0
    expected = [
        brentq(lambda t: trajectory(t)[0][0] - 5.0, times[k], times[k + 1])
        for k in np.flatnonzero(np.sign(y[1:]) != np.sign(y[:-1]))
    ]
    (finding,) = [f for f in report.findings if f.kind == "singular"]
    found = [float(v) for v in finding.message.split("t = ")[1].split(" s")[0].split(", ")]
    assert len(found) == len(expected) == 2
    np.testing.assert_allclose(found, expected, atol=1e-3)


@pytest.mark.parametrize("case", ["paper-case1", "paper-case2", "examples/gallery/six-cables.toml"])
def test_the_papers_plans_are_sound(case):
    path = Path(__file__).parents[1] / case if case.endswith(".toml") else case
    report = check(cdpr.load(path))
    assert report.sound, [f.message for f in report.findings if f.problem]


def test_the_compiled_replay_is_the_controllers_python_command():
    """The pre-flight's compiled replay of the compensated controller on the reference against
    its Python ``command`` tick by tick (the reference implementation): equal to 1e-9 N."""
    from cdpr.engine.reference import References
    from cdpr.preflight import replayed_commands

    scenario = cdpr.load("paper-case2").override({"controller.kind": "compensated"})
    system = cdpr.build(scenario, "massive")
    times = np.arange(301) * 1e-3
    forces, infeasible = replayed_commands(system, times)
    controller = system.controller
    controller.reset()
    rows = References(system.trajectory, 1e-3, controller.reference_offsets, 300)
    expected = []
    for k, t in enumerate(times):
        row = rows.row(k)
        expected.append(controller.command(t, row[0, 0], row[0, 1], row).forces)
    np.testing.assert_allclose(forces, expected, rtol=0, atol=1e-9)
    assert not infeasible.any()


def test_the_check_judges_the_scenarios_own_controller():
    """The tutorial's suspended robot: its PID runs with 0 clamped ticks, and its check finds
    the plan sound (it used to judge the compensated controller in its place); with
    controller.kind = compensated the check finds that controller's commands clamped on the
    reference and says why, and that controller's run clamps too."""
    scenario = tutorial_robot("three-cables.toml")
    pid = check(scenario, frequencies=False)
    assert pid.sound, [f.message for f in pid.findings]
    assert not any("compensated controller" in row[0] for row in pid.table)
    compensated = scenario.override({"controller.kind": "compensated"})
    report = check(compensated, frequencies=False)
    (own,) = [f for f in report.findings if f.kind == "infeasible-controller"]
    assert own.problem and "the compensated controller, replayed on the reference" in own.message
    assert "the massive plant's own model needs commands within them" in own.message
    assert "the compensated controller's model of the cables does not fit" in own.message
    assert "infeasible-massive" not in kinds(report)
    clamped = cdpr.simulate(compensated, "massive").infeasible_ticks
    quoted = re.search(r"its commands clamp at f_min on\s+(\d+) ticks", TUTORIAL.read_text())
    assert clamped == int(quoted.group(1)) > 0
    (needs,) = [r for r in report.table if r[0].startswith("commands the motion needs")]
    told = flat_text(ROOT / "docs" / "workspace.md")
    assert (
        f"from t = {own.time:.2f} s on, although the plant needs {needs[1].split(' … ')[0]} N "
        f"or more: its run clamps on {clamped} ticks"
    ) in told


def test_the_tutorial_says_what_the_check_prints():
    """Its suspended robot: sound, no mode near the bandwidth (the EE's lowest, quoted in Hz,
    to its digits), the PID's error estimate to the millimetre; its six-cable robot: sound,
    the estimate to its digits."""
    text = flat_text(TUTORIAL)
    three = check(tutorial_robot("three-cables.toml"))
    assert three.sound and "resonance" not in kinds(three)
    (row,) = [r for r in three.table if r[0].startswith("lowest natural frequency, EE")]
    hertz = float(row[1]) / (1.0 if "[Hz]" in row[0] else 2 * np.pi)
    assert f"the lowest mode of the EE on its cables, {hertz:.2g} Hz, is well above" in text
    (advice,) = [f for f in three.findings if f.kind == "controller"]
    assert f"will miss by about {1e3 * advice.value:.0f} mm" in text
    six = check(tutorial_robot("six-cables.toml"), frequencies=False)
    (advice,) = [f for f in six.findings if f.kind == "controller"]
    assert six.sound
    assert (
        f"finds the plan sound and estimates an error of about {1e3 * advice.value:.2g} mm" in text
    )


@pytest.mark.parametrize(
    "case, kind, changes",
    [
        ("singular", "pid", {}),
        ("paper-case1", "compensated", {"cables.EA": 1000.0}),
        ("paper-case1", "model-based", {"massive.length_law": "exact"}),
        ("paper-case1", "pid", {}),
        ("steel", "pid", {}),
    ],
)
def test_every_finding_names_the_controller_it_judges(case, kind, changes):
    """Singular crossings and massless tensions outside the limits (the robot of issue 13),
    soft cables, another length law, the PID's error and modes near the bandwidth (case 1),
    the massive plant's needs outside the limits (the steel rig): each finding names the
    scenario's controller."""
    if case == "singular":
        base = cdpr.load(SINGULAR)
    elif case == "steel":
        base = steel_rig()
    else:
        base = cdpr.load(case)
    if kind == "model-based":
        changes = changes | {"controller.model.length_law": "paper"}
    scenario = base.override({"controller.kind": kind, **changes})
    report = check(scenario, frequencies=case == "paper-case1" and kind == "pid")
    assert report.findings
    for finding in report.findings:
        assert f"the {kind} controller" in finding.message, finding.message


def steel_rig(f_min: float = 100.0) -> cdpr.Scenario:
    """The gallery's suspended rig made of 8 mm steel wire (its README), 0.5 s of its run."""
    return cdpr.load(GALLERY / "three-cables-suspended.toml").override(
        {"cables.EA": 4e6, "cables.rhoA": 0.25, "cables.f_min": f_min, "simulation.duration": 0.5}
    )


def test_commands_the_plant_needs_outside_the_limits_are_shown_unclamped():
    """The steel rig with f_min = 150 N: at rest at its start pose its middle rope needs a
    command of 106 N (the paper's length law through the plant's own static equilibrium,
    found by Newton's method: T = EA (1 − L/l)). The check's first commands agree to 0.3 N
    (they are for the middle of the first tick, where the jerk-limited start has accelerated
    the 200 kg rig by j_max dt / 2: 0.2 N), its table and finding show them below f_min (not
    clamped to it), and the PID's run clamps."""
    from cdpr.plants import make_plant
    from cdpr.preflight import needed_commands

    scenario = steel_rig(f_min=150.0)
    pose = scenario.make_trajectory()(0.0)[0]
    rest = make_plant(scenario, "massive").equilibrium(pose)
    chords = np.linalg.norm(scenario.make_robot().cable_vectors(pose), axis=1)
    expected = scenario.cables.EA * (1.0 - rest.unstretched_lengths / chords)
    assert expected[1] < 150.0 < expected[[0, 2]].min()
    times = np.arange(11) * 1e-3
    needed, short = needed_commands(scenario, times)
    np.testing.assert_allclose(needed[0], expected, rtol=0, atol=0.3)
    assert short.all()
    report = check(scenario, frequencies=False)
    (row,) = [r for r in report.table if r[0].startswith("commands the motion needs")]
    assert row[1].split(" … ")[0] == f"{expected[1]:.0f}" and "outside [150, 20000]" in row[2]
    (finding,) = [f for f in report.findings if f.kind == "infeasible-massive"]
    assert finding.problem and finding.value == pytest.approx(expected[1], abs=0.1)
    assert cdpr.simulate(scenario, "massive").infeasible_ticks > 0


def test_a_massive_plant_that_cannot_start_is_a_problem_not_a_traceback():
    """Case 2 with a 400 kg EE: no static equilibrium within the limits at the start pose.
    The check says that the massive plant cannot start, for the reason the run then gives."""
    scenario = cdpr.load("paper-case2").override({"robot.mass": 400.0, "simulation.duration": 0.05})
    report = check(scenario, frequencies=False)
    (start,) = [f for f in report.findings if f.kind == "massive-start"]
    assert start.problem and "the pid controller" in start.message
    with pytest.raises(cdpr.SimulationError, match="cannot start") as info:
        cdpr.simulate(scenario, "massive")
    assert start.message.split(": ", 1)[1] in str(info.value)


def test_cables_too_soft_for_their_tensions_are_a_problem_not_a_traceback():
    """EA = 1000 N with f_max = 4000 N: 400 % strain, past the 5 % overstretch limit; the
    massive plant cannot even be linearised there (tension ≥ EA), which the check survives;
    nor does it invert the massive model there."""
    report = check(cdpr.load("paper-case1").override({"cables.EA": 1000.0}))
    (soft,) = [f for f in report.findings if f.kind == "stiffness"]
    assert soft.problem and soft.value == pytest.approx(4.0, rel=1e-12)
    assert kinds(report) == {"stiffness"}
    assert ("commands the motion needs, massive cables [N]", "not computed", "") in report.table
    assert "stiffness" not in kinds(check(cdpr.load("paper-case1"), frequencies=False))


@pytest.mark.parametrize("kind", ["compensated", "model-based"])
def test_a_controller_inverting_another_length_law_than_the_plants_is_reported(kind):
    """Stated apart (``controller.model.length_law``), the laws are named in a finding; left
    unset, the controller follows the plant and nothing is reported."""
    base = cdpr.load("paper-case1").override(
        {"controller.kind": kind, "massive.length_law": "exact"}
    )
    apart = check(base.override({"controller.model.length_law": "paper"}), frequencies=False)
    (law,) = [f for f in apart.findings if f.kind == "length-law"]
    assert not law.problem and "paper length law" in law.message and "exact one" in law.message
    assert "length-law" not in kinds(check(base, frequencies=False))
    pid = base.override({"controller.kind": "pid", "controller.model.length_law": "paper"})
    assert "length-law" not in kinds(check(pid, frequencies=False))


def test_the_compensated_controller_without_its_length_law_term_inverts_the_exact_law():
    """Without the term it sends T as a straight cable's tension: the exact law, whatever
    controller.model.length_law says; on a paper-law plant the check says so."""
    base = cdpr.load("paper-case1").override(
        {"controller.kind": "compensated", "controller.terms": ["end-force", "inertia"]}
    )
    report = check(base, frequencies=False)
    (law,) = [f for f in report.findings if f.kind == "length-law"]
    assert "inverts the exact length law" in law.message and "the paper one" in law.message
    assert ("length law, plant / controller", "paper / exact", "") in report.table
    exact = base.override({"massive.length_law": "exact"})
    assert "length-law" not in kinds(check(exact, frequencies=False))


def test_modes_near_the_bandwidth_are_reported():
    """Case 1 at ωn = 10 rad/s (1.59 Hz): the EE's lowest mode, 1.62 Hz (docs/workspace.md's
    map: 1.57 Hz at the centre), and the cables' with the EE held, 2.99 Hz, are below
    3 × 1.59 = 4.77 Hz; at ωn = 3 rad/s (3 × 0.477 = 1.43 Hz) neither is."""
    fast = check(cdpr.load("paper-case1"))
    slow = check(cdpr.load("paper-case1").override({"controller.natural_frequency": 3.0}))
    resonances = [f for f in fast.findings if f.kind == "resonance"]
    assert {round(f.value, 2) for f in resonances} == {1.62, 2.99}
    assert "resonance" not in kinds(slow)


def test_the_check_gives_natural_frequencies_in_hz_and_the_bandwidth_in_both_units():
    """One unit for frequencies (Hz, as ``cdpr workspace``), the controller's ωn in rad/s
    beside its value in Hz: ωn = 10 rad/s is 10 / 2π = 1.59 Hz."""
    report = check(cdpr.load("paper-case1"))
    (ee,) = [row for row in report.table if row[0].startswith("lowest natural frequency, EE")]
    assert ee[:2] == ("lowest natural frequency, EE on quasi-static cables [Hz]", "1.62")
    messages = [f.message for f in report.findings if f.kind == "resonance"]
    assert messages[0].startswith("the lowest mode of the EE on quasi-static cables (1.62 Hz at")
    for message in messages:
        assert "the bandwidth of the pid controller, 1.59 Hz (ωn = 10 rad/s)" in message
        assert message.count("rad/s") == 1


def test_a_failure_is_explained_physically():
    """The robot of issue 13 with massive cables: the message names the singular crossings,
    the infeasible ticks, the first slack cable and the growth of the error, and clears the
    step (RK4 substeps of the ETD fallback, within RK4's limit)."""
    with pytest.raises(cdpr.SimulationError) as info:
        cdpr.simulate(cdpr.load(SINGULAR), "massive")
    message = str(info.value)
    head, why = message.split("\n  why: ")
    assert "RK4 substep" in head and "of 4 per tick" in head and "slack cable to RK4" in head
    assert "within RK4's limit" in head
    for fragment in (
        "singular pose of the structure matrix at t = 0.969, 2.540 s",
        "no feasible tensions",
        "went slack first",
        "the closed loop lost control",
    ):
        assert fragment in why, why
    assert info.value.result.metadata["message"] == message
    # docs/workspace.md shows this message as the run prints it: word for word, and with the
    # figures the run's geometry and physics fix (the reference's singular crossings, the
    # first infeasible tick, the first slack cable, the step); the ones after the loop lost
    # control (when the plant gave way, the error then) move with round-off, and are masked
    shown = flat_text(ROOT / "docs" / "workspace.md")
    printed = " ".join(message.split())
    masked = re.sub(r"\d+(\.\d+)?", "#", printed)
    assert masked in re.sub(r"\d+(\.\d+)?", "#", shown), printed
    for fixed in (
        "at t = 0.969, 2.540 s",
        "from t = 0.965 s",
        "first, at t = 2.620 s",
        "step 0.00025 s, |ω_max h| = 2.73, within RK4's limit 2.83",
        "of 4 per tick",
    ):
        assert fixed in printed and fixed in shown, fixed


@pytest.mark.filterwarnings("ignore:.*stability limit:RuntimeWarning")
def test_a_step_beyond_its_stability_limit_is_blamed():
    diverging = cdpr.load("paper-case2").override({"massive.modes": 16, "simulation.substeps": 1})
    with pytest.raises(cdpr.SimulationError) as info:
        cdpr.simulate(diverging, "massive")
    assert "the plant step is at fault" in str(info.value)


def test_ticks_at_a_singular_structure_matrix_are_reported_as_such():
    """Up the line y = 5 the structure matrix is singular at every tick: the force
    distribution has nothing to solve, and the run says so."""
    scenario = cdpr.load(SINGULAR).override(
        {
            "trajectory.path": "line",
            "trajectory.center": None,
            "trajectory.radius": None,
            "trajectory.start": [5.0, 2.5],
            "trajectory.end": [5.0, 3.0],
            "simulation.duration": 0.2,
        }
    )
    result = cdpr.simulate(scenario, "massless")
    (singular,) = [e for e in result.events if e["kind"] == "singular"]
    assert singular["count"] == result.infeasible_ticks > 0
    assert "cable lines met in a point" in singular["message"]


def test_cdpr_check_exits_1_for_an_unsound_plan_and_0_for_a_sound_one(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    unsound = runner.invoke(app, ["check", str(SINGULAR)])
    assert unsound.exit_code == 1, unsound.output
    assert "problem:" in unsound.stderr and "not sound" in unsound.stdout
    sound = runner.invoke(app, ["check", "paper-case2", "--set", "controller.kind=compensated"])
    assert sound.exit_code == 0 and "the plan is sound" in sound.stdout


def test_a_run_that_fails_on_one_plant_still_reports_the_other(tmp_path, monkeypatch):
    """--plant both: the massive plant diverges; the massless summary, both result files and
    the comparison figures up to the failure are written, and the exit status is 3."""
    monkeypatch.chdir(tmp_path)
    ran = CliRunner().invoke(app, ["run", str(SINGULAR), "--plant", "both", "--out", "out"])
    assert ran.exit_code == 3
    assert "massive (failed)" in ran.stdout and "massless" in ran.stdout
    for name in ("massless.nc", "massive.nc", "comparison-error.png", "comparison-path.png"):
        assert (tmp_path / "out" / name).is_file(), name
    assert cdpr.Result.load(tmp_path / "out" / "massive.nc").status == "failed"


ROBOTS = {
    "paper-case1": lambda: cdpr.load("paper-case1"),
    "paper-case2": lambda: cdpr.load("paper-case2"),
    **{p.stem: (lambda p=p: cdpr.load(p)) for p in sorted(GALLERY.glob("*.toml"))},
    "three-cables (tutorial)": lambda: tutorial_robot("three-cables.toml"),
    "six-cables (tutorial)": lambda: tutorial_robot("six-cables.toml"),
}
"""The robots whose PID runs measure the check's error estimate (docs/workspace.md)."""
ACCURACY = 0.10
"""The estimate's stated accuracy on those runs, inside the loop's linear range [-]."""
BEYOND_LINEAR = {("paper-case1", 3.0)}
"""The runs that leave the loop's linear range (docs/workspace.md says which and why)."""


def estimate_and_run(robot: str, wn: float):
    """The check's PID error estimate [m] for ``robot`` at ωn [rad/s], its report, and the
    PID's run on the massive plant."""
    scenario = ROBOTS[robot]().override({"controller.natural_frequency": wn})
    report = check(scenario, frequencies=False)
    (advice,) = [f for f in report.findings if f.kind == "controller"]
    return advice.value, report, cdpr.simulate(scenario, "massive")


def documented_estimates() -> list[list[str]]:
    """The rows of docs/workspace.md's table of the estimate against the runs."""
    text = (ROOT / "docs" / "workspace.md").read_text()
    table = text.split("| robot | ωn [rad/s] | estimate [mm] |")[1].split("\n\n")[0]
    return [table_cells(line) for line in table.splitlines()[2:]]


def test_the_estimates_table_covers_the_gallery_the_papers_cases_and_the_tutorial():
    rows = documented_estimates()
    assert {row[0] for row in rows} == set(ROBOTS)
    assert f"within {100 * ACCURACY:.0f} % of the runs" in (ROOT / "README.md").read_text()


def test_the_estimates_range_in_the_prose_is_the_tables():
    """ "Within 10 % of the runs (LOW–HIGH)": the table's ratios of the rows in the linear range
    (each row is recomputed by the test below)."""
    ratios = [
        float(r[4]) for r in documented_estimates() if (r[0], float(r[1])) not in BEYOND_LINEAR
    ]
    told = flat_text(ROOT / "docs" / "workspace.md")
    assert (
        f"Within {100 * ACCURACY:.0f} % of the runs ({min(ratios):.2f}–{max(ratios):.2f})" in told
    )


@pytest.mark.slow
@pytest.mark.parametrize("row", documented_estimates(), ids=lambda row: f"{row[0]}-{row[1]}")
def test_the_pid_error_estimate_is_what_the_docs_say_against_a_live_run(row):
    """Each row of docs/workspace.md recomputed: the estimate and the PID's maximum error on
    the massive plant (a live run) to the digits shown, their ratio within ACCURACY of 1
    except where the docs say the run leaves the loop's linear range (there the estimate is
    low); and the plan is sound, as every such run has no infeasible tick or the check says
    why."""
    robot, wn = row[0], float(row[1])
    estimate, report, run = estimate_and_run(robot, wn)
    measured = run.max_tracking_error
    assert [row[2], row[3], row[4]] == [
        f"{1e3 * estimate:.3g}",
        f"{1e3 * measured:.3g}",
        f"{estimate / measured:.2f}",
    ]
    if (robot, wn) in BEYOND_LINEAR:
        assert estimate < measured and run.infeasible_ticks > 0
        told = flat_text(ROOT / "docs" / "workspace.md")  # the prose on this run
        turn = np.abs(run.pose[:, 2]).max()
        assert f"the EE turn by up to {turn:.2f} rad" in told
        assert f"the PID's commands clamp on {run.infeasible_ticks} ticks" in told
        assert f"the estimate is {measured / estimate:.1f} times too low" in told
    else:
        assert abs(estimate / measured - 1) <= ACCURACY
        assert report.sound and run.infeasible_ticks == 0


OWN_CONTROLLERS = '''
"""A user's controllers for the check: a compiled step and a Python object, each holding one
force per cable (the mean of the limits), that may fail (raise, or command a non-finite force)
after 0.0495 s."""
from typing import NamedTuple

import numpy as np
from numba import njit

import cdpr
from cdpr.controllers import Command


class HoldParams(NamedTuple):
    force: float  # [N]
    after: float  # [s]
    failure: int  # 0: none, 1: an index out of range, 2: a non-finite force
    scratch: np.ndarray  # (n,)


@njit
def hold_step(params, state, t, pose, velocity, reference, forces):
    for i in range(forces.shape[0]):
        forces[i] = params.force
    if t > params.after:
        if params.failure == 1:
            params.scratch[forces.shape[0]] = 1.0
        elif params.failure == 2:
            forces[0] = np.nan
    return True


def hold(scenario, failure):
    n = len(scenario.robot.anchors)
    params = HoldParams(mean(scenario), 0.0495, failure, np.zeros(n))
    return cdpr.CompiledController(hold_step, params, name="hold", cables=n)


def compiled(scenario, robot, trajectory):
    return hold(scenario, 0)


def compiled_raising(scenario, robot, trajectory):
    return hold(scenario, 1)


def compiled_not_finite(scenario, robot, trajectory):
    return hold(scenario, 2)


def mean(scenario):
    return 0.5 * (scenario.cables.f_min + scenario.cables.f_max)


class Hold:
    """Only command: no reset, no compiled face."""

    name = "hold-python"
    reference_offsets = (0.0,)
    stop_on_infeasible = False

    def __init__(self, scenario, failure=0, feasible=True):
        self.forces = np.full(len(scenario.robot.anchors), mean(scenario))
        self.failure, self.feasible = failure, feasible

    def command(self, t, pose, velocity, reference):
        forces = self.forces.copy()
        if t > 0.0495:
            if self.failure == 1:
                raise RuntimeError("no tension for this pose")
            if self.failure == 2:
                forces[0] = np.nan
        return Command(forces, self.feasible)


def python(scenario, robot, trajectory):
    return Hold(scenario)


def python_raising(scenario, robot, trajectory):
    return Hold(scenario, failure=1)


def python_not_finite(scenario, robot, trajectory):
    return Hold(scenario, failure=2)


def python_infeasible(scenario, robot, trajectory):
    return Hold(scenario, feasible=False)
'''
OWN_NUMBERS = itertools.count()


@pytest.fixture
def own(tmp_path, monkeypatch):
    """The name of a module holding OWN_CONTROLLERS in tmp_path (the current folder), a name
    of its own per test, and so is its params class's (numba tells first-class functions apart
    by their types' names, and refuses one class name for two classes in a process). Should a
    test leave the module named in the replay kernel's cache index (the fault
    ``test_checking_a_users_compiled_controller_leaves_numbas_cache_usable_elsewhere`` checks),
    the index's bytes from before are put back: later processes would fail loading it."""
    number = next(OWN_NUMBERS)
    name = f"own_check_{number}"
    (tmp_path / f"{name}.py").write_text(OWN_CONTROLLERS.replace("HoldParams", f"Hold{number}"))
    monkeypatch.chdir(tmp_path)
    index = replay_index()
    before = index.read_bytes() if index.exists() else None
    yield name
    sys.modules.pop(name, None)
    if index.exists() and name.encode() in index.read_bytes():
        if before is None:
            index.unlink()
        else:
            index.write_bytes(before)


def replay_index() -> Path:
    """The file of numba's cache index of the replay kernel."""
    from cdpr.kernels.replay import replay

    return Path(replay._cache._cache_file._index_path)


def own_check(module: str, factory: str, case: str = "paper-case2", **options):
    scenario = cdpr.load(case).override(
        {"simulation.duration": 0.3, "controller.kind": f"python:{module}:{factory}"}
    )
    return check(scenario, **options)


@pytest.mark.parametrize("factory", ["compiled", "python"])
def test_cdpr_check_runs_on_a_users_compiled_or_python_controller(factory, own):
    """Both faces of a user's controller, the Python one with only ``command`` (``reset`` is
    optional, as in ``cdpr.simulate``): the plan is sound, and the check shows the commands,
    the mean of the limits on every tick (no tick clamped)."""
    done = invoke("check", "paper-case2", "--controller", f"{own}:{factory}", "--duration", "0.3")
    assert done.exit_code == 0 and "the plan is sound" in done.stdout, done.stderr
    limits = cdpr.load("paper-case2").cables
    (row,) = [r for r in own_check(own, factory).table if r[0].startswith("commands of the")]
    middle = f"{0.5 * (limits.f_min + limits.f_max):.0f}"
    assert row == (
        f"commands of the python:{own}:{factory} controller on the reference [N]",
        f"{middle} … {middle}",
        f"0 ticks clamped to [{limits.f_min:g}, {limits.f_max:g}]",
    )


def test_checking_a_users_compiled_controller_leaves_numbas_cache_usable_elsewhere(own, tmp_path):
    """The replay of a user's step holds the user's NamedTuple class, which numba would pickle
    by reference into the replay kernel's cache index: every later process that cannot import
    the user's module would fail loading it. Replayed uncached, the index never names it, and
    a check in another folder (the module out of reach) runs."""
    done = invoke("check", "paper-case2", "--controller", f"{own}:compiled", "--duration", "0.3")
    assert done.exit_code == 0, done.stderr
    index = replay_index()
    assert not index.exists() or own.encode() not in index.read_bytes()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    later = subprocess.run(
        [sys.executable, "-m", "cdpr", "check", "paper-case2", "--duration", "0.3"],
        cwd=elsewhere,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert later.returncode == 0 and "the plan is sound" in later.stdout, later.stderr


@pytest.mark.parametrize(
    "factory, what",
    [
        ("compiled_raising", "controller hold: its step raised IndexError at t = 0.0500 s"),
        (
            "compiled_not_finite",
            "controller hold: it commanded a non-finite force at t = 0.0500 s: cable 1 = nan N",
        ),
        (
            "python_raising",
            "controller hold-python: its command raised RuntimeError at "
            "t = 0.0500 s: no tension for this pose",
        ),
        (
            "python_not_finite",
            "controller hold-python: it commanded a non-finite force at t = 0.0500 s: cable 1 = "
            "nan N",
        ),
    ],
)
def test_a_user_controller_that_fails_on_the_reference_is_a_problem_at_its_time(factory, what, own):
    """Each fails at the first tick after 0.0495 s: tick 50 of 1 ms, t = 0.050 s. The check
    says so (what it raised: the compiled step's exception found from Python), and reports no
    clamped commands in its place."""
    report = own_check(own, factory, frequencies=False)
    (failed,) = [f for f in report.findings if f.kind == "controller-failed"]
    assert failed.problem and failed.time == pytest.approx(0.050, abs=1e-12)
    assert failed.message.startswith(
        f"the python:{own}:{factory} controller failed at t = 0.050 s, replayed on the reference"
    )
    assert what in failed.message
    assert "infeasible-controller" not in kinds(report)
    done = invoke("check", "paper-case2", "--controller", f"{own}:{factory}", "--duration", "0.3")
    assert done.exit_code == 1 and "Traceback" not in done.stderr + done.stdout
    assert "problem:" in done.stderr and "controller failed at t = 0.050 s" in done.stderr


def test_only_a_compensating_controller_is_told_its_model_of_the_cables_does_not_fit(own):
    """A user's controller that reports every tick infeasible, its forces within the limits:
    clamped, but it has no model of the cables to blame (the compensated one is told so:
    ``test_the_check_judges_the_scenarios_own_controller``)."""
    report = own_check(own, "python_infeasible", frequencies=False)
    (clamped,) = [f for f in report.findings if f.kind == "infeasible-controller"]
    assert clamped.problem and clamped.time == 0.0
    assert "model of the cables" not in clamped.message
    assert "controller's own commands leave them where the motion need not" in clamped.message


def test_a_users_controller_is_held_against_the_scenarios_natural_frequency_if_it_follows_it(
    own,
):
    """Case 1's lowest modes, the EE's and the cables' (as for its PID:
    ``test_modes_near_the_bandwidth_are_reported``), are within 3 × 1.59 Hz of the scenario's
    ωn = 10 rad/s, which a user's controller may ignore: the finding says whose it is."""
    report = own_check(own, "python", case="paper-case1")
    messages = [f.message for f in report.findings if f.kind == "resonance"]
    assert len(messages) == 2
    for message in messages:
        assert (
            "within 3× the scenario's controller.natural_frequency, 1.59 Hz (ωn = 10 rad/s), "
            f"if the python:{own}:python controller follows it: the loop" in message
        )
        assert "the bandwidth of" not in message


@pytest.mark.parametrize("case", ["paper-case1", "paper-case2"])
def test_the_needs_are_the_same_from_the_model_based_python_face_and_its_compiled_step(case):
    """A first check inverts the plant's model by the model-based controller's Python face
    (``PYTHON_FACE_TICKS``); a later one by its compiled step: the same commands to 1e-8 N
    (measured ≤ 1e-8 N on the gallery's robots), the same ticks outside the limits, and the
    same with the limits widened."""
    from cdpr.preflight import needed_scenario, replayed_commands
    from cdpr.system import build

    scenario = cdpr.load(case).override({"simulation.duration": 1.0, "cables.f_max": 2000.0})
    system = build(needed_scenario(scenario), "massive")
    times = np.arange(system.recording.ticks + 1) * system.recording.sample_time
    for widen in (0.0, 1500.0):
        compiled, short = replayed_commands(system, times, widen=widen)
        python, short_python = replayed_commands(system, times, widen=widen, python=True)
        np.testing.assert_allclose(python, compiled, rtol=0, atol=1e-8)
        np.testing.assert_array_equal(short_python, short)


def test_a_first_check_of_a_scenario_that_stops_on_infeasible_ticks_reports_them(monkeypatch):
    """The Python face (a cache without the model-based step) inverts the plant clamping,
    as the compiled replay does, whatever the scenario's ``controller.infeasible``: the
    check reports the ticks outside the limits instead of stopping at the first."""
    from cdpr.kernels import cache

    scenario = cdpr.load("paper-case1").override(
        {"cables.f_max": 2000.0, "controller.infeasible": "error", "simulation.duration": 2.0}
    )
    compiled = check(scenario, frequencies=False)
    monkeypatch.setattr(cache, "has_entries", lambda dispatcher: False)
    first = check(scenario, frequencies=False)
    kinds = [f.kind for f in first.findings]
    assert "infeasible-massive" in kinds and kinds == [f.kind for f in compiled.findings]
    assert first.table == compiled.table


def test_a_spatial_robots_check_solves_its_sagging_cables_along_the_path():
    """CoGiRo's check over the first 4 s of its circle: with cables 10⁴ times lighter the
    sagging cables' margin at its 40
    poses is HiGHS's massless margin of the motion's wrench there, to the digits printed;
    with cables
    20 times heavier (1.28 kg/m) and f_max = 650 N the massless cables hold the motion
    (margin 158.6 N) but the winches would carry the cables' weight beyond f_max: a problem
    naming the limits and the first time; 150 times heavier they have no statics at all."""
    from references import lp_margin

    from cdpr.preflight import SAGGING_POSES, needed_wrench
    from cdpr.system import build

    scenario = cdpr.load("cogiro").override({"simulation.duration": 4.0})  # of its circle
    light = scenario.override({"cables.rhoA": scenario.cables.rhoA * 1e-4})
    report = check(light, frequencies=False)
    row = next(r for r in report.table if r[0] == "smallest tension margin, sagging cables [N]")
    system = build(light, "massless")
    times = np.arange(system.recording.ticks + 1) * system.recording.sample_time
    reference = system.trajectory.sample(times)
    wrench = needed_wrench(system.robot, reference, light.simulation.gravity)
    picks = np.unique(np.linspace(0, len(times) - 1, SAGGING_POSES).round().astype(int))
    expected = min(
        lp_margin(system.robot.structure_matrix(reference[k, 0]), wrench[k], 100.0, 5000.0)
        for k in picks
    )
    assert row[1] == f"{expected:.4g}"  # as printed (158.9 N): to 0.05 N
    assert not [f for f in report.findings if "sagging" in f.kind]
    heavy = scenario.override({"cables.rhoA": scenario.cables.rhoA * 20, "cables.f_max": 650.0})
    report = check(heavy, frequencies=False)
    (found,) = [f for f in report.findings if f.kind == "infeasible-sagging"]
    assert found.problem and found.value < 0 and "outside [100, 650] N from t = " in found.message
    assert not [f for f in report.findings if f.kind == "infeasible-massless"]
    # 150 times heavier (9.6 kg/m): no settled statics at any pose, a problem and no figure
    heavier = scenario.override({"cables.rhoA": scenario.cables.rhoA * 150})
    report = check(heavier, frequencies=False)
    (found,) = [f for f in report.findings if f.kind == "no-sagging-statics"]
    assert found.problem and f"at {SAGGING_POSES} of {SAGGING_POSES} poses" in found.message
    assert ("smallest tension margin, sagging cables [N]", "no statics", "") in report.table
