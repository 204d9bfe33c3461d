"""A user's controller named by its factory, ``controller.kind = "python:MODULE:FACTORY"``
(``--controller MODULE:FACTORY``): it runs on the command line and in sweeps, and
``cdpr run --from`` reruns it exactly, or refuses with one line saying why.

The factory of these tests returns cdpr's own PID at half the scenario's natural frequency: a
controller that is not the scenario's, whose reference numbers come from the built-in PID run
at that frequency (a rerun with the scenario's PID would differ).
"""

import itertools
import sys

import numpy as np
import pytest
from helpers import dask_cluster, invoke

import cdpr

FACTORY = '''
"""A user's controller: cdpr's PID at half the scenario's natural frequency."""
from cdpr.controllers import pid


def make(scenario, robot, trajectory):
    half = 0.5 * scenario.controller.bandwidth()
    softer = scenario.override({"controller.natural_frequency": half, "controller.kind": "pid"})
    return pid.make(softer, robot, trajectory)


def broken(scenario, robot, trajectory):
    raise RuntimeError("no gains for this robot")


def nothing(scenario, robot, trajectory):
    return 42


NOT_A_FUNCTION = 3
'''
SHORT = {"simulation.duration": 0.1}
QUICK = ["--no-check", "--no-figures"]


NUMBERS = itertools.count()


@pytest.fixture
def module(tmp_path, monkeypatch):
    """The name of a module holding FACTORY in tmp_path (the current folder), a name of its
    own per test (a process imports a module of one name once)."""
    name = f"mine_{next(NUMBERS)}"
    (tmp_path / f"{name}.py").write_text(FACTORY)
    monkeypatch.chdir(tmp_path)
    yield name
    sys.modules.pop(name, None)


def reference(natural_frequency: float) -> cdpr.Result:
    """The built-in PID at ``natural_frequency`` [rad/s] on paper-case2 (0.1 s, massless)."""
    scenario = cdpr.load("paper-case2").override(
        SHORT | {"controller.natural_frequency": natural_frequency}
    )
    return cdpr.simulate(scenario, "massless")


def one_error_line(done) -> str:
    lines = done.stderr.strip().splitlines()
    assert done.exit_code == 2 and len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    return lines[0]


def test_a_factory_named_on_the_command_line_runs_and_reruns_from_its_result(module, tmp_path):
    done = invoke("run", "paper-case2", "--controller", f"{module}:make", "--plant", "massless",
                  "--duration", "0.1", *QUICK, "--out", "a")  # fmt: skip
    assert done.exit_code == 0, done.stderr
    made = cdpr.Result.load(tmp_path / "a" / "massless.nc")
    half = reference(5.0)  # the scenario's ωn is 10 rad/s by default
    np.testing.assert_array_equal(made.pose, half.pose)
    assert made.metadata["controller_kind"] == f"python:{module}:make"
    again = invoke("run", "--from", "a/massless.nc", *QUICK, "--out", "b")
    assert again.exit_code == 0, again.stderr
    rerun = cdpr.Result.load(tmp_path / "b" / "massless.nc")
    np.testing.assert_array_equal(rerun.pose, made.pose)
    np.testing.assert_array_equal(rerun.tensions_commanded, made.tensions_commanded)
    assert abs(reference(10.0).max_tracking_error - rerun.max_tracking_error) > 1e-5  # not the PID


def test_a_factory_named_in_the_scenario_runs_from_python_and_records_its_code(module, tmp_path):
    import hashlib

    scenario = cdpr.load("paper-case2").override(
        SHORT | {"controller.kind": f"python:{module}:make"}
    )
    result = cdpr.simulate(scenario, "massless")
    np.testing.assert_array_equal(result.pose, reference(5.0).pose)
    source = result.metadata["controller_source"]
    assert source["module"] == module
    assert source["sha256"] == hashlib.sha256((tmp_path / f"{module}.py").read_bytes()).hexdigest()


def _made(module: str) -> None:
    done = invoke("run", "paper-case2", "--controller", f"{module}:make", "--plant", "massless",
                  "--duration", "0.1", *QUICK, "--out", "a")  # fmt: skip
    assert done.exit_code == 0, done.stderr


def test_from_refuses_a_controller_whose_code_changed_or_is_gone(module, tmp_path):
    _made(module)
    file = tmp_path / f"{module}.py"
    file.write_text(FACTORY.replace("0.5 *", "0.25 *"))
    refused = one_error_line(invoke("run", "--from", "a/massless.nc", *QUICK, "--out", "b"))
    assert f"the module {module}" in refused and "has changed since the run" in refused
    assert not (tmp_path / "b").exists()
    file.write_text(FACTORY)  # the code that made it: reruns
    assert invoke("run", "--from", "a/massless.nc", *QUICK, "--out", "b").exit_code == 0
    file.unlink()
    refused = one_error_line(invoke("run", "--from", "a/massless.nc", *QUICK, "--out", "c"))
    assert f"no module {module} in the current folder or on the Python path" in refused


@pytest.mark.parametrize("where", ["beside", "below"])
def test_from_imports_code_outside_the_current_folder_only_when_named(
    where, module, tmp_path, monkeypatch
):
    """Found through the Python path (beside the current folder, or in a folder of the path
    below it, as an installed package in a virtual environment there), a module is imported
    only when the user names it."""
    _made(module)
    result = str(tmp_path / "a" / "massless.nc")
    if where == "beside":
        run_in = tmp_path / "elsewhere"
        run_in.mkdir()
        monkeypatch.syspath_prepend(str(tmp_path))
    else:
        run_in, lib = tmp_path, tmp_path / "lib"
        lib.mkdir()
        (tmp_path / f"{module}.py").rename(lib / f"{module}.py")
        monkeypatch.syspath_prepend(str(lib))
    monkeypatch.chdir(run_in)
    refused = one_error_line(invoke("run", "--from", result, *QUICK, "--out", "b"))
    assert "not from the current folder" in refused and f"--controller {module}:make" in refused
    named = invoke("run", "--from", result, "--controller", f"{module}:make", *QUICK, "--out", "b")
    assert named.exit_code == 0, named.stderr
    np.testing.assert_array_equal(cdpr.Result.load(run_in / "b" / "massless.nc").pose,
                                  cdpr.Result.load(result).pose)  # fmt: skip
    other = invoke("run", "--from", result, "--controller", "pid", *QUICK, "--out", "c")
    assert "--from reruns a stored run as it was" in one_error_line(other)


class Wrapped:
    """A controller handed to cdpr.simulate: the built-in PID under another name."""

    def __init__(self, inner):
        self.inner = inner
        self.name, self.reference_offsets = "wrapped", inner.reference_offsets
        self.stop_on_infeasible = inner.stop_on_infeasible

    def reset(self):
        self.inner.reset()

    def command(self, t, pose, velocity, reference):
        return self.inner.command(t, pose, velocity, reference)

    def infeasible_message(self, t, pose, state=None):
        return self.inner.infeasible_message(t, pose, state)


@pytest.mark.parametrize(
    "how, fragment",
    [
        ("given", "made by a controller handed to cdpr.simulate (wrapped)"),
        ("open loop", "an open-loop run (prescribed tensions: hold)"),
        ("offset", "started [0.01, 0.0, 0.0] off the reference"),
    ],
)
def test_from_refuses_a_run_its_stored_scenario_would_not_repeat(how, fragment, tmp_path):
    """The runs --from cannot repeat from the stored scenario and plant (a controller object
    was rerun with the scenario's PID, with exit status 0 and no word)."""
    scenario = cdpr.load("paper-case2").override({"simulation.duration": 0.01})
    if how == "given":
        controller = Wrapped(cdpr.make_controller(scenario))
        result = cdpr.simulate(scenario, "massless", controller=controller)
    elif how == "open loop":

        def hold(t):
            return np.full(4, 1000.0)

        result = cdpr.simulate(scenario, "massless", open_loop=hold)
    else:
        result = cdpr.simulate(scenario, "massless", initial_offset=(0.01, 0.0, 0.0))
    result.to_netcdf(tmp_path / "r.nc")
    done = invoke("run", "--from", str(tmp_path / "r.nc"), *QUICK, "--out", str(tmp_path / "o"))
    assert fragment in one_error_line(done)
    assert not (tmp_path / "o").exists()


UNAVAILABLE = [
    ("nowhere_at_all:make", "no module nowhere_at_all in the current folder or on the Python"),
    ("{module}:absent", "module {module} ({folder}/{module}.py) has no absent"),
    ("{module}:NOT_A_FUNCTION", "{module}.NOT_A_FUNCTION is a int, not a function"),
    ("{module}.inner:make", "{module} is a module, not a package of modules"),
    ("1x:make", "give python:MODULE:FACTORY"),
]
FAILING = [  # a sweep imports the factory before it runs; a point it fails fails on its own
    ("{module}:broken", "{module}.broken(scenario, robot, trajectory) raised RuntimeError: no"),
    ("{module}:nothing", "{module}.nothing returned a int; give a controller"),
]


@pytest.mark.parametrize(
    "command, controller, fragment",
    [(c, *case) for c in ("run", "check", "sweep") for case in UNAVAILABLE]
    + [(c, *case) for c in ("run", "check") for case in FAILING],
)
def test_a_factory_that_cannot_be_had_is_one_line(command, controller, fragment, module, tmp_path):
    named = controller.format(module=module)
    args = [command, "paper-case2", "--controller", named]
    args += ["--vary", "controller.natural_frequency=5,10"] if command == "sweep" else []
    line = one_error_line(invoke(*args))
    assert f"controller.kind = 'python:{named}'" in line
    assert fragment.format(module=module, folder=tmp_path.resolve()) in line


def test_an_import_that_raises_is_one_line_and_validate_and_show_import_nothing(
    tmp_path, monkeypatch
):
    (tmp_path / "loud_module.py").write_text(
        "import pathlib\npathlib.Path('imported').write_text('yes')\nraise ImportError('numbaa')\n"
    )
    monkeypatch.chdir(tmp_path)
    kind = ["--set", 'controller.kind="python:loud_module:make"']
    for command in ("validate", "show"):
        assert invoke(command, "paper-case2", *kind).exit_code == 0
    assert not (tmp_path / "imported").exists()  # validated without running its code
    line = one_error_line(invoke("run", "paper-case2", "--controller", "loud_module:make"))
    assert "importing loud_module raised ImportError: numbaa" in line
    sys.modules.pop("loud_module", None)


def test_a_sweep_runs_a_factory_named_by_the_scenario_or_the_command_line(module, tmp_path):
    base = cdpr.load("paper-case2").override(SHORT | {"controller.kind": f"python:{module}:make"})
    result = cdpr.sweep(base, {"controller.natural_frequency": [8.0, 12.0]}, "massless", workers=2)
    expected = [reference(4.0).max_tracking_error, reference(6.0).max_tracking_error]
    assert result.values("max_tracking_error", "massless").tolist() == expected
    command = ["sweep", "paper-case2", "--controller", f"{module}:make", "--plant", "massless",
               "--vary", "controller.natural_frequency=8,12", "--set", "simulation.duration=0.1",
               "--out", "s"]  # fmt: skip
    done = invoke(*command)
    assert done.exit_code == 0, done.stderr
    stored = cdpr.open_sweep(tmp_path / "s").max_tracking_error.sel(plant="massless")
    assert stored.values.tolist() == expected
    file = tmp_path / f"{module}.py"
    file.write_text(FACTORY + "\n# edited\n")  # other code: not resumed in its directory
    assert "holds a different sweep" in one_error_line(invoke(*command))
    file.write_text(FACTORY)
    resumed = invoke(*command)
    assert resumed.exit_code == 0 and "(0 computed now, 0 failed)" in resumed.stdout


def test_a_sweep_varies_the_controller_kind_over_built_in_and_users_kinds(module, tmp_path):
    kinds = ["pid", f"python:{module}:make"]
    done = invoke("sweep", "paper-case2", "--plant", "massless", "--vary",
                  f"controller.kind={','.join(kinds)}", "--set", "simulation.duration=0.1",
                  "--out", "s")  # fmt: skip
    assert done.exit_code == 0, done.stderr
    stored = cdpr.open_sweep(tmp_path / "s").max_tracking_error.sel(plant="massless")
    assert stored["controller.kind"].values.tolist() == kinds
    expected = [reference(10.0).max_tracking_error, reference(5.0).max_tracking_error]
    assert stored.values.tolist() == expected


def test_a_sweeps_fingerprint_reads_the_users_module_once_a_run(module, tmp_path, monkeypatch):
    """Not once per batch of points or file written: once, until the run ends."""
    import hashlib

    from cdpr.controllers import user
    from cdpr.sweep import make_spec

    kind = f"python:{module}:make"
    base = cdpr.load("paper-case2").override(SHORT | {"controller.kind": kind})
    spec = make_spec(base, {"controller.natural_frequency": [8.0, 12.0]}, "massless")
    read, digest = [], user.digest
    monkeypatch.setattr(user, "digest", lambda file: read.append(file) or digest(file))
    file = (tmp_path / f"{module}.py").resolve()
    first = spec.fingerprint
    assert [spec.fingerprint for _ in range(3)] == [first] * 3
    sha = hashlib.sha256(FACTORY.encode()).hexdigest()
    assert spec.describe()["controller_code"] == {kind: sha}
    assert read == [file]
    spec.forget_run()  # as a run ends: the next one reads the module again
    file.write_text(FACTORY + "\n# edited\n")
    assert spec.fingerprint != first and read == [file, file]


def test_a_module_edited_after_its_import_runs_its_new_code_for_any_factory(module, tmp_path):
    """Imported for one factory, then edited, a module is imported again for another (its
    old code ran, stored with the new file's sha256)."""
    import hashlib

    from cdpr.controllers import user

    user.load(f"python:{module}:broken")
    file = tmp_path / f"{module}.py"
    file.write_text(FACTORY.replace("0.5 *", "0.25 *"))
    scenario = cdpr.load("paper-case2").override(
        SHORT | {"controller.kind": f"python:{module}:make"}
    )
    result = cdpr.simulate(scenario, "massless")
    np.testing.assert_array_equal(result.pose, reference(2.5).pose)
    stored = result.metadata["controller_source"]["sha256"]
    assert stored == hashlib.sha256(file.read_bytes()).hexdigest()


def test_a_module_other_code_imported_from_its_file_is_used_as_it_is(module, tmp_path, monkeypatch):
    """Not reloaded (run again in place): only the modules the loader imported are."""
    import importlib

    from cdpr.controllers import user

    monkeypatch.syspath_prepend(str(tmp_path))
    imported = importlib.import_module(module)
    assert user.load(f"python:{module}:make").factory is imported.make
    assert sys.modules[module] is imported


def test_a_module_named_as_one_imported_from_another_file_is_refused_not_run(tmp_path, monkeypatch):
    """./json.py named by python:json:make: the standard library's json, imported already,
    was reloaded from it, for the whole process."""
    import json
    from pathlib import Path

    (tmp_path / "json.py").write_text(
        "import pathlib\npathlib.Path('ran').write_text('yes')\n\n\n"
        "def make(scenario, robot, trajectory):\n    raise RuntimeError('mine')\n"
    )
    monkeypatch.chdir(tmp_path)
    dumps = json.dumps
    line = one_error_line(invoke("run", "paper-case2", "--controller", "json:make", *QUICK))
    held = Path(json.__file__).resolve()
    assert line.endswith(
        f"controller.kind = 'python:json:make': module json is imported already from {held}; "
        "rename yours"
    )
    scenario = cdpr.load("paper-case2").override({"controller.kind": "python:json:make"})
    with pytest.raises(cdpr.ScenarioError, match="module json is imported already from"):
        cdpr.simulate(scenario, "massless")
    assert not (tmp_path / "ran").exists()
    assert sys.modules["json"] is json and json.dumps is dumps


def test_a_controllers_of_its_own_form_is_checked_without_importing():
    with pytest.raises(cdpr.ScenarioError, match="controller.kind = 'python:a:b:c': give python"):
        cdpr.load("paper-case2").override({"controller.kind": "python:a:b:c"})
    with pytest.raises(cdpr.ScenarioError, match="or a controller of your own as python:MODULE"):
        cdpr.load("paper-case2").override({"controller.kind": "lqr"})
    named = cdpr.load("paper-case2").override({"controller.kind": "python:not_imported:make"})
    assert named.controller.kind == "python:not_imported:make" and "not_imported" not in sys.modules


def test_the_factory_of_the_pd_example_is_the_pd_of_the_scenarios_gains():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parents[1] / "examples" / "pd_gravity.py"
    spec = importlib.util.spec_from_file_location("pd_gravity_factory", path)
    pd = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(pd)
    scenario = cdpr.load("paper-case2").override({"controller.natural_frequency": 7.0})
    made = pd.make(scenario, scenario.make_robot(), scenario.make_trajectory())
    assert (made.params.kp, made.params.kd) == (49.0, 14.0)  # ωn², 2ζωn with ζ = 1


@pytest.mark.slow
def test_a_dask_worker_process_imports_the_factory_from_its_folder(module, tmp_path):
    """On a Dask cluster each point's worker process imports the module itself (only the
    scenario travels): a worker started in the module's folder gives the threads' numbers."""
    from distributed import Client

    with dask_cluster(tmp_path, worker_folder=tmp_path) as address:
        base = cdpr.load("paper-case2").override(
            SHORT | {"controller.kind": f"python:{module}:make"}
        )
        with Client(address, timeout="60s") as client:
            client.wait_for_workers(1, timeout=120)
            result = cdpr.sweep(base, {"controller.natural_frequency": [8.0]}, "massless", client)
        assert [r["status"] for r in result.rows] == ["ok"], result.rows
        expected = reference(4.0).max_tracking_error
        assert result.values("max_tracking_error", "massless").tolist() == [expected]
