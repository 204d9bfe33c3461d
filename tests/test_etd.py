"""The exponential integrator (ETDRK4) of the massive plant: kernel, accuracy, order, choice."""

import numpy as np
import pytest
from helpers import DOCS, e_notation, flat_text, spaced, table_cells
from massive_helpers import model_for, random_state

import cdpr
from cdpr.kernels import etd as kernel
from cdpr.kernels.massive_rk4 import make_step_work
from cdpr.kernels.protocol import new_failure, new_outputs
from cdpr.kernels.status import Status
from cdpr.plants.massive_model import CableInput
from cdpr.plants.massive_reference import etd_step


@pytest.mark.parametrize("consistent", [True, False])
@pytest.mark.parametrize("kind", list(CableInput))
@pytest.mark.parametrize("h", [1e-3, 1e-6])
def test_compiled_step_matches_the_reference(consistent, kind, h):
    model = model_for(modes=5, consistent=consistent, tension_only=False, damping=0.3)
    rng = np.random.default_rng(11)
    y = random_state(model, rng, spread=1e-3)
    tensions = rng.uniform(800, 3000, size=model.n)
    u = (
        tensions
        if kind is not CableInput.LENGTH
        else model.lengths(y[:3], tensions, CableInput.TENSION_EXACT)
    )
    ref = etd_step(model, y, u, kind, h)
    fast = y.copy()
    n, m = model.n, model.m
    status = kernel.etd_step(
        fast,
        u,
        int(kind),
        h,
        model.params,
        new_failure(),
        make_step_work(y.size, n, m, model.basis.quadrature),
        kernel.make_etd_work(y.size, n, m),
        new_outputs(n),
        True,
    )
    assert status == Status.OK
    # increments agree to round-off of the state (they are formed as E y − y)
    tolerance = 1e-11 * np.abs(ref - y).max() + 1e-14 * np.abs(y).max()
    np.testing.assert_allclose(fast - y, ref - y, rtol=0, atol=tolerance)


def test_etd_is_exact_for_the_frozen_oscillators():
    """With gravity off, EE held (huge mass), a straight taut cable: each mode is a free
    oscillator at the frozen frequencies, and one ETD step of any length is exact."""
    s = cdpr.load("paper-case2").override(
        {"simulation.gravity": 0.0, "robot.mass": 1e10, "robot.inertia": 1e10}
    )
    plant = cdpr.make_plant(s, "massive")
    y = plant.initial_state(s.make_trajectory()(0.0)[0]).copy()
    lengths = plant.initial_lengths
    from cdpr.plants.massive_reference import modal_oscillators, modal_propagate

    m = plant.model
    _, _, q, qdot = m.split(y)
    qdot[:, 2, :] = [3e-6, -2e-6]  # mode 3 ringing, small enough to be linear
    axes, omega = modal_oscillators(m, y, lengths, CableInput.LENGTH)
    h = 5e-3  # ωh ≈ 50 for the axial modes
    exact = modal_propagate(m, axes, omega, y, h)
    stepped = etd_step(m, y, lengths, CableInput.LENGTH, h)
    _, _, qe, _ = m.split(exact)
    _, _, qs, _ = m.split(stepped)
    assert np.abs(qs - qe).max() < 1e-6 * np.abs(qe).max()


def closed_loop(case, **changes):
    s = cdpr.load(case).override({"simulation.duration": 1.0} | changes)
    return cdpr.simulate(s, "massive")


@pytest.mark.parametrize(
    "case, modes, integrator",
    [("paper-case2", 8, "auto"), ("paper-case2", 16, "auto"), ("paper-case1", 16, "etdrk4")],
)
def test_etd_agrees_with_fine_rk4_on_what_users_read(case, modes, integrator):
    etd = closed_loop(case, **{"massive.modes": modes, "massive.integrator": integrator})
    assert etd.metadata["integration"]["scheme"] == "etdrk4"
    assert etd.metadata["integration"]["substeps"] == 1
    fine = closed_loop(case, **{"massive.modes": modes, "simulation.substeps": 64})
    assert fine.metadata["integration"]["scheme"] == "rk4"
    assert np.abs(etd.pose[:, :2] - fine.pose[:, :2]).max() < 1e-6
    assert np.abs(etd.tensions_end - fine.tensions_end).max() < 0.05  # N
    assert abs(etd.max_tracking_error / fine.max_tracking_error - 1) < 1e-4


def test_etd_converges_at_fourth_order():
    """Against RK4 with 256 substeps, path and end-tension errors fall like h⁴; the tension
    errors are docs/model.md's (2.9e-5, 1.7e-6, 6.6e-8 N at 2, 4, 8 steps per tick in case 2,
    to their printed digits)."""
    base = {"massive.integrator": "etdrk4", "simulation.duration": 0.3}
    runs = {k: closed_loop("paper-case2", **base, **{"simulation.substeps": k}) for k in (2, 4, 8)}
    reference = closed_loop(
        "paper-case2",
        **{"simulation.duration": 0.3, "massive.integrator": "rk4", "simulation.substeps": 256},
    )
    path = [np.abs(runs[k].pose[:, :2] - reference.pose[:, :2]).max() for k in (2, 4, 8)]
    tensions = [np.abs(runs[k].tensions_end - reference.tensions_end).max() for k in (2, 4, 8)]
    assert np.polyfit(np.log([2, 4, 8]), np.log(path), 1)[0] < -3.5
    assert np.polyfit(np.log([2, 4, 8]), np.log(tensions), 1)[0] < -3.5
    text = flat_text(DOCS / "model.md")
    quoted = ", ".join(e_notation(e, 1) for e in tensions)
    assert f"(case 2: tension errors {quoted} N at 2, 4, 8 steps per tick)" in text


def test_automatic_choice():
    def scheme(case, **changes):
        s = cdpr.load(case).override(changes)
        plant = cdpr.make_plant(s, "massive")
        plant.initial_state(s.make_trajectory()(0.0)[0])
        return plant.integration

    assert scheme("paper-case1").scheme == "rk4"  # one RK4 substep already
    case2 = scheme("paper-case2")
    assert case2.scheme == "etdrk4" and case2.substeps == 1
    assert case2.notes["rk4_substeps"] == 4
    assert scheme("paper-case2", **{"simulation.substeps": 6}).scheme == "rk4"
    assert scheme("paper-case2", **{"massive.integrator": "rk4"}).scheme == "rk4"


def test_slack_ticks_fall_back_to_rk4_and_agree_with_it():
    changes = {
        "cables.f_min": 0.0,
        "controller.natural_frequency": 2.0,
        "simulation.duration": 2.5,
        "massive.integrator": "etdrk4",
    }
    s = cdpr.load("paper-case1").override(changes)
    plant = cdpr.make_plant(s, "massive")
    etd = cdpr.simulate(s, plant)
    assert etd.metadata["integration"]["scheme"] == "etdrk4"
    assert etd.slack_events > 0 and plant.fallback_ticks > 0
    rk4 = cdpr.simulate(s.override({"massive.integrator": "rk4"}), "massive")
    assert etd.slack_events == rk4.slack_events
    assert abs(etd.max_tracking_error / rk4.max_tracking_error - 1) < 1e-3


def test_several_etd_steps_per_tick_record_the_outputs_at_the_tick_start():
    """Regression: the record of a tick must hold the tensions of its first step's state, for
    any number of steps (found: with 4 steps the record held the last step's, 0.13 N off)."""
    s = cdpr.load("paper-case1").override(
        {"massive.modes": 16, "simulation.duration": 1.5, "massive.integrator": "etdrk4"}
    )
    reference = cdpr.simulate(
        s.override({"massive.integrator": "rk4", "simulation.substeps": 64}), "massive"
    )
    for steps in (1, 4):
        run = cdpr.simulate(s.override({"simulation.substeps": steps}), "massive")
        assert np.abs(run.tensions_end - reference.tensions_end).max() < 0.02  # N


def test_too_many_steps_per_tick_are_refused_naming_the_highest_frequency_in_hz():
    """Case 2 with 64 modes per cable and a 1 s tick on RK4: the highest mode is the shortest
    cable's 64th axial one, 64 π √(EA/ρA) / L rad/s = 32 √(EA/ρA) / L Hz (L ≈ 4.47 m from
    (10, 0) to the EE's nearest corner at the start, (5.6875, 1.1875)); the estimate adds
    1 % for the coupling to the EE and a little for the shorter chords along the circle."""
    from cdpr.plants import PlantError, make_plant

    scenario = cdpr.load("paper-case2").override(
        {"controller.sample_time": 1.0, "massive.modes": 64, "massive.integrator": "rk4"}
    )
    plant = make_plant(scenario, "massive")
    with pytest.raises(PlantError, match="Hz needs") as info:
        plant.initial_state(scenario.make_trajectory()(0.0)[0])
    shown = float(str(info.value).split("frequency ")[1].split(" Hz")[0])
    length = np.hypot(10.0 - 5.6875, 1.1875)
    axial = 32 * np.sqrt(scenario.cables.EA / scenario.cables.rhoA) / length
    assert 1.0 <= shown / axial <= 1.05


def test_the_documented_spectrum_of_case_2_is_the_plants():
    """docs/model.md: ETD's explicit remainder against the whole plant's largest |λ| (case 2,
    m = 8), as estimated per cable before the coupling margin (``FREQUENCY_MARGIN``)."""
    from cdpr.plants.massive import FREQUENCY_MARGIN

    s = cdpr.load("paper-case2")
    plant = cdpr.make_plant(s, "massive")
    plant.initial_state(s.make_trajectory()(0.0)[0])
    notes = plant.integration.notes
    remainder = notes["omega_remainder"] / FREQUENCY_MARGIN
    whole = spaced(round(notes["omega_max"] / FREQUENCY_MARGIN))
    text = flat_text(DOCS / "model.md")
    assert f"(case 2, m = 8: {remainder:.0f} rad/s, against {whole} rad/s for the whole" in text


def test_the_energy_sentence_quotes_the_energy_table():
    """docs/model.md's "2.6e-5 against 5.4e-8" (ETD at one step per tick against RK4 at its
    automatic 4 substeps, case 2's free vibration over 1 s) is its energy table's pair, which
    tests/test_validation_tables.py computes afresh: three free vibrations of 1 s are too
    long to run here again."""
    header = "| scheme | steps per tick | largest relative energy drift |"
    lines = (DOCS / "model.md").read_text().split(header, 1)[1].splitlines()[2:5]
    drift = {tuple(cells[:2]): float(cells[2]) for cells in map(table_cells, lines)}
    etd, rk4 = (e_notation(drift[key], 1) for key in (("etdrk4", "1"), ("rk4", "4")))
    assert (
        f"as well as RK4 at its automatic step ({etd} against {rk4} in case 2's free vibration "
        "over 1 s, the energy table below)"
    ) in flat_text(DOCS / "model.md")


def test_the_automatic_choice_is_the_one_docs_model_md_gives():
    """The scheme and steps per tick `auto` takes, and the RK4 substeps it weighed, for both
    paper cases at 8 and 16 modes (three ticks of each), as docs/model.md's sentence says."""

    def choice(case, modes):
        s = cdpr.load(case).override({"massive.modes": modes, "simulation.duration": 0.003})
        info = cdpr.simulate(s, "massive").metadata["integration"]
        return info["scheme"], info["substeps"], info["notes"]["rk4_substeps"]

    def told(case, modes):
        scheme, steps, rk4 = choice(case, modes)
        if scheme == "rk4":
            return f"runs {steps} RK4 substep" + ("s" if steps > 1 else "")
        return f"one ETD step instead of {rk4} RK4 substeps" if steps == 1 else f"{steps} ETD steps"

    case2_16 = choice("paper-case2", 16)
    assert case2_16[:2] == ("etdrk4", 1)
    text = flat_text(DOCS / "model.md")
    sentence = (
        f"case 1 at m = 8 {told('paper-case1', 8)}, at m = 16 {told('paper-case1', 16)}; "
        f"case 2 at m = 8 {told('paper-case2', 8)}, at m = 16 one instead of {case2_16[2]}."
    )
    assert sentence in text, sentence
