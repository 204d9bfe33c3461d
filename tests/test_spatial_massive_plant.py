"""The massive plant on a spatial robot, compiled: its tick against classical RK4 of the
readable face, its automatic step against the whole plant's spectrum, energy without
damping, light cables against the massless plant, and the compiled loop against the Python
loop."""

import numpy as np
import pytest

import cdpr
from cdpr.plants.massive import FREQUENCY_MARGIN
from cdpr.plants.massive_model import CableInput
from cdpr.plants.massive_reference import accelerations, cable_forces, rhs_reference

COGIRO = cdpr.load("cogiro")


def started(scenario):
    """The scenario's massive plant at its start equilibrium, and that state."""
    plant = cdpr.make_plant(scenario, "massive")
    return plant, plant.initial_state(scenario.make_trajectory()(0.0)[0])


def normalised(y):
    """The state with its quaternion (entries 3–6) scaled to unit length."""
    y = y.copy()
    y[3:7] /= np.linalg.norm(y[3:7])
    return y


@pytest.mark.parametrize("case", ["cogiro", "ipanema3"])
def test_a_tick_is_classical_rk4_of_the_readable_face(case):
    """A controller tick of the compiled plant (its automatic RK4 substeps, the quaternion
    normalised after each) from a moving, bent state under commanded tensions is as many
    RK4 steps of the readable right-hand side, to 1e-12 of the state's scale (measured
    ≤ 1e-15); the outputs it keeps are the readable face's at the tick's start (1e-12)."""
    scenario = cdpr.load(case)
    plant, y = started(scenario)
    steps = plant.tick.steps
    rng = np.random.default_rng(5)
    model = plant.model
    pose, rate, q, qdot = model.split(y)
    y = model.join(pose, rng.normal(size=6) * 0.05, q + rng.normal(size=q.shape) * 1e-3,
                   qdot + rng.normal(size=q.shape) * 0.05)  # fmt: skip
    tensions = plant.start.tensions * rng.uniform(0.95, 1.05, model.n)
    h = scenario.controller.sample_time / steps
    want = y.copy()
    for _ in range(steps):
        f = lambda state: rhs_reference(model, state, tensions, plant.kind)  # noqa: E731
        k1 = f(want)
        k2 = f(want + h / 2 * k1)
        k3 = f(want + h / 2 * k2)
        k4 = f(want + h * k3)
        want = normalised(want + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    got = plant.advance(y, tensions)
    scale = np.abs(want).max()
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale)
    kept = plant._scratch  # the outputs the compiled tick kept at its start
    forces = accelerations(model, y, tensions, plant.kind)[1]
    np.testing.assert_allclose(kept.end, np.linalg.norm(forces, axis=1), rtol=1e-12)
    tension = cable_forces(model, y, tensions, plant.kind).tension
    np.testing.assert_allclose(kept.lowest, tension.min(axis=1), rtol=1e-12)
    np.testing.assert_allclose(kept.highest, tension.max(axis=1), rtol=1e-12)


@pytest.mark.parametrize("case", ["cogiro", "ipanema3"])
def test_the_automatic_step_bounds_the_whole_plants_spectrum(case):
    """The per-cable estimate of the highest frequency (each cable's in-plane statics at
    rest, times its 1 % margin for the coupling) is above the largest |λ| of the whole
    spatial plant's Jacobian (central differences of its compiled right-hand side; both
    transverse fields, the EE's six) at the start, m = 4 and 8, and within the margin of it
    (the coupling adds at most 0.024 %: IPAnema 3 at m = 4)."""
    for modes in (4, 8):
        plant, y = started(cdpr.load(case).override({"massive.modes": modes}))
        lengths = plant.start.unstretched_lengths
        size = y.size
        jacobian = np.empty((size, size))
        for j in range(size):
            step = max(abs(y[j]), 1e-3) * 1e-7
            up, down = y.copy(), y.copy()
            up[j] += step
            down[j] -= step
            rise = plant.rhs(up, lengths, CableInput.LENGTH)
            jacobian[:, j] = (rise - plant.rhs(down, lengths, CableInput.LENGTH)) / (2 * step)
        whole = np.abs(np.linalg.eigvals(jacobian)).max()
        estimate = plant.highest_frequency(plant.start)
        assert whole <= estimate <= FREQUENCY_MARGIN * whole, (case, modes, whole, estimate)


def test_energy_is_conserved_by_the_compiled_plant_in_space():
    """CoGiRo without damping, its lengths held, released 1 mm and 1 mrad off its
    equilibrium (every cable stays taut): over 0.3 s the energy (kinetic, elastic,
    gravitational; the readable face's) drifts by less than 2e-7 of the elastic energy at
    the automatic 5 substeps a tick (measured 8.5e-8) and falls at least 3× with 10 (measured
    6×: at |ω h| = 2.5 the highest modes sit near RK4's stability limit, where its error is
    no longer of fourth order)."""
    drifts = []
    for substeps in (5, 10):
        scenario = COGIRO.override({"cables.damping": 0.0, "simulation.substeps": substeps})
        plant, y = started(scenario)
        lengths = plant.start.unstretched_lengths
        y[0] += 0.001
        y[5] += 0.0005  # the quaternion's z: about 1 mrad about z
        y[3:7] /= np.linalg.norm(y[3:7])
        before = plant.energy(y, lengths)
        for _ in range(300):
            y = plant.advance_lengths(y, lengths)
        after = plant.energy(y, lengths)
        change = sum(after.values()) - sum(before.values())
        drifts.append(abs(change) / before["elastic"])
    assert drifts[0] < 2e-7 and drifts[1] < drifts[0] / 3, drifts


def test_light_cables_recover_the_massless_plant_in_space():
    """CoGiRo's circle for 1 s with cables 1000 times lighter (2 modes): under the exact
    length law the massive plant's path is the massless plant's to 0.01 mm (measured
    0.0022 mm), under the paper's law further but within 0.1 mm (its own error: 0.036 mm)."""
    scenario = COGIRO.override({"simulation.duration": 1.0})
    massless = cdpr.simulate(scenario, "massless")
    off = {}
    for law in ("exact", "paper"):
        light = scenario.override(
            {"cables.rhoA": scenario.cables.rhoA / 1000, "massive.modes": 2,
             "massive.length_law": law}
        )  # fmt: skip
        run = cdpr.simulate(light, "massive")
        off[law] = np.abs(run.pose[:, :3] - massless.pose[:, :3]).max()
    assert off["exact"] < 1e-5 < off["paper"] < 1e-4, off


def test_the_compiled_loop_and_the_python_loop_agree_in_space():
    """1 s of CoGiRo's circle on massive cables: the compiled loop and the Python loop give
    the same path to 1e-12 m (measured 6e-17 m), end tensions to 1e-9 N and cable shapes
    (the compiled shapes kernel against the readable ones) to 1e-12 m (measured 3.6e-15 m)."""
    scenario = COGIRO.override({"simulation.duration": 1.0})
    compiled = cdpr.simulate(scenario, "massive")
    python = cdpr.simulate(scenario, "massive", engine="python")
    np.testing.assert_allclose(compiled.pose, python.pose, rtol=0, atol=1e-12)
    np.testing.assert_allclose(compiled.tensions_end, python.tensions_end, rtol=0, atol=1e-9)
    assert compiled.shapes.shape[-1] == 3
    np.testing.assert_allclose(compiled.shapes, python.shapes, rtol=0, atol=1e-12)


def test_the_plant_itself_refuses_etdrk4_on_a_spatial_robot():
    """The scenario refuses it first (``test_spatial_loop``); a plant built by hand too."""
    from cdpr.cable import CableProperties
    from cdpr.plants.massive import MassivePlant

    with pytest.raises(ValueError, match="ETDRK4 is planar only so far"):
        MassivePlant(COGIRO.make_robot(), CableProperties(1e6, 0.06, 0.0), 1e-3,
                     integrator="etdrk4")  # fmt: skip


def test_the_documented_closed_loop_errors_on_massive_cables_in_space():
    """docs/model.md's and the README's figures of the PID at its default gains on both
    built-in spatial robots, massive and massless cables, as the runs give them now (to the
    printed digits)."""
    from helpers import DOCS, flat_text

    text = flat_text(DOCS / "model.md")
    errors = {
        case: [1e3 * cdpr.simulate(cdpr.load(case), plant).max_tracking_error
               for plant in ("massive", "massless")]
        for case in ("cogiro", "ipanema3")
    }  # fmt: skip
    (c_massive, c_massless), (i_massive, i_massless) = errors["cogiro"], errors["ipanema3"]
    assert (
        f"circle to {c_massive:.2f} mm, where it tracks it to {c_massless:.3f} mm on massless "
        f"cables, and IPAnema 3's to {i_massive:.2f} mm ({i_massless:.3f} mm)"
    ) in text
    readme = flat_text(DOCS.parent / "README.md")
    assert (
        f"circle to {c_massless:.2f} mm and IPAnema 3 its turning circle to {i_massless:.2f} mm "
        f"on massless cables, and to {c_massive:.1f} mm and {i_massive:.1f} mm on their massive"
    ) in readme


def test_the_spatial_modes_are_the_free_vibration_spectrum():
    """CoGiRo's massive plant linearised at its start (``natural_modes``: positions (p, φ, q),
    the pose turned by a small rotation vector) against 20 s of its free vibration, lengths
    held, released 0.02 mm and 0.02 mrad off rest (at 2 mm CoGiRo's light, slack-ish cables
    are already nonlinear: the linear motion is 0.6 % off in 0.2 s, at 0.02 mm 2.4e-5): the
    strongest peak of each of the EE's six
    coordinates is a mode of the linearisation to 2e-4 (measured 2.3e-6 to 8.2e-5: within the
    20 s window the peaks of neighbouring modes, 4.28 and 4.47 Hz, pull on each other), the
    stiffness symmetric to 1e-6 (measured 5.7e-8), six EE modes and 3 m cable modes each."""
    from references import spectrum_peaks
    from scipy.spatial.transform import Rotation

    from cdpr.workspace.frequencies import natural_modes

    plant, y = started(COGIRO.override({"cables.damping": 0.0}))
    modes = natural_modes(plant, plant.start)
    assert modes.asymmetry < 1e-6
    lengths = plant.start.unstretched_lengths
    rest = Rotation.from_quat(y[3:7])
    y[:3] += 2e-5
    y[3:7] = (Rotation.from_rotvec(np.full(3, 2e-5 / np.sqrt(3))) * rest).as_quat()
    ticks, dt = 20000, COGIRO.controller.sample_time
    record = np.empty((ticks, 6))
    for k in range(ticks):
        y = plant.advance_lengths(y, lengths)
        record[k, :3] = y[:3]
        record[k, 3:] = (Rotation.from_quat(y[3:7]) * rest.inv()).as_rotvec()
    worst = 0.0
    for column in record.T:
        peaks, amplitude = spectrum_peaks(column, dt)
        strongest = peaks[np.argmax(amplitude)]
        nearest = modes.frequencies[np.argmin(np.abs(modes.frequencies - strongest))]
        worst = max(worst, abs(strongest / nearest - 1))
    assert worst < 2e-4, worst
    assert modes.ee_frequencies.size == 6 and modes.cable_frequencies.shape == (8, 3 * 8)
