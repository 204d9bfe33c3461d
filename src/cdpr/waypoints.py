"""Paths through waypoints, travelled by arc length: a polyline with rounded corners, or a
cubic spline through the points.

polyline: straight segments from point to point, each corner rounded by a quartic Bézier
blend with control points C − d a, C − d a/2, C, C + d b/2, C + d b (C the corner, a and b
the unit directions in and out, d the blend's length along each segment). Its tangent turns
from a to b with smoothstep weights, so its curvature is continuous (zero where it meets the
straight segments) and, at the deflection θ between a and b, largest in its middle:
κ_max = 1.5 sin(θ/2) / (d cos²(θ/2)). The blend lies in the triangle (C − d a, C, C + d b),
so the path never leaves its waypoints' convex hull; it passes (3/8) d sin(θ/2) inside the
corner. The ends, and a closed path's first point, are met at rest, without a blend.

spline: a cubic spline through every point (periodic when closed): continuous curvature
through the points themselves, but it overshoots them, out of their hull (``hull.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

INTERPOLATIONS = ("polyline", "spline")
"""The ways to join waypoints (``WaypointPath.interpolation``)."""
DEFAULT_INTERPOLATION = "polyline"
"""How a scenario's waypoints are joined when ``trajectory.interpolation`` is not given
(results made before it existed ran the spline: ``Result.stored_run``)."""
HULL_TOLERANCE = 1e-3
"""A path further than this share of its waypoints' extent outside their convex hull is
reported (``WaypointPath.hull_excursion``) [-]."""
STRAIGHT = 1e-9
"""A blend shorter than this share of the room it has is left out: the turn is negligible,
of order STRAIGHT · room / corner_radius [rad] [-]."""
REVERSAL = 1e-2
"""|a + b| / 2 = cos(θ/2) below which a corner of deflection θ counts as turning back on
itself (a, b unit directions) [-]: θ above 178.85°. The blend's speed |p'| at its middle is
cos(θ/2); its acceleration at unit speed is already 9000 m/s² at 179°."""


def corner_length(sin_half: float, cos_half: float, radius: float) -> float:
    """The blend length d [m] along each segment whose smallest radius of curvature is
    ``radius`` [m], at a corner of deflection θ (sin and cos of θ/2 given)."""
    return 1.5 * radius * sin_half / cos_half**2


def spline_curve(points: np.ndarray, closed: bool):
    """A cubic spline through ``points`` (k, 2) [m] in the chord-length parameter [m]
    (periodic if closed: then points[-1] repeats points[0]), as a scipy PPoly."""
    from scipy.interpolate import CubicSpline

    knots = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    return CubicSpline(knots, points, bc_type="periodic" if closed else "not-a-knot")


def polyline_curve(points: np.ndarray, corner_radius: float | None):
    """The polyline through ``points`` (k, 2) [m], its interior corners rounded (module
    docstring), as a scipy PPoly of degree 4 in a parameter x [m] with |p'| = 1 on the
    straight pieces and at the blends' ends. corner_radius [m]: the blends' smallest radius
    of curvature; None, or a blend longer than half of a segment beside its corner, gives the
    longest blend that fits: half of the shorter segment.

    A blend over x ∈ [0, 2d] in powers of x (the quartic Bézier's, exactly):
    p = C − d a + a x + (b − a) x³ / (4 d²) − (b − a) x⁴ / (16 d³)."""
    from scipy.interpolate import PPoly

    delta = np.diff(points, axis=0)
    lengths = np.linalg.norm(delta, axis=1)
    units = delta / lengths[:, None]
    cuts = np.zeros(len(points))  # each corner's blend length d [m]; none at the ends
    for k in range(1, len(points) - 1):
        a, b = units[k - 1], units[k]
        sin_half, cos_half = np.linalg.norm(b - a) / 2, np.linalg.norm(a + b) / 2
        if cos_half <= REVERSAL:
            turn = 180 - 2 * np.degrees(np.arcsin(min(cos_half, 1.0)))
            limit = 180 - 2 * np.degrees(np.arcsin(REVERSAL))
            raise ValueError(
                f"points[{k}]: the path turns back on itself there (by {turn:.2f}°); a rounded "
                f"corner needs a turn of at most {limit:.2f}°: add a point beside it"
            )
        room = min(lengths[k - 1], lengths[k]) / 2
        wanted = room if corner_radius is None else corner_length(sin_half, cos_half, corner_radius)
        cuts[k] = min(wanted, room) if wanted > STRAIGHT * room else 0.0
    zero = np.zeros(points.shape[1])
    pieces, spans = [], []  # power coefficients (x⁴ … x⁰) of each piece, its span in x [m]
    for k, (a, length) in enumerate(zip(units, lengths, strict=True)):
        straight = length - cuts[k] - cuts[k + 1]
        if straight > 1e-12 * length:  # else the blends meet (round-off apart)
            pieces.append([zero, zero, zero, a, points[k] + cuts[k] * a])
            spans.append(straight)
        d = cuts[k + 1]
        if d > 0:
            turn = units[k + 1] - a
            corner = points[k + 1]
            pieces.append([-turn / (16 * d**3), turn / (4 * d**2), zero, a, corner - d * a])
            spans.append(2 * d)
    breaks = np.concatenate([[0.0], np.cumsum(spans)])
    return PPoly(np.array(pieces).transpose(1, 0, 2), breaks)


def _table_nodes(knots: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """The parameters that cut each knot interval k into ``counts[k]`` equal parts, the knots
    among them."""
    interval = np.repeat(np.arange(len(counts)), counts)
    part = np.arange(len(interval)) - np.repeat(np.cumsum(counts) - counts, counts)
    cut = knots[interval] + np.diff(knots)[interval] * (part / counts[interval])
    return np.append(cut, knots[-1])


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a · b over the last axis of 2 or 3 entries, spelt out (as fast as it gets at this size,
    and the plane's sums in their order)."""
    total = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]
    if a.shape[-1] == 3:
        total = total + a[..., 2] * b[..., 2]
    return total


@dataclass(frozen=True)
class WaypointPath:
    """A path through given points, travelled by arc length s: a polyline with rounded
    corners or a cubic spline (module docstring), p(u) piecewise polynomial in u.

    points [m]: (k, d) waypoints ((y, z) in the plane, (x, y, z) in space), k ≥ 2, consecutive
    points distinct; closed: the path returns to its first point (a spline with continuous
    tangent and curvature there, a periodic spline, k ≥ 3; a polyline at rest there, as at the
    start). interpolation: "polyline" or "spline"; corner_radius [m]: the polyline's smallest
    radius of curvature at its corners (None: as round as the segments allow). The double-S law
    limits ṡ, s̈, s⃛ along the path, not the curvature's centripetal acceleration ṡ² κ.

    u(s): a cubic Hermite table of u over s (each knot interval's nodes doubled until the
    table's error there is below ``TABLE_ERROR`` of the path, at most ``TABLE_MAX_INTERVALS``),
    then one Newton step on the arc length S(u) = ∫ |p'| du (4-point Gauss–Legendre from the
    table node at or below the guess), which leaves an error of order (table error)² κ: far
    below round-off of the positions.
    """

    points: tuple[tuple[float, float], ...]
    closed: bool = False
    interpolation: str = DEFAULT_INTERPOLATION
    corner_radius: float | None = None
    knots: np.ndarray = field(init=False, repr=False, compare=False)
    curve: object = field(init=False, repr=False, compare=False)
    table: tuple = field(init=False, repr=False, compare=False)

    TABLE_ERROR = 1e-8
    """Largest error of the table's u(s) relative to the path's parameter range [-]."""
    TABLE_MAX_INTERVALS = 4096
    """Most table intervals in one knot interval (a near-reversal's blend, where |p'| dips to
    cos of half the turn, may need them all; the table's guess then gets its Newton step) [-]."""
    _NODES, _WEIGHTS = np.polynomial.legendre.leggauss(16)
    _LOCAL_NODES, _LOCAL_WEIGHTS = np.polynomial.legendre.leggauss(4)

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicHermiteSpline

        if self.interpolation not in INTERPOLATIONS:
            raise ValueError(
                f"interpolation must be one of {INTERPOLATIONS}, got {self.interpolation!r}"
            )
        if self.corner_radius is not None:
            if self.interpolation != "polyline":
                raise ValueError("corner_radius rounds a polyline's corners; a spline has none")
            if not self.corner_radius > 0:
                raise ValueError(f"corner_radius must be > 0, got {self.corner_radius}")
        points = np.array(self.points, dtype=float)
        need = 3 if self.closed else 2
        if points.ndim != 2 or points.shape[1] not in (2, 3) or len(points) < need:
            raise ValueError(
                f"points must be at least {need} [y, z] or [x, y, z] points, got {points.shape}"
            )
        if self.closed and np.array_equal(points[0], points[-1]):
            points = points[:-1]  # the closing point is implied
        if self.closed:
            points = np.vstack([points, points[:1]])
        gaps = np.linalg.norm(np.diff(points, axis=0), axis=1)
        if not np.all(gaps > 1e-9 * max(gaps.max(), 1e-300)):
            k = int(np.argmin(gaps))
            raise ValueError(f"points[{k}] and points[{k + 1}] coincide; consecutive points differ")
        if self.interpolation == "spline":
            curve = spline_curve(points, self.closed)
        else:
            curve = polyline_curve(points, self.corner_radius)
        knots = curve.x
        object.__setattr__(self, "knots", knots)
        object.__setattr__(self, "curve", curve)
        counts = np.full(len(knots) - 1, 16)  # the table's intervals in each knot interval
        while True:
            u = _table_nodes(knots, counts)
            arc = np.concatenate([[0.0], np.cumsum(self._arc_from(u[:-1], u[1:]))])
            table = CubicHermiteSpline(arc, u, 1.0 / self._speed(u))
            middle = 0.5 * (u[:-1] + u[1:])
            error = np.abs(table(arc[:-1] + self._arc_from(u[:-1], middle)) - middle)
            worst = np.maximum.reduceat(error, np.cumsum(counts) - counts)
            finer = (worst > self.TABLE_ERROR * knots[-1]) & (counts < self.TABLE_MAX_INTERVALS)
            if not finer.any():
                break
            counts[finer] *= 2  # a Hermite interval's error is its own: refine where it is
        object.__setattr__(self, "table", (u, arc, table))

    def _pieces(self, u: np.ndarray):
        """(rows, x, degree) at u: the coefficients of each u's polynomial piece (highest
        first), u's offset in its piece, and the pieces' degree (one search for all)."""
        breaks, c = self.curve.x, self.curve.c  # c: (degree + 1, pieces, 2), highest first
        piece = np.clip(np.searchsorted(breaks, u, side="right") - 1, 0, len(breaks) - 2)
        return c[:, piece], (u - breaks[piece])[..., None], len(c) - 1

    @staticmethod
    def _tangent(rows, x, degree: int) -> np.ndarray:
        """p' by Horner's scheme on the pieces' ``rows`` at offsets ``x`` (``_pieces``)."""
        d1 = degree * rows[0]
        for i in range(1, degree):
            d1 = d1 * x + (degree - i) * rows[i]
        return d1

    def _derivatives(self, u: np.ndarray):
        """(p, p', p'') at u from the curve's polynomial pieces."""
        rows, x, degree = self._pieces(u)
        d1 = self._tangent(rows, x, degree)
        position, d2 = rows[0], degree * (degree - 1) * rows[0]
        for i in range(1, degree + 1):  # Horner's scheme for p and p''
            power = degree - i
            position = position * x + rows[i]
            if power >= 2:
                d2 = d2 * x + power * (power - 1) * rows[i]
        return position, d1, d2

    def _speed(self, u: np.ndarray) -> np.ndarray:
        """|dp/du| [-]: the arc length's integrand, p' alone."""
        d1 = self._tangent(*self._pieces(u))
        return np.sqrt(_dot(d1, d1))

    def _arc_from(self, start, end, nodes=_NODES, weights=_WEIGHTS) -> np.ndarray:
        """∫ |p'(u)| du from ``start`` to ``end`` (arrays) by Gauss–Legendre [m]."""
        half = 0.5 * (end - start)
        xi = start[..., None] + half[..., None] * (nodes + 1.0)
        return half * (self._speed(xi) @ weights)

    def arc_length(self, u: np.ndarray) -> np.ndarray:
        """Arc length S(u) from the start [m]: the table's, summed interval by interval, and
        16-point Gauss–Legendre from the table node at or below u (a blend's |p'| may dip to
        cos of half its turn, where one rule over a whole piece was out by up to 2 cm)."""
        return self._arc_at(np.asarray(u, dtype=float))

    def _arc_at(self, u: np.ndarray, nodes=_NODES, weights=_WEIGHTS) -> np.ndarray:
        """``arc_length`` at u with a Gauss–Legendre rule of ``nodes``, ``weights`` from the
        table node at or below u [m]."""
        table_nodes, arcs, _ = self.table
        node = np.clip(np.searchsorted(table_nodes, u, side="right") - 1, 0, len(arcs) - 2)
        return arcs[node] + self._arc_from(table_nodes[node], u, nodes, weights)

    def parameter(self, s: np.ndarray) -> np.ndarray:
        """Curve parameter u at arc length s [m]: the table's guess and one Newton step."""
        table = self.table[2]
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        guess = np.clip(table(s), 0.0, self.knots[-1])
        arc = self._arc_at(guess, self._LOCAL_NODES, self._LOCAL_WEIGHTS)
        return np.clip(guess - (arc - s) / self._speed(guess), 0.0, self.knots[-1])

    @property
    def dimension(self) -> int:
        """Coordinates of a point of the path [-]."""
        return len(self.points[0])

    @property
    def length(self) -> float:
        """Arc length of the whole path [m]."""
        return float(self.table[1][-1])

    def evaluate(self, s: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, ...]:
        """Position [m], velocity [m/s], acceleration [m/s²] at arc length s, shape (..., d):
        ṗ = ṡ p_s, p̈ = s̈ p_s + ṡ² p_ss with p_s = p'/|p'| and
        p_ss = (p'' − (p'·p''/|p'|²) p')/|p'|² (primes: derivatives in u)."""
        position, d1, d2 = self._derivatives(self.parameter(s))
        speed2 = _dot(d1, d1)[..., None]
        tangent = d1 / np.sqrt(speed2)
        along = _dot(d1, d2)[..., None]
        curve = (d2 - (along / speed2) * d1) / speed2
        v, a = np.asarray(v)[..., None], np.asarray(a)[..., None]
        return position, v * tangent, a * tangent + v * v * curve

    def evaluate_into(self, s, v, a, out: np.ndarray) -> None:
        """``evaluate`` written into out (..., 3, d): rows position, velocity, acceleration."""
        for row, value in enumerate(self.evaluate(s, v, a)):
            out[..., row, :] = value

    SAMPLES = 32
    """Points per piece of the curve at which ``hull_excursion`` measures it [-]."""

    def hull_excursion(self) -> tuple[float, np.ndarray]:
        """The largest distance [m] of the path outside its waypoints' convex hull, and where
        (its coordinates [m]), measured at ``SAMPLES`` points per piece of the curve."""
        from .hull import outside_hull

        fractions = np.linspace(0.0, 1.0, self.SAMPLES + 1)
        u = (self.knots[:-1, None] + np.outer(np.diff(self.knots), fractions)).ravel()
        positions = self.curve(u)
        distance = outside_hull(np.array(self.points, dtype=float), positions)
        worst = int(np.argmax(distance))
        return float(distance[worst]), positions[worst]

    @property
    def hull_tolerance(self) -> float:
        """How far outside its waypoints' hull the path may go unreported [m]:
        ``HULL_TOLERANCE`` of their largest extent along an axis."""
        return HULL_TOLERANCE * float(np.ptp(np.array(self.points, dtype=float), axis=0).max())


def hull_advice(distance: float, point) -> str:
    """The sentence for a path ``distance`` [m] outside its waypoints' hull at ``point`` [m]."""
    names = "(y, z)" if len(point) == 2 else "(x, y, z)"
    where = ", ".join(f"{x:.4g}" for x in point)
    return (
        f"the spline through trajectory.points leaves their convex hull by {distance:.3g} m "
        f"at {names} = ({where}) m: a cubic spline overshoots its "
        'points; trajectory.interpolation = "polyline" stays inside them'
    )


def hull_warning(path) -> str | None:
    """``hull_advice`` for a waypoint path that leaves its waypoints' hull by more than its
    ``hull_tolerance``; None for any other path."""
    if not isinstance(path, WaypointPath):
        return None
    distance, point = path.hull_excursion()
    return hull_advice(distance, point) if distance > path.hull_tolerance else None
