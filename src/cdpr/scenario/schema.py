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
from ..controllers.options import ControllerSection
from ..controllers.pid import ControllerSettings, InfeasiblePolicy
from ..plants import option_sections
from ..recording import Recording
from ..robot import GRAVITY, Robot, polygon_contains
from ..sections import (
    MISSING,
    FieldProblem,
    Inertia,
    Length,
    Limit,
    Mass,
    NonNegative,
    Point,
    Positive,
    Real,
    Section,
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
    """The robot: its frame, its end-effector (EE) and their scale."""

    anchors: Annotated[
        list[Point],
        key("the cables' exits on the frame, one [y, z] per cable (3 to 64 cables)", "m"),
    ]
    attachments: Annotated[
        list[Point],
        key("where the cables hold the EE, in the EE's frame, one [y, z] per anchor", "m"),
    ]
    mass: Annotated[Mass, key("the EE's mass", "kg")]
    inertia: Annotated[Inertia, key("the EE's moment of inertia about its centre", "kg·m²")]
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

    @model_validator(mode="after")
    def _geometry(self) -> RobotSection:
        n = len(self.anchors)
        if not 3 <= n <= MAX_CABLES:
            raise FieldProblem("anchors", MISSING, f"{n} given; need 3 to {MAX_CABLES} cables")
        if len(self.attachments) != n:
            raise FieldProblem(
                "attachments", MISSING, f"{len(self.attachments)} given; need one per anchor ({n})"
            )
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
            raise FieldProblem(
                "anchors",
                self.anchors,
                "are collinear; they must span an area (or set "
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
        return self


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
    jerk), the orientation held, then a rest."""

    path: Annotated[
        Literal["circle", "line", "waypoints"],
        key(
            "the path's kind; each needs its own keys (circle: center, radius; line: start, "
            "end; waypoints: points) and refuses the others'"
        ),
    ] = "circle"
    center: Annotated[
        Point | None, key('the circle\'s centre [y, z]; required by path = "circle"', "m")
    ] = None
    radius: Annotated[
        Length | None, key('the circle\'s radius; required by path = "circle"', "m")
    ] = None
    start_angle: Annotated[
        Real, key("where on the circle the motion starts, from the +y axis", "rad")
    ] = 0.0
    direction: Annotated[Literal["ccw", "cw"], key("the sense of travel on the circle")] = "ccw"
    revolutions: Annotated[Positive, key("turns travelled on the circle", "-")] = 1.0
    start: Annotated[
        Point | None, key('the line\'s first point [y, z]; required by path = "line"', "m")
    ] = None
    end: Annotated[
        Point | None, key('the line\'s last point [y, z]; required by path = "line"', "m")
    ] = None
    points: Annotated[
        Annotated[list[Point], Field(min_length=2, max_length=MAX_WAYPOINTS)] | None,
        key('the points [y, z] the path passes through; required by path = "waypoints"', "m"),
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
    orientation: Annotated[Real, key("the EE's orientation, held along the path", "rad")] = 0.0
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

    @model_validator(mode="after")
    def _inside_frame(self) -> ScenarioBase:
        """The EE stays inside the frame along its path (remembered per robot and trajectory
        section: a sweep over other keys checks its geometry once)."""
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
            len(self.robot.anchors), recording.rows, recording.shape_rows, recording.shape_points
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
        size = np.ptp(robot.attachments, axis=0).max()
        frame = np.ptp(robot.frame(), axis=0)
        if frame.min() < 1e-3:
            raise FieldProblem(
                "robot.anchors",
                MISSING,
                f"the frame ({frame[0]:.3g} × {frame[1]:.3g} m, robot.scale included) must be "
                "at least 1 mm across in both directions",
            )
        if size >= frame.min():
            raise FieldProblem(
                "robot.attachments",
                MISSING,
                f"the end-effector ({size:.4g} m across) is larger than the frame "
                f"({frame[0]:.4g} × {frame[1]:.4g} m)",
            )
        corners = (pose[:, None, :2] + robot.attachment_vectors_along(pose)).reshape(-1, 2)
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
                f"the end-effector leaves the frame at ({bad[0]:.4g}, {bad[1]:.4g}) m; "
                + (
                    "a suspended robot's EE must stay below its anchors, within their span"
                    if robot.suspended
                    else "it must stay inside the anchors' polygon"
                )
                + (f"; {overshoot}" if overshoot else ""),
            )

    # -- domain objects ---------------------------------------------------------------------
    def make_robot(self) -> Robot:
        """The robot in SI units, lengths multiplied by ``robot.scale``."""
        r = self.robot
        k = r.scale
        return Robot(
            k * np.array(r.anchors), k * np.array(r.attachments), r.mass, r.inertia, r.suspended
        )

    def make_trajectory(self) -> Trajectory:
        """The trajectory, lengths and limits multiplied by ``robot.scale``."""
        tr = self.trajectory
        k = self.robot.scale
        if tr.path == "circle":
            path = CirclePath(
                (k * tr.center[0], k * tr.center[1]),
                k * tr.radius,
                tr.start_angle,
                1 if tr.direction == "ccw" else -1,
                tr.revolutions,
            )
        elif tr.path == "waypoints":
            radius = None if tr.corner_radius is None else k * tr.corner_radius
            points = tuple((k * y, k * z) for y, z in tr.points)
            path = WaypointPath(points, tr.closed, tr.joined_by, radius)
        else:
            path = LinePath((k * tr.start[0], k * tr.start[1]), (k * tr.end[0], k * tr.end[1]))
        law = DoubleS(path.length, k * tr.v_max, k * tr.a_max, k * tr.j_max)
        return Trajectory(path, law, tr.orientation, tr.hold)

    def controller_settings(self) -> ControllerSettings:
        c = self.controller
        return ControllerSettings(
            c.gains(),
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
