"""User plug-ins (issue 23, finding 8): a user's compiled step runs checked by default, its
constructor's arguments are checked, a Python controller cannot corrupt the state it is
handed, and a Ctrl-C stops a compiled run between calls of the loop with what was computed.

A hostile step could crash the interpreter before these fixes, so those tests run it in a
subprocess. Their steps take a plain tuple of parameters: the loop compiled for it goes into
numba's cache, and each later process loads it."""

import json
import select
import signal
import subprocess
import sys
import textwrap
import time
from typing import NamedTuple

import numpy as np
import pytest
from helpers import RESULT_ARRAYS
from numba import njit

import cdpr
from cdpr.controllers import ControllerError
from cdpr.kernels.protocol import PluginArgumentError, PluginError

PRELUDE = """
import json, warnings
import numpy as np
from numba import njit
import cdpr
warnings.simplefilter("ignore")
SCENARIO = cdpr.load("paper-case2").override({"simulation.duration": 0.1})
PARAMS = (np.zeros((4, 2)), 1500.0)


def outcome(step, engine, **keywords):
    controller = cdpr.CompiledController(step, PARAMS, cables=4, **keywords)
    try:
        result = cdpr.simulate(SCENARIO, "massless", controller=controller, engine=engine)
    except cdpr.SimulationError as exc:
        result = exc.result
    except Exception as exc:
        return {"raised": type(exc).__name__, "message": str(exc)}
    return {
        "status": result.status,
        "message": result.metadata["message"],
        "rows": len(result.t),
        "finite": bool(np.isfinite(result.pose).all()),
    }
"""


def in_subprocess(code: str, folder, timeout: float = 600) -> list[dict]:
    """The JSON lines the code prints, run after ``PRELUDE`` as a script in ``folder`` by a
    fresh interpreter (which must exit cleanly: no crash, no traceback, nothing numba
    ignored). The timeout is for a cold numba cache: a warm run takes a few seconds."""
    script = folder / "plugin.py"
    script.write_text(PRELUDE + textwrap.dedent(code))
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=timeout
    )
    assert done.returncode == 0, f"exit {done.returncode}: {done.stderr[-2000:]}"
    assert "Traceback" not in done.stderr and "Exception ignored" not in done.stderr
    return [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]


@pytest.mark.parametrize("index", [4, 100_000_000])
def test_a_step_writing_past_its_forces_fails_the_run_naming_the_tick(index, tmp_path):
    """Before: one past the end corrupted memory and the run came out ok; far past it, the
    process died (SIGSEGV), in either engine. Now numba's bounds checks catch the write: a
    failed run naming the tick, the ticks before it kept."""
    outcomes = in_subprocess(
        f"""
        @njit
        def step(params, state, t, pose, velocity, reference, forces):
            for i in range(forces.shape[0]):
                forces[i] = params[1]
            if t > 0.05:
                forces[{index}] = 1.0
            return True

        for engine in ("compiled", "python"):
            print(json.dumps(outcome(step, engine)))
        """,
        tmp_path,
    )
    compiled, python = outcomes
    for run in outcomes:
        assert run["status"] == "failed" and run["rows"] == 51  # t = 0 … 0.050 s recorded
        assert run["message"].startswith("controller compiled: its step raised")
        assert "at t = 0.0510 s" in run["message"]
    assert "index is out of bounds" in python["message"]  # the Python loop knows which
    assert "bounds checks are on" in compiled["message"]


@pytest.mark.parametrize(
    ("write", "where"),
    [("reference[2, 0, 0] = 1.0", "reference[2, 0, 0]"), ("pose[0] = np.nan", "pose[0]")],
)
def test_a_step_writing_into_its_inputs_does_not_compile(write, where, tmp_path):
    """Before: a write into the reference (past its row) ended in a segfault, one into the
    pose went unnoticed. Now pose, velocity and reference are typed read-only: such a step
    does not compile, and the one-line error names the line."""
    (compiled, python) = in_subprocess(
        f"""
        @njit
        def step(params, state, t, pose, velocity, reference, forces):
            for i in range(forces.shape[0]):
                forces[i] = params[1]
            {write}
            return True

        for engine in ("compiled", "python"):
            print(json.dumps(outcome(step, engine)))
        """,
        tmp_path,
    )
    for run in (compiled, python):
        assert run["raised"] == "PluginError", run
        message = run["message"]
        assert "\n" not in message and "writes into its pose, velocity or reference" in message
        line = PRELUDE.count("\n") + 6  # the write's line in the script
        assert f"plugin.py, line {line}: {where}" in message


def test_a_step_that_raises_fails_the_run_in_both_engines(tmp_path):
    """Before: an exception raised in a step called through a first-class pointer was
    printed as 'Exception ignored' and the step's return value was garbage."""
    compiled, python, unchecked = in_subprocess(
        """
        @njit
        def step(params, state, t, pose, velocity, reference, forces):
            for i in range(forces.shape[0]):
                forces[i] = params[1]
            if t > 0.02:
                raise ValueError("the user's own check")
            return True

        print(json.dumps(outcome(step, "compiled")))
        print(json.dumps(outcome(step, "python")))
        print(json.dumps({"checked": cdpr.CompiledController(step, PARAMS, cables=4).checked}))
        """,
        tmp_path,
    )
    assert compiled["status"] == python["status"] == "failed"
    assert compiled["rows"] == python["rows"] == 21
    assert "raised an exception at t = 0.0210 s" in compiled["message"]
    assert "raised ValueError at t = 0.0210 s: the user's own check" in python["message"]
    assert unchecked == {"checked": True}  # the default


@njit
def nan_after(params, state, t, pose, velocity, reference, forces):
    for i in range(forces.shape[0]):
        forces[i] = params[1]
    if t > 0.05:
        forces[1] = np.nan
    return True


def short(duration=0.1) -> cdpr.Scenario:
    return cdpr.load("paper-case2").override({"simulation.duration": duration})


def test_non_finite_forces_end_the_run_naming_the_tick_and_cable():
    """Checked, either engine: the tick's time and the cable, the same partial result.
    Unchecked, the plant's own check still fails the run (not ok)."""
    params = (np.zeros((4, 2)), 1500.0)
    results = {}
    for engine in ("compiled", "python"):
        controller = cdpr.CompiledController(nan_after, params, name="mine", cables=4)
        with pytest.raises(cdpr.SimulationError) as info:
            cdpr.simulate(short(), "massless", controller=controller, engine=engine)
        message = str(info.value)
        assert message == (
            "controller mine: it commanded a non-finite force at t = 0.0510 s: cable 2 = nan N"
        )
        assert isinstance(info.value.__cause__, ControllerError)
        results[engine] = info.value.result
        assert results[engine].status == "failed" and len(results[engine].t) == 51
        assert results[engine].events[-1]["kind"] == "failure"
    for name in RESULT_ARRAYS:
        a, b = getattr(results["compiled"], name), getattr(results["python"], name)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9, err_msg=name)
    unchecked = cdpr.CompiledController(nan_after, params, checked=False, cables=4)
    with pytest.raises(cdpr.SimulationError, match="not finite"):
        cdpr.simulate(short(), "massless", controller=unchecked)


class Meddling:
    """A Python controller that holds the EE with constant forces and, from the 10th tick,
    writes into one of the arrays it is handed (or returns a bad force)."""

    name, reference_offsets, stop_on_infeasible = "meddling", (0.0,), False

    def __init__(self, how: str) -> None:
        self.how = how

    def reset(self):
        self.ticks = 0

    def command(self, t, pose, velocity, reference):
        self.ticks += 1
        forces = np.full(4, 1500.0)
        if self.ticks >= 10:
            if self.how == "pose":
                pose[0] = np.nan
            elif self.how == "velocity":
                velocity[:] = np.inf
            elif self.how == "reference":
                reference[0, 0, 0] = np.nan
            elif self.how == "inf force":
                forces[3] = np.inf
            elif self.how == "three forces":
                forces = forces[:3]
        return cdpr.controllers.Command(forces, True)

    def infeasible_message(self, t, pose, state=None):
        return ""


@pytest.mark.parametrize("how", ["pose", "velocity", "reference"])
def test_a_python_controller_cannot_write_into_the_state_it_is_handed(how):
    """Before: NaN written into the pose was recorded and the result was marked ok. Now the
    controller gets read-only views: the write raises in the controller's own code (numpy's
    ValueError), which ends the run as failed, with the partial result."""
    with pytest.raises(cdpr.SimulationError, match="raised ValueError at .*read-only") as info:
        cdpr.simulate(short(), "massless", controller=Meddling(how), engine="python")
    assert info.value.result.status == "failed"


@pytest.mark.parametrize(
    ("how", "fragment"),
    [
        ("inf force", "a non-finite force at t = 0.0090 s: cable 4 = inf N"),
        ("three forces", "forces of shape (3,) at t = 0.0090 s; give one force per cable (4,)"),
    ],
)
def test_a_python_controllers_bad_forces_end_the_run(how, fragment):
    with pytest.raises(cdpr.SimulationError, match="controller meddling: it commanded") as info:
        cdpr.simulate(short(), "massless", controller=Meddling(how), engine="python")
    assert fragment in str(info.value)
    assert info.value.result.status == "failed" and len(info.value.result.t) == 9


@njit
def hold(params, state, t, pose, velocity, reference, forces):
    for i in range(forces.shape[0]):
        forces[i] = params[1]
    return True


PARAMS = (np.zeros((4, 2)), 1500.0)
"""A plain tuple: it has no ``anchors`` to count the cables by, so they are given."""


@pytest.mark.parametrize(
    ("keywords", "fragment"),
    [
        ({"cables": 0}, "cables = 0: give the number of forces the step writes, a positive"),
        ({"cables": -1}, "cables = -1: give"),
        ({"cables": 4.5}, "cables = 4.5: give"),
        ({"cables": "4"}, "cables = '4': give"),
        ({"cables": True}, "cables = True: give"),
        ({"reference_offsets": (0.0, float("nan"))}, "reference_offsets[1] = nan: give 1 to 64"),
        ({"reference_offsets": (0.0, -0.5)}, "reference_offsets[1] = -0.5: give"),
        ({"reference_offsets": (0.0, 2.0)}, "reference_offsets[1] = 2.0: give"),
        ({"reference_offsets": (0.0, "0.5")}, "reference_offsets[1] = '0.5': give"),
        ({"reference_offsets": (0.0, True)}, "reference_offsets[1] = True: give"),
        ({"reference_offsets": (0.5,)}, "reference_offsets = (0.5,): the first offset must"),
        ({"reference_offsets": ()}, "reference_offsets has 0 entries: give"),
        ({"reference_offsets": "0"}, "reference_offsets = '0': give"),
        ({"reference_offsets": (0.0,) * 65}, "reference_offsets has 65 entries: give"),
        ({"state": np.zeros((2, 2))}, "state = an array of shape (2, 2): give the step's"),
        ({"state": "memory"}, "state = 'memory': give"),
        ({"name": ""}, "name = '': give a label"),
        ({"stop_on_infeasible": "yes"}, "stop_on_infeasible = 'yes': give True or False"),
        ({"checked": 1}, "checked = 1: give True or False"),
    ],
)
def test_compiled_controller_arguments_are_one_line_errors(keywords, fragment):
    """Before: cables = 0, −1, 4.5 and '4' and NaN or negative offsets were taken."""
    with pytest.raises(PluginArgumentError) as info:
        cdpr.CompiledController(hold, PARAMS, **{"cables": 4} | keywords)
    message = str(info.value)
    assert message.startswith("CompiledController: ") and "\n" not in message
    assert fragment in message
    assert isinstance(info.value, ValueError) and isinstance(info.value, TypeError)


class Anchored(NamedTuple):
    anchors: np.ndarray
    force: float


def test_a_compiled_controller_needs_a_compiled_step_and_its_cable_count():
    with pytest.raises(PluginError, match="step = 'hold' is not a numba-compiled function"):
        cdpr.CompiledController("hold", PARAMS)
    with pytest.raises(PluginArgumentError, match="params has no anchors"):
        cdpr.CompiledController(hold, PARAMS)
    assert cdpr.CompiledController(hold, PARAMS, cables=np.int64(4)).cables == 4
    anchored = Anchored(np.zeros((4, 2)), 1500.0)
    assert cdpr.CompiledController(hold, anchored).cables == 4  # the rows of its anchors
    three = cdpr.CompiledController(hold, PARAMS, cables=3, name="three")
    for engine in ("compiled", "python"):  # the compiled loop would have written four
        with pytest.raises(PluginArgumentError, match="cables = 3: the scenario's robot has 4"):
            cdpr.simulate(short(), "massless", controller=three, engine=engine)


@pytest.mark.parametrize(
    ("register", "arguments", "fragment"),
    [
        ("plants", ("../elsewhere", Anchored), "plants.register: name = '../elsewhere': give"),
        ("plants", ("a,b", Anchored), "name = 'a,b': give a label"),
        ("plants", (".hidden", Anchored), "name = '.hidden': give a label"),
        ("plants", (7, Anchored), "name = 7: give a label"),
        ("plants", ("mine", "factory"), "factory = 'factory': give a function (scenario, robot"),
        ("plants", ("mine", Anchored, "options"), "options = 'options': give the section class"),
        ("plants", ("mine", Anchored, None, 3), "label = 3: give text or None"),
        ("controllers", ("", Anchored), "controllers.register: kind = '': give a label"),
        ("controllers", ("mine", None), "factory = None: give a function (scenario, robot"),
    ],
)
def test_registering_a_plug_in_checks_its_name_and_factory(register, arguments, fragment):
    """A plant's name names its result files (``NAME.nc``) and is a --plant choice: one with
    a path in it wrote outside the output folder."""
    from cdpr import controllers, plants

    registry = plants if register == "plants" else controllers
    before = dict(registry._REGISTRY)
    with pytest.raises(PluginArgumentError) as info:
        registry.register(*arguments)
    assert fragment in str(info.value) and "\n" not in str(info.value)
    assert registry._REGISTRY == before


def test_cdprs_own_compiled_controllers_run_unchecked():
    """Checked mode is for a user's step; the built-in kinds keep their speed."""
    for kind in ("pid", "compensated", "model-based"):
        s = cdpr.load("paper-case1").override({"controller.kind": kind})
        controller = cdpr.build(s, "massless").controller.compiled()
        assert controller.checked is False, kind
        assert controller.face().checks is None, kind


@pytest.mark.parametrize("first", [1, 5])
def test_slicing_the_compiled_loop_changes_no_number(monkeypatch, first):
    """The compiled loop runs a slice of ticks per call (a Ctrl-C waits at most one slice).
    A run cut into one tick per call equals the run in whole chunks bit for bit: a built-in
    run longer than a chunk (record and shape phases crossing the cuts) and a user's step."""
    from cdpr.engine import compiled

    s = cdpr.load("paper-case1").override(
        {
            "simulation.duration": 8.5,  # 8501 ticks: one chunk of 8192 and a part
            "simulation.record_every": 7,
            "simulation.shape_every": 13,
        }
    )
    user = cdpr.CompiledController(hold, PARAMS, cables=4)
    runs = [(s, None), (short(0.3), user)]
    whole = [cdpr.simulate(scenario, "massless", controller=c) for scenario, c in runs]
    calls = []
    original = compiled.kernel.run

    def counted(first, last, *arguments):
        calls.append(last - first)
        return original(first, last, *arguments)

    monkeypatch.setattr(compiled.kernel, "run", counted)
    cdpr.simulate(s, "massless")
    assert [n for n in calls if n] == [8192, 309]  # the built-in loop: one call per chunk
    monkeypatch.setattr(compiled, "SLICE", 0.0)  # then one tick per call
    monkeypatch.setattr(compiled, "FIRST", first)
    sliced = [cdpr.simulate(scenario, "massless", controller=c) for scenario, c in runs]
    for a, b in zip(whole, sliced, strict=True):
        for name in RESULT_ARRAYS:
            assert np.array_equal(getattr(a, name), getattr(b, name)), name


def line_of(process, stream, text: str, timeout: float = 600) -> str:
    """The first line of ``stream`` holding ``text``; fails if none comes within ``timeout``
    seconds (compiling on a cold cache takes minutes; a warm start a few seconds)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ready, _, _ = select.select([stream], [], [], deadline - time.monotonic())
        line = stream.readline() if ready else ""
        if text in line:
            return line
        if not line and process.poll() is not None:
            break
    process.kill()
    out, err = process.communicate()
    pytest.fail(f"no line with {text!r} (exit {process.returncode}): {out[-1000:]} {err[-2000:]}")


CLOCK = """
import ctypes
from cdpr.kernels.pid import pid_step

libc = ctypes.CDLL(None)
clock_gettime = libc.clock_gettime
clock_gettime.argtypes = [ctypes.c_int, ctypes.c_void_p]
clock_gettime.restype = ctypes.c_int


@njit
def now(buf):
    clock_gettime(1, buf.ctypes)  # CLOCK_MONOTONIC [s, ns]
    return buf[0] * 1_000_000_000 + buf[1]


@njit
def slow_pid(params, state, t, pose, velocity, reference, forces):
    \"\"\"The built-in PID, after waiting 5 ms of wall time: a step 20 000 times slower.\"\"\"
    end = now(params[1]) + 5_000_000
    while now(params[1]) < end:
        pass
    return pid_step(params[0], state, t, pose, velocity, reference, forces)
"""


@pytest.mark.slow
def test_ctrl_c_stops_a_slow_compiled_step_between_slices_with_its_result(tmp_path):
    """Before: the loop ran 8192 ticks per call, 41 s of this 5 ms step, and a Ctrl-C waited
    for the call to end, then lost the run. Now a call runs about 0.2 s of ticks (64 ticks
    first, as a user's step's cost is unknown): the run stops within a slice, and
    SimulationInterrupted (a KeyboardInterrupt) carries what was computed."""
    script = tmp_path / "slow.py"
    script.write_text(
        PRELUDE
        + CLOCK
        + textwrap.dedent(
            """
            import sys
            pid = cdpr.build(SCENARIO, "massless").controller.compiled()
            controller = cdpr.CompiledController(
                slow_pid, (pid.params, np.zeros(2, np.int64)), pid.state, cables=4
            )
            long = SCENARIO.override({"simulation.duration": 100.0})  # 500 s of this step

            def progress(done, total):
                print("running", done, flush=True)

            try:
                cdpr.simulate(long, "massless", controller=controller, progress=progress)
            except KeyboardInterrupt as exc:
                result = exc.result
                print(json.dumps({"kind": type(exc).__name__, "status": result.status,
                                  "rows": len(result.t), "message": str(exc)}))
            """
        )
    )
    process = subprocess.Popen(
        [sys.executable, str(script)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # as in a terminal
    )
    line_of(process, process.stdout, "running")  # the first slice ran
    process.send_signal(signal.SIGINT)
    began = time.monotonic()
    out, err = process.communicate(timeout=120)
    # a slice is 0.2 s of ticks; 20 s is 100 times that, and half a chunk of this step
    assert time.monotonic() - began < 20
    assert process.returncode == 0 and "Traceback" not in err, err
    stopped = json.loads(out.splitlines()[-1])
    assert stopped["kind"] == "SimulationInterrupted" and stopped["status"] == "interrupted"
    assert stopped["rows"] >= 64 and "interrupted (Ctrl-C) after t = " in stopped["message"]


@pytest.mark.slow
def test_ctrl_c_during_cdpr_run_exits_130_with_the_partial_result_saved(tmp_path):
    """Before: exit 130 and nothing saved of the run. Now the ticks computed before the
    Ctrl-C are saved (NetCDF and CSV, status "interrupted") and one line says where."""
    out = tmp_path / "out"
    command = [
        sys.executable,
        "-m",
        "cdpr",
        "run",
        "paper-case1",
        "--plant",
        "massive",
        "--duration",
        "5000",  # about 25 s of loop here: far longer than the test waits
        "--set",
        "simulation.record_every=100",
        "--set",
        "simulation.shape_every=100000",
        "--no-check",
        "--no-figures",
        "--out",
        str(out),
    ]
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    line_of(process, process.stderr, "% after")  # "paper-case1 · massive: 0 % after 2 s"
    process.send_signal(signal.SIGINT)
    began = time.monotonic()
    _, stderr = process.communicate(timeout=120)
    # the loop stops between two chunks of 8192 ticks (~40 ms each); 30 s is far more
    assert process.returncode == 130 and time.monotonic() - began < 30, stderr
    assert "interrupted:" in stderr and "Traceback" not in stderr
    result = cdpr.Result.load(out / "massive.nc")
    assert result.status == "interrupted" and 0 < result.t[-1] < 5000
    assert (out / "massive.csv").is_file()


def test_the_plug_in_errors_survive_pickling():
    """They may be raised on a worker of a process pool (finding 5's class of fault)."""
    import pickle

    from cdpr.simulate import SimulationInterrupted

    for error in (PluginArgumentError("CompiledController: cables = 0: …"), ControllerError("c")):
        back = pickle.loads(pickle.dumps(error))
        assert type(back) is type(error) and str(back) == str(error)
    result = cdpr.simulate(short(0.01), "massless")
    back = pickle.loads(pickle.dumps(SimulationInterrupted("interrupted", result)))
    assert str(back) == "interrupted" and np.array_equal(back.result.pose, result.pose)
