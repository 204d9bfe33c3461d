"""Cable properties and Irvine's elastic catenary (statics of a heavy, elastic cable).

Catenary conventions: the cable hangs from end A at the origin to end B at (x_b, z_b) in the
vertical plane (z up); L₀ is the unstretched length, w = ρA g the weight per unstretched length.
(F_x, F_z) is the tension vector at B along the tangent from A to B, so the cable pulls B with
−(F_x, F_z). With V(s) = F_z − w (L₀ − s) and T(s) = √(F_x² + V²):

    x(s) = F_x s / EA + (F_x / w) [asinh(V(s)/F_x) − asinh(V(0)/F_x)]
    z(s) = (F_z − w L₀) s / EA + w s² / (2 EA) + (T(s) − T(0)) / w

(Irvine, *Cable Structures*, 1981, §2.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from .robot import GRAVITY

LengthLaw = Literal["paper", "exact"]
"""How a plant turns a commanded tension T into an unstretched length (``commanded_length``,
``massive.length_law``): the paper's L = l (1 − T/EA), or the exact L = l / (1 + T/EA)."""
LENGTH_LAWS: tuple[str, ...] = get_args(LengthLaw)


def check_length_law(law: str, field: str = "length_law") -> str:
    """``law`` if it is one of ``LENGTH_LAWS``, else a one-line ValueError naming ``field``."""
    if law not in LENGTH_LAWS:
        raise ValueError(f"{field} = {law!r}: choose one of {', '.join(LENGTH_LAWS)}")
    return law


def commanded_length(tension, chord, EA: float, law: str = "paper") -> np.ndarray:
    """The unstretched length L [m] a plant sets for the commanded tension T [N] at the chord
    l [m] (arrays broadcast): the paper's law L = l (1 − T/EA) or the exact one
    L = l / (1 + T/EA) (``massive.length_law``), EA [N]."""
    check_length_law(law, "law")
    strain = np.asarray(tension, dtype=float) / EA
    chord = np.asarray(chord, dtype=float)
    return chord * (1.0 - strain) if law == "paper" else chord / (1.0 + strain)


@dataclass(frozen=True)
class CableProperties:
    """EA [N] axial stiffness, rhoA [kg/m] mass per unstretched length, damping [N·s/m²]."""

    EA: float
    rhoA: float
    damping: float = 0.0

    def __post_init__(self) -> None:
        if not (self.EA > 0 and self.rhoA > 0 and self.damping >= 0):
            raise ValueError(f"need EA > 0, rhoA > 0, damping ≥ 0; got {self}")

    @property
    def wave_speed(self) -> float:
        """Axial wave speed √(EA/ρA) [m/s]."""
        return float(np.sqrt(self.EA / self.rhoA))


@dataclass(frozen=True)
class Catenary:
    """A solved elastic catenary: end B at span [m], unstretched length [m], end force [N]."""

    span: tuple[float, float]
    unstretched_length: float
    end_force: tuple[float, float]
    EA: float
    weight: float

    @property
    def end_tension(self) -> float:
        """Tension magnitude at B [N]."""
        return float(np.hypot(*self.end_force))

    @property
    def anchor_force(self) -> tuple[float, float]:
        """Tension vector at A [N] (along the tangent from A to B)."""
        fx, fz = self.end_force
        return fx, fz - self.weight * self.unstretched_length

    def positions(self, s: np.ndarray) -> np.ndarray:
        """Positions of material points at unstretched arc length s from A [m], shape (.., 2)."""
        s = np.asarray(s, dtype=float)
        fx, fz = self.end_force
        w, ea, length = self.weight, self.EA, self.unstretched_length
        v = fz - w * (length - s)
        v0 = fz - w * length
        if fx == 0.0:  # vertical, taut: the tangent points along sign(V)
            z = v0 * s / ea + w * s**2 / (2 * ea) + np.sign(fz) * s
            return np.stack([np.zeros_like(s), z], axis=-1)
        x = fx * s / ea + (fx / w) * (np.arcsinh(v / abs(fx)) - np.arcsinh(v0 / abs(fx)))
        z = v0 * s / ea + w * s**2 / (2 * ea) + (np.hypot(fx, v) - np.hypot(fx, v0)) / w
        return np.stack([x, z], axis=-1)


def _span_and_jacobian(force: np.ndarray, length: float, ea: float, w: float):
    """End point (x_b, z_b) of a catenary with F_x > 0, and its Jacobian d(x_b, z_b)/d(F_x, F_z)."""
    fx, fz = force
    v0 = fz - w * length
    tb, ta = np.hypot(fx, fz), np.hypot(fx, v0)
    asinh_gap = np.arcsinh(fz / fx) - np.arcsinh(v0 / fx)
    span = np.array(
        [
            fx * length / ea + fx / w * asinh_gap,
            fz * length / ea - w * length**2 / (2 * ea) + (tb - ta) / w,
        ]
    )
    jac = np.array(
        [
            [length / ea + asinh_gap / w + (v0 / ta - fz / tb) / w, fx / w * (1 / tb - 1 / ta)],
            [fx / w * (1 / tb - 1 / ta), length / ea + (fz / tb - v0 / ta) / w],
        ]
    )
    return span, jac


def catenary(
    span: tuple[float, float],
    unstretched_length: float,
    EA: float,
    rhoA: float,
    gravity: float = GRAVITY,
) -> Catenary:
    """Solve the end force of an elastic catenary from its end point and unstretched length.

    span [m]: (x_b, z_b) of B relative to A; unstretched_length [m]; EA [N]; rhoA [kg/m].
    Damped Newton iteration on (F_x, F_z) with the analytic Jacobian.
    """
    xb, zb = map(float, span)
    length, w = float(unstretched_length), rhoA * gravity
    if length <= 0 or EA <= 0 or w <= 0:
        raise ValueError("catenary needs unstretched_length > 0, EA > 0 and rhoA·g > 0")
    if xb == 0.0:  # vertical: taut along its whole length, pulled up (B above A) or down
        up = zb > 0
        fz = (zb + (-length if up else length) + w * length**2 / (2 * EA)) * EA / length
        if (up and fz < w * length) or (not up and fz > 0):
            raise ValueError("a vertical catenary must be taut along its whole length")
        return Catenary((xb, zb), length, (0.0, fz), EA, w)
    mirror = -1.0 if xb < 0 else 1.0
    target = np.array([abs(xb), zb])
    chord = float(np.hypot(*target))
    if length < chord:  # taut: start from the straight elastic cable carrying half its weight
        force = EA * (chord / length - 1) * target / chord + np.array([0.0, w * length / 2])
    else:  # Peyrot & Goulois' starting rule for the sag parameter λ
        lam = np.sqrt(max(3 * ((length**2 - zb**2) / xb**2 - 1), 0.04))
        force = np.array([abs(w * xb / (2 * lam)), w / 2 * (zb / np.tanh(lam) + length)])
    span_now, jac = _span_and_jacobian(force, length, EA, w)
    error = np.abs(span_now - target).max()
    for _ in range(100):
        if error <= 1e-14 * max(chord, length):
            break
        step = np.linalg.solve(jac, target - span_now)
        factor = 1.0
        while True:
            trial = force + factor * step
            if trial[0] > 0:
                trial_span, trial_jac = _span_and_jacobian(trial, length, EA, w)
                trial_error = np.abs(trial_span - target).max()
                if trial_error < error or factor < 1e-6:
                    break
            factor /= 2
        if trial_error >= 0.5 * error and error <= 1e-10 * max(chord, length):
            break  # stalled at round-off
        force, span_now, jac, error = trial, trial_span, trial_jac, trial_error
    if error > 1e-10 * max(chord, length):
        raise ValueError(f"elastic catenary did not converge (end-point error {error:.3g} m)")
    return Catenary((xb, zb), length, (mirror * force[0], force[1]), EA, w)


def unstretched_length(
    span: tuple[float, float],
    end_tension: float,
    EA: float,
    rhoA: float,
    gravity: float = GRAVITY,
) -> Catenary:
    """The elastic catenary whose tension at B is ``end_tension`` [N]; returns the solved cable."""
    chord = float(np.hypot(*span))
    if end_tension <= 0:
        raise ValueError(f"end_tension must be > 0, got {end_tension}")

    def excess(length: float) -> float:
        return catenary(span, length, EA, rhoA, gravity).end_tension - end_tension

    short = chord / (1 + 4 * end_tension / EA + 1e-9)
    long = chord
    while excess(long) > 0:
        long *= 1.05
    from scipy.optimize import brentq  # here: scipy.optimize takes ~0.4 s to import

    length = brentq(excess, short, long, xtol=1e-15 * chord, rtol=1e-15, maxiter=200)
    return catenary(span, length, EA, rhoA, gravity)
