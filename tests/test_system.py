"""The assembled System, the registries and the compiled protocol of plants and controllers."""

import json
import subprocess
import sys

import numpy as np
import pytest
from helpers import seeded_cache
from typer.testing import CliRunner

import cdpr
from cdpr import plants
from cdpr.kernels.status import Status


def test_build_makes_every_part_once():
    system = cdpr.build(cdpr.load("paper-case1"), "massive")
    assert system.plant.model.robot is system.robot
    assert system.controller.robot is system.robot and system.controller.trajectory is (
        system.trajectory
    )
    # the motion lasts 2.9748 s; the first 1 ms tick at or after its end is tick 2975
    assert system.trajectory.duration == pytest.approx(2.97475, abs=1e-5)
    assert system.recording.ticks == 2975
    assert (system.limits.f_min, system.limits.f_max) == (500.0, 4000.0)
    assert cdpr.build(cdpr.load("paper-case1"), closed_loop=False).controller is None


def test_status_codes_are_one_namespace_without_aliases():
    values = [s.value for s in Status]
    assert len(values) == len(set(values)) == len(Status.__members__)


class Copy(plants.massless.MasslessPlant):
    """A third plant: the massless model under another name, Python face only."""

    name = "copy"
    compiled = None


def test_a_registered_plant_runs_everywhere_a_plant_name_is_taken(monkeypatch, tmp_path):
    def factory(scenario, robot, trajectory):
        return Copy(robot, scenario.controller.sample_time)

    monkeypatch.setitem(plants._REGISTRY, "copy", plants.Entry(factory, None, "copy", "k"))
    s = cdpr.load("paper-case2").override({"simulation.duration": 0.05})
    result = cdpr.simulate(s, "copy")
    assert result.plant == "copy" and result.metadata["engine"] == "python"
    np.testing.assert_allclose(result.pose, cdpr.simulate(s, "massless").pose, atol=1e-12)
    from cdpr.sweep import make_spec

    spec = make_spec(s, {"controller.natural_frequency": [5.0]}, plant="copy,massless")
    assert spec.plants == ("copy", "massless")
    from cdpr.cli import app

    done = CliRunner().invoke(
        app,
        ["run", "paper-case2", "--plant", "copy", "--duration", "0.05", "--out", str(tmp_path)],
    )
    assert done.exit_code == 0, done.output
    assert (tmp_path / "copy-path.png").is_file()


def test_strain_guards_belong_to_the_massive_plant():
    """A strain limit so low that the massive plant reports every cable; the same run on
    another plant (one that wraps the massive model) reports none."""
    s = cdpr.load("paper-case1").override(
        {"massive.strain_limit": 1e-4, "simulation.duration": 0.1}
    )
    massive = cdpr.simulate(s, "massive")
    assert {e["cable"] for e in massive.events if e["kind"] == "overstretch"} == {1, 2, 3, 4}

    class Wrapped:
        name = "wrapped"

        def __init__(self, plant):
            self.plant, self.integration = plant, plant.integration

        def initial_state(self, pose):
            state = self.plant.initial_state(pose)
            self.integration = self.plant.integration
            return state

        def __getattr__(self, attribute):  # advance, outputs, pose_velocity, cable_shapes
            if attribute in ("events", "setup_events", "notes", "compiled"):
                raise AttributeError(attribute)
            return getattr(self.plant, attribute)

    wrapped = cdpr.simulate(s, Wrapped(cdpr.make_plant(s, "massive")))
    np.testing.assert_allclose(wrapped.tensions_max, massive.tensions_max, rtol=1e-12)
    assert not [e for e in wrapped.events if e["kind"] == "overstretch"]


def test_etd_fallbacks_are_counted_per_run():
    """A plant object used twice reports each run's own count of ETD ticks that fell back to
    RK4 (slack cables), not a running total."""
    s = cdpr.load("paper-case1").override(
        {
            "cables.f_min": 0.0,
            "controller.natural_frequency": 2.0,
            "simulation.duration": 2.5,
            "massive.integrator": "etdrk4",
        }
    )
    plant = cdpr.make_plant(s, "massive")
    first = cdpr.simulate(s, plant)
    second = cdpr.simulate(s, plant)
    count = first.metadata["integration"]["notes"]["etd_fallback_ticks"]
    assert count > 0 and second.metadata["integration"]["notes"]["etd_fallback_ticks"] == count
    python = cdpr.simulate(s, plant, engine="python")
    assert python.metadata["integration"]["notes"]["etd_fallback_ticks"] == count


def test_the_private_refcount_option_is_used_only_where_numba_declares_it():
    from numba.core.cpu import CPUTargetOptions

    from cdpr.kernels import options
    from cdpr.kernels.loop import run

    assert options.REFCOUNTS_DISABLED == hasattr(CPUTargetOptions, "_nrt")
    assert run.targetoptions.get("_nrt", True) is not options.REFCOUNTS_DISABLED


@pytest.mark.slow
def test_a_massless_run_compiles_no_massive_code_and_an_rk4_run_no_etd_code(tmp_path):
    """In a fresh process whose cache lacks the massive plant's integrators (the rest
    cached), a massless run compiles or loads nothing of the massive plant; a massive run
    integrated by RK4 (case 1) then compiles its RK4 tick but nothing of ETDRK4 (a kernel
    loaded from the cache counts as well: ``signatures``)."""
    probe = (
        "import json, cdpr\n"
        "from cdpr.kernels import etd, massive, massive_plant, massive_rk4, statics\n"
        "kernels = [massive.massive_rhs, massive_rk4.massive_step, statics.cable_statics,\n"
        "           massive_plant.rk4_tick, massive_plant.etdrk4_tick, etd.etd_step,\n"
        "           etd.etd_tick]\n"
        "s = cdpr.load('paper-case1').override({'simulation.duration': 0.01})\n"
        "counts = lambda: {k.__name__: len(k.signatures) for k in kernels}\n"
        "cdpr.simulate(s, 'massless')\n"
        "massless = counts()\n"
        "cdpr.simulate(s.override({'massive.integrator': 'rk4'}), 'massive')\n"
        "print(json.dumps([massless, counts()]))\n"
    )
    env, _ = seeded_cache(tmp_path, left_out=("massive_plant", "massive_rk4", "etd"))
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, env=env, timeout=600
    )
    assert done.returncode == 0, done.stderr
    massless, rk4 = json.loads(done.stdout.strip().splitlines()[-1])
    assert massless == dict.fromkeys(massless, 0)
    assert rk4["massive_step"] == rk4["rk4_tick"] == 1 and rk4["cable_statics"] >= 1
    assert rk4["etdrk4_tick"] == rk4["etd_step"] == rk4["etd_tick"] == 0


def test_a_compiled_step_that_does_not_fit_the_protocol_is_named():
    from numba import njit

    @njit
    def wrong(params, state):
        return True

    s = cdpr.load("paper-case2").override({"simulation.duration": 0.01})
    bad = cdpr.CompiledController(wrong, (np.zeros((4, 2)),), cables=4, name="mine")
    with pytest.raises(TypeError, match="controller mine 'wrong' does not compile"):
        cdpr.simulate(s, "massless", controller=bad)
    with pytest.raises(TypeError, match="is not a numba-compiled function"):
        cdpr.simulate(
            s, "massless", controller=cdpr.CompiledController(lambda *a: True, (), cables=4)
        )


def test_a_params_class_redefined_under_the_same_name_is_refused_clearly():
    """numba tells first-class function types apart by name: a second class named like the
    first (a reloaded module) gets a clear error, not a crash deep in numba."""
    from typing import NamedTuple

    from numba import njit

    @njit
    def step(params, state, t, pose, velocity, reference, forces):
        for i in range(forces.shape[0]):
            forces[i] = params.force
        return True

    s = cdpr.load("paper-case2").override({"simulation.duration": 0.01})
    runs = []
    for _ in range(2):

        class Same(NamedTuple):
            force: float

        runs.append(cdpr.CompiledController(step, Same(1500.0), cables=4))
    cdpr.simulate(s, "massless", controller=runs[0])
    with pytest.raises(TypeError, match="restart Python or rename the class"):
        cdpr.simulate(s, "massless", controller=runs[1])
