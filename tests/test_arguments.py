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
from helpers import invoke

import cdpr


def _exception_classes() -> list[type[BaseException]]:
    """Every exception class that cdpr's modules define (``__main__`` runs the command; the
    former ``kernels.geometry`` only warns that it moved)."""
    found = {}
    for module in pkgutil.walk_packages(cdpr.__path__, "cdpr."):
        if module.name.endswith("__main__") or module.name == "cdpr.kernels.geometry":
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


# -- workspace sizes, --step, --region, --workers -------------------------------------------------
def _one_line_error(done, *fragments):
    assert done.exit_code == 2, done.output
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    assert "Traceback" not in done.output and "Usage:" not in done.output
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


MAP = ["workspace", "paper-case1", "--no-frequencies"]


@pytest.mark.parametrize(
    "args, fragments",
    [
        (["--step", "1e-9"], ["--step = 1e-09", "more than the 1 000 000", "smallest step"]),
        (["--step", "1e-3"], ["--step = 0.001", "375 299 001 poses", "0.02 m"]),
        (["--step", "1e300"], ["--step = 1e+300", "wider than the region", "≤ 9.5 m"]),
        (["--step", "inf"], ["--step = inf", "a finite number > 0"]),
        (["--step", "nan"], ["--step = nan", "a finite number > 0"]),
        (["--step", "-1"], ["--step = -1.0", "a finite number > 0"]),
        (["--step", "0"], ["--step = 0.0", "a finite number > 0"]),
        (["--step", "abc"], ["--step = 'abc'", "a finite number > 0"]),
        (["--region", ""], ["--region = ''", "give y0:y1,z0:z1"]),
        (["--region", "0.1:0.2,0.1:0.2"], ["--region = '0.1:0.2,0.1:0.2'", "step ≤ 0.1 m"]),
        (["--region", "100:200,100:200"], ["--region = '100:200,100:200'", "within the frame"]),
        (["--region", "-inf:1,0:1"], ["--region = '-inf:1,0:1'", "finite"]),
        (["--region", "1:2,1:1"], ["--region = '1:2,1:1'", "z0 < z1"]),
        (["--workers", "99999999999999999999"], ["--workers = 99999999999999999999", "from 1 to"]),
        (["--workers", "0"], ["--workers = 0", "a whole number from 1 to"]),
        (["--workers", "-1"], ["--workers = -1", "a whole number from 1 to"]),
        (["--workers", "abc"], ["--workers = 'abc'", "a whole number from 1 to"]),
        (["--orientation", "x"], ["--orientation = 'x'"]),
    ],
)
def test_map_arguments_that_cannot_work_are_one_line_errors_before_any_work(
    args, fragments, tmp_path
):
    """Findings 4 and 9: --step 1e-9 tried a 294 GiB array, 1e300 overflowed, inf failed in
    pcolormesh, a region holding no grid point raised IndexError, a huge --workers an
    OverflowError, --step 1e-3 started 375 million poses; --step abc, --workers -1 printed
    click's usage text. Each is now one line naming the option, the value and what is
    allowed, before the map is started (nothing written)."""
    done = invoke(*MAP, *args, "--out", str(tmp_path / "map"))
    _one_line_error(done, *fragments)
    assert not (tmp_path / "map").exists()


@pytest.mark.parametrize(
    "args, fragments",
    [
        (["run", "--duration", "abc"], ["--duration = 'abc'", "number"]),
        (["run", "--exaggeration", "x"], ["--exaggeration = 'x'"]),
        (["sweep", "paper-case2", "--vary", "robot.scale=1,2", "--workers", "-1", "--dry-run"],
         ["--workers = -1", "from 1 to"]),
        (["sweep", "paper-case2", "--vary", "robot.scale=1,2", "--workers", "1e3"],
         ["--workers = '1e3'", "from 1 to"]),
        (["reproduce", "--workers", "0"], ["--workers = 0", "from 1 to"]),
        (["workspace", "paper-case1", "--stpe", "1"], ["No such option: --stpe", "--step"]),
        (["workspace"], ["Missing argument 'SCENARIO'", "--help"]),
        (["sweep", "paper-case2"], ["Missing option '--vary'"]),
        (["nosuch"], ["No such command 'nosuch'"]),
        (["run", "--no-figures=3"], ["--no-figures"]),
    ],
)  # fmt: skip
def test_usage_errors_are_one_line_with_exit_2(args, fragments):
    """Finding 9: click's usage errors (a value that is not a number, an unknown option, a
    missing argument) printed its usage text and 'Error:' on three lines."""
    _one_line_error(invoke(*args), *fragments)


def test_help_is_still_help():
    done = invoke()
    assert "Usage:" in done.output and "workspace" in done.output
    done = invoke("workspace", "--help")
    assert done.exit_code == 0 and "--step" in done.stdout


@pytest.mark.parametrize("name", ["paper-case1", "paper-case2"])
def test_the_smallest_step_offered_fits_and_the_next_smaller_does_not(name):
    import re

    from cdpr.sections import FieldProblem
    from cdpr.workspace.grid import plan_grid

    robot = cdpr.load(name).make_robot()
    with pytest.raises(FieldProblem, match="smallest step that fits is") as caught:
        plan_grid(robot, 1e-3, [0.0, 0.1])
    assert caught.value.field == "step" and "× 2 orientations" in str(caught.value)
    offered = float(re.search(r"fits is ([0-9.e-]+) m", str(caught.value))[1])
    plan_grid(robot, offered, [0.0, 0.1])
    smaller = offered - 10 ** (np.floor(np.log10(offered)) - 1)  # one in its second digit
    with pytest.raises(FieldProblem, match="more than the 1 000 000"):
        plan_grid(robot, smaller, [0.0, 0.1])


def test_a_map_beyond_the_free_memory_is_refused_in_bytes(monkeypatch, tmp_path):
    """The bound in bytes: a map's estimate (POSE_BYTES a pose and MAP_BYTES) against 80 %
    of the free memory, here 1 GiB: room for 0.56 million poses."""
    from cdpr import memory

    monkeypatch.setattr(memory, "available_bytes", lambda: 2**30)
    done = invoke(*MAP, "--step", "0.02", "--out", str(tmp_path / "map"))
    _one_line_error(
        done, "--step = 0.02", "938 125 poses", "about 1.1 GiB", "1.0 GiB of memory this machine"
    )
    from cdpr.workspace.grid import plan_grid

    assert plan_grid(cdpr.load("paper-case1").make_robot(), 0.03, 0.0).poses == 417_489


@pytest.mark.slow
def test_the_map_estimate_bounds_what_a_large_map_holds(monkeypatch, tmp_path):
    """A map of 58 000 poses (each pose's evaluation replaced by constants: the evaluation
    works a batch at a time) assembled, written and drawn (PNG): its traced peak stays within
    the estimate (measured for 0.15 to 0.94 million poses, SVG figures too, in
    docs/reliability.md)."""
    import sys
    import tracemalloc

    from cdpr.workspace.grid import MODES_KEPT, plan_grid

    module = sys.modules["cdpr.workspace"]

    def constant(scenario, poses, statics_modes, frequencies):
        n = len(poses)
        ones, flags = np.linspace(1.0, 2.0, n), np.ones(n, dtype=bool)
        out = {k: ones.copy() for k in ("margin_massless", "condition", "margin_massive")}
        out |= {k: ones.copy() for k in ("massive_residual", "tension_ee_min")}
        out |= {k: ones.copy() for k in ("tension_winch_max", "ee_frequency", "cable_frequency")}
        out |= {k: np.tile(ones[:, None], MODES_KEPT) for k in ("frequencies", "ee_share")}
        return out | {"reachable": flags, "singular": ~flags, "massive_converged": flags}

    monkeypatch.setattr(module, "evaluate_poses", constant)
    scenario = cdpr.load("paper-case1")
    plan = plan_grid(scenario.make_robot(), 0.08, 0.0)
    tracemalloc.start()
    try:
        result = cdpr.workspace(scenario, step=0.08, workers=1)
        result.to_netcdf(tmp_path / "w.nc")
        result.plot(tmp_path, formats=("png",))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert result.dataset.margin_massless.size == plan.poses > 50_000
    assert peak <= plan.memory, (peak, plan.memory)


def _evaluate_slowly_or_fail(toml, poses, statics_modes, frequencies):
    """A worker's batch: the first fails at once, the others take 2 s each."""
    import time

    if poses[0, 0] < 0:
        raise cdpr.ScenarioError("robot.mass", -1.0, "must be > 0")
    time.sleep(2.0)
    return {"margin_massless": np.zeros(len(poses))}


@pytest.mark.slow
def test_an_error_in_a_map_worker_reaches_the_caller_as_itself_and_at_once(monkeypatch):
    """Finding 5: a worker's ScenarioError could not be unpickled (the pool broke, or Dask
    showed a TypeError), and the pool ran every other batch before the error was raised.
    Now the error itself arrives and the batches not started are dropped: 60 batches of 2 s
    on two workers would take a minute; the bound says that did not happen."""
    import sys
    import time

    module = sys.modules["cdpr.workspace"]
    monkeypatch.setattr(module, "_evaluate_toml", _evaluate_slowly_or_fail)
    batches = [np.full((4, 3), -1.0)] + [np.ones((4, 3))] * 59
    began = time.monotonic()
    with pytest.raises(cdpr.ScenarioError, match="robot.mass = -1.0: must be > 0"):
        module._on_workers(cdpr.load("paper-case2"), batches, 4, False, None, 2, None)
    assert time.monotonic() - began < 40


def _die(toml, poses, statics_modes, frequencies):
    import os

    os._exit(9)


@pytest.mark.slow
def test_a_map_worker_that_dies_is_a_one_line_error_with_exit_3(monkeypatch, tmp_path):
    import sys

    monkeypatch.setattr(sys.modules["cdpr.workspace"], "_evaluate_toml", _die)
    done = invoke(*MAP[:2], "--step", "0.5", "--workers", "2", "--out", str(tmp_path / "m"))
    assert done.exit_code == 3, done.output
    errors = [line for line in done.stderr.splitlines() if line.startswith("error:")]
    assert errors == [
        "error: a worker process of the map ended abruptly (killed, or out of memory?); try "
        "fewer --workers or a coarser --step"
    ]
    assert "Traceback" not in done.output


def test_a_map_outside_the_frame_is_refused_at_once():
    """Finding 5's reproduction: --region 100:200,100:200 on paper-case1 started 160 801
    poses far outside the frame (45 minutes on two cores, seen as a hang)."""
    done = invoke("workspace", "paper-case1", "--region", "100:200,100:200")
    _one_line_error(done, "must lie within the frame (y 0 … 40 m, z 0 … 10 m)")


# -- the pre-flight check's size --------------------------------------------------------------
def test_a_check_beyond_the_free_memory_is_refused_before_it_starts(monkeypatch, tmp_path):
    """A check replays at most ``plausibility.CHECK_TICKS`` ticks of 4 cables (its memory is
    then bounded too: 3 126 ticks of 64 cables take 9 MiB); with that bound lifted, a check of
    1 000 001 ticks is estimated and refused before it starts."""
    from cdpr import memory, plausibility

    monkeypatch.setattr(memory, "available_bytes", lambda: 2**30)
    long = ["--duration", "1000", "--set", "simulation.record_every=100000"]
    long += ["--set", "simulation.shape_every=100000"]
    scenario = cdpr.load("paper-case2").override(
        {
            "simulation.duration": 1000.0,
            "simulation.record_every": 100_000,
            "simulation.shape_every": 100_000,
        }
    )
    assert plausibility.check_stride(scenario) == 20  # ⌈1 000 000 / 50 000⌉
    monkeypatch.setattr(plausibility, "CHECK_TICKS", 10**7)
    done = invoke("check", "paper-case2", *long)
    _one_line_error(done, "simulation.duration = 1000.0", "1000001 ticks of 4 cables", "1.2 GiB")
    done = invoke("run", "paper-case2", *long, "--out", str(tmp_path / "run"))
    _one_line_error(done, "pre-flight check", "or give --no-check")


@pytest.mark.slow
def test_the_check_estimate_bounds_what_a_16_cable_check_holds():
    """The check's estimate (memory.check_estimate, less the fixed part that is not traced)
    against its traced peak for 16 cables (measured 0.6 kB a tick beyond the margin's
    blocks, 2.2 kB for 64)."""
    import tracemalloc

    from cdpr import memory
    from cdpr.preflight import check

    scenario = cdpr.load("paper-case2").override(
        {
            "robot.anchors": _perimeter(10.0, 2.5, 16, 0.0, 0.0),
            "robot.attachments": _perimeter(0.125, 0.125, 16, -0.0625, -0.0625),
            "simulation.duration": 1.0,
        }
    )
    tracemalloc.start()
    try:
        check(scenario, frequencies=False)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak <= memory.check_estimate(16, 1001) - memory.FIXED_BYTES, peak


def _perimeter(width, height, count, y0, z0):
    points = []
    for s in (np.arange(count) + 0.5) / count * 2 * (width + height):
        if s < width:
            points.append([y0 + s, z0])
        elif s < width + height:
            points.append([y0 + width, z0 + s - width])
        elif s < 2 * width + height:
            points.append([y0 + width - (s - width - height), z0 + height])
        else:
            points.append([y0, z0 + height - (s - 2 * width - height)])
    return [[float(y), float(z)] for y, z in points]


# -- SIGTERM ----------------------------------------------------------------------------------
def _started(command, tmp_path):
    import subprocess

    return subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path
    )


@pytest.mark.slow
def test_sigterm_stops_a_sweep_as_ctrl_c_does_with_exit_143(tmp_path):
    """Finding 9: SIGTERM during a sweep killed it (exit -15) without a word. Now it ends as
    Ctrl-C does: the running points finish, one line says so, every finished point is in the
    journal, the rerun resumes; the exit status is 143 (128 + SIGTERM, as a shell shows a
    process SIGTERM ended)."""
    import json
    import signal
    import sys
    import time

    out = tmp_path / "sweep"
    grid = ["--vary", "controller.natural_frequency=3:10:400", "--plant", "massive"]
    process = _started(
        [sys.executable, "-m", "cdpr", "sweep", "paper-case1", *grid, "--out", str(out)], tmp_path
    )
    journal = out / "rows.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (
        not journal.exists() or journal.read_text().count("\n") < 3
    ):
        time.sleep(0.05)
    process.send_signal(signal.SIGTERM)
    began = time.monotonic()
    _, stderr = process.communicate(timeout=60)
    # the running points finish (1-3 s measured); the bound is a generous multiple of that
    # (before, the process died at once with status -15 and said nothing)
    assert process.returncode == 143 and time.monotonic() - began < 30, stderr
    assert "terminated: stopped by SIGTERM; the finished points are recorded" in stderr
    assert "Traceback" not in stderr
    rows = [json.loads(line) for line in journal.read_text().splitlines()]
    assert 3 <= len(rows) < 400 and all(r["status"] == "ok" for r in rows)


@pytest.mark.slow
def test_sigterm_stops_a_run_with_one_line_and_exit_143(tmp_path):
    """A run (600 s simulated: a minute or more of ticks) ends within seconds of a SIGTERM
    sent once it reports progress, between two chunks of its compiled loop; the bound is
    generous (a busy machine)."""
    import signal
    import sys
    import threading
    import time

    command = [sys.executable, "-m", "cdpr", "run", "paper-case1", "--plant", "massive"]
    command += ["--duration", "600", "--no-check", "--no-figures", "--out", "r"]
    process = _started(command, tmp_path)
    lines, running = [], threading.Event()

    def read() -> None:  # stderr line by line: the first progress line says it runs
        for line in process.stderr:
            lines.append(line)
            if " % after " in line:
                running.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    assert running.wait(180), "".join(lines)
    process.send_signal(signal.SIGTERM)
    began = time.monotonic()
    process.wait(timeout=120)
    reader.join(10)
    stderr = "".join(lines)
    assert process.returncode == 143 and time.monotonic() - began < 30, stderr
    assert "terminated: massive stopped by SIGTERM after t = " in stderr, stderr
    assert "partial result is saved" in stderr and "Traceback" not in stderr
    assert cdpr.Result.load(tmp_path / "r" / "massive.nc").status == "interrupted"
