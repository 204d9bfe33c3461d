"""Massless plant: kernel against reference, RK4 order on a closed-form motion, symmetry."""

import numpy as np
import pytest
from helpers import DOCS, flat_text, mirrored, permuted

import cdpr
from cdpr.integrate import rk4
from cdpr.kernels.massless import massless_rhs
from cdpr.plants.massless import MasslessPlant, rhs_reference

MODEL_MD = DOCS / "model.md"


@pytest.fixture(scope="module")
def robot():
    return cdpr.load("paper-case1").make_robot()


def test_kernel_matches_reference_rhs(robot):
    rng = np.random.default_rng(0)
    for _ in range(50):
        state = np.concatenate(
            [[rng.uniform(15, 25), rng.uniform(2, 8), rng.uniform(-1, 1)], rng.normal(size=3)]
        )
        tensions = rng.uniform(500, 4000, size=4)
        out = np.empty(6)
        massless_rhs(state, tensions, MasslessPlant(robot, 1e-3).params, out)
        ref = rhs_reference(state, tensions, robot, 9.81)
        np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_compiled_tick_matches_reference_integrator(robot):
    plant = MasslessPlant(robot, 1e-3, substeps=3)
    state = np.array([22.0, 5.0, 0.1, 1.0, -2.0, 0.5])
    tensions = np.array([900.0, 1500.0, 2000.0, 1200.0])
    fast = plant.advance(state, tensions)
    slow = rk4(lambda t, y: rhs_reference(y, tensions, robot, 9.81), state, 0.0, 1e-3 / 3, 3)
    np.testing.assert_allclose(fast, slow, rtol=1e-13, atol=1e-13)


def test_rk4_is_fourth_order_on_uniform_circular_motion():
    """g = 0, one cable at the EE centre with constant tension T: the EE circles the anchor
    at radius l with speed √(T l / M), a closed-form motion through the nonlinear W(pose)."""
    anchors = np.array([[0.0, 0.0], [40.0, 0.0], [40.0, 10.0], [0.0, 10.0]])
    robot = cdpr.Robot(anchors, np.zeros((4, 2)), 20.0, 0.8)
    radius, tension = 5.0, 1000.0
    speed = np.sqrt(tension * radius / robot.mass)
    omega = speed / radius
    duration = 1.0
    errors, steps = [], [25, 50, 100, 200, 400]
    for n in steps:
        plant = MasslessPlant(robot, duration / n, substeps=1, gravity=0.0)
        state = np.array([radius, 0.0, 0.0, 0.0, speed, 0.0])
        for _ in range(n):
            state = plant.advance(state, np.array([tension, 0.0, 0.0, 0.0]))
        exact = radius * np.array([np.cos(omega * duration), np.sin(omega * duration)])
        errors.append(np.linalg.norm(state[:2] - exact))
    slope = np.polyfit(np.log(duration / np.array(steps)), np.log(errors), 1)[0]
    # docs/model.md's "RK4 order 4.1", to its printed digit (measured 4.09)
    assert f"RK4 order {slope:.1f} on a closed-form circular motion" in flat_text(MODEL_MD)


@pytest.fixture(scope="module")
def case1_result():
    return cdpr.simulate(cdpr.load("paper-case1"), "massless")


def test_case1_massless_tracks_as_documented_and_within_the_limits(case1_result):
    """docs/model.md: \"max error 1.32 mm with tensions 894–3141 N\" (to their last digit:
    measured 1.3238 mm, 893.99 and 3140.90 N)."""
    r = case1_result
    assert r.status == "ok"
    tensions = r.tensions_commanded
    assert (
        f"`paper-case1` massless max error {1e3 * r.max_tracking_error:.2f} mm with tensions "
        f"{tensions.min():.0f}–{tensions.max():.0f} N"
    ) in flat_text(MODEL_MD)
    assert r.tensions_commanded.min() >= 500.0 - 1e-9
    assert r.tensions_commanded.max() <= 4000.0 + 1e-9
    assert r.infeasible_ticks == 0
    assert r.t[-1] == pytest.approx(2.975, abs=1e-12)  # the first tick at or after 2.9748 s


def test_mirrored_robot_gives_mirrored_results(case1_result):
    r = case1_result
    m = cdpr.simulate(mirrored(cdpr.load("paper-case1"), 20.0), "massless")
    np.testing.assert_allclose(m.pose[:, 0], 40.0 - r.pose[:, 0], atol=1e-9)
    np.testing.assert_allclose(m.pose[:, 1], r.pose[:, 1], atol=1e-9)
    np.testing.assert_allclose(m.pose[:, 2], -r.pose[:, 2], atol=1e-9)
    np.testing.assert_allclose(m.tensions_commanded, r.tensions_commanded, atol=1e-6)


def test_permuted_cables_give_permuted_tensions(case1_result):
    order = [2, 0, 3, 1]
    p = cdpr.simulate(permuted(cdpr.load("paper-case1"), order), "massless")
    np.testing.assert_allclose(p.pose, case1_result.pose, atol=1e-9)
    np.testing.assert_allclose(
        p.tensions_commanded, case1_result.tensions_commanded[:, order], atol=1e-6
    )
