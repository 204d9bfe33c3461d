"""Jerk-limited motion laws and paths; a trajectory maps time to pose references.

The double-S law (seven segments: jerk +j, 0, −j, 0, −j, 0, +j) moves a distance h from rest
to rest with |ṡ| ≤ v, |s̈| ≤ a, |s⃛| ≤ j, covering the cases where v or a are not reached
(Biagiotti & Melchiorri, *Trajectory Planning for Automatic Machines and Robots*, §3.4).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class DoubleS:
    """Rest-to-rest double-S law on a distance.

    distance [m] ≥ 0; v_max [m/s], a_max [m/s²], j_max [m/s³] > 0.
    Call with t [s] (scalar or array) to get (s [m], ṡ [m/s], s̈ [m/s²]).
    """

    distance: float
    v_max: float
    a_max: float
    j_max: float
    breaks: np.ndarray = field(init=False, repr=False)
    segment_start: np.ndarray = field(init=False, repr=False)
    jerks: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.distance >= 0:
            raise ValueError(f"distance must be ≥ 0, got {self.distance}")
        for name in ("v_max", "a_max", "j_max"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        jerk_time, accel_time, cruise_time = _phase_durations(
            self.distance, self.v_max, self.a_max, self.j_max
        )
        durations = [
            jerk_time,
            accel_time - 2 * jerk_time,
            jerk_time,
            cruise_time,
            jerk_time,
            accel_time - 2 * jerk_time,
            jerk_time,
        ]
        jerks = self.j_max * np.array([1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0])
        if not np.all(np.isfinite(durations)):
            raise ValueError(
                f"the double-S law over {self.distance:g} m with v_max = {self.v_max:g}, "
                f"a_max = {self.a_max:g}, j_max = {self.j_max:g} has no finite duration"
            )
        breaks = np.concatenate([[0.0], np.cumsum(durations)])
        start = np.zeros((7, 3))  # (s, ṡ, s̈) at the start of each segment
        for k in range(6):
            start[k + 1] = _advance(start[k], jerks[k], durations[k])
        object.__setattr__(self, "breaks", breaks)
        object.__setattr__(self, "segment_start", start)
        object.__setattr__(self, "jerks", jerks)

    @property
    def duration(self) -> float:
        """Total time of the motion [s]."""
        return float(self.breaks[-1])

    @property
    def peak_velocity(self) -> float:
        """Largest ṡ reached [m/s]."""
        return float(self.segment_start[3, 1])

    @property
    def peak_acceleration(self) -> float:
        """Largest s̈ reached [m/s²]."""
        return float(self.segment_start[1, 2])

    def __call__(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        k = np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, 6)
        start = np.moveaxis(self.segment_start[k], -1, 0)
        s, v, a = _advance(start, self.jerks[k], t - self.breaks[k])
        done = t >= self.duration
        s = np.where(done, self.distance, s)
        v = np.where(done, 0.0, v)
        a = np.where(done, 0.0, a)
        return s, v, a


def _advance(state: np.ndarray, jerk: float | np.ndarray, dt: float | np.ndarray) -> np.ndarray:
    """Exact (s, ṡ, s̈) after dt under constant jerk."""
    s, v, a = state
    return np.array(
        [
            s + v * dt + a * dt**2 / 2 + jerk * dt**3 / 6,
            v + a * dt + jerk * dt**2 / 2,
            a + jerk * dt,
        ]
    )


def _phase_durations(h: float, v: float, a: float, j: float) -> tuple[float, float, float]:
    """(T_j, T_a, T_v): jerk, acceleration and cruise phase durations [s] for rest to rest."""
    if h == 0.0:
        return 0.0, 0.0, 0.0
    if v * j >= a * a:
        jerk_time, accel_time = a / j, a / j + v / a
    else:
        jerk_time = np.sqrt(v / j)
        accel_time = 2 * jerk_time
    cruise_time = h / v - accel_time
    if cruise_time >= 0:
        return jerk_time, accel_time, cruise_time
    # v_max not reached: try with a_max reached
    jerk_time = a / j
    accel_time = (a * a / j + np.sqrt(a**4 / j**2 + 4 * a * h)) / (2 * a)
    if accel_time >= 2 * jerk_time:
        return jerk_time, accel_time, 0.0
    # neither v_max nor a_max reached
    jerk_time = (h / (2 * j)) ** (1.0 / 3.0)
    return jerk_time, 2 * jerk_time, 0.0


@dataclass(frozen=True)
class CirclePath:
    """Circle of centre [m] and radius [m], starting at angle start_angle [rad].

    direction: +1 counter-clockwise, −1 clockwise. revolutions: turns to travel [-].
    """

    center: tuple[float, float]
    radius: float
    start_angle: float = 0.0
    direction: int = 1
    revolutions: float = 1.0

    @property
    def length(self) -> float:
        """Arc length travelled [m]."""
        return 2 * np.pi * self.radius * self.revolutions

    def evaluate(self, s: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, ...]:
        """Position [m], velocity [m/s], acceleration [m/s²] at arc length s, shape (..., 2)."""
        phi = self.start_angle + self.direction * s / self.radius
        radial = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
        tangent = self.direction * np.stack([-np.sin(phi), np.cos(phi)], axis=-1)
        position = np.asarray(self.center) + self.radius * radial
        velocity = v[..., None] * tangent
        acceleration = a[..., None] * tangent - (v**2 / self.radius)[..., None] * radial
        return position, velocity, acceleration


@dataclass(frozen=True)
class LinePath:
    """Straight segment from start [m] to end [m]."""

    start: tuple[float, float]
    end: tuple[float, float]

    @property
    def length(self) -> float:
        return float(np.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1]))

    def evaluate(self, s: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, ...]:
        start = np.asarray(self.start, dtype=float)
        delta = np.asarray(self.end, dtype=float) - start
        tangent = delta / self.length if self.length > 0 else np.zeros(2)
        return (
            start + s[..., None] * tangent,
            v[..., None] * tangent,
            a[..., None] * tangent,
        )


@dataclass(frozen=True)
class WaypointPath:
    """A smooth path through given points: a cubic spline in the chord-length parameter u,
    travelled by arc length s (u(s) by Newton's method on the exact arc length).

    points [m]: (k, 2) waypoints, k ≥ 2, consecutive points distinct; closed: the path returns
    to its first point with continuous tangent and curvature (a periodic spline, k ≥ 3).
    Straight points give a straight segment; the double-S law limits ṡ, s̈, s⃛ along the
    path, not the curvature's centripetal acceleration ṡ² κ.
    """

    points: tuple[tuple[float, float], ...]
    closed: bool = False
    knots: np.ndarray = field(init=False, repr=False, compare=False)
    spline: object = field(init=False, repr=False, compare=False)
    arc: np.ndarray = field(init=False, repr=False, compare=False)
    table: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicSpline

        points = np.array(self.points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2 or len(points) < (3 if self.closed else 2):
            need = 3 if self.closed else 2
            raise ValueError(f"points must be at least {need} [y, z] pairs, got {points.shape}")
        if self.closed and np.array_equal(points[0], points[-1]):
            points = points[:-1]  # the closing point is implied
        if self.closed:
            points = np.vstack([points, points[:1]])
        gaps = np.linalg.norm(np.diff(points, axis=0), axis=1)
        if not np.all(gaps > 1e-9 * max(gaps.max(), 1e-300)):
            k = int(np.argmin(gaps))
            raise ValueError(f"points[{k}] and points[{k + 1}] coincide; consecutive points differ")
        knots = np.concatenate([[0.0], np.cumsum(gaps)])
        spline = CubicSpline(knots, points, bc_type="periodic" if self.closed else "not-a-knot")
        object.__setattr__(self, "knots", knots)
        object.__setattr__(self, "spline", spline)
        ends = self._arc_from_knot(np.arange(len(knots) - 1), knots[1:])
        object.__setattr__(self, "arc", np.concatenate([[0.0], np.cumsum(ends)]))
        u = np.linspace(0.0, knots[-1], 64 * len(knots) + 1)
        object.__setattr__(self, "table", (self._arc_length(u), u))

    _NODES, _WEIGHTS = np.polynomial.legendre.leggauss(16)

    def _arc_from_knot(self, segment: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Arc length [m] from the knot of ``segment`` to u, by 16-point Gauss–Legendre."""
        start = self.knots[segment]
        half = 0.5 * (u - start)
        xi = start[..., None] + half[..., None] * (self._NODES + 1.0)
        speed = np.linalg.norm(self.spline(xi, 1), axis=-1)
        return half * (speed @ self._WEIGHTS)

    def _segment(self, u: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.knots, u, side="right") - 1, 0, len(self.knots) - 2)

    def _arc_length(self, u: np.ndarray) -> np.ndarray:
        segment = self._segment(u)
        return self.arc[segment] + self._arc_from_knot(segment, u)

    def parameter(self, s: np.ndarray) -> np.ndarray:
        """Spline parameter u at arc length s [m] (Newton on the exact arc length)."""
        shape = np.shape(s)
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length).reshape(-1)
        u = np.interp(s, *self.table)
        active = np.ones(u.shape, dtype=bool)  # each value iterates on its own, independent
        for _ in range(50):  # of the others in the array
            if not active.any():
                break
            ua = u[active]
            step = (self._arc_length(ua) - s[active]) / np.linalg.norm(self.spline(ua, 1), axis=-1)
            u[active] = np.clip(ua - step, 0.0, self.knots[-1])
            active[active] = np.abs(step) > 1e-13 * self.knots[-1]
        return u.reshape(shape)

    @property
    def length(self) -> float:
        """Arc length of the whole path [m]."""
        return float(self.arc[-1])

    def evaluate(self, s: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, ...]:
        """Position [m], velocity [m/s], acceleration [m/s²] at arc length s, shape (..., 2):
        ṗ = ṡ p_s, p̈ = s̈ p_s + ṡ² p_ss with p_s = p'/|p'| and
        p_ss = (p'' − (p'·p''/|p'|²) p')/|p'|² (primes: derivatives in u)."""
        u = self.parameter(s)
        d1, d2 = self.spline(u, 1), self.spline(u, 2)
        speed2 = (d1 * d1).sum(axis=-1)[..., None]
        tangent = d1 / np.sqrt(speed2)
        curve = (d2 - ((d1 * d2).sum(axis=-1)[..., None] / speed2) * d1) / speed2
        v, a = np.asarray(v)[..., None], np.asarray(a)[..., None]
        return self.spline(u), v * tangent, a * tangent + v * v * curve


Path = CirclePath | LinePath | WaypointPath


@dataclass(frozen=True)
class Trajectory:
    """A path travelled with a double-S law, constant orientation [rad], then a hold [s].

    ``trajectory(t)`` gives the pose, pose-rate and pose-acceleration references at t [s];
    ``sample(times)`` the same stacked as (..., 3, 3) for the compiled loop, which receives the
    reference as arrays and never knows the kind of path.
    """

    path: Path
    law: DoubleS
    orientation: float = 0.0
    hold: float = 0.0

    @property
    def duration(self) -> float:
        """Motion plus hold [s]."""
        return self.law.duration + self.hold

    @property
    def motion_duration(self) -> float:
        """Time of the motion alone [s]."""
        return self.law.duration

    def __call__(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose, pose rate and pose acceleration references at t [s], shape (..., 3)."""
        s, v, a = self.law(t)
        position, velocity, acceleration = self.path.evaluate(s, v, a)
        theta = np.full(np.shape(s), self.orientation)
        zero = np.zeros(np.shape(s))
        return (
            np.concatenate([position, theta[..., None]], axis=-1),
            np.concatenate([velocity, zero[..., None]], axis=-1),
            np.concatenate([acceleration, zero[..., None]], axis=-1),
        )

    def sample(self, times: np.ndarray) -> np.ndarray:
        """References at ``times`` [s] as one array (..., 3, 3): [..., 0, :] the pose,
        [..., 1, :] its rate, [..., 2, :] its acceleration."""
        return np.stack(self(np.asarray(times, dtype=float)), axis=-2)
