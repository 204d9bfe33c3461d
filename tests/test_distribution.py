"""Force distribution: exactness of W T = w, agreement with the exact bounded optimum."""

from pathlib import Path

import numpy as np
import pytest
from helpers import flat_text
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from reference_solutions import bounded_optimum_redundancy_one

from cdpr import Robot, closed_form, improved_closed_form

F_MIN, F_MAX = 500.0, 4000.0


@st.composite
def robot_pose_wrench(draw):
    """A robot with anchors around a frame, an EE inside it, a pose and a wrench."""
    width = draw(st.floats(2.0, 60.0))
    height = draw(st.floats(2.0, 30.0))
    corners = np.array([[0, 0], [width, 0], [width, height], [0, height]], dtype=float)
    jitter = np.array(draw(st.lists(st.floats(-0.1, 0.1), min_size=8, max_size=8)))
    anchors = corners + jitter.reshape(4, 2) * [width, height]
    size = draw(st.floats(0.05, 0.2)) * min(width, height)
    attachments = (anchors - anchors.mean(axis=0)) / np.abs(anchors - anchors.mean(axis=0)).max()
    attachments = attachments * size / 2
    y = draw(st.floats(0.3, 0.7)) * width
    z = draw(st.floats(0.3, 0.7)) * height
    theta = draw(st.floats(-0.3, 0.3))
    robot = Robot(anchors, attachments, 20.0, 0.8)
    wrench = np.array(
        [draw(st.floats(-3000, 3000)), draw(st.floats(-3000, 3000)), draw(st.floats(-300, 300))]
    )
    return robot, np.array([y, z, theta]), wrench


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robot_pose_wrench())
def test_icf_matches_exact_bounded_optimum_for_four_cables(case):
    robot, pose, wrench = case
    W = robot.structure_matrix(pose)
    assume(np.linalg.svd(W, compute_uv=False)[-1] > 1e-3)
    icf = improved_closed_form(W, wrench, F_MIN, F_MAX)
    optimum, qp_feasible = bounded_optimum_redundancy_one(W, wrench, F_MIN, F_MAX)
    if icf.feasible:
        # W T = w to round-off and limits respected
        assert np.allclose(W @ icf.forces, wrench, rtol=0, atol=1e-9 * F_MAX)
        assert icf.forces.min() >= F_MIN - 1e-9 and icf.forces.max() <= F_MAX + 1e-9
        # ICF is sound: a feasible ICF answer means the bounded problem is feasible
        assert qp_feasible
    if not qp_feasible:
        assert not icf.feasible
    if icf.feasible and not icf.clamped:
        np.testing.assert_allclose(icf.forces, optimum, rtol=0, atol=1e-8 * F_MAX)


def test_icf_can_miss_a_feasible_point_for_redundancy_one():
    """ICF is a heuristic: clamping the largest violation first may cut off the feasible set.
    On 20 000 random 4-cable wrenches (seed 7) the exact bounded optimum finds the feasible
    ones and ICF misses some, never the other way round: the counts docs/model.md quotes.
    This is the algorithm as published, not a bug of the implementation.
    """
    rng = np.random.default_rng(7)
    feasible_count = missed = 0
    for _ in range(20000):
        W = rng.normal(size=(3, 4))
        w = rng.normal(size=3) * 3000
        icf = improved_closed_form(W, w, F_MIN, F_MAX)
        _, feasible = bounded_optimum_redundancy_one(W, w, F_MIN, F_MAX)
        assert not (icf.feasible and not feasible)
        feasible_count += feasible
        missed += feasible and not icf.feasible
    assert missed > 0
    text = flat_text(Path(__file__).parents[1] / "docs" / "model.md")
    assert (
        f"on 20 000 random 4-cable wrenches with [500, 4000] N limits, {feasible_count} were "
        f"feasible and ICF missed {missed} ({100 * missed / feasible_count:.2f} %)" in text
    )


@pytest.mark.parametrize("n", [3, 5, 6, 8])
def test_icf_solves_the_wrench_for_any_cable_count(n):
    """Wrenches built from tensions within the limits, so a feasible distribution exists."""
    rng = np.random.default_rng(n)
    solved = 0
    for _ in range(200):
        W = rng.normal(size=(3, n))
        w = W @ rng.uniform(F_MIN, F_MAX, size=n)
        icf = improved_closed_form(W, w, F_MIN, F_MAX)
        if icf.feasible:
            solved += 1
            np.testing.assert_allclose(W @ icf.forces, w, rtol=0, atol=1e-8)
            assert F_MIN - 1e-9 <= icf.forces.min() and icf.forces.max() <= F_MAX + 1e-9
            assert len(icf.clamped) <= n - 3
        else:
            assert np.all((icf.forces >= F_MIN) & (icf.forces <= F_MAX))
    # a square system has one solution, which ICF must find; with redundancy ICF may miss some
    assert solved == 200 if n == 3 else solved >= 190


def test_closed_form_is_the_nearest_point_to_the_mean():
    rng = np.random.default_rng(1)
    W = rng.normal(size=(3, 5))
    w = W @ np.full(5, 2250.0) + rng.normal(size=3) * 10
    cf = closed_form(W, w, F_MIN, F_MAX)
    assert cf.feasible
    np.testing.assert_allclose(W @ cf.forces, w, atol=1e-9)
    # the correction from f_m is orthogonal to the null space of W
    from scipy.linalg import null_space

    assert np.abs(null_space(W).T @ (cf.forces - 2250.0)).max() < 1e-8


def test_bad_arguments_name_the_problem():
    W = np.ones((3, 4))
    with pytest.raises(ValueError, match="shape"):
        improved_closed_form(np.ones((2, 4)), np.zeros(3), F_MIN, F_MAX)
    with pytest.raises(ValueError, match="f_min < f_max"):
        improved_closed_form(W, np.zeros(3), 10.0, 5.0)
    with pytest.raises(ValueError, match="f_min"):
        closed_form(W, np.zeros(3), -1.0, 5.0)


@pytest.mark.parametrize("n", [3, 4, 6, 8])
def test_compiled_icf_agrees_with_the_reference(n):
    """The closed loop's compiled ICF: same forces and verdict as ``improved_closed_form`` on
    wrenches from comfortably feasible to infeasible (clamping one cable or several)."""
    from cdpr.kernels.distribution import improved_closed_form as compiled_icf

    rng = np.random.default_rng(10 + n)
    forces, free = np.empty(n), np.empty(n, dtype=bool)
    verdicts = set()
    for spread in np.repeat([0.2, 1.0, 3.0], 100):
        W = rng.normal(size=(3, n))
        w = W @ rng.uniform(F_MIN, F_MAX, size=n) + rng.normal(size=3) * spread * 2000
        reference = improved_closed_form(W, w, F_MIN, F_MAX)
        feasible = compiled_icf(W, w, F_MIN, F_MAX, forces, free)
        assert feasible == reference.feasible
        np.testing.assert_allclose(forces, reference.forces, rtol=0, atol=1e-9 * F_MAX)
        verdicts.add((feasible, len(reference.clamped) > 0))
    if n == 3:  # a square system: its one solution within the limits, or none; nothing clamps
        assert verdicts == {(True, False), (False, False)}
    else:  # feasible as it is, feasible after clamping, and infeasible all occur
        assert verdicts == {(True, False), (True, True), (False, True)}


def test_the_numpy_and_compiled_distributions_share_their_tolerances():
    """One definition of the singularity and residual tolerances (no copies to drift apart)."""
    from cdpr import distribution
    from cdpr.kernels import distribution as kernel

    assert distribution.SINGULAR is kernel.SINGULAR
    assert distribution.RESIDUAL_TOLERANCE is kernel.RESIDUAL_TOLERANCE
