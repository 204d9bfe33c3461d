"""Irvine's elastic catenary against direct integration of the cable ODE."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cdpr.cable import CableProperties, catenary, unstretched_length

EA, RHOA, G = 150360.0, 4.19e-2, 9.81


def integrate_from_anchor(cat):
    """dp/ds = (1 + |T|/EA) T/|T| with T(s) = T_A + w s e_z, from A over the unstretched length."""
    ta = np.array(cat.anchor_force)

    def rhs(s, p):
        t = ta + np.array([0.0, RHOA * G * s])
        return (1 + np.linalg.norm(t) / EA) * t / np.linalg.norm(t)

    sol = solve_ivp(
        rhs, (0.0, cat.unstretched_length), [0.0, 0.0], rtol=1e-12, atol=1e-12, dense_output=True
    )
    return sol


@pytest.mark.parametrize(
    "span, length",
    [
        ((20.0, 0.0), 19.95),
        ((22.25, 4.75), 22.6),
        ((-17.25, 4.75), 17.9),
        ((4.0, -3.0), 5.4),
        ((20.0, 0.0), 21.0),
    ],
)
def test_closed_form_matches_direct_integration(span, length):
    cat = catenary(span, length, EA, RHOA, G)
    sol = integrate_from_anchor(cat)
    np.testing.assert_allclose(sol.y[:, -1], span, atol=1e-8)
    s = np.linspace(0, length, 7)
    np.testing.assert_allclose(cat.positions(s), sol.sol(s).T, atol=1e-8)


def test_inverse_returns_the_requested_tension():
    cat = unstretched_length((20.0, 0.0), 500.0, EA, RHOA, G)
    assert cat.end_tension == pytest.approx(500.0, rel=1e-11)
    again = catenary((20.0, 0.0), cat.unstretched_length, EA, RHOA, G)
    np.testing.assert_allclose(again.end_force, cat.end_force, rtol=1e-10)
    # symmetric ends: each carries half the weight
    assert cat.end_force[1] == pytest.approx(RHOA * G * cat.unstretched_length / 2, rel=1e-10)


def test_swapping_the_ends_gives_the_same_cable():
    """A cable from A to B, described from B to A: the end forces swap and reverse."""
    forward = catenary((15.0, 4.0), 15.8, EA, RHOA, G)
    backward = catenary((-15.0, -4.0), 15.8, EA, RHOA, G)
    np.testing.assert_allclose(backward.end_force, -np.array(forward.anchor_force), rtol=1e-9)
    np.testing.assert_allclose(backward.anchor_force, -np.array(forward.end_force), rtol=1e-9)


def test_vertical_and_bad_inputs():
    for span in ((0.0, -10.0), (0.0, 10.0)):
        cat = catenary(span, 9.9, EA, RHOA, G)
        assert cat.end_force[0] == 0.0
        np.testing.assert_allclose(cat.positions(9.9), span, atol=1e-12)
        np.testing.assert_allclose(integrate_from_anchor(cat).y[:, -1], span, atol=1e-8)
    with pytest.raises(ValueError, match="unstretched_length"):
        catenary((1.0, 0.0), -1.0, EA, RHOA, G)
    with pytest.raises(ValueError, match="end_tension"):
        unstretched_length((1.0, 0.0), 0.0, EA, RHOA, G)


@pytest.mark.parametrize("area", [1e-6, 1.26e-5, 1e-3])  # [m²]: a 4 mm rod's is 1.26e-5
def test_the_axial_wave_speed_is_the_bar_speed_whatever_the_section(area):
    """Steel (E = 200 GPa, ρ = 7850 kg/m³): EA / ρA = E / ρ for every section, so the axial
    waves run at the thin bar's √(E/ρ) = 5047.5 m/s (a handbook's figure for steel: about
    5000-5200 m/s); the paper's cable (EA = 150360 N, ρA = 0.0419 kg/m) at 1894.3 m/s."""
    steel = CableProperties(EA=200e9 * area, rhoA=7850.0 * area)
    assert steel.wave_speed == pytest.approx(5047.5, abs=0.05)
    assert CableProperties(EA=150360.0, rhoA=4.19e-2).wave_speed == pytest.approx(1894.3, abs=0.05)
