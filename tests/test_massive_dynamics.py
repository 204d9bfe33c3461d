"""Dynamics of the massive plant: modal frequencies, energy, limits, symmetry, convergence."""

import re
from pathlib import Path

import numpy as np
import pytest
from helpers import as_printed, flat_text, mirrored, permuted, rounded_up, table_cells
from massive_helpers import model_for
from references import irvine_symmetric_roots

import cdpr
from cdpr.integrate import rk4
from cdpr.plants.equilibrium import cable_for_tension
from cdpr.plants.massive_model import CableInput
from cdpr.plants.massive_reference import rhs_reference

EA, RHOA, G = 150360.0, 4.19e-2, 9.81


def test_small_oscillations_have_the_frequencies_of_a_taut_cable():
    """Cable of 20 m at 500 N, ends fixed, m = 16: axial kπ√(EA/ρA)/L; transverse kπ c/l with
    c = √(H l / (ρA L)), the symmetric ones shifted by sag (Irvine–Caughey): docs/model.md's
    λ² = 0.081 and the shift of mode 1, +0.33 % (the reference's +0.331 %, the model's
    +0.332 %), to their printed digits."""
    span, tension, m = np.array([20.0, 0.0]), 500.0, 16
    model = model_for(modes=m)
    length, q, st = cable_for_tension(model, span, tension)
    omega2, vectors = np.linalg.eig(-2 * st.jacobian)  # q̈ = 2 A(q) with ends fixed
    omega = np.sqrt(omega2.real)
    shapes = vectors.real.reshape(m, 2, -1)
    axial = (shapes[:, 0] ** 2).sum(axis=0) / (shapes**2).sum(axis=(0, 1)) > 0.5
    measured_axial = np.sort(omega[axial])[:3]
    measured_transverse = np.sort(omega[~axial])[:3]

    h, chord = st.end_force[0], span[0]
    expected_axial = np.arange(1, 4) * np.pi * np.sqrt(EA / RHOA) / length
    c = np.sqrt(h * chord / (RHOA * length))
    lambda2 = (RHOA * G * length / h) ** 2 * EA / h
    b1, b3 = irvine_symmetric_roots(lambda2, 2)
    expected_transverse = np.array([b1, 2 * np.pi, b3]) * c / chord
    np.testing.assert_allclose(measured_axial, expected_axial, rtol=0.01)
    np.testing.assert_allclose(measured_transverse, expected_transverse, rtol=0.01)
    # the figures are far better than 1 %: record how much
    assert np.abs(measured_axial / expected_axial - 1).max() < 1e-4
    assert np.abs(measured_transverse / expected_transverse - 1).max() < 1e-4
    # and the sag shift of the first mode is resolved, to the digits the document prints
    shift = 100 * (b1 / np.pi - 1)  # [%]
    assert f"(λ² = {lambda2:.3f} here, shifting mode 1 by +{shift:.2f} %)" in flat_text(MODEL_MD)
    assert as_printed(100 * (measured_transverse[0] / (np.pi * c / chord) - 1), f"{shift:.2f}")


def free_vibration_energy(end_force, modes, substeps="auto"):
    s = cdpr.load("paper-case1").override(
        {
            "simulation.duration": 1.0,
            "massive.end_force": end_force,
            "massive.modes": modes,
            "simulation.substeps": substeps,
        }
    )
    plant = cdpr.make_plant(s, "massive")
    y = plant.initial_state(np.array([22.5, 5.0, 0.0]))
    y[0] += 0.05
    lengths = plant.initial_lengths
    energies = [sum(plant.energy(y, lengths).values())]
    for _ in range(1000):
        y = plant.advance_lengths(y, lengths)
        energies.append(sum(plant.energy(y, lengths).values()))
    energies = np.array(energies)
    return np.abs(energies - energies[0]).max() / abs(energies[0])


def test_energy_is_conserved_with_the_consistent_end_force():
    assert free_vibration_energy("consistent", 8) < 1e-6


def test_energy_error_of_the_paper_end_force_falls_with_modes():
    errors = [free_vibration_energy("paper", m) for m in (2, 4, 8)]
    assert errors[0] > errors[1] > errors[2]
    assert 5e-5 < errors[1] < 2e-4  # about 1e-4 at m = 4, as measured outside the project
    # it is a property of the formulation, not of the time step
    assert free_vibration_energy("paper", 4, substeps=8) == pytest.approx(errors[1], rel=0.05)


def test_reduced_cable_mass_recovers_the_massless_plant():
    """ρA / 1000 with the exact length law: the massless plant's path to 0.031 mm, and with
    the paper's law 14.571 mm off it (the law's own error; docs/model.md, departures)."""
    s = cdpr.load("paper-case1")
    massless = cdpr.simulate(s, "massless")
    for law, documented in (("exact", 0.031e-3), ("paper", 14.571e-3)):
        light = cdpr.simulate(
            s.override({"cables.rhoA": 4.19e-5, "massive.modes": 2, "massive.length_law": law}),
            "massive",
        )
        off = np.abs(light.pose[:, :2] - massless.pose[:, :2]).max()
        assert off == pytest.approx(documented, rel=0.02)  # measured 0.0310, 14.5707 mm


@pytest.fixture(scope="module")
def case1_massive():
    return cdpr.simulate(cdpr.load("paper-case1"), "massive")


def test_mirrored_robot_gives_mirrored_massive_results(case1_massive):
    r = case1_massive
    m = cdpr.simulate(mirrored(cdpr.load("paper-case1"), 20.0), "massive")
    np.testing.assert_allclose(m.pose[:, 0], 40.0 - r.pose[:, 0], atol=1e-8)
    np.testing.assert_allclose(m.pose[:, 1:], r.pose[:, 1:] * [1, -1], atol=1e-8)
    np.testing.assert_allclose(m.tensions_end, r.tensions_end, atol=1e-5)


def test_permuted_cables_give_permuted_massive_outputs(case1_massive):
    order = [3, 1, 0, 2]
    p = cdpr.simulate(permuted(cdpr.load("paper-case1"), order), "massive")
    np.testing.assert_allclose(p.pose, case1_massive.pose, atol=1e-8)
    np.testing.assert_allclose(p.tensions_end, case1_massive.tensions_end[:, order], atol=1e-5)
    np.testing.assert_allclose(p.shapes, case1_massive.shapes[:, order], atol=1e-8)


def test_length_law_follows_the_chord_at_every_stage():
    """One tick of the plant equals RK4 on the reference RHS with the tension input (L from the
    current chord at each stage), and differs from holding L at its value at the tick start."""
    s = cdpr.load("paper-case1").override({"simulation.substeps": 2})
    plant = cdpr.make_plant(s, "massive")
    y = plant.initial_state(np.array([22.5, 5.0, 0.0]))
    y[3:5] = [0.0, 12.0]  # moving at the paper's top speed
    tensions = np.array([1500.0, 1200.0, 2600.0, 2400.0])
    tick = plant.advance(y, tensions)
    reference = rk4(
        lambda t, x: rhs_reference(plant.model, x, tensions, CableInput.TENSION_PAPER),
        y,
        0.0,
        5e-4,
        2,
    )
    np.testing.assert_allclose(tick, reference, rtol=1e-11, atol=1e-11)
    held = plant.advance_lengths(y, plant.model.lengths(y[:3], tensions, plant.kind))
    assert np.abs(held[3:5] - tick[3:5]).max() > 100 * np.abs(tick[3:5] - reference[3:5]).max()


def test_holding_lengths_over_a_tick_is_a_different_plant(case1_massive):
    """Guard against evaluating the length law once per tick: that plant's case-1 error is
    several times larger (measured: 3.8× at the default gains)."""

    class HeldLengths:
        name = "massive-held-lengths"

        def __init__(self, plant):
            self.plant = plant
            self.integration = plant.integration

        def initial_state(self, pose):
            state = self.plant.initial_state(pose)
            self.integration = self.plant.integration
            return state

        def _lengths(self, y, tensions):
            return self.plant.model.lengths(y[:3], tensions, self.plant.kind)

        def advance(self, y, tensions):
            return self.plant.advance_lengths(y, self._lengths(y, tensions))

        def outputs(self, y, tensions):
            return self.plant.outputs_lengths(y, self._lengths(y, tensions))

        def pose_velocity(self, y):
            return self.plant.pose_velocity(y)

        def cable_shapes(self, y, points):
            return self.plant.cable_shapes(y, points)

    s = cdpr.load("paper-case1")
    held = cdpr.simulate(s, HeldLengths(cdpr.make_plant(s, "massive")))
    assert held.max_tracking_error > 2.5 * case1_massive.max_tracking_error


MODEL_MD = Path(__file__).parents[1] / "docs" / "model.md"
MODES = (2, 4, 8, 16, 32)


def documented_convergence(case: str) -> tuple[str, dict[str, list[str]]]:
    """docs/model.md's closed-loop table of ``case`` ("Case 1 (massless: 1.324 mm):" and
    the rows under it): the massless figure and {end force: the figures for MODES} [mm]."""
    label = f"Case {case[-1]} (massless: "
    lines = MODEL_MD.read_text().split(label, 1)[1].splitlines()
    massless = lines[0].split(" mm")[0]
    rows = {}
    for line in lines[1:8]:
        cells = table_cells(line)
        if cells[0] in ("consistent", "paper"):
            rows[cells[0]] = cells[1:]
    assert set(rows) == {"consistent", "paper"} and all(len(r) == len(MODES) for r in rows.values())
    return massless, rows


@pytest.mark.parametrize("case", ["paper-case1", "paper-case2"])
def test_closed_loop_converges_in_modes_as_the_validation_table_says(case):
    """docs/model.md's closed-loop table (default gains), each figure to its last digit: the
    consistent end force is settled at m = 2 already; the paper's approaches the same value
    like 1/m (the gap halves when m doubles)."""
    s = cdpr.load(case)
    massless, rows = documented_convergence(case)
    assert as_printed(1e3 * cdpr.simulate(s, "massless").max_tracking_error, massless)
    errors = {}
    for end_force, figures in rows.items():
        errors[end_force] = np.array(
            [
                1e3
                * cdpr.simulate(
                    s.override({"massive.modes": m, "massive.end_force": end_force}), "massive"
                ).max_tracking_error
                for m in MODES
            ]
        )
        for m, value, figure in zip(MODES, errors[end_force], figures, strict=True):
            assert as_printed(value, figure), (end_force, m, value, figure)
    consistent, paper = errors["consistent"], errors["paper"]
    limit = consistent[-1]
    assert np.abs(consistent - limit).max() < 1e-3 * limit
    gaps = limit - paper
    assert np.all(gaps > 0)
    np.testing.assert_allclose(gaps[1:-1] / gaps[2:], 2.0, rtol=0.15)  # from m = 4 on
    if case != "paper-case1":
        return
    text = flat_text(MODEL_MD)
    listed = ", ".join(f"{g:.1f}" for g in gaps[:4]) + f" and {gaps[4]:.2f} mm"
    assert f"in case 1 the gap is {listed}" in text
    low, settled = 100 * gaps[2] / limit, 100 * abs(consistent[0] - limit) / limit  # [%]
    assert f"like 1/m, {low:.1f} % low at m = 8 in case 1" in text
    assert f"the consistent form is within {rounded_up(settled, 2)} % at m = 2" in text
    assert abs(consistent[1] - limit) < 1e-4 * limit  # "m = 4 gives the same error to 0.01 %"
    needed = gaps[3] * MODES[3] / (0.01 * limit)  # the 1/m rate from m = 16
    assert f"the paper's form would need about m = {round(needed, -1):.0f} for 1 %" in text


def test_plant_step_convergence_is_fourth_order():
    s = cdpr.load("paper-case1").override({"simulation.duration": 0.5})
    fine = cdpr.simulate(s.override({"simulation.substeps": 128}), "massive")
    steps = [8, 16, 32]
    errors = [
        np.abs(
            cdpr.simulate(s.override({"simulation.substeps": k}), "massive").tensions_end
            - fine.tensions_end
        ).max()
        for k in steps
    ]
    slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert slope == pytest.approx(-4.0, abs=0.4)


def test_automatic_step_is_converged_on_what_users_read():
    """At the plant's own scheme and step, EE path and end tensions agree with RK4 at 8× the
    substeps RK4 itself would need."""
    for case in ("paper-case1", "paper-case2"):
        s = cdpr.load(case).override({"simulation.duration": 1.0})
        auto = cdpr.simulate(s, "massive")
        rk4 = auto.metadata["integration"]["notes"]["rk4_substeps"]
        fine = cdpr.simulate(
            s.override({"massive.integrator": "rk4", "simulation.substeps": 8 * rk4}), "massive"
        )
        assert np.abs(auto.pose[:, :2] - fine.pose[:, :2]).max() < 1e-6
        assert np.abs(auto.tensions_end - fine.tensions_end).max() < 0.1  # N, of ~3000 N


def test_prescribed_tensions_open_loop():
    s = cdpr.load("paper-case1").override({"simulation.duration": 0.3})
    pose = np.array([22.5, 5.0, 0.0])
    robot = s.make_robot()
    static = cdpr.improved_closed_form(
        robot.structure_matrix(pose), np.array([0.0, robot.mass * 9.81, 0.0]), 500.0, 4000.0
    )

    def tensions(t):
        return static.forces * (1 + 0.1 * np.sin(20 * t))

    # massless: the static distribution holds the EE exactly at rest
    still = cdpr.simulate(s, "massless", open_loop=lambda t: static.forces)
    assert still.max_tracking_error < 1e-12
    # massive: the same as stepping the plant by hand with those forces
    r = cdpr.simulate(s, "massive", open_loop=tensions)
    assert r.metadata["open_loop"].startswith("prescribed")
    plant = cdpr.make_plant(s, "massive")
    y = plant.initial_state(pose)
    for k in range(len(r.t) - 1):
        np.testing.assert_array_equal(r.tensions_commanded[k], tensions(k * 1e-3))
        y = plant.advance(y, tensions(k * 1e-3))
    np.testing.assert_array_equal(r.pose[-1], y[:3])
    assert r.max_tracking_error > 1e-3  # the ±10 % force modulation moves the EE


@pytest.mark.slow
def test_step_frequency_bounds_the_whole_plants_spectrum():
    """The per-cable estimate (times its 1 % margin for the coupling to the EE) is above the
    largest |λ| of the whole plant's Jacobian in both paper cases, m = 2 and 8, both end
    forces; the coupling adds at most docs/model.md's 0.2 % to the per-cable estimate
    (rounded up from the measured 0.166 %, case 1 at m = 2)."""
    from cdpr.plants.massive import FREQUENCY_MARGIN

    added = []
    for case in ("paper-case1", "paper-case2"):
        for modes in (2, 8):
            for end_force in ("consistent", "paper"):
                changes = {"massive.modes": modes, "massive.end_force": end_force}
                s = cdpr.load(case).override(changes)
                plant = cdpr.make_plant(s, "massive")
                plant.initial_state(s.make_trajectory()(0.0)[0])
                eq = plant.start
                jacobian = plant.jacobian(eq.state, eq.unstretched_lengths)
                whole = np.abs(np.linalg.eigvals(jacobian)).max()
                estimate = plant.highest_frequency(eq)
                assert whole <= estimate <= FREQUENCY_MARGIN * whole, (case, modes, end_force)
                added.append(100 * (whole * FREQUENCY_MARGIN / estimate - 1))  # [%]
    assert FREQUENCY_MARGIN == 1.01
    assert (
        f"times {FREQUENCY_MARGIN} for the coupling to the EE (which adds at most "
        f"{rounded_up(max(added), 1)} % in the paper's cases"
    ) in flat_text(MODEL_MD)


@pytest.mark.parametrize(
    ("case", "stable", "diverges_at"),
    [("paper-case1", 8, None), ("paper-case2", 2, "case 2 diverges at {:.3f} s;")],
)
def test_one_rk4_step_per_1_ms_tick_holds_the_papers_modes_up_to_its_limit(
    case, stable, diverges_at
):
    """docs/model.md's departure: the paper's solver (RK4, one 1 ms step per tick) holds case 1
    up to m = 8 and case 2 up to m = 2 (ω h = 2.73 in both); one mode more and the whole run
    leaves RK4's stability interval on the imaginary axis, |ω h| ≤ 2√2 (the scheme's, not
    cdpr's), as the plant's spectrum says: case 2 diverges at 0.011 s (measured 0.0110 s, to
    its printed digits). Case 1's mode is just beyond the interval and grows so slowly that
    round-off decides whether its 3 s run diverges (at 2.957 s here, not at all after a 1e-9 m
    offset of the start): only its step is asserted."""
    import warnings

    text = flat_text(MODEL_MD)
    for modes in (stable, stable + 1):
        s = cdpr.load(case).override(
            {"massive.modes": modes, "massive.integrator": "rk4", "simulation.substeps": 1}
        )
        plant = cdpr.make_plant(s, "massive")
        plant.initial_state(s.make_trajectory()(0.0)[0])
        omega_h = plant.integration.notes["omega_step"]
        assert (omega_h <= 2 * np.sqrt(2)) == (modes == stable), (modes, omega_h)
        if modes == stable:
            assert f"up to m = 2 (ω h = {omega_h:.2f}, within 2√2)" in text
            if case == "paper-case1":  # the energy table's automatic step at m = 8
                assert f"up to m = 8, where ω h reaches {omega_h:.2f}, near its limit" in text
        with warnings.catch_warnings():  # the unstable step's own warning
            warnings.filterwarnings("ignore", ".*exceeds RK4's stability limit")
            if modes == stable:
                assert cdpr.simulate(s, "massive").status == "ok"
                continue
            if diverges_at is None:
                continue
            with pytest.raises(cdpr.SimulationError, match="runaway in RK4") as info:
                cdpr.simulate(s, "massive")
        t = float(re.search(r"at t = ([\d.]+) s", str(info.value)).group(1))
        assert diverges_at.format(t) in text


def test_cable_damping_drags_on_the_closed_loop_as_the_departures_table_says():
    """docs/model.md, departures: case 1 at ωn = 10, the PID's largest error 22.1 mm without
    damping, 25.5 mm at c = 0.1 and 154 mm at 1 N·s/m² (each to its last digit; measured
    22.117, 25.475, 154.36 mm)."""
    base = cdpr.load("paper-case1").override({"controller.natural_frequency": 10.0})
    for damping, documented, digit in ((0.0, 22.1, 0.1), (0.1, 25.5, 0.1), (1.0, 154.0, 1.0)):
        run = cdpr.simulate(base.override({"cables.damping": damping}), "massive")
        assert abs(1e3 * run.max_tracking_error - documented) <= digit / 2, damping
