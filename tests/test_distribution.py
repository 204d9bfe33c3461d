"""Force distribution: exactness of W T = w, agreement with the exact bounded optimum."""

from pathlib import Path

import numpy as np
import pytest
from helpers import flat_text
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from reference_solutions import bounded_optimum_redundancy_one
from spatial_helpers import ATTACHMENTS, BOX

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
    Ws, ws = [], []
    for _ in range(20000):  # drawn in the order the loop of one wrench at a time drew them
        Ws.append(rng.normal(size=(3, 4)))
        ws.append(rng.normal(size=3) * 3000)
    _, optimum_feasible = bounded_optimum_redundancy_one(np.array(Ws), np.array(ws), F_MIN, F_MAX)
    for W, w, feasible in zip(Ws, ws, optimum_feasible, strict=True):
        icf = improved_closed_form(W, w, F_MIN, F_MAX)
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
    with pytest.raises(ValueError, match=r"W must have shape \(dof, n\) with dof in \(3, 6\)"):
        improved_closed_form(np.ones((2, 4)), np.zeros(2), F_MIN, F_MAX)
    with pytest.raises(ValueError, match="n ≥ dof, got \\(6, 5\\)"):
        improved_closed_form(np.ones((6, 5)), np.zeros(6), F_MIN, F_MAX)
    with pytest.raises(ValueError, match=r"w must have shape \(6,\)"):
        improved_closed_form(np.ones((6, 8)), np.zeros(3), F_MIN, F_MAX)
    with pytest.raises(ValueError, match="f_min < f_max"):
        improved_closed_form(W, np.zeros(3), 10.0, 5.0)
    with pytest.raises(ValueError, match="f_min"):
        closed_form(W, np.zeros(3), -1.0, 5.0)


def _compiled_icf(kernel: str, n: int, dof: int):
    """The compiled ICF called ``kernel`` as f(W, w, f_min, f_max, forces) -> feasible."""
    from cdpr.kernels import distribution

    if kernel == "planar":  # the plane's, its 3×3 solve unrolled
        free = np.empty(n, dtype=bool)
        return lambda *args: distribution.improved_closed_form(*args, free)
    work = distribution.distribution_work(n, dof)
    return lambda *args: distribution.improved_closed_form_any(*args, work)


@pytest.mark.parametrize(
    ("kernel", "dof", "n"),
    [("planar", 3, n) for n in (3, 4, 6, 8)] + [("any", 3, 4)]
    + [("any", 6, n) for n in (6, 7, 8, 12)],
)  # fmt: skip
def test_compiled_icf_agrees_with_the_reference(kernel, dof, n):
    """The closed loop's compiled ICFs (the plane's, and any wrench size's: the spatial
    pattern's): same forces and verdict as ``improved_closed_form`` on wrenches from
    comfortably feasible to infeasible (clamping one cable or several)."""
    compiled_icf = _compiled_icf(kernel, n, dof)
    rng = np.random.default_rng(10 + n + dof)
    forces = np.empty(n)
    verdicts = set()
    for spread in np.repeat([0.2, 1.0, 3.0], 100):
        W = rng.normal(size=(dof, n))
        w = W @ rng.uniform(F_MIN, F_MAX, size=n) + rng.normal(size=dof) * spread * 2000
        reference = improved_closed_form(W, w, F_MIN, F_MAX)
        feasible = compiled_icf(W, w, F_MIN, F_MAX, forces)
        assert feasible == reference.feasible
        np.testing.assert_allclose(forces, reference.forces, rtol=0, atol=1e-9 * F_MAX)
        verdicts.add((feasible, len(reference.clamped) > 0))
    if n == dof:  # a square system: its one solution within the limits, or none; no clamps
        assert verdicts == {(True, False), (False, False)}
    else:  # feasible as it is, feasible after clamping, and infeasible all occur
        assert verdicts == {(True, False), (True, True), (False, True)}


def test_the_numpy_and_compiled_distributions_share_their_tolerances():
    """One definition of the singularity and residual tolerances (no copies to drift apart)."""
    from cdpr import distribution
    from cdpr.kernels import distribution as kernel

    assert distribution.SINGULAR is kernel.SINGULAR
    assert distribution.RESIDUAL_TOLERANCE is kernel.RESIDUAL_TOLERANCE


def test_the_6dof_icf_is_sound_against_a_linear_program():
    """400 random poses and wrenches of the 8-cable spatial robot, tensions in [100, 3000] N:
    wherever the ICF finds tensions, a linear program (HiGHS) finds the wrench feasible, and
    the tensions give it to 1e-9; the ICF misses at most 2 % of the wrenches the program
    finds feasible, and both verdicts occur; docs/model.md quotes the counts."""
    from scipy.optimize import linprog
    from scipy.spatial.transform import Rotation

    from cdpr.geometry import spatial

    anchors, attachments = BOX, ATTACHMENTS
    rng = np.random.default_rng(3)
    feasible = found = missed = 0
    for _ in range(400):
        turn = Rotation.from_rotvec(rng.uniform(-0.2, 0.2, 3)).as_quat()
        pose = np.concatenate([rng.uniform(-0.8, 0.8, 3) * [1, 0.8, 0.6], turn])
        W = spatial.structure_matrix(pose, anchors, attachments)
        w = np.concatenate([rng.normal(scale=300, size=3), rng.normal(scale=30, size=3)])
        w[2] += 500.0
        icf = improved_closed_form(W, w, 100.0, 3000.0)
        lp = linprog(np.zeros(8), A_eq=W, b_eq=w, bounds=[(100.0, 3000.0)] * 8, method="highs")
        feasible += lp.status == 0
        if icf.feasible:
            found += 1
            assert lp.status == 0
            assert np.all((icf.forces >= 100.0) & (icf.forces <= 3000.0))
            np.testing.assert_allclose(W @ icf.forces, w, rtol=0, atol=1e-9 * 3000.0)
        missed += lp.status == 0 and not icf.feasible
    assert 0.25 < feasible / 400 < 0.75 and missed <= 0.02 * feasible, (feasible, found, missed)
    text = flat_text(Path(__file__).parents[1] / "docs" / "model.md")
    assert f"a linear program found {feasible} feasible; the ICF found {found} of them" in text


def test_six_cables_in_space_are_the_exactly_determined_system():
    """n = 6: the ICF's tensions are W⁻¹ w where those lie within the limits, else
    infeasible with nothing clamped (1e-9 relative)."""
    from scipy.spatial.transform import Rotation

    from cdpr.geometry import spatial

    anchors, attachments = BOX, ATTACHMENTS
    rng = np.random.default_rng(4)
    verdicts = set()
    for _ in range(100):
        turn = Rotation.from_rotvec(rng.uniform(-0.2, 0.2, 3)).as_quat()
        pose = np.concatenate([rng.uniform(-0.5, 0.5, 3), turn])
        W = spatial.structure_matrix(pose, anchors[:6], attachments[:6])
        exact = rng.uniform(50.0, 3050.0, 6)
        icf = improved_closed_form(W, W @ exact, 100.0, 3000.0)
        inside = bool(np.all((exact >= 100.0) & (exact <= 3000.0)))
        assert icf.feasible == inside and icf.clamped == ()
        if inside:
            np.testing.assert_allclose(icf.forces, exact, rtol=1e-9)
        verdicts.add(inside)
    assert verdicts == {True, False}
