"""The examples a user copies: they run, and what they claim holds."""

import functools
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_same_run

import cdpr

EXAMPLES = Path(__file__).parents[1] / "examples"


@functools.cache
def example(name: str):
    """The example module, loaded once (its classes are defined once per process)."""
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def six_cables() -> cdpr.Scenario:
    """A robot other than the paper's: six cables on a 20 × 10 m frame, a 1 m circle."""
    angles = np.linspace(0, 2 * np.pi, 6, endpoint=False) + np.pi / 6
    directions = np.column_stack([np.cos(angles), np.sin(angles)])
    reach = np.minimum(10 / np.abs(directions[:, 0]), 5 / np.abs(directions[:, 1]))
    return cdpr.load("paper-case1").override(
        {
            "robot.anchors": (np.array([10.0, 5.0]) + reach[:, None] * directions).tolist(),
            "robot.attachments": (0.25 * directions).tolist(),
            "trajectory.center": [10.0, 5.0],
            "trajectory.radius": 1.0,
            "simulation.duration": 0.8,
        }
    )


@pytest.mark.parametrize("scenario", ["paper-case2", "six-cables"])
def test_the_users_pd_controller_runs_compiled_and_in_python_alike(scenario):
    pd = example("pd_gravity")
    s = (
        six_cables()
        if scenario == "six-cables"
        else cdpr.load(scenario).override({"simulation.duration": 0.8})
    )
    controller = pd.pd_controller(s, kp=100.0, kd=20.0)
    fast = cdpr.simulate(s, "massive", controller=controller)
    slow = cdpr.simulate(s, "massive", controller=controller, engine="python")
    assert fast.metadata["engine"] == "compiled" and slow.metadata["engine"] == "python"
    assert fast.metadata["controller"] == "pd-gravity"
    assert_same_run(fast, slow, 1e-12)
    # written from scratch, it is the built-in PID with Ki = 0 (an independent implementation)
    pid = s.override(
        {"controller.kp": [100.0] * 3, "controller.kd": [20.0] * 3, "controller.ki": [0.0] * 3}
    )
    assert_same_run(fast, cdpr.simulate(pid, "massive"), 1e-12)


def test_checked_mode_changes_no_number_of_the_users_pd_controller():
    """Checked mode (the default: bounds checks in the step, read-only inputs, the forces
    checked every tick) against checked=False, in both engines: measured identical; the
    bound is the agreement of freshly compiled and cached kernels (docs/reliability.md)."""
    pd = example("pd_gravity")
    s = cdpr.load("paper-case2").override({"simulation.duration": 0.5})
    checked = pd.pd_controller(s, kp=100.0, kd=20.0)
    unchecked = cdpr.CompiledController(
        checked.step, checked.params, name=checked.name, checked=False
    )
    assert checked.checked and not unchecked.checked
    for engine in ("compiled", "python"):
        a = cdpr.simulate(s, "massive", controller=checked, engine=engine)
        b = cdpr.simulate(s, "massive", controller=unchecked, engine=engine)
        assert a.status == b.status == "ok"
        assert_same_run(a, b, 1e-12)


def loop_cache_entries_for(type_name: str) -> int:
    """How many compiled loops in numba's on-disk cache have a type named ``type_name`` in
    their signature (read from the cache's index: other tests running beside this one may add
    loops of their own)."""
    from cdpr.kernels.loop import run

    index = run._cache._cache_file._load_index()  # numba's private API: a test's probe only
    return sum(f"{type_name}(" in str(key[0]) for key in index)


@pytest.mark.slow
def test_the_pd_example_script_runs_and_adds_nothing_to_the_cache():
    """The script's classes live in ``__main__``: numba's cache could not find a loop
    compiled for them again, and each run of the script used to add one (about 1 MB)."""
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / "pd_gravity.py")], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert "largest pose difference" in done.stdout
    assert loop_cache_entries_for("PDParams") == 0
    assert loop_cache_entries_for("PlanarPIDParams") >= 1  # the probe reads what the cache holds


def test_a_loop_for_a_scripts_classes_calls_every_step_through_pointers():
    from cdpr.engine import compiled
    from cdpr.kernels import loop
    from cdpr.kernels.protocol import is_direct

    s = cdpr.load("paper-case1").override({"simulation.duration": 0.01})
    scripted = cdpr.build(s, "massive", example("pd_gravity").pd_controller(s, 100.0, 20.0))
    builtin = cdpr.build(s, "massive")
    for system in (scripted, builtin):
        system.plant.initial_state(system.start)
    prepared = compiled.prepare(scripted)
    assert prepared.loop is loop.run_uncached
    assert not any(map(is_direct, prepared.steps))
    prepared = compiled.prepare(builtin)
    # the built-in PID is inlined; the massive plant's steps are called through pointers
    assert prepared.loop is loop.run and is_direct(prepared.steps.controller)
    assert not any(map(is_direct, prepared.steps[1:]))


def test_only_cdprs_own_classes_go_into_the_loop_cache():
    from collections import namedtuple

    import helpers

    from cdpr.engine.compiled import cacheable
    from cdpr.kernels.pid import PlanarPIDParams

    pid = cdpr.build(cdpr.load("paper-case1"), "massless").controller.compiled().params
    assert isinstance(pid, PlanarPIDParams) and cacheable(pid, (1.0, np.zeros(2)))
    local = namedtuple("Local", "a b")(1.0, np.zeros(2))  # defined here: pickled by value
    assert not cacheable(local)
    assert not cacheable(example("pd_gravity").PDParams(*range(12)))  # loaded from a path
    importable = helpers.Importable(1.0)  # pickled by reference: breaks who cannot import it
    assert not cacheable(importable)
    assert not cacheable((pid, (local,)))  # found inside a tuple


def test_the_waypoint_example_is_a_valid_scenario():
    s = cdpr.load(EXAMPLES / "waypoints.toml")
    assert s.trajectory.path == "waypoints" and s.trajectory.closed
    result = cdpr.simulate(s.override({"simulation.duration": 0.5}), "massless")
    assert result.max_tracking_error < 0.005


def test_a_cdpr_controller_drives_a_plant_written_outside_cdpr():
    """examples/external_plant.py: force-controlled winches of an independent NumPy plant,
    driven through the step-wise face, reproduce cdpr's own massless run to 1e-9 m (case 1 at
    ωn = 10: 1.324 mm); lengths held over the tick instead cost the PID 83 mm, far more."""
    errors = example("external_plant").main()
    force = errors["pid, force-controlled winches"]
    assert abs(force - errors["pid, cdpr's massless plant"]) <= 1e-9
    assert errors["pid, length-controlled winches"] > 20 * force
