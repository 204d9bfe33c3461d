"""The compiled closed loop against the Python reference loop."""

import pytest
from helpers import assert_same_run

import cdpr

LOOPS = {"tol": 1e-12, "pose_tol": 1e-13}
"""The compiled loop against the Python loop: every recorded array to 1e-12 (tensions to
4e-9 N), poses to 1e-13 m (measured at most 1.2e-13 (a velocity) and 3.6e-15 m)."""


@pytest.mark.parametrize("case", ["paper-case1", "paper-case2"])
@pytest.mark.parametrize("plant", ["massless", "massive"])
def test_compiled_loop_equals_python_loop(case, plant):
    s = cdpr.load(case).override({"simulation.duration": 1.0})
    python = cdpr.simulate(s, plant, engine="python")
    fast = cdpr.simulate(s, plant, engine="compiled")
    assert fast.metadata["engine"] == "compiled" and python.metadata["engine"] == "python"
    assert_same_run(python, fast, **LOOPS)


@pytest.mark.parametrize(
    "changes",
    [
        {"massive.end_force": "paper", "massive.length_law": "exact", "cables.damping": 0.3},
        {"simulation.record_every": 7, "simulation.shape_every": 13, "simulation.shape_points": 5},
        {"controller.natural_frequency": 3.0, "massive.tension_only": False},
        {
            "trajectory.path": "line",
            "trajectory.center": None,
            "trajectory.radius": None,
            "trajectory.start": [18.0, 4.0],
            "trajectory.end": [23.0, 6.0],
            "controller.kp": [50.0, 60.0, 70.0],
            "controller.kd": [10.0, 12.0, 14.0],
            "controller.ki": [5.0, 6.0, 7.0],
            "controller.feedforward": False,
        },
    ],
)
def test_compiled_loop_equals_python_loop_for_options(changes):
    s = cdpr.load("paper-case1").override({"simulation.duration": 0.6} | changes)
    assert_same_run(
        cdpr.simulate(s, "massive", engine="python"),
        cdpr.simulate(s, "massive", engine="compiled"),
        **LOOPS,
    )


@pytest.mark.filterwarnings("ignore:.*stability limit:RuntimeWarning")
def test_failures_have_the_same_message_and_partial_result():
    infeasible = cdpr.load("paper-case1").override(
        {"controller.infeasible": "error", "controller.natural_frequency": 3.0}
    )
    diverging = cdpr.load("paper-case2").override({"massive.modes": 16, "simulation.substeps": 1})
    for scenario, plant in ((infeasible, "massive"), (diverging, "massive")):
        errors = {}
        for engine in ("python", "compiled"):
            with pytest.raises(cdpr.SimulationError) as info:
                cdpr.simulate(scenario, plant, engine=engine)
            errors[engine] = info.value
        assert str(errors["python"]) == str(errors["compiled"])
        # these runs saturate tensions at their limits, where ICF's clamping decisions are
        # discontinuous: round-off differences (NumPy's solve vs the compiled 3×3 adjugate)
        # grow to ~3e-5 N by the failure (measured 3.3e-5 N, poses 3.9e-15 m), so the partial
        # results agree to 1e-7 here (4e-4 N), the poses to 1e-13 m
        assert_same_run(errors["python"].result, errors["compiled"].result, 1e-7, 1e-13)


def test_a_user_controller_that_raises_ends_the_run_as_failed_with_the_partial_result():
    """Its exception, at the tick it raised (t = 0.050 s: the 51st tick of 1 ms), is the
    run's failure, as a checked compiled step's is: a SimulationError naming the controller,
    what it raised and when, with the ticks before it kept."""
    s = cdpr.load("paper-case2").override({"simulation.duration": 0.2})

    class Breaks:
        def __init__(self):
            self.pid = cdpr.make_controller(s)

        def command(self, t, pose, velocity, reference):
            if t >= 0.0495:
                raise RuntimeError("lost the encoder")
            return self.pid.command(t, pose, velocity, reference)

    with pytest.raises(cdpr.SimulationError) as info:
        cdpr.simulate(s, "massless", controller=Breaks())
    assert "controller Breaks: its step raised RuntimeError at t = 0.0500 s: lost the encoder" in (
        str(info.value)
    )
    partial = info.value.result
    assert partial.status == "failed" and len(partial.t) == 50 and partial.t[-1] == 0.049


def test_compiled_engine_refuses_what_it_cannot_run():
    s = cdpr.load("paper-case1").override({"simulation.duration": 0.1})
    with pytest.raises(ValueError, match="engine = 'compiled'"):
        cdpr.simulate(s, "massive", engine="compiled", open_loop="lengths")
    with pytest.raises(ValueError, match="engine = 'turbo'"):
        cdpr.simulate(s, "massless", engine="turbo")
    # open-loop runs fall back to the Python loop under "auto"
    r = cdpr.simulate(s, "massive", open_loop="lengths")
    assert r.metadata["engine"] == "python"


def test_progress_is_reported_in_chunks():
    from cdpr.engine.reference import CHUNK

    calls = []
    ticks = int(3.5 * CHUNK)
    s = cdpr.load("paper-case1").override({"simulation.duration": ticks * 1e-3})
    cdpr.simulate(s, "massless", progress=lambda done, total: calls.append((done, total)))
    assert calls[-1] == (ticks, ticks) and len(calls) == 4
    assert all(b[0] >= a[0] for a, b in zip(calls, calls[1:], strict=False))


def test_a_user_controller_runs_on_the_python_loop():
    """A controller written by a user (here: the built-in PID wrapped, with a logger) runs on
    the Python loop and, doing the same thing, gives the compiled loop's numbers."""
    s = cdpr.load("paper-case1").override({"simulation.duration": 0.5})

    class Logged:
        def __init__(self):
            self.pid = cdpr.CartesianPID(
                s.make_robot(),
                s.make_trajectory(),
                s.controller_settings(),
                s.cables.f_min,
                s.cables.f_max,
            )
            self.calls = 0

        def command(self, t, pose, velocity, reference):
            self.calls += 1
            return self.pid.command(t, pose, velocity, reference)

    mine = Logged()
    user = cdpr.simulate(s, "massive", controller=mine)
    assert user.metadata["engine"] == "python" and user.metadata["controller"] == "Logged"
    assert mine.calls == len(user.t)
    assert_same_run(user, cdpr.simulate(s, "massive", engine="compiled"), **LOOPS)
    with pytest.raises(ValueError, match="command"):
        cdpr.simulate(s, "massless", controller=object())

    class OldProtocol:
        def command(self, t, pose, velocity):
            raise AssertionError("never called")

    with pytest.raises(ValueError, match=r"command must accept \(t, pose, velocity, reference\)"):
        cdpr.simulate(s, "massless", controller=OldProtocol())
