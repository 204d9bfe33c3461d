"""Statics of the Galerkin cable against Irvine's elastic catenary."""

import numpy as np
import pytest
from helpers import DOCS, e_notation, flat_text
from massive_helpers import model_for

import cdpr
from cdpr.cable import catenary, unstretched_length
from cdpr.plants import equilibrium, massive_reference
from cdpr.plants.equilibrium import solve_cable, static_equilibrium
from cdpr.plants.massive_model import CableInput

MODES = [2, 4, 8, 16]
MODEL_MD = DOCS / "model.md"
LIGHT = {"EA": 150360.0 * 100, "rhoA": 4.19e-2 / 100}
"""Light, stiff cables (EA × 100, ρA / 100): near the massless limit."""


def newton_calls(monkeypatch) -> list[tuple[str, int, float]]:
    """Every Newton solve of a cable at a given tension the equilibrium runs from now on (the
    compiled ones), recorded as (what it solves, its steps, the error it stopped at): one
    evaluation of the statics per step (a halved step would count once more; none is halved
    in the paper's cases)."""
    calls, solve = [], equilibrium._solve_for_tension

    def counted(kernel, q0, tension, x, params):
        solved = solve(kernel, q0, tension, x, params)
        calls.append((f"the cable at {tension:.6g} N", solved[1] - 1, solved[2]))
        return solved

    monkeypatch.setattr(equilibrium, "_solve_for_tension", counted)
    return calls


def start_equilibrium(case, consistent=True, **cable):
    """The model (m = 8) and static equilibrium at the start pose of ``case``."""
    scenario = cdpr.load(case)
    model = model_for(scenario.make_robot(), modes=8, consistent=consistent, **cable)
    pose = scenario.make_trajectory()(0.0)[0]
    return model, pose, static_equilibrium(model, pose, 500.0, 4000.0)


def direct_difference(model, q0, bend, lengths, excess):
    """``axial_force`` with the strain as the direct difference |∂p/∂σ|/L − 1 (what the
    cancellation-free form replaced)."""
    slope = q0[:, None, :] + bend
    stretch = np.linalg.norm(slope, axis=-1)
    tension = model.cable.EA * (stretch / lengths[:, None] - 1.0)
    if model.tension_only:
        tension = np.maximum(tension, 0.0)
    return tension, tension[..., None] * slope / stretch[..., None]


def single_cable(span, tension, consistent, modes):
    """Galerkin cable with both ends fixed, unstretched length from the catenary at ``tension``."""
    cat = unstretched_length(span, tension, 150360.0, 4.19e-2, 9.81)
    model = model_for(modes=modes, consistent=consistent)
    q, st = solve_cable(model, np.asarray(span), cat.unstretched_length, np.zeros((modes, 2)))
    middle = model.basis.shape(np.asarray(span), q, [0.5])[0]
    return cat, st, middle


def sag(point, span):
    """Distance of a point from the chord from the origin to ``span`` [m]."""
    span = np.asarray(span)
    return abs(span[0] * point[1] - span[1] * point[0]) / np.linalg.norm(span)


@pytest.mark.parametrize("consistent", [True, False])
@pytest.mark.parametrize("span", [(20.0, 0.0), (17.25, 4.75)])
def test_end_tension_and_sag_converge_to_the_catenary(consistent, span):
    tension_errors, sag_errors = [], []
    for m in MODES:
        cat, st, middle = single_cable(span, 500.0, consistent, m)
        tension_errors.append(abs(np.linalg.norm(st.end_force) - cat.end_tension) / 500.0)
        exact_middle = cat.positions(cat.unstretched_length / 2)
        sag_errors.append(
            abs(sag(middle, span) - sag(exact_middle, span)) / sag(exact_middle, span)
        )
    assert all(b < a for a, b in zip(tension_errors, tension_errors[1:], strict=False))
    assert tension_errors[-1] < 0.005 and sag_errors[-1] < 0.005
    # sag converges like m⁻³ (the sine series of a near-parabolic shape)
    assert np.polyfit(np.log(MODES), np.log(sag_errors), 1)[0] < -2.5
    slope = np.polyfit(np.log(MODES), np.log(tension_errors), 1)[0]
    if consistent:  # ∫n + ρA L g/2 is the exact end force of the Galerkin statics: like m⁻³
        assert slope < -2.5 and tension_errors[-1] < 1e-6
    else:  # the end value of the truncated series converges like 1/m
        assert -1.3 < slope < -0.7


@pytest.mark.parametrize("case", ["paper-case1", "paper-case2"])
@pytest.mark.parametrize("consistent", [True, False])
def test_robot_equilibrium_is_static_and_matches_the_catenary(case, consistent, monkeypatch):
    """The start equilibrium (m = 8): its residual below docs/model.md's 1e-10 m/s² (Round-off;
    measured 1.2e-11 to 3.3e-11, and 8.6e-12 to 2.7e-11 by the NumPy reference), where the
    strain as the direct difference |∂p/∂σ|/L − 1 leaves more at the same state (the NumPy
    reference's accelerations; measured 2.9e-10 to 1.2e-9); the EE balanced, each cable a
    catenary, the tensions near the ICF's."""
    model, pose, eq = start_equilibrium(case, consistent)
    robot = model.robot
    split, lengths = 1e-10, eq.unstretched_lengths
    assert eq.residual < split
    reference = massive_reference.rhs_reference(model, eq.state, lengths, CableInput.LENGTH)
    assert np.abs(reference[3:]).max() < split
    with monkeypatch.context() as patch:
        patch.setattr(massive_reference, "axial_force", direct_difference)
        direct = massive_reference.rhs_reference(model, eq.state, lengths, CableInput.LENGTH)
    assert np.abs(direct[3:]).max() > split
    assert (
        "at the paper's start equilibria (m = 8) it leaves a residual below 1e-10 m/s², where "
        "the direct difference |∂p/∂σ|/L − 1 leaves more"
    ) in flat_text(MODEL_MD)
    # EE balance: the cables carry the weight, no net moment (measured at most 1.9e-11 N)
    r = robot.attachment_vectors(pose)
    net = eq.end_forces.sum(axis=0) - np.array([0.0, robot.mass * 9.81])
    moment = np.sum(r[:, 0] * eq.end_forces[:, 1] - r[:, 1] * eq.end_forces[:, 0])
    assert np.abs(net).max() < 1e-10 and abs(moment) < 1e-10
    # each cable is an elastic catenary between its anchor and attachment
    chords = model.chords(pose)
    tolerance = 1e-7 if consistent else 2e-4
    for i in range(robot.n_cables):
        cat = catenary(chords[i], eq.unstretched_lengths[i], 150360.0, 4.19e-2, 9.81)
        error = np.linalg.norm(-eq.end_forces[i] - np.array(cat.end_force)) / cat.end_tension
        assert error < tolerance
    # tensions stay near the massless static distribution (the catenary adds the cable weight)
    icf = cdpr.improved_closed_form(
        robot.structure_matrix(pose), np.array([0, robot.mass * 9.81, 0]), 500.0, 4000.0
    )
    assert np.abs(eq.tensions - icf.forces).max() < 0.01 * icf.forces.max()
    # shapes run from the anchor to the attachment point
    np.testing.assert_allclose(eq.shapes[:, 0], robot.anchors, atol=1e-12)
    np.testing.assert_allclose(eq.shapes[:, -1], pose[:2] + r, atol=1e-12)


@pytest.mark.parametrize("case", ["paper-case1", "paper-case2"])
def test_light_stiff_cables_reach_their_equilibrium(case, monkeypatch):
    """EA × 100 and ρA / 100 (near the massless limit): round-off in the axial force stalls
    Newton about 1e4 times higher than for the paper's cables (the ratio of the largest errors
    its last solves stop at, within a decade of it: measured 7.0e3 in case 1, 1.1e4 in case
    2); the equilibrium is still the catenary's, to
    docs/model.md's 1e-7 (measured 2.0e-8 and 2.9e-8, 2.3e-8 on an earlier build; residuals
    7.0e-10 and 2.9e-9 m/s²)."""
    calls = newton_calls(monkeypatch)
    robot = cdpr.load(case).make_robot()
    start_equilibrium(case)
    paper = max(error for _, _, error in calls[-robot.n_cables :])
    model, pose, eq = start_equilibrium(case, **LIGHT)
    light = max(error for _, _, error in calls[-robot.n_cables :])
    text = flat_text(MODEL_MD)
    assert 1e3 < light / paper < 1e5 and "stall 1e4 times higher than the paper's" in text
    assert eq.residual < 1e-8
    chords = model.chords(pose)
    worst, bound = 0.0, 1e-7
    for i in range(robot.n_cables):
        cat = catenary(chords[i], eq.unstretched_lengths[i], LIGHT["EA"], LIGHT["rhoA"], 9.81)
        error = np.linalg.norm(-eq.end_forces[i] - np.array(cat.end_force)) / cat.end_tension
        worst = max(worst, error)
    assert worst < bound
    assert f"equilibrium matches the catenary to {e_notation(bound)}, a test" in text


def test_newton_takes_the_documented_steps(monkeypatch):
    """docs/model.md's count of Newton steps at the paper's start equilibria (m = 8, both end
    forces): 1-4 per cable and solve, 2.3-2.6 on average (measured 2.30, 2.40, 2.58, 2.58),
    each cable solved 5-6 times while the end-force directions settle (from a taut string
    first, then from its last shape)."""
    steps, means, solves = [], [], []
    calls = newton_calls(monkeypatch)
    for case in ("paper-case1", "paper-case2"):
        for consistent in (True, False):
            calls.clear()
            model, _, _ = start_equilibrium(case, consistent)
            counts = [count for what, count, _ in calls if what.startswith("the cable at")]
            assert len(counts) == len(calls) and len(counts) % model.n == 0
            steps += counts
            means.append(np.mean(counts))
            solves.append(len(counts) // model.n)
    assert (
        f"{min(steps)}–{max(steps)} Newton steps per cable and solve ({min(means):.1f}–"
        f"{max(means):.1f} on average in the paper's cases, each cable solved {min(solves)}–"
        f"{max(solves)} times while the end-force directions settle)"
    ) in flat_text(MODEL_MD)


def test_more_quadrature_points_do_not_change_the_closed_loop():
    base = cdpr.load("paper-case1").override({"simulation.duration": 1.0})
    runs = [
        cdpr.simulate(base.override({"massive.quadrature_points": q}), "massive") for q in (20, 40)
    ]
    # measured 7.1e-13 m and 6.9e-7 N (docs/model.md: "changes by 1e-12 m")
    assert abs(runs[0].max_tracking_error - runs[1].max_tracking_error) < 5e-12
    assert np.abs(runs[0].tensions_end - runs[1].tensions_end).max() < 5e-6


FIELDS = ("length", "modes", "end_force", "d_end_force", "anchor_tension", "d_anchor_tension")
"""The fields of a ``CableResponse``."""


@pytest.mark.parametrize("modes", [4, 16])
def test_the_compiled_cable_response_is_the_readable_one(modes):
    """The compiled solve of a cable at a given tension (Newton's method and the derivatives
    of the solved statics) against the readable one, on cables steep and flat, light and
    heavy (10× ρA), both end forces, from the taut string and warm: every field to 1e-12
    relative (measured ≤ 1.7e-13; the two solve their linear systems in different orders of
    operations, and may stop one evaluation apart at the stopping test's threshold)."""
    robot = cdpr.load("paper-case1").make_robot()
    for rhoA, consistent in ((4.19e-2, True), (4.19e-1, True), (4.19e-2, False)):
        model = model_for(robot, modes=modes, consistent=consistent, rhoA=rhoA)
        for chord, tension in (((3.0, -2.0), 500.0), ((-6.0, 1.0), 900.0), ((0.5, -4.0), 1500.0)):
            q0 = np.array(chord)
            readable = equilibrium.cable_response(model, q0, tension)
            warm = (readable.modes * 1.01, readable.length * (1 + 1e-4))
            for start in ((None, None), warm):
                compiled = equilibrium.compiled_cable_response(model, q0, tension, *start)
                for field in FIELDS:
                    a = np.asarray(getattr(readable, field))
                    b = np.asarray(getattr(compiled, field))
                    assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max(), (field, start)


def test_a_compiled_cable_too_heavy_for_its_tension_is_the_readable_error():
    """A cable far too heavy for its end tension (1 N on a 10 m span, ρA × 1000): the compiled
    and readable solves end in the same EquilibriumError, naming the cable's tension."""
    robot = cdpr.load("paper-case1").make_robot()
    model = model_for(robot, modes=4, consistent=True, rhoA=41.9)
    q0 = np.array([10.0, 0.0])
    with pytest.raises(equilibrium.EquilibriumError) as readable:
        equilibrium.cable_response(model, q0, 1.0)
    with pytest.raises(equilibrium.EquilibriumError) as compiled:
        equilibrium.compiled_cable_response(model, q0, 1.0)
    assert str(compiled.value) == str(readable.value) and "the cable at 1 N" in str(readable.value)
