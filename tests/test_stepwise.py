"""The step-wise faces of controllers and plants, driven from outside cdpr: the same run as the
engines, and a one-line error for each misuse."""

import importlib.util
import re
from pathlib import Path

import numpy as np
import pytest
from helpers import flat_text

import cdpr
from cdpr.cable import commanded_length

KINDS = ["pid", "compensated", "model-based"]
ROOT = Path(__file__).parents[1]


def short(kind: str, **changes) -> cdpr.Scenario:
    return cdpr.load("paper-case1").override(
        {"controller.kind": kind, "controller.natural_frequency": 3.0, "simulation.duration": 0.2}
        | changes
    )


@pytest.mark.parametrize("kind", KINDS)
def test_driving_a_controller_and_a_plant_step_by_step_is_the_python_loops_run(kind):
    """make_controller (no plant), reset, step at the measured state with the reference the
    controller samples itself, and the plant's initial_state / advance: the poses and commands
    of cdpr's Python loop, to 1e-12."""
    scenario = short(kind)
    engine = cdpr.simulate(scenario, "massive", engine="python")
    controller = cdpr.make_controller(scenario)
    controller.reset()
    plant = cdpr.make_plant(scenario, "massive")
    state = plant.initial_state(scenario.make_trajectory()(0.0)[0])
    dt = scenario.controller.sample_time
    poses, commands = [], []
    for k in range(len(engine.t)):
        pose, velocity = plant.pose_velocity(state)
        command = controller.step(k * dt, pose, velocity)
        poses.append(pose)
        commands.append(command.forces)
        state = plant.advance(state, command.forces)
    np.testing.assert_allclose(poses, engine.pose, rtol=0, atol=1e-12)
    np.testing.assert_allclose(commands, engine.tensions_commanded, rtol=0, atol=1e-9)


def test_a_new_model_based_controller_takes_its_first_command_without_a_reset():
    scenario = short("model-based")
    pose = scenario.make_trajectory()(0.0)[0]
    first = cdpr.make_controller(scenario).command(0.0, pose, np.zeros(3))
    reset = cdpr.make_controller(scenario)
    reset.reset()
    np.testing.assert_array_equal(first.forces, reset.command(0.0, pose, np.zeros(3)).forces)


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_takes_what_the_pid_takes(kind):
    """No reference (sampled from the controller's trajectory) or the block of its offsets."""
    controller = cdpr.make_controller(short(kind))
    pose = controller.trajectory(0.0)[0]
    by_default = controller.command(0.0, pose, np.zeros(3)).forces
    controller.reset()
    given = controller.command(0.0, pose, np.zeros(3), controller.reference(0.0)).forces
    np.testing.assert_array_equal(by_default, given)
    assert controller.reference(0.0).shape == (len(controller.reference_offsets), 3, 3)


@pytest.mark.parametrize(
    "arguments, message",
    [
        ((float("nan"), [20.0, 5.0, 0.0], [0, 0, 0]), "t = nan: give the tick's time"),
        (("0", [20.0, 5.0, 0.0], [0, 0, 0]), "t = '0': give the tick's time"),
        ((0.0, [20.0, 5.0], [0, 0, 0]), "pose has shape (2,): give 3 numbers"),
        ((0.0, [20.0, 5.0, 0.0], [0, np.inf, 0]), "velocity = [0.0, inf, 0.0]: every entry"),
        ((0.0, "up", [0, 0, 0]), "pose = 'up': give 3 numbers"),
    ],
)
@pytest.mark.parametrize("kind", KINDS)
def test_a_controllers_step_refuses_bad_input_in_one_line(kind, arguments, message):
    controller = cdpr.make_controller(short(kind))
    with pytest.raises(cdpr.StepInputError, match=re.escape(message)) as info:
        controller.step(*arguments)
    assert "\n" not in str(info.value)


def test_a_reference_of_the_wrong_shape_names_the_shape_wanted():
    controller = cdpr.make_controller(short("compensated"))
    with pytest.raises(cdpr.StepInputError, match=r"wants \(3, 3, 3\)"):
        controller.step(0.0, [20.0, 5.0, 0.0], np.zeros(3), reference=np.zeros((1, 3, 3)))


def test_a_plants_advance_refuses_bad_input_in_one_line():
    scenario = short("pid")
    massive, massless = cdpr.make_plant(scenario, "massive"), cdpr.make_plant(scenario, "massless")
    pose = scenario.make_trajectory()(0.0)[0]
    with pytest.raises(cdpr.StepInputError, match="call initial_state"):
        massive.advance(np.zeros(134), np.full(4, 1000.0))
    state = massive.initial_state(pose)
    cases = [
        (massive, np.zeros(7), np.full(4, 1000.0), r"state has shape \(7,\), not \(134,\)"),
        (massive, state, np.full(3, 1000.0), r"tensions has shape \(3,\): give 4 numbers"),
        (massive, state, [1000.0, np.nan, 1000.0, 1000.0], "every entry must be finite"),
        (massless, np.zeros(5), np.full(4, 1000.0), r"state has shape \(5,\), not \(6,\)"),
    ]
    for plant, state_, tensions, message in cases:
        steps = [plant.advance, plant.outputs] + ([plant.rhs] if plant is massive else [])
        for step in steps:
            with pytest.raises(cdpr.StepInputError, match=message) as info:
                step(state_, tensions)
            assert "\n" not in str(info.value)


@pytest.mark.parametrize("plant", ["massless", "massive"])
@pytest.mark.parametrize("forces", [np.full(3, 1000.0), np.array([1e3, np.nan, 1e3, 1e3])])
def test_an_open_loop_input_the_plant_cannot_take_fails_the_run_with_its_partial_result(
    plant, forces
):
    """An open-loop callable that gives three tensions for four cables, or a NaN, from
    t = 0.05 s: on either plant a SimulationError saying the plant cannot take the command,
    with the ticks before it kept (the plants' outputs used to let it escape, as a bare
    StepInputError or a ValueError of the recorder)."""
    scenario = short("pid")
    start = cdpr.make_plant(scenario, "massive")
    start.initial_state(scenario.make_trajectory()(0.0)[0])
    held = np.array(start.start.tensions)

    def tensions(t):
        return held if t < 0.05 - 1e-9 else forces

    with pytest.raises(cdpr.SimulationError, match="the plant cannot take the command") as info:
        cdpr.simulate(scenario, plant, open_loop=tensions)
    assert 45 <= len(info.value.result.t) <= 51


def read_only(values) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.flags.writeable = False
    return array


def test_read_only_arrays_step_the_cached_kernels_and_compile_nothing():
    """Arrays a user cannot write (a plant's initial_lengths, a reference kept from a frozen
    record) go through each controller's step and each plant's advance, outputs and rhs, on
    the kernels the session's warm-up cached: numba types a read-only array apart, and
    compiling a massive tick for one took 8 s."""
    from numba.core import event

    compiled = []

    class Compiles(event.Listener):
        def on_start(self, ev):
            compiled.append(ev.data["dispatcher"].py_func.__name__)

        def on_end(self, ev):
            pass

    scenario = short("pid")
    pose = read_only(scenario.make_trajectory()(0.0)[0])
    with event.install_listener("numba:compile", Compiles()):
        for kind in KINDS:
            controller = cdpr.make_controller(short(kind))
            controller.reset()
            reference = read_only(controller.reference(0.0))
            controller.step(0.0, pose, read_only(np.zeros(3)), reference=reference)
        massless = cdpr.make_plant(scenario, "massless")
        state = read_only(massless.initial_state(pose))
        massless.advance(state, read_only(np.full(4, 1000.0)))
        massive = cdpr.make_plant(scenario, "massive")
        state = read_only(massive.initial_state(pose))
        tensions = read_only(massive.start.tensions)
        massive.advance(state, tensions)
        massive.outputs(state, tensions)
        massive.rhs(state, tensions)
        massive.advance_lengths(state, massive.initial_lengths)
        massive.outputs_lengths(state, massive.initial_lengths)
        massive.step(state, tensions, massive.half_tick())
    assert not compiled, compiled


@pytest.mark.parametrize("law", ["paper", "exact"])
def test_the_commanded_length_is_the_plants_length_law(law):
    """L = l (1 − T/EA) or l / (1 + T/EA) (written out here), as the massive plant sets it."""
    scenario = short("pid", **{"massive.length_law": law})
    plant = cdpr.make_plant(scenario, "massive")
    pose = scenario.make_trajectory()(0.0)[0]
    state = plant.initial_state(pose)
    tensions = np.array([600.0, 1500.0, 2500.0, 3900.0])
    chord = scenario.make_robot().chord_lengths(pose)
    EA = scenario.cables.EA
    expected = chord * (1 - tensions / EA) if law == "paper" else chord / (1 + tensions / EA)
    np.testing.assert_allclose(commanded_length(tensions, chord, EA, law), expected, rtol=1e-15)
    np.testing.assert_allclose(plant.commanded_lengths(state, tensions), expected, rtol=1e-14)
    with pytest.raises(ValueError, match="law = 'hooke': choose one of paper, exact"):
        commanded_length(tensions, chord, EA, "hooke")


def test_a_python_controllers_non_finite_forces_end_the_run_with_its_partial_result():
    """The Python loop checks a controller's forces before the plant takes them: a
    SimulationError naming the controller, the tick and the cable, with the ticks before it
    kept."""
    scenario = short("pid")

    class Broken:
        name, reference_offsets, stop_on_infeasible = "broken", (0.0,), False

        def reset(self):
            self.ticks = 0

        def command(self, t, pose, velocity, reference):
            self.ticks += 1
            forces = np.full(4, 1500.0 if self.ticks < 50 else np.nan)
            return cdpr.controllers.Command(forces, True)

        def infeasible_message(self, t, pose, state=None):
            return ""

    with pytest.raises(cdpr.SimulationError, match="controller broken: it commanded") as info:
        cdpr.simulate(scenario, "massless", controller=Broken(), engine="python")
    assert "a non-finite force at t = 0.0490 s: cable 1 = nan N" in str(info.value)
    assert 40 <= len(info.value.result.t) < 60


@pytest.mark.parametrize("law", ["paper", "exact"])
def test_the_inversion_commands_the_tension_whose_length_is_the_one_wanted(law):
    """Limits.command turns lengths into commands, commanded_length (the plant's law, written
    independently) turns them back: the round trip is the identity, over the whole range of
    lengths the tension limits allow."""
    from cdpr.controllers.inversion import Limits

    EA, chord = 150360.0, np.array([12.0, 20.0, 25.0, 31.0])
    limits = Limits(500.0, 4000.0, EA, law == "paper")
    s_lo, s_hi = limits.bounds(chord)
    for x in np.linspace(0.0, 1.0, 7):
        lengths = 1.0 / (s_lo + x * (s_hi - s_lo))
        command = limits.command(lengths, chord)
        assert np.all((command >= 500.0 - 1e-9) & (command <= 4000.0 + 1e-9))
        np.testing.assert_allclose(commanded_length(command, chord, EA, law), lengths, rtol=1e-14)


def default_gains() -> cdpr.Scenario:
    """Case 1 at ωn = 10 rad/s, as examples/external_plant.py runs it."""
    return cdpr.load("paper-case1").override({"controller.natural_frequency": 10.0})


def test_winches_that_hold_a_length_over_the_tick_cost_the_pid_what_the_docs_say():
    """docs/control.md on examples/external_plant.py (case 1, ωn = 10): cdpr's massless run
    (measured 1.3238 mm; that the example's force-controlled winches give it to 1e-9 m is
    tests/test_examples.py's) and the example's length-controlled winches (measured
    83.331 mm), each as printed. About 1.5 s."""
    path = ROOT / "examples" / "external_plant.py"
    spec = importlib.util.spec_from_file_location("external_plant", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    scenario = default_gains()
    massless = 1e3 * cdpr.simulate(scenario, "massless").max_tracking_error
    held = 1e3 * example.track(scenario, "length")
    assert (
        f"reproduces cdpr's massless run to 1e-9 m (case 1 at ωn = 10: {massless:.3f} mm); with "
        "winches that set an unstretched length per tick and hold it the PID misses by "
        f"{held:.1f} mm" in flat_text(ROOT / "docs" / "control.md")
    )


def test_cdprs_massive_plant_with_its_lengths_held_over_the_tick():
    """docs/control.md's "(cdpr's massive plant with lengths held over the tick: 83.8 mm":
    the PID and the massive plant driven step by step, the plant's commanded lengths
    (``commanded_lengths``) set at the start of each tick and held (``advance_lengths``), the
    error taken at each tick as cdpr's loops take it (measured 83.784 mm, as
    tests/test_massive_dynamics.py's plant of held lengths gives it). About 1.7 s."""
    scenario = default_gains()
    controller = cdpr.make_controller(scenario)
    controller.reset()
    plant = cdpr.make_plant(scenario, "massive")
    trajectory = scenario.make_trajectory()
    state = plant.initial_state(trajectory(0.0)[0])
    dt = scenario.controller.sample_time
    worst = 0.0
    for k in range(int(np.ceil(scenario.duration / dt - 1e-9)) + 1):
        pose, velocity = plant.pose_velocity(state)
        worst = max(worst, float(np.linalg.norm(trajectory(k * dt)[0][:2] - pose[:2])))
        forces = controller.step(k * dt, pose, velocity).forces
        state = plant.advance_lengths(state, plant.commanded_lengths(state, forces))
    text = flat_text(ROOT / "docs" / "control.md")
    assert f"(cdpr's massive plant with lengths held over the tick: {1e3 * worst:.1f} mm" in text
