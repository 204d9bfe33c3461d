"""Statics of the Galerkin cable against Irvine's elastic catenary."""

import numpy as np
import pytest
from massive_helpers import model_for

import cdpr
from cdpr.cable import catenary, unstretched_length
from cdpr.plants.equilibrium import solve_cable, static_equilibrium

MODES = [2, 4, 8, 16]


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
def test_robot_equilibrium_is_static_and_matches_the_catenary(case, consistent):
    scenario = cdpr.load(case)
    robot = scenario.make_robot()
    model = model_for(robot, modes=8, consistent=consistent)
    pose = scenario.make_trajectory()(0.0)[0]
    eq = static_equilibrium(model, pose, 500.0, 4000.0)
    assert eq.residual < 1e-10  # measured 1.2e-11 to 3.3e-11 m/s² (docs/model.md, Round-off)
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
def test_light_stiff_cables_reach_their_equilibrium(case):
    """EA × 100 and ρA / 100 (near the massless limit): round-off in the axial force stalls
    Newton 1e4 times higher than for the paper's cables; the equilibrium is still the
    catenary's (measured 1.1e-8 and 2.3e-8; residuals 7.0e-10 and 2.9e-9 m/s²)."""
    scenario = cdpr.load(case)
    robot = scenario.make_robot()
    EA, rhoA = 150360.0 * 100, 4.19e-2 / 100
    model = model_for(robot, modes=8, EA=EA, rhoA=rhoA)
    pose = scenario.make_trajectory()(0.0)[0]
    eq = static_equilibrium(model, pose, 500.0, 4000.0)
    assert eq.residual < 1e-8
    chords = model.chords(pose)
    for i in range(robot.n_cables):
        cat = catenary(chords[i], eq.unstretched_lengths[i], EA, rhoA, 9.81)
        error = np.linalg.norm(-eq.end_forces[i] - np.array(cat.end_force)) / cat.end_tension
        assert error < 1e-7


def test_more_quadrature_points_do_not_change_the_closed_loop():
    base = cdpr.load("paper-case1").override({"simulation.duration": 1.0})
    runs = [
        cdpr.simulate(base.override({"massive.quadrature_points": q}), "massive") for q in (20, 40)
    ]
    # measured 7.1e-13 m and 6.9e-7 N (docs/model.md: "changes by 1e-12 m")
    assert abs(runs[0].max_tracking_error - runs[1].max_tracking_error) < 5e-12
    assert np.abs(runs[0].tensions_end - runs[1].tensions_end).max() < 5e-6
