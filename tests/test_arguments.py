"""Findings of the second attack campaign (issue 23) on arguments and errors, each kept fixed
by a test: exceptions that round-trip through pickle, an override with a key that is not
text."""

import dataclasses
import importlib
import inspect
import pickle
import pkgutil

import numpy as np
import pytest

import cdpr


def _exception_classes() -> list[type[BaseException]]:
    """Every exception class that cdpr's modules define (``__main__`` runs the command)."""
    found = {}
    for module in pkgutil.walk_packages(cdpr.__path__, "cdpr."):
        if module.name.endswith("__main__"):
            continue
        for value in vars(importlib.import_module(module.name)).values():
            if (
                inspect.isclass(value)
                and issubclass(value, BaseException)
                and value.__module__.startswith("cdpr")
            ):
                found[f"{value.__module__}.{value.__qualname__}"] = value
    return [found[name] for name in sorted(found)]


EXCEPTIONS = _exception_classes()


def _partial_result():
    scenario = cdpr.load("paper-case2").override({"simulation.duration": 0.005})
    return cdpr.simulate(scenario, "massless")


SAMPLES = {"field": "robot.mass", "value": -1.0, "allowed": "must be > 0", "message": "it broke"}
"""Arguments by parameter name for exceptions whose __init__ takes more than a message
(``result``: a real partial result); any other parameter gets a string."""


def _example(cls):
    init = cls.__init__
    if init is BaseException.__init__ or init is Exception.__init__:
        return cls("a message naming the field = 1: and what is allowed")
    parameters = [
        p
        for p in list(inspect.signature(init).parameters.values())[1:]
        if p.default is inspect.Parameter.empty and p.kind is p.POSITIONAL_OR_KEYWORD
    ]
    arguments = [
        _partial_result() if p.name == "result" else SAMPLES.get(p.name, f"<{p.name}>")
        for p in parameters
    ]
    return cls(*arguments)


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        return type(a) is type(b) and all(
            _same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a)
        )
    return a == b


def test_the_exception_classes_are_found():
    names = {cls.__name__ for cls in EXCEPTIONS}
    assert {"ScenarioError", "SimulationError", "SweepError", "ResultFileError"} <= names
    assert len(EXCEPTIONS) >= 10


@pytest.mark.parametrize("cls", EXCEPTIONS, ids=lambda cls: cls.__name__)
def test_every_exception_survives_pickle_with_its_message_and_attributes(cls):
    """Finding 5: ScenarioError and SimulationError could not be unpickled (their __init__
    takes more than their args hold): raised in a worker process, the error was lost."""
    error = _example(cls)
    again = pickle.loads(pickle.dumps(error))
    assert type(again) is cls
    assert str(again) == str(error) and again.args == error.args
    assert vars(again).keys() == vars(error).keys()
    for name, value in vars(error).items():
        assert _same(value, getattr(again, name)), name


def test_a_scenario_error_without_a_value_keeps_its_message_through_pickle():
    from cdpr.sections import MISSING

    error = cdpr.ScenarioError("trajectory.points", MISSING, "give at least two points")
    again = pickle.loads(pickle.dumps(error))
    assert again.value is MISSING and str(again) == "trajectory.points: give at least two points"


def test_a_scenario_error_from_validation_survives_pickle():
    with pytest.raises(cdpr.ScenarioError) as caught:
        cdpr.load("paper-case2").override({"robot.mass": -1.0})
    again = pickle.loads(pickle.dumps(caught.value))
    assert str(again) == str(caught.value) and again.field == caught.value.field


@pytest.mark.parametrize("changes", [{1: 2}, {None: 1}, {("robot", "mass"): 1}, [("a", 1)]])
def test_an_override_with_a_key_that_is_not_text_is_a_one_line_scenario_error(changes):
    """Finding 8 (one of): scenario.override({1: 2}) raised a bare AttributeError."""
    with pytest.raises(cdpr.ScenarioError) as caught:
        cdpr.load("paper-case2").override(changes)
    message = str(caught.value)
    assert "\n" not in message and ("keys are text" in message or "give a dict" in message)
    if isinstance(changes, dict):
        assert repr(next(iter(changes))) in message


def _many_cable_wrenches(count: int, cables: int = 64, seed: int = 3):
    """Structure matrices of a robot with ``cables`` cables at ``count`` poses (unit cable
    directions u and moments r × u, attachments within 0.1 m) and the EE's weight."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0, 2 * np.pi, (count, cables))
    u = np.stack([np.cos(angle), np.sin(angle)], axis=1)  # (count, 2, n)
    r = rng.uniform(-0.1, 0.1, (count, 2, cables))
    moment = r[:, 0] * u[:, 1] - r[:, 1] * u[:, 0]
    return np.concatenate([u, moment[:, None]], axis=1), np.array([0.0, 196.2, 0.0])


def test_the_tension_margin_of_64_cables_keeps_its_temporaries_bounded():
    """Finding 4: cdpr check on a 64-cable robot built 9.4 GiB of temporaries in the tension
    margin (2 081 facet normals × 64 cables per tick, every tick at once); the wrenches are now
    taken in blocks of at most BLOCK_BYTES (100 wrenches: 316 MiB before, 3.6 MB each)."""
    import tracemalloc

    from cdpr.workspace.feasibility import BLOCK_BYTES, tension_margin

    W, w = _many_cable_wrenches(100)
    tracemalloc.start()
    try:
        margin = tension_margin(W, w, 50.0, 4000.0)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert margin.margin.shape == (100,) and margin.tensions.shape == (100, 64)
    assert peak <= BLOCK_BYTES + 8 * 2**20, peak


def test_the_margin_in_blocks_equals_the_margin_at_once(monkeypatch):
    """Blocks change no result: the paper cases' grid and a 64-cable robot, bit for bit."""
    from cdpr.workspace import feasibility
    from cdpr.workspace.grid import make_grid

    cases = []
    for name in ("paper-case1", "paper-case2"):
        scenario = cdpr.load(name)
        robot = scenario.make_robot()
        poses = make_grid(robot, None, [0.0, 0.2]).poses()[::7]
        span = np.ptp(robot.anchors, axis=0).max()
        poses = poses[robot.chord_lengths_along(poses).min(axis=1) >= 0.01 * span]
        W = np.array([robot.structure_matrix(p) for p in poses])
        wrench = [0.0, robot.mass * scenario.simulation.gravity, 0.0]
        cases.append((W, wrench, scenario.cables.f_min, scenario.cables.f_max))
    cases.append((*_many_cable_wrenches(30), 50.0, 4000.0))
    at_once = [feasibility.tension_margin(*case) for case in cases]
    monkeypatch.setattr(feasibility, "BLOCK_BYTES", 8 * 2**10)  # a few wrenches a block
    assert feasibility.block_size(4) < 10 and feasibility.block_size(64) == 1
    for case, whole in zip(cases, at_once, strict=True):
        blocked = feasibility.tension_margin(*case)
        for name in ("margin", "tensions", "singular"):
            assert np.array_equal(getattr(blocked, name), getattr(whole, name), equal_nan=True)
