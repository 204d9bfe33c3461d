"""The scenario schema: sections in SI units, validated into immutable objects.

A scenario has the sections ``robot``, ``cables``, ``trajectory``, ``controller`` and
``simulation``, and one options section per plant that has options (``massive``; they come from
the plant registry, ``cdpr.plants``). Unknown keys, wrong types, non-finite numbers and
physically meaningless values are errors that name the field, the value and what is allowed.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, ValidationError, create_model, field_validator, model_validator

from .. import memory
from ..controllers import pattern_problem as controller_pattern_problem
from ..controllers.options import ControllerSection
from ..controllers.pid import ControllerSettings, InfeasiblePolicy
from ..geometry import pattern_by_dimension, spatial
from ..orientation import CONVENTIONS, DEFAULT_ANGLES, Turn, from_angles
from ..plants import option_sections
from ..recording import Recording
from ..robot import GRAVITY, Robot, mass_properties, polygon_contains
from ..sections import (
    MISSING,
    AngleOrAngles,
    Coordinates,
    FieldProblem,
    InertiaValue,
    Length,
    Limit,
    Mass,
    NonNegative,
    Positive,
    Real,
    Section,
    Triple,
    key,
)
from ..trajectory import CirclePath, DoubleS, LinePath, Trajectory, WaypointPath
from ..waypoints import DEFAULT_INTERPOLATION, hull_warning
from .errors import ScenarioError, field_problems, scenario_error
from .overrides import apply, migrate, remove_keys

MAX_CABLES = 64
MAX_TICKS = 10_000_000
MAX_WAYPOINTS = 1000


class RobotSection(Section):
    """The robot: its frame, its end-effector (EE) and their scale. Points [y, z] make a
    planar robot (3-DOF, in the vertical (y, z) plane), points [x, y, z] a spatial one
    (6-DOF, z up)."""

    anchors: Annotated[
        list[Coordinates],
        key(
            "the cables' exits on the frame, one [y, z] (planar, 3 to 64 cables) or "
            "[x, y, z] (spatial, 6 to 64 cables) per cable",
            "m",
        ),
    ]
    attachments: Annotated[
        list[Coordinates],
        key(
            "where the cables hold the EE, in the EE's frame from its origin (the point the "
            "pose places), one per anchor with the anchors' coordinates",
            "m",
        ),
    ]
    mass: Annotated[Mass, key("the EE's mass", "kg")]
    inertia: Annotated[
        InertiaValue,
        key(
            "the EE's inertia about its centre of mass, in its frame: planar, the moment "
            "about x; spatial, the principal moments [I_xx, I_yy, I_zz] or the tensor (three "
            "rows; off the diagonal the tensor's entries, minus the products of inertia a "
            "CAD program prints)",
            "kg·m²",
        ),
    ]
    com: Annotated[
        Triple | None,
        key(
            "spatial only: the EE's centre of mass from its origin, in its frame; unset: at "
            "the origin",
            "m",
        ),
    ] = None
    scale: Annotated[
        float,
        Field(ge=1e-3, le=1000, allow_inf_nan=False),
        key(
            "multiplies every length of the robot and its trajectory (frame, EE, path) and "
            "the limits v_max, a_max, j_max, so that the motion keeps its angular velocity "
            "(the paper's case 2 is case 1 at scale 1/4); mass and inertia are kept",
            "-",
        ),
    ] = 1.0
    suspended: Annotated[
        bool,
        key(
            "the EE hangs below the anchors and gravity pulls it down (three cables, or "
            "anchors on one line); else the anchors' polygon must enclose the path"
        ),
    ] = False

    @property
    def dimension(self) -> int:
        """Coordinates of a point: 2 (planar) or 3 (spatial) [-]."""
        return len(self.anchors[0]) if self.anchors else 2

    @model_validator(mode="after")
    def _geometry(self) -> RobotSection:
        n = len(self.anchors)
        d = self.dimension
        least = 3 if d == 2 else 6
        if not least <= n <= MAX_CABLES:
            kind = "" if d == 2 else " for a spatial robot"
            raise FieldProblem(
                "anchors", MISSING, f"{n} given; need {least} to {MAX_CABLES} cables{kind}"
            )
        for name in ("anchors", "attachments"):
            for i, point in enumerate(getattr(self, name)):
                if len(point) != d:
                    raise FieldProblem(
                        f"{name}[{i}]",
                        point,
                        f"has {len(point)} coordinates; anchors[0] has {d}, and every point of "
                        "a robot has the same (2: [y, z], 3: [x, y, z])",
                    )
        if len(self.attachments) != n:
            raise FieldProblem(
                "attachments", MISSING, f"{len(self.attachments)} given; need one per anchor ({n})"
            )
        self._mass_properties()
        a = np.array(self.anchors)
        span = max(np.ptp(a, axis=0).max(), 1e-300)
        gaps = np.linalg.norm(a[:, None] - a[None], axis=-1) + np.eye(n) * span
        i, j = np.unravel_index(np.argmin(gaps), gaps.shape)
        if gaps[i, j] <= 1e-9 * span:
            raise FieldProblem(
                f"anchors[{j}]",
                self.anchors[j],
                f"coincides with anchors[{i}]; anchors must differ",
            )
        centred = a - a.mean(axis=0)
        flat = np.linalg.svd(centred, compute_uv=False)[-1] <= 1e-9 * span
        if flat and not self.suspended:
            shape, room = ("collinear", "an area") if d == 2 else ("in one plane", "a volume")
            raise FieldProblem(
                "anchors",
                self.anchors,
                f"are {shape}; they must span {room} (or set "
                "robot.suspended = true for an EE hanging below them)",
            )
        points = np.array(self.attachments)
        if np.ptp(points, axis=0).max() < 1e-6:
            raise FieldProblem(
                "attachments",
                self.attachments,
                "all at one point: the cables could not turn the EE, whose rotation would be "
                "uncontrolled; give the attachment points on the EE",
            )
        if d == 3:
            sizes = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
            if sizes[1] <= 1e-6 * sizes[0]:
                raise FieldProblem(
                    "attachments",
                    self.attachments,
                    "all on one line: the cables could not turn the EE about it, a rotation "
                    "that would be uncontrolled; give attachment points off that line",
                )
        return self

    def _mass_properties(self) -> None:
        """The inertia's and com's form for the robot's points, and a body's tensor."""
        planar = self.dimension == 2
        if planar and not isinstance(self.inertia, float):
            raise FieldProblem(
                "inertia", self.inertia, "a planar robot's is one number, the moment about x"
            )
        if not planar and isinstance(self.inertia, float):
            raise FieldProblem(
                "inertia",
                self.inertia,
                "a spatial robot's is [I_xx, I_yy, I_zz] or the 3 × 3 tensor",
            )
        if planar and self.com is not None:
            raise FieldProblem(
                "com", self.com, "spatial only: a planar robot's centre of mass is its origin"
            )
        if not planar:
            try:
                mass_properties(spatial, self.mass, self.robot_inertia, self.com)
            except ValueError as exc:
                raise FieldProblem("inertia", self.inertia, str(exc).split(": ", 1)[-1]) from None

    @property
    def robot_inertia(self) -> float | np.ndarray:
        """The inertia as the robot takes it: J (planar) or the tensor (3, 3) [kg·m²]."""
        if self.dimension == 2:
            return self.inertia
        inertia = np.array(self.inertia, dtype=float)
        return np.diag(inertia) if inertia.ndim == 1 else inertia


class CablesSection(Section):
    """The cables, all alike: stiffness, mass, damping and tension limits."""

    EA: Annotated[Positive, key("axial stiffness: Young's modulus times cross-section", "N")]
    rhoA: Annotated[Positive, key("mass per unit length", "kg/m")]
    damping: Annotated[
        NonNegative,
        key("viscous damping per unit length, on the cable's absolute velocity", "N·s/m²"),
    ] = 0.0
    f_min: Annotated[NonNegative, key("the least tension the controller commands", "N")]
    f_max: Annotated[
        Positive, key("the most tension the controller commands (greater than f_min)", "N")
    ]

    @model_validator(mode="after")
    def _limits(self) -> CablesSection:
        if self.f_min >= self.f_max:
            raise FieldProblem("f_min", self.f_min, f"must be < f_max = {self.f_max}")
        return self


class TrajectorySection(Section):
    """A path travelled by arc length with a double-S law (bounded velocity, acceleration and
    jerk), the orientation held (or, in space, turned along the path), then a rest. Points
    have the robot's coordinates: [y, z] in the plane, [x, y, z] in space."""

    path: Annotated[
        Literal["circle", "line", "waypoints"],
        key(
            "the path's kind; each needs its own keys (circle: center, radius; line: start, "
            "end; waypoints: points) and refuses the others'"
        ),
    ] = "circle"
    center: Annotated[
        Coordinates | None, key('the circle\'s centre; required by path = "circle"', "m")
    ] = None
    normal: Annotated[
        Triple | None,
        key(
            "spatial only: the normal of the circle's plane, which it travels ccw about "
            "(start_angle from the x axis projected onto the plane, or from y where the "
            "normal is along x); unset: [0, 0, 1], a horizontal circle",
            "-",
        ),
    ] = None
    radius: Annotated[
        Length | None, key('the circle\'s radius; required by path = "circle"', "m")
    ] = None
    start_angle: Annotated[
        Real,
        key(
            "where on the circle the motion starts, from the +y axis (in space: see normal)",
            "rad",
        ),
    ] = 0.0
    direction: Annotated[Literal["ccw", "cw"], key("the sense of travel on the circle")] = "ccw"
    revolutions: Annotated[Positive, key("turns travelled on the circle", "-")] = 1.0
    start: Annotated[
        Coordinates | None, key('the line\'s first point; required by path = "line"', "m")
    ] = None
    end: Annotated[
        Coordinates | None, key('the line\'s last point; required by path = "line"', "m")
    ] = None
    points: Annotated[
        Annotated[list[Coordinates], Field(min_length=2, max_length=MAX_WAYPOINTS)] | None,
        key('the points the path passes through; required by path = "waypoints"', "m"),
    ] = None
    closed: Annotated[
        bool, key('the path returns to the first point (path = "waypoints" only)')
    ] = False
    interpolation: Annotated[
        Literal["polyline", "spline"] | None,
        key(
            'how the waypoints are joined (path = "waypoints" only); unset: "polyline", straight '
            "segments whose corners are rounded with continuous curvature, never outside the "
            'points\' convex hull; "spline": a cubic spline through every point, which '
            "overshoots them"
        ),
    ] = None
    corner_radius: Annotated[
        Length | None,
        key(
            "the polyline's smallest radius of curvature at a corner; unset: as round as the "
            "segments allow (each blend takes up to half of each segment beside it)",
            "m",
        ),
    ] = None
    orientation: Annotated[
        AngleOrAngles,
        key(
            "the EE's orientation at the start: planar, the angle θ about x [rad], held "
            "along the path; spatial, three numbers written as `angles` says (0: aligned "
            "with the fixed frame)",
            "rad or angles",
        ),
    ] = 0.0
    end_orientation: Annotated[
        Triple | None,
        key(
            "spatial only: the orientation at the path's end, written as `angles` says; "
            "the EE turns to it about one fixed axis (slerp) as the path is travelled; "
            "unset: the orientation is held",
            "angles",
        ),
    ] = None
    angles: Annotated[
        Literal["rpy_deg", "rpy", "rotvec"] | None,
        key(
            "spatial only: how orientations are written: roll, pitch, yaw in degrees "
            '("rpy_deg") or radians ("rpy"): turned about the fixed x, then y, then z axis; '
            'or a rotation vector ("rotvec"): axis times angle in radians; unset: "rpy_deg"'
        ),
    ] = None
    v_max: Annotated[Limit, key("the double-S law's speed limit along the path", "m/s")]
    a_max: Annotated[Limit, key("the double-S law's acceleration limit", "m/s²")]
    j_max: Annotated[Limit, key("the double-S law's jerk limit", "m/s³")]
    hold: Annotated[NonNegative, key("rest at the end point after the motion", "s")] = 1.0

    @model_validator(mode="after")
    def _path_fields(self) -> TrajectorySection:
        needed = {
            "circle": ("center", "radius"),
            "line": ("start", "end"),
            "waypoints": ("points",),
        }
        unused = f"not used by path = {self.path!r}; remove it (or --unset it)"
        problems = []
        for kind, fields in needed.items():
            for name in fields:
                value = getattr(self, name)
                if kind == self.path and value is None:
                    problems.append(FieldProblem(name, None, f"required for path = {kind!r}"))
                if kind != self.path and value is not None:
                    problems.append(FieldProblem(name, value, unused))
        if self.closed and self.path != "waypoints":
            problems.append(FieldProblem("closed", True, unused))
        if self.interpolation is not None and self.path != "waypoints":
            problems.append(FieldProblem("interpolation", self.interpolation, unused))
        if self.corner_radius is not None and self.joined_by != "polyline":
            kind = self.joined_by
            used = f"interpolation = {kind!r}" if kind else f"path = {self.path!r}"
            problems.append(
                FieldProblem(
                    "corner_radius",
                    self.corner_radius,
                    f"not used by {used}; remove it (or --unset it)",
                )
            )
        if problems:  # each at once: switching the path kind from the command line
            raise FieldProblem.of(problems)
        return self

    def points_of_path(self) -> list[tuple[str, list[float]]]:
        """(key, point) of every point the path's kind uses (its coordinates: the robot's)."""
        if self.path == "circle":
            return [("center", self.center)]
        if self.path == "line":
            return [("start", self.start), ("end", self.end)]
        return [(f"points[{k}]", p) for k, p in enumerate(self.points)]

    def turn(self) -> Turn:
        """The spatial orientation along the path: from ``orientation`` to ``end_orientation``
        (held when it is unset)."""
        start = self.orientation
        start = [0.0, 0.0, 0.0] if isinstance(start, float) and start == 0.0 else start
        end = self.end_orientation if self.end_orientation is not None else start
        angles = self.angles or DEFAULT_ANGLES
        return Turn(tuple(from_angles(angles, start)), tuple(from_angles(angles, end)))

    @property
    def joined_by(self) -> str | None:
        """How a waypoint path joins its points: ``interpolation``, else the polyline; None
        for the other paths."""
        if self.path != "waypoints":
            return None
        return self.interpolation or DEFAULT_INTERPOLATION


class SimulationSection(Section):
    """How long and how finely a run is simulated and recorded."""

    duration: Annotated[
        Positive | None, key("simulated time; unset: the trajectory with its hold", "s")
    ] = None
    substeps: Annotated[
        Literal["auto"] | Annotated[int, Field(ge=1, le=10_000)],
        key(
            'the plant\'s integration steps per controller tick; "auto": chosen from the '
            "plant's fastest dynamics",
            "-",
        ),
    ] = "auto"
    gravity: Annotated[
        float,
        Field(ge=0, le=1000, allow_inf_nan=False),
        key("gravitational acceleration, along −z", "m/s²"),
    ] = GRAVITY
    record_every: Annotated[
        int,
        Field(ge=1, le=1_000_000),
        key("keep one controller tick in this many in the result", "ticks"),
    ] = 1
    min_step: Annotated[
        Positive,
        key(
            "a plant step below it is reported (the run gets slow, or the cables are too "
            "stiff for it)",
            "s",
        ),
    ] = 1e-6
    shape_points: Annotated[
        int, Field(ge=2, le=1000), key("points along each cable of a recorded shape", "-")
    ] = 21
    shape_every: Annotated[
        int,
        Field(ge=1, le=MAX_TICKS),
        key("record the cables' shapes every so many ticks", "ticks"),
    ] = 20


FRAMES_REMEMBERED = 1024
"""Robot and trajectory sections whose path was found inside the frame, remembered [-]."""
_FRAMES_INSIDE: set[str] = set()

NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,79}")
"""A scenario name: a label that is also a safe folder name (no path, no leading dot)."""


class ScenarioBase(Section):
    """A complete, validated simulation setup (immutable, SI units)."""

    name: Annotated[
        str,
        key(
            "a label of 1 to 80 letters, digits, '.', '_', '+' or '-', starting with a letter "
            "or digit; it names the output folder"
        ),
    ] = "custom"
    description: Annotated[
        str, Field(max_length=10_000), key("free text, shown by `cdpr scenarios`")
    ] = ""

    @field_validator("name")
    @classmethod
    def _label(cls, value: str) -> str:
        if not NAME.fullmatch(value):
            raise ValueError(
                "a label of 1 to 80 letters, digits, '.', '_', '+' or '-', starting with a "
                "letter or digit (it names the output folder)"
            )
        return value

    robot: RobotSection
    cables: CablesSection
    trajectory: TrajectorySection
    controller: ControllerSection = ControllerSection()
    simulation: SimulationSection = SimulationSection()

    @property
    def pattern(self):
        """The robot's motion pattern (``cdpr.geometry``), found by its points."""
        return pattern_by_dimension(self.robot.dimension)

    @property
    def dof(self) -> int:
        """The robot's degrees of freedom: 3 (planar) or 6 (spatial) [-]."""
        return self.pattern.DOF

    def _pattern_problems(self) -> list[FieldProblem]:
        """The keys whose form does not fit the robot's motion pattern (points with other
        coordinates than the anchors', spatial keys on a planar robot and back, gains of
        another count, the controllers and the plant that are planar only)."""
        d, tr, c = self.robot.dimension, self.trajectory, self.controller
        kind = "[y, z]" if d == 2 else "[x, y, z]"
        problems = [
            FieldProblem(
                f"trajectory.{name}",
                point,
                f"has {len(point)} coordinates; the robot's points are {kind}",
            )
            for name, point in tr.points_of_path()
            if len(point) != d
        ]
        if d == 2:
            spatial_only = {
                "normal": tr.normal, "end_orientation": tr.end_orientation, "angles": tr.angles
            }  # fmt: skip
            problems += [
                FieldProblem(f"trajectory.{name}", value, "spatial only (a robot of [x, y, z])")
                for name, value in spatial_only.items()
                if value is not None
            ]
            if not isinstance(tr.orientation, float):
                problems.append(
                    FieldProblem(
                        "trajectory.orientation",
                        tr.orientation,
                        "a planar robot's is one angle θ about x [rad]",
                    )
                )
        elif isinstance(tr.orientation, float) and tr.orientation != 0.0:
            problems.append(
                FieldProblem(
                    "trajectory.orientation",
                    tr.orientation,
                    f"a spatial robot's is three numbers, written as trajectory.angles = "
                    f"{tr.angles or DEFAULT_ANGLES!r} says ({', '.join(CONVENTIONS)})",
                )
            )
        if c.kp is not None and len(c.kp) != self.dof:
            problems.append(
                FieldProblem("controller.kp", c.kp, f"one gain per axis: {self.dof} for this robot")
            )
        refused = controller_pattern_problem(c.kind, self.pattern.NAME)
        if refused is not None:
            problems.append(FieldProblem("controller.kind", c.kind, refused))
        if self.pattern.NAME != "planar" and self.massive.integrator == "etdrk4":
            problems.append(
                FieldProblem(
                    "massive.integrator",
                    "etdrk4",
                    "ETDRK4 is planar only so far; a spatial robot's massive plant integrates "
                    "by RK4 ('auto' or 'rk4')",
                )  # fmt: skip
            )
        return problems

    @model_validator(mode="after")
    def _inside_frame(self) -> ScenarioBase:
        """The EE stays inside the frame along its path (remembered per robot and trajectory
        section: a sweep over other keys checks its geometry once)."""
        problems = self._pattern_problems()
        if problems:
            raise FieldProblem.of(problems)
        key = self.robot.model_dump_json() + self.trajectory.model_dump_json()
        if key not in _FRAMES_INSIDE:
            self._check_frame()
            if len(_FRAMES_INSIDE) >= FRAMES_REMEMBERED:
                _FRAMES_INSIDE.clear()
            _FRAMES_INSIDE.add(key)
        duration = self.duration  # builds the trajectory: once
        ticks = duration / self.controller.sample_time
        if ticks > MAX_TICKS:
            given = self.simulation.duration is not None
            raise self._with_slip(
                FieldProblem(
                    "simulation.duration" if given else "trajectory",
                    duration if given else MISSING,
                    ("" if given else f"the motion with its hold lasts {duration:.4g} s and ")
                    + f"needs {ticks:.3g} controller ticks; at most {MAX_TICKS:.0e} are allowed",
                )
            )
        problem = self.memory_problem(duration=duration)
        if problem is not None:
            raise self._with_slip(problem)
        return self

    def _with_slip(self, problem: FieldProblem) -> FieldProblem:
        """``problem`` (a run too long or too large), followed by the first implausible scale
        that may have caused it (``plausibility.unlikely``: a frame in millimetres, say)."""
        from ..plausibility import unlikely

        flags = unlikely(self)
        if not flags:
            return problem
        first = flags[0]
        cause = f"; first see {first.key}: {first.message}"
        return FieldProblem(problem.field, problem.value, problem.allowed + cause)

    def memory_problem(self, plants: int = 1, duration: float | None = None) -> FieldProblem | None:
        """Why a run on ``plants`` plants held at once (``--plant both``: 2) will not fit in
        the memory this machine has free, naming the key to change; None if it fits.
        ``duration`` [s]: the run's, when already known."""
        recording = Recording.of(self, self.duration if duration is None else duration)
        need = memory.estimate(
            len(self.robot.anchors),
            recording.rows,
            recording.shape_rows,
            recording.shape_points,
            self.robot.dimension,
        ).times(plants)
        free = memory.beyond_free(need.total, need.fixed)
        if free is None:
            return None
        sim = self.simulation
        if need.shapes > need.ticks:
            field, value = "simulation.shape_every", sim.shape_every
            change = "raise simulation.shape_every or lower simulation.shape_points"
        else:
            field, value = "simulation.record_every", sim.record_every
            change = "raise simulation.record_every"
        held = f" on {plants} plants" if plants > 1 else ""
        return FieldProblem(
            field,
            value,
            f"the run{held} would need {need.describe()} of memory, more than the "
            f"{memory.size_text(free)} this machine has free; {change}, or shorten the run",
        )

    def _check_frame(self) -> None:
        try:
            traj = self.make_trajectory()
        except ValueError as exc:
            raise FieldProblem("trajectory", MISSING, str(exc)) from None
        t = np.linspace(0.0, traj.motion_duration, 721)
        pose = traj(t)[0]
        robot = self.make_robot()
        d = robot.pattern.DIMENSION
        size = np.ptp(robot.attachments, axis=0).max()
        frame = np.ptp(robot.frame(), axis=0)
        if frame.min() < 1e-3:
            raise FieldProblem(
                "robot.anchors",
                MISSING,
                f"the frame ({' × '.join(f'{x:.3g}' for x in frame)} m, robot.scale included) "
                "must be at least 1 mm across in every direction",
            )
        if size >= frame.min():
            raise FieldProblem(
                "robot.attachments",
                MISSING,
                f"the end-effector ({size:.4g} m across) is larger than the frame "
                f"({' × '.join(f'{x:.4g}' for x in frame)} m)",
            )
        corners = (pose[:, None, :d] + robot.attachment_vectors_along(pose)).reshape(-1, d)
        from scipy.spatial import QhullError

        try:
            inside = polygon_contains(robot.frame(), corners)
        except QhullError as exc:  # Qhull refuses degenerate point sets
            raise FieldProblem(
                "robot.anchors", MISSING, f"do not span a usable frame ({type(exc).__name__})"
            ) from None
        if not inside.all():
            bad = corners[np.argmin(inside)]
            overshoot = hull_warning(traj.path)  # a spline's, out of its points' hull
            if self.trajectory.path == "circle":
                centre = np.array([self.trajectory.center]) * self.robot.scale
                centre_in = polygon_contains(robot.frame(), centre)[0]
                field = "radius" if centre_in else "center"
            elif self.trajectory.path == "waypoints":
                field = "points"
            else:
                start_in = polygon_contains(robot.frame(), corners[: robot.n_cables]).all()
                field = "end" if start_in else "start"
            raise FieldProblem(
                f"trajectory.{field}",
                getattr(self.trajectory, field),
                f"the end-effector leaves the frame at ({', '.join(f'{x:.4g}' for x in bad)}) m; "
                + (
                    "a suspended robot's EE must stay below its anchors, within their span"
                    if robot.suspended
                    else "it must stay inside the anchors' "
                    + ("polygon" if d == 2 else "convex hull")
                )
                + (f"; {overshoot}" if overshoot else ""),
            )

    # -- domain objects ---------------------------------------------------------------------
    def make_robot(self) -> Robot:
        """The robot in SI units, lengths multiplied by ``robot.scale``."""
        r = self.robot
        k = r.scale
        com = None if r.com is None else k * np.array(r.com)
        points = k * np.array(r.anchors), k * np.array(r.attachments)
        return Robot(*points, r.mass, r.robot_inertia, r.suspended, com)

    def make_trajectory(self) -> Trajectory:
        """The trajectory, lengths and limits multiplied by ``robot.scale``."""
        tr = self.trajectory
        k = self.robot.scale
        spatial = self.robot.dimension == 3

        def scaled(point) -> tuple[float, ...]:
            return tuple(k * x for x in point)

        if tr.path == "circle":
            normal = tuple(tr.normal) if tr.normal is not None else None
            path = CirclePath(
                scaled(tr.center),
                k * tr.radius,
                tr.start_angle,
                1 if tr.direction == "ccw" else -1,
                tr.revolutions,
                normal if normal is not None or not spatial else (0.0, 0.0, 1.0),
            )
        elif tr.path == "waypoints":
            radius = None if tr.corner_radius is None else k * tr.corner_radius
            points = tuple(scaled(p) for p in tr.points)
            path = WaypointPath(points, tr.closed, tr.joined_by, radius)
        else:
            path = LinePath(scaled(tr.start), scaled(tr.end))
        law = DoubleS(path.length, k * tr.v_max, k * tr.a_max, k * tr.j_max)
        return Trajectory(path, law, tr.turn() if spatial else tr.orientation, tr.hold)

    def controller_settings(self) -> ControllerSettings:
        c = self.controller
        return ControllerSettings(
            c.gains(self.dof),
            c.sample_time,
            c.feedforward,
            c.integral_limit,
            InfeasiblePolicy(c.infeasible),
        )

    def controller_length_law(self) -> str:
        """The length law the compensating controllers invert: ``controller.model.length_law``,
        else the massive plant's (``massive.length_law``)."""
        return self.controller.model.length_law or self.massive.length_law

    @property
    def duration(self) -> float:
        """Simulated time [s]: simulation.duration or the trajectory with its hold."""
        return self.simulation.duration or self.make_trajectory().duration

    # -- files and overrides ----------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return self.model_dump(exclude_none=True)

    def to_toml(self) -> str:
        """The scenario as TOML text (every key, defaults included; None values left out)."""
        import tomli_w

        return tomli_w.dumps(self.to_dict())

    def override(self, changes: dict[str, Any], unset: Sequence[str] = ()) -> ScenarioBase:
        """A new scenario with dotted keys replaced, e.g. ``{"controller.sample_time": 5e-4}``,
        and the keys ``unset`` removed (so that they take their defaults: unset
        ``trajectory.points`` to switch a waypoint path to a circle), before the changes."""
        unset = (unset,) if isinstance(unset, str) else tuple(unset)
        keys = {k for k in unset if isinstance(k, str)}
        both = keys.intersection(changes) if isinstance(changes, dict) else set()
        if both:
            key = sorted(both, key=str)[0]
            raise ScenarioError(key, MISSING, "both set and unset; give it once")
        cls = type(self)
        data = remove_keys(self.model_dump(exclude_none=True), unset, cls)
        return cls.from_data(apply(data, changes, cls.model_fields))

    @classmethod
    def from_data(cls, data: dict[str, Any]) -> ScenarioBase:
        """Validate a nested dict (as read from TOML) into a scenario; raises ScenarioError."""
        if not isinstance(data, dict):
            raise ScenarioError("scenario", data, "must be a table of sections")
        data = migrate(data)
        try:
            return cls.model_validate(data)
        except ValidationError as exc:
            raise scenario_error(exc, cls) from None
        except FieldProblem as exc:  # raised by a domain constructor outside pydantic's wrapping
            raise ScenarioError.of(field_problems(exc)) from None


Scenario = create_model(
    "Scenario",
    __base__=ScenarioBase,
    __module__=__name__,
    __doc__=ScenarioBase.__doc__,
    **{name: (section, section()) for name, section in option_sections().items()},
)
"""A complete, validated simulation setup: the sections above and the plants' options."""
