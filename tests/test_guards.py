"""Physics guards during a run, reproducibility from a result file, exit statuses."""

import warnings

import numpy as np
import pytest

import cdpr


def test_guards_report_time_and_cable():
    s = cdpr.load("paper-case1").override(
        {"controller.natural_frequency": 3.0, "massive.strain_limit": 0.02}
    )
    r = cdpr.simulate(s, "massive")
    kinds = {e["kind"] for e in r.events}
    assert {"infeasible", "overstretch"} <= kinds
    infeasible = next(e for e in r.events if e["kind"] == "infeasible")
    first = r.t[np.argmax(~r.feasible)]
    assert infeasible["time"] == first and infeasible["count"] == r.infeasible_ticks
    for e in (e for e in r.events if e["kind"] == "overstretch"):
        strain = r.tensions_max[:, e["cable"] - 1] / s.cables.EA
        assert e["time"] == r.t[np.argmax(strain > 0.02)]
        assert e["value"] == pytest.approx(strain.max())
    assert r.summary()["overstretched_cables"] == sum(e["kind"] == "overstretch" for e in r.events)


def test_slack_is_reported_per_cable():
    # light pretension and a fast, weakly controlled motion let cables go slack
    s = cdpr.load("paper-case1").override(
        {
            "cables.f_min": 0.0,
            "cables.f_max": 4000.0,
            "controller.natural_frequency": 2.0,
            "simulation.duration": 2.5,
        }
    )
    r = cdpr.simulate(s, "massive")
    slack = [e for e in r.events if e["kind"] == "slack"]
    assert slack, "expected slack with zero lower tension limit"
    # from the signal: a cable is slack where its smallest tension reaches zero (a cable
    # carries no compression), an event is each onset of that
    carries_none = r.tensions_min <= 0.0
    onsets = carries_none[0].astype(int) + (carries_none[1:] & ~carries_none[:-1]).sum(axis=0)
    assert sorted(e["cable"] for e in slack) == [c + 1 for c in np.flatnonzero(onsets)]
    for e in slack:
        column = carries_none[:, e["cable"] - 1]
        assert e["time"] == r.t[np.argmax(column)] and e["count"] == onsets[e["cable"] - 1]
    assert r.slack_events == onsets.sum()


def test_forced_unstable_step_warns_and_the_run_stops_with_a_clear_error():
    s = cdpr.load("paper-case2").override({"massive.modes": 16, "simulation.substeps": 1})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(cdpr.SimulationError) as info:
            cdpr.simulate(s, "massive")
    assert any("stability limit" in str(w.message) for w in caught)
    message = str(info.value)
    assert "t = " in message and "cable" in message
    kinds = [e["kind"] for e in info.value.result.events]
    assert kinds[0] == "unstable-step" and kinds[-1] == "failure"


def test_small_plant_step_is_reported():
    s = cdpr.load("paper-case1").override(
        {"simulation.min_step": 2e-3, "simulation.duration": 0.01}
    )
    with pytest.warns(RuntimeWarning, match="below simulation.min_step"):
        r = cdpr.simulate(s, "massive")
    assert r.events[0]["kind"] == "small-step"


def test_result_file_reruns_to_identical_numbers(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from cdpr.cli import app

    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    first = runner.invoke(
        app,
        [
            "run",
            "paper-case2",
            "--plant",
            "massive",
            "--duration",
            "0.3",
            "--set",
            "controller.natural_frequency=4",
            "--no-figures",
            "--out",
            "a",
        ],
    )
    assert first.exit_code == 0, first.stderr
    again = runner.invoke(app, ["run", "--from", "a/massive.nc", "--no-figures", "--out", "b"])
    assert again.exit_code == 0, again.stderr
    a = cdpr.Result.load(tmp_path / "a" / "massive.nc")
    b = cdpr.Result.load(tmp_path / "b" / "massive.nc")
    for name in ("t", "pose", "tensions_commanded", "tensions_end", "tensions_max", "shapes"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.metadata["scenario"] == b.metadata["scenario"]
    assert a.metadata["versions"]["cdpr"] == cdpr.__version__
    bad = runner.invoke(app, ["run", "--from", "a/massive.nc", "--plant", "massless"])
    assert bad.exit_code == 2 and "--from reruns" in bad.stderr
    missing = runner.invoke(app, ["run", "--from", "nothing.nc"])
    assert missing.exit_code == 2 and "no such result file" in missing.stderr


def test_a_result_made_before_the_controllers_followed_the_length_law_reruns_as_it_ran():
    """A compensating controller on an exact-law plant inverted the paper's law until this
    version; a stored run without the law it inverted is pinned to that and says so, one made
    now reruns as it is."""
    import dataclasses

    scenario = cdpr.load("paper-case1").override(
        {
            "controller.kind": "compensated",
            "massive.length_law": "exact",
            "simulation.duration": 0.05,
        }
    )
    result = cdpr.simulate(scenario, "massive")
    assert result.metadata["controller_length_law"] == "exact"
    now, plant, notes = result.stored_run("new.nc")
    assert now == scenario and plant == "massive" and notes == []
    old = dataclasses.replace(result, metadata=dict(result.metadata))
    del old.metadata["controller_length_law"]
    pinned, _, notes = old.stored_run("old.nc")
    assert pinned.controller.model.length_law == "paper"
    assert len(notes) == 1 and "always inverted the paper's length law" in notes[0]


class FailedStep(Exception):
    """A plant's failure as ``explain`` reads it: (|ω h|, the scheme's limit) or None."""

    def __init__(self, stability=None):
        super().__init__("failed")
        self.stability = stability


def explained(error: np.ndarray, stability=None) -> str:
    """The diagnosis of case 1's robot failing at the last of 1 ms ticks, the EE held at its
    regular start pose with this position error [m] along y."""
    from helpers import made_result

    from cdpr.diagnosis import explain
    from cdpr.system import build

    t = np.arange(len(error)) * 1e-3
    reference = np.tile([22.5, 5.0, 0.0], (len(t), 1))
    pose = reference - np.column_stack([error, 0 * t, 0 * t])
    system = build(cdpr.load("paper-case1"), "massless")
    return explain(system, made_result(t, pose, reference), float(t[-1]), FailedStep(stability))


def test_a_failure_is_told_a_slow_loss_of_control_a_sudden_event_or_the_steps_fault():
    """An error growing as 0.1 mm · 1000^(t / 0.5 s) grew tenfold over the last 0.5/3 s (its
    tenfold time): a loss of control; an error that jumps from 1 to 100 mm within
    the last 5 ms: a sudden event; a step beyond its scheme's limit is blamed first, and
    one within it is said to be within it."""
    t = np.arange(501) * 1e-3
    growing = 1e-4 * 1000.0 ** (t / 0.5)
    slow = explained(growing)
    # the last tick at most a tenth of the end's: t = 0.333 s, 0.1 mm · 1000^0.666 = 9.95 mm
    assert "grew from 9.95 mm at t = 0.333 s to 100 mm at the failure" in slow
    assert "the closed loop lost control: the error grew over 0.167 s" in slow
    jump = np.where(t < 0.4955, 1e-3, 0.1)
    sudden = explained(jump)
    assert "a sudden event" in sudden and "lost control" not in sudden
    within = explained(growing, stability=(1.0, 2.83))
    assert (
        "within its stability limit (|ω h| = 1.00 ≤ 2.83), so the closed loop lost control"
        in within
    )
    beyond = explained(jump, stability=(3.1, 2.83))
    assert (
        "the plant step is at fault: |ω h| = 3.10 is beyond its scheme's stability limit 2.83"
        in beyond
    )
