"""The pre-flight check (cdpr check) and failures explained: the robot of issue 13, whose path
crosses a pose where its three cable lines meet, and the paper's cases."""

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq
from typer.testing import CliRunner

import cdpr
from cdpr.cli import app
from cdpr.preflight import check

SINGULAR = Path(__file__).parent / "data" / "three-cables-singular.toml"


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


@pytest.mark.parametrize(
    "case, wn, measured",
    [
        ("paper-case1", 10.0, 22.1e-3),
        ("paper-case1", 3.0, 247.7e-3),
        ("paper-case2", 10.0, 4.59e-3),
    ],
)
def test_the_pid_error_estimate_is_of_the_order_of_the_run(case, wn, measured):
    """|ΔF| / (M ωn²), with ΔF the force the cables' mass adds, against the PID's measured
    maximum error on the massive plant (docs/control.md): within a factor 1.5 (measured
    1.21, 1.20 and 0.87)."""
    scenario = cdpr.load(case).override({"controller.natural_frequency": wn})
    report = check(scenario, frequencies=False)
    (advice,) = [f for f in report.findings if f.kind == "controller"]
    assert 1 / 1.5 < advice.value / measured < 1.5
    compensated = check(scenario.override({"controller.kind": "compensated"}), False)
    assert "controller" not in kinds(compensated)  # no advice to a compensating controller


def test_the_compiled_replay_is_the_controllers_python_command():
    """The pre-flight's compiled replay of the compensated controller on the reference against
    its Python ``command`` tick by tick (the reference implementation): equal to 1e-9 N."""
    from cdpr.engine.reference import References
    from cdpr.preflight import compensated_tensions

    scenario = cdpr.load("paper-case2").override({"controller.kind": "compensated"})
    system = cdpr.build(scenario, "massive")
    times = np.arange(301) * 1e-3
    forces, infeasible = compensated_tensions(system, times)
    controller = system.controller
    controller.reset()
    rows = References(system.trajectory, 1e-3, controller.reference_offsets, 300)
    expected = []
    for k, t in enumerate(times):
        row = rows.row(k)
        expected.append(controller.command(t, row[0, 0], row[0, 1], row).forces)
    np.testing.assert_allclose(forces, expected, rtol=0, atol=1e-9)
    assert not infeasible.any()


def test_cables_too_soft_for_their_tensions_are_a_problem_not_a_traceback():
    """EA = 1000 N with f_max = 4000 N: 400 % strain, past the 5 % overstretch limit; the
    massive plant cannot even be linearised there (tension ≥ EA), which the check survives."""
    report = check(cdpr.load("paper-case1").override({"cables.EA": 1000.0}))
    (soft,) = [f for f in report.findings if f.kind == "stiffness"]
    assert soft.problem and soft.value == pytest.approx(4.0, rel=1e-12)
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
        assert "the controller's bandwidth 1.59 Hz (ωn = 10 rad/s)" in message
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
