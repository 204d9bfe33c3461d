"""Scenario files (TOML) validated into immutable objects in SI units.

A scenario has the sections ``robot``, ``cables``, ``trajectory``, ``controller``,
``simulation`` and ``massive``; unknown keys, wrong types, non-finite numbers and physically
meaningless values are errors that name the field, the value and what is allowed.
Built-in scenarios live in ``cdpr/scenarios/*.toml``.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from . import tomlwrite
from .control import ControllerSettings, InfeasiblePolicy, PIDGains
from .robot import GRAVITY, Robot, polygon_contains
from .trajectory import CirclePath, DoubleS, LinePath, Trajectory

LARGEST = 1e10
"""Bound on the magnitude of every number in a scenario (SI units): far beyond any robot, and
far from floating-point overflow in the checks and the simulation."""
Real = Annotated[float, Field(ge=-LARGEST, le=LARGEST, allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, le=LARGEST, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, le=LARGEST, allow_inf_nan=False)]
Limit = Annotated[float, Field(ge=1e-6, le=LARGEST, allow_inf_nan=False)]
Point = Annotated[list[Real], Field(min_length=2, max_length=2)]
Triple = Annotated[list[Real], Field(min_length=3, max_length=3)]

MAX_CABLES = 64
MAX_MODES = 64
MAX_TICKS = 10_000_000
DEFAULT_NATURAL_FREQUENCY = 10.0
"""Controller bandwidth used when a scenario gives no gains [rad/s]."""


MISSING = object()
"""Marks an error without a value to show (a missing field, a count, a file)."""


class ScenarioError(ValueError):
    """A scenario that cannot be used: names the field, the value and what is allowed."""

    def __init__(self, field: str, value: Any, allowed: str) -> None:
        self.field, self.value, self.allowed = field, value, allowed
        if value is MISSING:
            super().__init__(f"{field}: {allowed}")
            return
        shown = repr(value) if not isinstance(value, dict) else "{…}"
        if len(shown) > 60:
            shown = shown[:57] + "..."
        super().__init__(f"{field} = {shown}: {allowed}")


class FieldProblem(ValueError):
    """Raised inside validators: the field (relative to its section) and the problem."""

    def __init__(self, field: str, value: Any, allowed: str) -> None:
        self.field, self.value, self.allowed = field, value, allowed
        super().__init__(f"{field} = {value!r}: {allowed}")


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class RobotSection(_Section):
    """anchors [m] on the frame; attachments [m] in the EE frame; mass [kg]; inertia [kg·m²].

    scale [-] multiplies every length of the robot and its trajectory (frame, EE geometry,
    path) and the trajectory's limits v, a, j, so that the motion keeps its angular velocity
    on the circle (the paper's case 2 is case 1 at scale 1/4); mass and inertia are kept.
    """

    anchors: list[Point]
    attachments: list[Point]
    mass: Positive
    inertia: Positive
    scale: Annotated[float, Field(ge=1e-3, le=1000, allow_inf_nan=False)] = 1.0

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
        if np.linalg.svd(centred, compute_uv=False)[-1] <= 1e-9 * span:
            raise FieldProblem("anchors", self.anchors, "are collinear; they must span an area")
        return self


class CablesSection(_Section):
    """EA [N]; rhoA [kg/m]; damping c [N·s/m²]; tension limits f_min, f_max [N]."""

    EA: Positive
    rhoA: Positive
    damping: NonNegative = 0.0
    f_min: NonNegative
    f_max: Positive

    @model_validator(mode="after")
    def _limits(self) -> CablesSection:
        if self.f_min >= self.f_max:
            raise FieldProblem("f_min", self.f_min, f"must be < f_max = {self.f_max}")
        return self


class TrajectorySection(_Section):
    """A path travelled with a double-S law (v_max [m/s], a_max [m/s²], j_max [m/s³]).

    circle: center [m], radius [m], start_angle [rad], direction, revolutions.
    line: start [m], end [m]. orientation [rad] is held; hold [s] follows the motion.
    """

    path: Literal["circle", "line"] = "circle"
    center: Point | None = None
    radius: Positive | None = None
    start_angle: Real = 0.0
    direction: Literal["ccw", "cw"] = "ccw"
    revolutions: Positive = 1.0
    start: Point | None = None
    end: Point | None = None
    orientation: Real = 0.0
    v_max: Limit
    a_max: Limit
    j_max: Limit
    hold: NonNegative = 1.0

    @model_validator(mode="after")
    def _path_fields(self) -> TrajectorySection:
        needed = {"circle": ("center", "radius"), "line": ("start", "end")}
        for kind, fields in needed.items():
            for name in fields:
                value = getattr(self, name)
                if kind == self.path and value is None:
                    raise FieldProblem(name, None, f"required for path = {kind!r}")
                if kind != self.path and value is not None:
                    raise FieldProblem(name, value, f"not used by path = {self.path!r}; remove it")
        return self


class ControllerSection(_Section):
    """Cartesian PID: either natural_frequency [rad/s] (with damping_ratio, integral_factor)
    or explicit per-axis gains kp [1/s²], kd [1/s], ki [1/s³]; sample_time [s]."""

    sample_time: Annotated[float, Field(ge=1e-6, le=1.0, allow_inf_nan=False)] = 1e-3
    natural_frequency: Positive | None = None
    damping_ratio: Positive = 1.0
    integral_factor: NonNegative = 0.1
    kp: Triple | None = None
    kd: Triple | None = None
    ki: Triple | None = None
    feedforward: bool = True
    integral_limit: Positive = 0.05
    infeasible: Literal["clamp", "error"] = "clamp"

    @model_validator(mode="after")
    def _gains(self) -> ControllerSection:
        explicit = [name for name in ("kp", "kd", "ki") if getattr(self, name) is not None]
        if explicit and self.natural_frequency is not None:
            raise FieldProblem(
                explicit[0], getattr(self, explicit[0]), "give either natural_frequency or kp/kd/ki"
            )
        if explicit and len(explicit) != 3:
            missing = next(n for n in ("kp", "kd", "ki") if n not in explicit)
            raise FieldProblem(missing, None, "kp, kd and ki must be given together")
        for name in explicit:
            if min(getattr(self, name)) < 0:
                raise FieldProblem(name, getattr(self, name), "gains must be ≥ 0")
        return self

    def gains(self) -> PIDGains:
        if self.kp is not None:
            return PIDGains(tuple(self.kp), tuple(self.kd), tuple(self.ki))
        wn = self.natural_frequency or DEFAULT_NATURAL_FREQUENCY
        return PIDGains.from_bandwidth(wn, self.damping_ratio, self.integral_factor)


class SimulationSection(_Section):
    """duration [s] (default: trajectory plus hold); substeps per tick ("auto" or ≥ 1);
    gravity [m/s²]; record_every: keep one controller tick in this many; min_step [s]: a plant
    step below it is reported (the run gets slow, or the cables are too stiff for it)."""

    duration: Positive | None = None
    substeps: Literal["auto"] | Annotated[int, Field(ge=1, le=10_000)] = "auto"
    gravity: Annotated[float, Field(ge=0, le=1000, allow_inf_nan=False)] = GRAVITY
    record_every: Annotated[int, Field(ge=1, le=1_000_000)] = 1
    min_step: Positive = 1e-6


class MassiveSection(_Section):
    """Options of the massive-cable plant: modes per cable, quadrature points, tension-only law,
    length law ("paper" or "exact"), end force ("consistent" or "paper"), the strain above
    which a cable is reported as overstretched [-] (the run goes on; a strain of 1 stops it
    as a runaway), cable-shape sampling (points per cable, every so many ticks)."""

    modes: Annotated[int, Field(ge=1, le=MAX_MODES)] = 8
    quadrature_points: Annotated[int, Field(ge=2)] | None = None
    tension_only: bool = True
    length_law: Literal["paper", "exact"] = "paper"
    end_force: Literal["consistent", "paper"] = "consistent"
    integrator: Literal["auto", "rk4", "etdrk4"] = "auto"
    strain_limit: Annotated[float, Field(gt=0, le=0.5, allow_inf_nan=False)] = 0.05
    shape_points: Annotated[int, Field(ge=2, le=1000)] = 21
    shape_every: Annotated[int, Field(ge=1)] = 20

    @model_validator(mode="after")
    def _quadrature(self) -> MassiveSection:
        q = self.quadrature_points
        if q is not None and q < 2 * self.modes + 4:
            raise FieldProblem(
                "quadrature_points", q, f"must be ≥ 2·modes + 4 = {2 * self.modes + 4}"
            )
        return self

    @property
    def quadrature(self) -> int:
        """Gauss–Legendre points along each cable [-]."""
        return self.quadrature_points or 2 * self.modes + 4


class Scenario(_Section):
    """A complete, validated simulation setup (immutable, SI units)."""

    name: str = "custom"
    description: str = ""
    robot: RobotSection
    cables: CablesSection
    trajectory: TrajectorySection
    controller: ControllerSection = ControllerSection()
    simulation: SimulationSection = SimulationSection()
    massive: MassiveSection = MassiveSection()

    @model_validator(mode="after")
    def _inside_frame(self) -> Scenario:
        try:
            traj = self.make_trajectory()
        except ValueError as exc:
            raise FieldProblem("trajectory", MISSING, str(exc)) from None
        t = np.linspace(0.0, traj.law.duration, 721)
        pose = traj(t)[0]
        robot = self.make_robot()
        size = np.ptp(robot.attachments, axis=0).max()
        frame = np.ptp(robot.anchors, axis=0)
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
        corners = np.concatenate(
            [pose[k, :2] + robot.attachment_vectors(pose[k]) for k in range(len(t))]
        )
        from scipy.spatial import QhullError

        try:
            inside = polygon_contains(robot.anchors, corners)
        except QhullError as exc:  # Qhull refuses degenerate point sets
            raise FieldProblem(
                "robot.anchors", MISSING, f"do not span a usable frame ({type(exc).__name__})"
            ) from None
        if not inside.all():
            bad = corners[np.argmin(inside)]
            if self.trajectory.path == "circle":
                centre_in = polygon_contains(robot.anchors, np.array([self.trajectory.center]))[0]
                field = "radius" if centre_in else "center"
            else:
                start_in = polygon_contains(robot.anchors, corners[: robot.n_cables]).all()
                field = "end" if start_in else "start"
            raise FieldProblem(
                f"trajectory.{field}",
                getattr(self.trajectory, field),
                f"the end-effector leaves the frame at ({bad[0]:.4g}, {bad[1]:.4g}) m; "
                "it must stay inside the anchors' polygon",
            )
        ticks = self.duration / self.controller.sample_time
        if ticks > MAX_TICKS:
            given = self.simulation.duration is not None
            raise FieldProblem(
                "simulation.duration" if given else "trajectory",
                self.duration if given else MISSING,
                ("" if given else f"the motion with its hold lasts {self.duration:.4g} s and ")
                + f"needs {ticks:.3g} controller ticks; at most {MAX_TICKS:.0e} are allowed",
            )
        return self

    # -- domain objects ---------------------------------------------------------------------
    def make_robot(self) -> Robot:
        """The robot in SI units, lengths multiplied by ``robot.scale``."""
        r = self.robot
        k = r.scale
        return Robot(k * np.array(r.anchors), k * np.array(r.attachments), r.mass, r.inertia)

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

    @property
    def duration(self) -> float:
        """Simulated time [s]: simulation.duration or the trajectory with its hold."""
        return self.simulation.duration or self.make_trajectory().duration

    # -- files and overrides ----------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return self.model_dump(exclude_none=True)

    def to_toml(self) -> str:
        return tomlwrite.dumps(self.to_dict())

    def override(self, changes: dict[str, Any]) -> Scenario:
        """A new scenario with dotted keys replaced, e.g. ``{"controller.sample_time": 5e-4}``."""
        data = self.model_dump(exclude_none=True, exclude_unset=False)
        for key, value in changes.items():
            _set_dotted(data, key, value)
        return from_dict(data)


def _set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    if not all(parts):
        raise ScenarioError(
            key, value, "keys look like section.field, e.g. controller.natural_frequency"
        )
    node = data
    for depth, part in enumerate(parts[:-1]):
        child = node.get(part)
        if child is None and part in Scenario.model_fields and depth == 0:
            child = node.setdefault(part, {})
        if not isinstance(child, dict):
            prefix = ".".join(parts[: depth + 1])
            raise ScenarioError(key, value, f"unknown section {prefix!r}")
        node = child
    if parts[-1] in ("natural_frequency",):
        for name in ("kp", "kd", "ki"):
            node.pop(name, None)
    if parts[-1] in ("kp", "kd", "ki"):
        node.pop("natural_frequency", None)
    node[parts[-1]] = value


_UNION_TAGS = ("int", "float", "str", "bool", "list[float]", "list[list[float]]")


def _format_location(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not str(part).startswith(("function-", "literal[", "constrained-")) and (
            part not in _UNION_TAGS
        ):
            out += ("." if out else "") + str(part)
    return out or "scenario"


def _scenario_error(exc: ValidationError) -> ScenarioError:
    """One ScenarioError for the first failing field (alternatives of a union joined by 'or')."""
    errors = exc.errors(include_url=False)
    location = _format_location(errors[0]["loc"])
    problem = (errors[0].get("ctx") or {}).get("error")
    if isinstance(problem, FieldProblem):
        field = problem.field if location == "scenario" else f"{location}.{problem.field}"
        return ScenarioError(field, problem.value, problem.allowed)
    value = MISSING if errors[0]["type"] == "missing" else errors[0].get("input")
    messages: list[str] = []
    for err in errors:
        if _format_location(err["loc"]) != location:
            continue
        if err["type"] == "extra_forbidden":
            message = "unknown key; compare with `cdpr show paper-case1`"
        elif err["type"] == "missing":
            message = "required field is missing"
        elif err["type"] in ("model_type", "dict_type"):
            message = "must be a table (a [section] in TOML)"
        else:
            message = err["msg"]
        if messages:
            message = message.removeprefix("Input should be ")
        if message not in messages:
            messages.append(message)
    return ScenarioError(location, value, " or ".join(messages))


def from_dict(data: dict[str, Any]) -> Scenario:
    """Validate a nested dict (as read from TOML) into a Scenario; raises ScenarioError."""
    if not isinstance(data, dict):
        raise ScenarioError("scenario", data, "must be a table of sections")
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise _scenario_error(exc) from None
    except FieldProblem as exc:  # raised by a domain constructor outside pydantic's wrapping
        raise ScenarioError(exc.field, exc.value, exc.allowed) from None


def from_toml(text: str, source: str = "scenario") -> Scenario:
    """Parse TOML text and validate it; syntax errors name the source and line."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, MISSING, f"malformed TOML: {exc}") from None
    return from_dict(data)


def builtin_names() -> list[str]:
    """Names of the scenarios shipped with the package."""
    folder = resources.files("cdpr") / "scenarios"
    return sorted(
        p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml")
    )


def load(name_or_path: str | Path) -> Scenario:
    """A built-in scenario by name, or a scenario file by path."""
    name = str(name_or_path)
    if name in builtin_names():
        text = (resources.files("cdpr") / "scenarios" / f"{name}.toml").read_text()
        return from_toml(text, name)
    path = Path(name)
    if not path.is_file():
        raise ScenarioError(
            "scenario", name, f"no such file and not a built-in ({', '.join(builtin_names())})"
        )
    return from_toml(path.read_text(), str(path))


def parse_assignment(text: str) -> tuple[str, Any]:
    """Parse ``key=value`` from the command line; the value is read as TOML, else a string."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError(
            "--set", text, "expected key=value, e.g. controller.natural_frequency=5"
        )
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value
