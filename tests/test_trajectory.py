"""Double-S law and paths: boundary values, limits, monotonicity, continuity, paper durations."""

import numpy as np
import pytest
from helpers import DOCS, flat_text
from hypothesis import given, settings
from hypothesis import strategies as st

import cdpr
from cdpr import CirclePath, DoubleS, LinePath, Trajectory

ROUND_OFF = 1e-9


def test_paper_durations_for_one_revolution():
    """docs/model.md's double-S durations of one revolution, 1.97475 s (case 1) and 1.96927 s
    (case 2), to their printed digits (the paper: 1.975 s), and case 1's unlimited centripetal
    acceleration ṡ² κ, 57.6 m/s² (v_max²/R: the law reaches v_max)."""
    paper = [cdpr.load(case).make_trajectory().law for case in ("paper-case1", "paper-case2")]
    case1, case2 = paper
    limits = [(law.distance, law.v_max, law.a_max, law.j_max) for law in paper]
    assert limits == [(2 * np.pi * 2.5, 12.0, 27.0, 122.0), (2 * np.pi * 0.625, 3.0, 6.9, 30.6)]
    text = flat_text(DOCS / "model.md")
    assert (
        f"double-S durations {case1.duration:.5f} s (case 1) and {case2.duration:.5f} s "
        "(case 2) for one revolution (paper: 1.975 s)"
    ) in text
    # both reach v_max and a_max
    assert case1.peak_velocity == pytest.approx(12.0, rel=1e-12)
    assert case1.peak_acceleration == pytest.approx(27.0, rel=1e-12)
    trajectory = cdpr.load("paper-case1").make_trajectory()
    _, rate, _ = trajectory(np.linspace(0.0, case1.duration, 20001))
    centripetal = (np.linalg.norm(rate[:, :2], axis=1) ** 2 / trajectory.path.radius).max()
    assert f"is not limited ({centripetal:.1f} m/s² in case 1)" in text


laws = st.builds(
    DoubleS,
    distance=st.floats(1e-3, 100.0),
    v_max=st.floats(0.05, 20.0),
    a_max=st.floats(0.05, 50.0),
    j_max=st.floats(0.05, 500.0),
)


@settings(max_examples=300, deadline=None)
@given(laws)
def test_double_s_invariants(law):
    t = np.linspace(0.0, law.duration, 4001)
    s, v, a = law(t)
    scale = max(law.distance, 1.0)
    # boundary values
    assert s[0] == 0.0 and v[0] == 0.0 and a[0] == 0.0
    assert s[-1] == law.distance and v[-1] == 0.0 and a[-1] == 0.0
    # limits respected to round-off, s monotone
    assert v.max() <= law.v_max * (1 + ROUND_OFF) and v.min() >= -ROUND_OFF * scale
    assert np.abs(a).max() <= law.a_max * (1 + ROUND_OFF)
    assert np.all(np.diff(s) >= -ROUND_OFF * scale)
    jerk = np.diff(a) / np.diff(t)
    assert np.abs(jerk).max() <= law.j_max * (1 + 1e-6)
    # the last segment ends exactly where the motion does
    end = law.segment_start[6]
    dt = law.breaks[7] - law.breaks[6]
    assert end[0] + end[1] * dt + end[2] * dt**2 / 2 + law.j_max * dt**3 / 6 == pytest.approx(
        law.distance, rel=1e-9, abs=1e-12
    )


@settings(max_examples=100, deadline=None)
@given(laws)
def test_double_s_is_continuous_at_segment_breaks(law):
    """Across a break, each of s, ṡ, s̈ changes by at most 2ε times the bound on its rate."""
    eps = 1e-9 * max(law.duration, 1.0)
    bound = 2 * eps * np.array([law.v_max, law.a_max, law.j_max]) + 1e-12 * (1 + law.distance)
    for tb in law.breaks[1:-1]:
        before = np.array(law(tb - eps))
        after = np.array(law(tb + eps))
        assert np.all(np.abs(after - before) <= bound)


def test_cases_where_limits_are_not_reached():
    short = DoubleS(0.01, 12.0, 27.0, 122.0)  # neither v nor a reached
    assert short.peak_velocity < 12.0 and short.peak_acceleration < 27.0
    assert short.breaks[2] - short.breaks[1] == pytest.approx(0.0, abs=1e-15)  # no constant-a
    assert short.breaks[4] - short.breaks[3] == pytest.approx(0.0, abs=1e-15)  # no cruise
    medium = DoubleS(4.0, 12.0, 27.0, 122.0)  # a reached, v not
    assert medium.peak_acceleration == pytest.approx(27.0)
    assert medium.peak_velocity < 12.0
    low_v = DoubleS(10.0, 1.0, 27.0, 122.0)  # v·j < a²: a never reached
    assert low_v.peak_velocity == pytest.approx(1.0) and low_v.peak_acceleration < 27.0
    # the distance is still covered exactly
    for law in (short, medium, low_v):
        assert law(law.duration)[0] == law.distance


def test_zero_distance_is_a_zero_length_motion():
    law = DoubleS(0.0, 1.0, 1.0, 1.0)
    assert law.duration == 0.0
    assert law(0.3)[0] == 0.0


@pytest.mark.parametrize("bad", [dict(distance=-1.0), dict(v_max=0.0), dict(j_max=float("nan"))])
def test_double_s_rejects_bad_limits(bad):
    args = dict(distance=1.0, v_max=1.0, a_max=1.0, j_max=1.0) | bad
    with pytest.raises(ValueError, match=next(iter(bad))):
        DoubleS(**args)


def test_circle_kinematics_match_finite_differences():
    law = DoubleS(2 * np.pi * 2.5, 12.0, 27.0, 122.0)
    traj = Trajectory(CirclePath((20.0, 5.0), 2.5, 0.3, -1), law, orientation=0.1, hold=0.5)
    t = np.linspace(0.01, law.duration - 0.01, 50)
    h = 1e-5
    pose, rate, acc = traj(t)
    fd_rate = (traj(t + h)[0] - traj(t - h)[0]) / (2 * h)
    fd_acc = (traj(t + h)[1] - traj(t - h)[1]) / (2 * h)
    np.testing.assert_allclose(rate, fd_rate, atol=1e-6)
    np.testing.assert_allclose(acc, fd_acc, atol=1e-4)
    np.testing.assert_allclose(np.linalg.norm(pose[:, :2] - [20, 5], axis=1), 2.5, rtol=1e-14)
    assert np.all(pose[:, 2] == 0.1)
    # the peak centripetal acceleration v²/R of the paper's case 1
    peak = traj(np.linspace(0, law.duration, 20001))[2]
    assert np.linalg.norm(peak[:, :2], axis=1).max() == pytest.approx(12.0**2 / 2.5, rel=1e-3)
    # hold: after the motion the reference rests at the start point (one full turn)
    end = traj(traj.duration)
    np.testing.assert_allclose(
        end[0][:2], [20 + 2.5 * np.cos(0.3), 5 + 2.5 * np.sin(0.3)], atol=1e-12
    )
    assert np.all(end[1] == 0) and np.all(end[2] == 0)


def test_line_path_follows_the_law():
    law = DoubleS(5.0, 2.0, 3.0, 10.0)
    traj = Trajectory(LinePath((1.0, 1.0), (4.0, 5.0)), law)
    pose, rate, _ = traj(law.duration)
    np.testing.assert_allclose(pose[:2], [4.0, 5.0], atol=1e-12)
    mid = traj(law.duration / 2)[1]
    assert np.linalg.norm(mid[:2]) == pytest.approx(law(law.duration / 2)[1])
