"""Jerk-limited motion laws and paths; a trajectory maps time to pose references.

The double-S law (seven segments: jerk +j, 0, −j, 0, −j, 0, +j) moves a distance h from rest
to rest with |ṡ| ≤ v, |s̈| ≤ a, |s⃛| ≤ j, covering the cases where v or a are not reached
(Biagiotti & Melchiorri, *Trajectory Planning for Automatic Machines and Robots*, §3.4).
Paths: circle and line here, through waypoints in ``waypoints.py``; each in the plane (points
(y, z), a planar robot's) or in space (points (x, y, z), a spatial robot's). A spatial
trajectory's orientation is held or turned along the path (``cdpr.orientation``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .geometry import pattern_by_dimension
from .orientation import Turn
from .waypoints import WaypointPath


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
        t = np.asarray(t, dtype=float)
        clipped = np.clip(t, 0.0, self.duration)
        k = np.searchsorted(self.breaks, clipped, side="right") - 1
        k = np.minimum(k, 6, out=k) if k.ndim else min(int(k), 6)
        dt = clipped - self.breaks.take(k)
        s0, v0, a0 = (self._start_columns[i].take(k) for i in range(3))
        jerk = self.jerks.take(k)
        dt2 = dt * dt
        s = s0 + v0 * dt + a0 * dt2 / 2 + jerk * dt2 * dt / 6
        v = v0 + a0 * dt + jerk * dt2 / 2
        a = a0 + jerk * dt
        done = t >= self.duration
        if np.any(done):
            s, v, a = (
                np.where(done, self.distance, s),
                np.where(done, 0.0, v),
                np.where(done, 0.0, a),
            )
        return s, v, a

    @cached_property
    def _start_columns(self) -> np.ndarray:
        """(s, ṡ, s̈) at the start of each segment as three contiguous rows (3, 7)."""
        return np.ascontiguousarray(self.segment_start.T)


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
    In the plane: center (y, z), the angle from the +y axis, counter-clockwise about +x. In
    space: center (x, y, z) and the plane's normal (3,) [-] (default +z: horizontal),
    counter-clockwise about the normal; the angle is measured from e_1, the fixed x axis
    projected onto the plane (the y axis where the normal is along x), towards
    e_2 = n × e_1 (normal +x gives the plane's convention: e_1 = y, e_2 = z).
    """

    center: tuple[float, ...]
    radius: float
    start_angle: float = 0.0
    direction: int = 1
    revolutions: float = 1.0
    normal: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if len(self.center) not in (2, 3):
            raise ValueError(f"center must be (y, z) or (x, y, z), got {self.center}")
        if self.normal is not None:
            if len(self.center) != 3:
                raise ValueError("a circle's normal is for a circle in space (a 3-D center)")
            normal = np.asarray(self.normal, dtype=float)
            if normal.shape != (3,) or not np.linalg.norm(normal) > 0:
                raise ValueError(f"normal must be a non-zero (x, y, z), got {self.normal}")

    @property
    def dimension(self) -> int:
        """Coordinates of a point of the path [-]."""
        return len(self.center)

    @cached_property
    def basis(self) -> np.ndarray:
        """(e_1, e_2) (2, 3) [-]: the circle's plane in space (class docstring)."""
        normal = np.asarray(self.normal if self.normal is not None else (0.0, 0.0, 1.0))
        normal = normal / np.linalg.norm(normal)
        for axis in np.eye(3)[:2]:
            e1 = axis - (axis @ normal) * normal
            if np.linalg.norm(e1) > 1e-6:
                break
        e1 = e1 / np.linalg.norm(e1)
        return np.array([e1, np.cross(normal, e1)])

    @property
    def length(self) -> float:
        """Arc length travelled [m]."""
        return 2 * np.pi * self.radius * self.revolutions

    def evaluate(self, s: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, ...]:
        """Position [m], velocity [m/s], acceleration [m/s²] at arc length s, shape (..., d)."""
        out = np.empty(np.shape(s) + (3, self.dimension))
        self.evaluate_into(s, v, a, out)
        return out[..., 0, :], out[..., 1, :], out[..., 2, :]

    def evaluate_into(self, s, v, a, out: np.ndarray) -> None:
        """``evaluate`` written into out (..., 3, d): rows position, velocity, acceleration."""
        if self.dimension == 3:  # each row = its two in-plane coordinates on (e_1, e_2)
            local = np.empty(np.shape(s) + (3, 2))
            self._in_plane(s, v, a, local, (0.0, 0.0))
            (e1, e2), center = self.basis, self.center
            for row in range(3):  # long loops over the samples: numpy is slow on rows of 3
                first, second = local[..., row, 0], local[..., row, 1]
                for axis in range(3):
                    column = out[..., row, axis]
                    np.multiply(first, e1[axis], out=column)
                    column += second * e2[axis]
                    if row == 0:
                        column += center[axis]
            return
        self._in_plane(s, v, a, out, self.center)

    def _in_plane(self, s, v, a, out: np.ndarray, center) -> None:
        """The circle in its plane's two coordinates about ``center`` into out (..., 3, 2)."""
        phi = self.start_angle + self.direction * s / self.radius
        c, sn = np.cos(phi), np.sin(phi)
        ty, tz = -self.direction * sn, self.direction * c
        inward = v * v / self.radius
        np.multiply(self.radius, c, out=out[..., 0, 0])
        out[..., 0, 0] += center[0]
        np.multiply(self.radius, sn, out=out[..., 0, 1])
        out[..., 0, 1] += center[1]
        np.multiply(v, ty, out=out[..., 1, 0])
        np.multiply(v, tz, out=out[..., 1, 1])
        out[..., 2, 0] = a * ty - inward * c
        out[..., 2, 1] = a * tz - inward * sn


@dataclass(frozen=True)
class LinePath:
    """Straight segment from start [m] to end [m]: (y, z) in the plane, (x, y, z) in space."""

    start: tuple[float, ...]
    end: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.start) not in (2, 3) or len(self.end) != len(self.start):
            raise ValueError(
                f"start and end must both be (y, z) or (x, y, z), got {self.start}, {self.end}"
            )

    @property
    def dimension(self) -> int:
        """Coordinates of a point of the path [-]."""
        return len(self.start)

    @property
    def length(self) -> float:
        if self.dimension == 2:
            return float(np.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1]))
        return float(np.linalg.norm(np.subtract(self.end, self.start)))

    def evaluate(self, s: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, ...]:
        out = np.empty(np.shape(s) + (3, self.dimension))
        self.evaluate_into(s, v, a, out)
        return out[..., 0, :], out[..., 1, :], out[..., 2, :]

    def evaluate_into(self, s, v, a, out: np.ndarray) -> None:
        """``evaluate`` written into out (..., 3, d): rows position, velocity, acceleration."""
        start = np.asarray(self.start, dtype=float)
        delta = np.asarray(self.end, dtype=float) - start
        tangent = delta / self.length if self.length > 0 else np.zeros(self.dimension)
        for axis in range(self.dimension):
            out[..., 0, axis] = start[axis] + s * tangent[axis]
            out[..., 1, axis] = v * tangent[axis]
            out[..., 2, axis] = a * tangent[axis]


Path = CirclePath | LinePath | WaypointPath


@dataclass(frozen=True)
class Trajectory:
    """A path travelled with a double-S law, the orientation held or turned, then a hold [s].

    The path's points give the motion pattern (``cdpr.geometry``): in the plane the
    orientation is an angle θ [rad], held; in space a ``Turn`` (held by default), moved with
    the share of the path travelled.

    ``trajectory(t)`` gives the pose, pose-rate and pose-acceleration references at t [s];
    ``sample(times)`` the same stacked as (..., 3, POSE_SIZE) for the compiled loop, which
    receives the reference as arrays and never knows the kind of path.
    """

    path: Path
    law: DoubleS
    orientation: float | Turn = 0.0
    hold: float = 0.0

    def __post_init__(self) -> None:
        spatial = self.path.dimension == 3
        if spatial and not isinstance(self.orientation, Turn):
            if self.orientation != 0.0:
                raise ValueError("a path in space turns the EE by a Turn, not by an angle")
            object.__setattr__(self, "orientation", Turn())
        if not spatial and isinstance(self.orientation, Turn):
            raise ValueError("a path in the plane holds an angle θ, not a Turn")
        if spatial and self.orientation.angle > 0 and not self.path.length > 0:
            raise ValueError(
                "the orientation turns with the share of the path travelled: a path of zero "
                "length cannot turn it"
            )

    @property
    def pattern(self):
        """The motion pattern of the poses (``cdpr.geometry``)."""
        return pattern_by_dimension(self.path.dimension)

    @property
    def duration(self) -> float:
        """Motion plus hold [s]."""
        return self.law.duration + self.hold

    @property
    def motion_duration(self) -> float:
        """Time of the motion alone [s]."""
        return self.law.duration

    def __call__(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose (..., POSE_SIZE), pose rate and pose acceleration (..., DOF) references at
        t [s]."""
        samples = self.sample(t)
        dof = self.pattern.DOF
        return samples[..., 0, :], samples[..., 1, :dof], samples[..., 2, :dof]

    def sample(self, times: np.ndarray) -> np.ndarray:
        """References at ``times`` [s] as one array (..., 3, POSE_SIZE): [..., 0, :] the pose,
        [..., 1, :DOF] its rate, [..., 2, :DOF] its acceleration (zeros after them). Times in
        the hold after the motion get the final pose at rest without evaluating the path."""
        times = np.asarray(times, dtype=float)
        width = self.pattern.POSE_SIZE
        out = np.empty(times.shape + (3, width))
        flat, rows = times.reshape(-1), out.reshape(-1, 3, width)
        end = self.law.duration
        if flat.size > 1 and np.all(flat[1:] >= flat[:-1]):  # ascending (the loops' chunks)
            cut = int(np.searchsorted(flat, end, side="left"))
            self._fill(flat[:cut], rows[:cut])
            rows[cut:] = self._end
            return out
        moving = flat < end
        rows[~moving] = self._end
        part = np.empty((int(moving.sum()), 3, width))
        self._fill(flat[moving], part)
        rows[moving] = part
        return out

    def _fill(self, times: np.ndarray, out: np.ndarray) -> None:
        s, v, a = self.law(times)
        d = self.path.dimension
        self.path.evaluate_into(s, v, a, out[..., :, :d])
        if d == 2:
            out[..., 0, 2] = self.orientation
            out[..., 1:, 2] = 0.0
            return
        length = self.path.length if self.path.length > 0 else 1.0
        self.orientation.fill(s / length, v / length, a / length, out[..., :, 3:7])

    @cached_property
    def _end(self) -> np.ndarray:
        """The reference at the end of the motion (3, POSE_SIZE): the final pose, at rest."""
        out = np.empty((3, self.pattern.POSE_SIZE))
        self._fill(np.array(self.law.duration), out)
        return out
