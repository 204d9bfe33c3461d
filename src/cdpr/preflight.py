"""Pre-flight check of a planned run: what the trajectory asks of the robot and of the
scenario's own controller, before simulating.

Along the reference, at every controller tick of the run:

- the structure matrix: where it is singular (for as many cables as degrees of freedom,
  where det W changes sign: in the plane the cable lines meet in a point) and its condition
  number (the moment rows divided by the EE's radius of gyration: ``robot.condition_number``);
- with massless cables, the exact tension margin of the wrench the motion needs,
  Newton–Euler's inverse (``needed_wrench``; in the plane w = (M p̈*_y, M (p̈*_z + g),
  J θ̈*)) (``workspace.feasibility``);
- with massive cables, the commands that make the massive plant follow the reference (its own
  model inverted tick by tick: ``needed_commands``) and whether they stay within the limits;
  for a controller other than the PID, its own commands on the reference (``replayed_commands``;
  a user's controller that fails there is a problem naming the time and what it raised);
  for the PID, the error it makes by meeting the force those commands add as a disturbance
  (``disturbance.pid_error``);
- at poses along the path, the lowest natural frequencies of the massive plant (the EE on its
  quasi-static cables and the cables with the EE held) against the controller's bandwidth.

On a spatial robot the massive rows are the sagging cables' quasi-static margin along the
path (``SAGGING_POSES`` poses) and the natural frequencies; the commands the massive plant
needs and the cables' strain are planar only so far, and its table says so.

A finding is a problem (the plan is not sound: ``cdpr check`` exits 1) or advice; each names
the controller it judges.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

CONDITION_ADVICE = 20.0
"""Condition number of W above which the tensions amplify wrench errors enough to mention [-]."""
RESONANCE = 3.0
"""A natural frequency below RESONANCE × the controller's bandwidth is reported [-]: the
rule of thumb that keeps a flexible mode out of a loop's crossover."""
ERROR_ADVICE = 1e-3
"""Estimated position error from ignoring the cables' mass above which another controller
kind is suggested [m]."""
COMPENSATING = ("compensated", "model-based")
"""The controller kinds that invert a length law."""
FREQUENCY_POSES = 9
"""Poses along the path where the natural frequencies are computed [-]."""
WIDENED = 1.0
"""Where the plant's needs leave the limits, the inversion is repeated with the limits
widened by WIDENED × (f_max − f_min) on each side (their mean kept), to show the commands
unclamped [-]."""


@dataclass(frozen=True)
class Finding:
    """One result of the check: kind, whether it makes the plan unsound (problem), the first
    time [s] and the cable (1-based) it concerns, a value, and a sentence."""

    kind: str
    problem: bool
    message: str
    time: float | None = None
    cable: int | None = None
    value: float | None = None


@dataclass
class Preflight:
    """The findings, and the table of what was measured: (quantity, value, where)."""

    name: str
    findings: list[Finding] = field(default_factory=list)
    table: list[tuple[str, str, str]] = field(default_factory=list)

    @property
    def sound(self) -> bool:
        return not any(f.problem for f in self.findings)


def memory_problem(scenario):
    """Why the check of ``scenario`` will not fit in the memory this machine has free (a
    ``FieldProblem`` naming the key to change; the estimate is ``memory.check_estimate``),
    or None."""
    from . import memory
    from .plausibility import checked
    from .recording import Recording
    from .sections import FieldProblem

    ticks = Recording.of(checked(scenario), scenario.duration).ticks + 1
    cables = len(scenario.robot.anchors)
    need = memory.check_estimate(cables, ticks)
    free = memory.beyond_free(need, memory.CHECK_FIXED_BYTES)
    if free is None:
        return None
    return FieldProblem(
        "simulation.duration",
        scenario.duration,
        f"the pre-flight check of {ticks} ticks of {cables} cables would need about "
        f"{memory.size_text(need)} of memory, more than the {memory.size_text(free)} this "
        "machine has free; shorten the run or raise controller.sample_time",
    )


def check(scenario, frequencies: bool = True) -> Preflight:
    """Check the run that ``scenario`` plans (its trajectory over its duration); first, that
    the check fits in memory (``memory_problem``, raised). A long run is checked at every
    k-th tick (``plausibility.checked``), so that the check takes bounded time."""
    from .plausibility import checked
    from .system import build

    scenario = checked(scenario)
    problem = memory_problem(scenario)
    if problem is not None:
        raise problem

    system = build(scenario, "massless")
    robot, ts = system.robot, system.recording.sample_time
    times = np.arange(system.recording.ticks + 1) * ts
    reference = system.trajectory.sample(times)  # (ticks, 3, POSE_SIZE): pose, rate, accel.
    poses = reference[:, 0]
    wrench = needed_wrench(robot, reference, scenario.simulation.gravity)
    W = robot.structure_matrices_along(poses)
    report = Preflight(scenario.name)
    planar = robot.pattern.NAME == "planar"
    _geometry(report, scenario, robot, W, times)
    if planar:  # the massive plant's length law: planar only so far
        _stiffness(report, scenario)
        _length_law(report, scenario)
    _massless(report, scenario, W, wrench, times, system.limits)
    if not planar:  # the massive plant's inversion is planar only so far
        report.table.append(
            ("commands the motion needs, massive cables [N]", "not computed", SPATIAL_MASSIVE)
        )
        _sagging(report, scenario, robot, poses, wrench, times, system.limits)
    elif "stiffness" in {f.kind for f in report.findings}:  # the massive model does not hold
        report.table.append(("commands the motion needs, massive cables [N]", "not computed", ""))
    else:
        _massive(report, scenario, W, wrench, times)
    _path_hull(report, system.trajectory.path, poses, times)
    if frequencies:
        _frequencies(report, scenario, poses, times)
    return report


SPATIAL_MASSIVE = "the massive plant's inversion is planar only so far"
"""Why a spatial robot's check has no row of the commands the massive plant needs."""
SAGGING_POSES = 40
"""Poses along the path (evenly in time) where a spatial robot's check solves the sagging
cables' statics for the motion's wrench [-]: about 3 ms each on CoGiRo."""
SINGULAR_MEANING = {
    "planar": "the cable lines meet in a point: no tensions can resist a moment about it",
    "spatial": "the cables' wrenches span less than space: some wrench no tensions can make",
}
"""What a singular structure matrix means, by motion pattern."""


def needed_wrench(robot, reference: np.ndarray, gravity: float) -> np.ndarray:
    """The wrench (ticks, DOF) [N, N·m] the cables must supply for the reference rows
    (ticks, 3, POSE_SIZE): Newton–Euler's inverse (``inertial_wrenches``: in the plane
    (M p̈_y, M (p̈_z + g), J θ̈); in space the centre of mass's offset and ω × I ω included)."""
    geometry, dof = robot.pattern, robot.pattern.DOF
    return geometry.inertial_wrenches(
        robot.body, reference[:, 0], reference[:, 1, :dof], reference[:, 2, :dof], gravity
    )


def _stiffness(report, scenario) -> None:
    """The strain at the upper tension limit against the massive plant's overstretch limit."""
    cables, limit = scenario.cables, scenario.massive.strain_limit
    strain = cables.f_max / cables.EA
    report.table.append(("strain at f_max, f_max / EA [-]", f"{strain:.3g}", ""))
    if strain >= limit:
        report.findings.append(
            Finding(
                "stiffness",
                True,
                f"at f_max = {cables.f_max:g} N the cables stretch by {100 * strain:.3g} % "
                f"(EA = {cables.EA:g} N), past massive.strain_limit = {limit:g}: the length "
                f"law L = l (1 − T/EA) that turns the commands of {_named(scenario)} into "
                "lengths holds for T ≪ EA only; raise cables.EA or lower cables.f_max",
                value=float(strain),
            )
        )


def _length_law(report, scenario) -> None:
    """The length law a compensating controller inverts against the one the plant applies."""
    if scenario.controller.kind not in COMPENSATING:
        return
    plant, controller = scenario.massive.length_law, inverted_law(scenario)
    report.table.append(("length law, plant / controller", f"{plant} / {controller}", ""))
    if plant != controller:
        report.findings.append(
            Finding(
                "length-law",
                False,
                f"the {scenario.controller.kind} controller inverts the {controller} length "
                f"law but the massive plant applies the {plant} one (massive.length_law): "
                "its commands are off by about T²/EA per cable, tens of millimetres of error "
                "in the paper's cases; leave controller.model.length_law unset (and the "
                "compensated controller's length-law term on) to follow the plant",
            )
        )


def inverted_law(scenario) -> str:
    """The length law a compensating controller of ``scenario`` inverts: its model's
    (``Scenario.controller_length_law``), except that the compensated controller without its
    length-law term sends T as the tension of a straight cable, which is the exact law."""
    c = scenario.controller
    if c.kind == "compensated" and "length-law" not in c.terms:
        return "exact"
    return scenario.controller_length_law()


def _geometry(report, scenario, robot, W, times) -> None:
    from .robot import SINGULAR_CONDITION, condition_number

    condition = condition_number(robot, W)
    worst = int(np.argmax(condition))
    report.table.append(
        ("largest condition number of W", f"{condition[worst]:.3g}", f"t = {times[worst]:.3f} s")
    )
    crossings = []
    if W.shape[-1] == W.shape[-2]:
        det = np.linalg.det(W)
        for k in np.flatnonzero(np.sign(det[1:]) != np.sign(det[:-1])):
            fraction = det[k] / (det[k] - det[k + 1])
            crossings.append(times[k] + fraction * (times[k + 1] - times[k]))
    else:
        singular = condition > SINGULAR_CONDITION
        crossings = list(times[np.flatnonzero(singular[1:] & ~singular[:-1]) + 1])
    if crossings:
        listed = ", ".join(f"{t:.3f}" for t in crossings)
        report.findings.append(
            Finding(
                "singular",
                True,
                f"the path crosses singular poses of the structure matrix at t = {listed} s "
                f"({SINGULAR_MEANING[robot.pattern.NAME]}, and {_named(scenario)} loses "
                "authority nearby)",
                float(crossings[0]),
            )
        )
    elif condition[worst] > CONDITION_ADVICE:
        report.findings.append(
            Finding(
                "ill-conditioned",
                False,
                f"the structure matrix is ill-conditioned at t = {times[worst]:.3f} s "
                f"(condition {condition[worst]:.3g} > {CONDITION_ADVICE:g}): wrench errors "
                f"of {_named(scenario)} there cost that many times more tension",
                float(times[worst]),
                value=float(condition[worst]),
            )
        )
    report.table.append(("singular crossings", str(len(crossings)), _times(crossings)))


def _ticks(count: int) -> str:
    return f"{count} tick" if count == 1 else f"{count} ticks"


def _times(values) -> str:
    if not len(values):
        return ""
    shown = ", ".join(f"{t:.3f}" for t in values[:4])
    return f"t = {shown}{' …' if len(values) > 4 else ''} s"


def _massless(report, scenario, W, wrench, times, limits) -> None:
    from .workspace.feasibility import tension_margin

    margin = tension_margin(W, wrench, limits.f_min, limits.f_max)
    worst = int(np.argmin(margin.margin))
    report.table.append(
        (
            "smallest tension margin, massless cables [N]",
            f"{margin.margin[worst]:.4g}",
            f"t = {times[worst]:.3f} s",
        )
    )
    short = margin.margin < 0
    if not short.any():
        return
    first = int(np.argmax(short))
    tensions = margin.tensions[worst]
    outside = [
        f"cable {i + 1} {tensions[i]:.0f} N"
        for i in range(tensions.size)
        if not limits.f_min <= tensions[i] <= limits.f_max
    ]
    report.findings.append(
        Finding(
            "infeasible-massless",
            True,
            f"even with massless cables the motion needs tensions outside "
            f"[{limits.f_min:g}, {limits.f_max:g}] N from t = {times[first]:.3f} s "
            f"({_ticks(int(short.sum()))}); at t = {times[worst]:.3f} s the best tensions miss "
            f"the limits by {-margin.margin[worst]:.0f} N ({', '.join(outside) or 'singular'}): "
            f"no controller, {_named(scenario)} included, can follow there",
            float(times[first]),
            value=float(margin.margin[worst]),
        )
    )


def _sagging(report, scenario, robot, poses, wrench, times, limits) -> None:
    """A spatial robot's cables as they sag, quasi-statically: at ``SAGGING_POSES`` poses
    along the path, the exact margin of the wrench the motion needs with each cable hanging
    as Irvine's elastic catenary in its vertical plane (``workspace.sag``: EE-end tensions
    ≥ f_min, winch-end ≤ f_max; the cables' own dynamics left out)."""
    from .workspace.grid import statics_model
    from .workspace.sag import sagging_margin
    from .workspace.spatial import STATICS_MODES

    model = statics_model(scenario, robot, STATICS_MODES)
    picks = np.unique(np.linspace(0, len(times) - 1, SAGGING_POSES).round().astype(int))
    solved = [sagging_margin(model, poses[k], wrench[k], limits.f_min, limits.f_max) for k in picks]
    margins = np.array([sag.margin for sag in solved])
    # an iteration that did not settle gives an estimate: below zero it counts as short (the
    # tensions reached their floor), at or above zero as no statics, as the maps count it
    settled = np.array([sag.converged for sag in solved])
    unsolved = ~np.isfinite(margins) | (~settled & ~(margins < 0))
    if unsolved.any():
        first = int(np.argmax(unsolved))
        report.findings.append(
            Finding(
                "no-sagging-statics",
                True,
                f"the sagging cables have no settled static equilibrium for the motion's "
                f"wrench at {int(unsolved.sum())} of {picks.size} poses checked, from t = "
                f"{times[picks[first]]:.3f} s: cables too heavy for the tensions they must carry "
                "(cables.rhoA, cables.f_min)?",
                float(times[picks[first]]),
            )
        )
    if unsolved.all():
        report.table.append(("smallest tension margin, sagging cables [N]", "no statics", ""))
        return
    worst = int(np.nanargmin(np.where(unsolved, np.nan, margins)))
    report.table.append(
        (
            "smallest tension margin, sagging cables [N]",
            f"{margins[worst]:.4g}",
            f"t = {times[picks[worst]]:.3f} s ({picks.size} poses, cables at rest)",
        )
    )
    short = ~unsolved & (margins < 0)
    if short.any():
        first = int(np.argmax(short))
        report.findings.append(
            Finding(
                "infeasible-sagging",
                True,
                f"with the cables sagging as they hang, the motion's wrench needs tensions "
                f"outside [{limits.f_min:g}, {limits.f_max:g}] N from t = "
                f"{times[picks[first]]:.3f} s ({int(short.sum())} of {picks.size} poses "
                f"checked): at t = {times[picks[worst]]:.3f} s the best tensions miss the "
                f"limits by {-margins[worst]:.3g} N",
                float(times[picks[first]]),
                value=float(margins[worst]),
            )
        )


def _massive(report, scenario, W, wrench, times) -> None:
    """The commands that make the massive plant follow the reference, those of the scenario's
    own controller there, and (for the PID) the error it will make by ignoring the cables' mass."""
    from .plants import PlantError
    from .plants.equilibrium import EquilibriumError

    limits, kind = scenario.cables, scenario.controller.kind
    try:
        needed, short = needed_commands(scenario, times)
    except (EquilibriumError, PlantError) as exc:  # no start: the massive run fails there
        report.table.append(("commands the motion needs, massive cables [N]", "not computed", ""))
        report.findings.append(
            Finding(
                "massive-start",
                True,
                f"the massive plant cannot start the run of {_named(scenario)}: {exc}",
                0.0,
            )
        )
        return
    bounds = f"[{limits.f_min:g}, {limits.f_max:g}]"
    report.table.append(
        (
            "commands the motion needs, massive cables [N]",
            _range(needed),
            f"{_ticks(int(short.sum()))} outside {bounds}",
        )
    )
    if short.any():
        first = int(np.argmax(short))
        report.findings.append(
            Finding(
                "infeasible-massive",
                True,
                f"with massive cables, following the reference needs commands outside {bounds} N "
                f"from t = {times[first]:.3f} s ({_ticks(int(short.sum()))}; {_range(needed)} N: "
                f"the massive plant's own model inverted, the cables' weight, sag, inertia and "
                f"length law included): {_named(scenario)} cannot follow there",
                float(times[first]),
                value=float(_farthest(needed, limits)),
            )
        )
    if kind != "pid":
        _own_commands(report, scenario, times, needed, short)
    disturbance = np.einsum("kij,kj->ki", W, needed) - wrench
    force = np.linalg.norm(disturbance[:, :2], axis=1)
    worst = int(np.argmax(force))
    report.table.append(
        ("force the cables' mass adds [N]", f"{force[worst]:.3g}", f"t = {times[worst]:.3f} s")
    )
    if kind == "pid":
        _pid_error(report, scenario, disturbance, force, times)


def _pid_error(report, scenario, disturbance, force, times) -> None:
    """The PID's error under the force the cables' mass adds (``disturbance.pid_error``)."""
    from .disturbance import pid_error

    robot = scenario.make_robot()
    errors = pid_error(disturbance, robot.mass, robot.inertia, scenario.controller_settings())
    position = np.linalg.norm(errors[:, :2], axis=1)
    worst = int(np.argmax(position))
    estimate = float(position[worst])
    report.table.append(
        (
            "pid error from the cables' mass, estimate [mm]",
            f"{1e3 * estimate:.3g}",
            f"t = {times[worst]:.3f} s; its loop on a rigid EE under that force",
        )
    )
    if estimate > ERROR_ADVICE and report.sound:
        push = int(np.argmax(force))
        report.findings.append(
            Finding(
                "controller",
                False,
                f"the cables' mass changes the force the motion needs by up to "
                f"{force[push]:.3g} N (t = {times[push]:.3f} s); the pid controller, designed "
                f"for massless cables, meets it as a disturbance: expect an error of about "
                f"{1e3 * estimate:.3g} mm (t = {times[worst]:.3f} s; its loop on a rigid EE "
                'under that force, docs/workspace.md). controller.kind = "compensated" or '
                '"model-based" model it (docs/control.md)',
                float(times[worst]),
                value=estimate,
            )
        )


def _own_commands(report, scenario, times, needed, short) -> None:
    """What the scenario's own controller (not the PID) commands on the reference."""
    from .controllers import ControllerError
    from .plants import PlantError
    from .plants.equilibrium import EquilibriumError
    from .system import build

    limits, kind = scenario.cables, scenario.controller.kind
    label = f"commands of the {kind} controller on the reference [N]"
    try:
        own, clamped = replayed_commands(build(scenario, "massive"), times)
    except (EquilibriumError, PlantError) as exc:  # its own massive model has no start
        report.table.append((label, "not computed", ""))
        report.findings.append(
            Finding("controller-start", True, f"the {kind} controller cannot start: {exc}", 0.0)
        )
        return
    except ControllerError as exc:  # a user's step raised, or its forces are not finite
        report.table.append((label, "not computed", f"it failed at t = {exc.time:.3f} s"))
        report.findings.append(
            Finding(
                "controller-failed",
                True,
                f"the {kind} controller failed at t = {exc.time:.3f} s, replayed on the "
                f"reference: {exc}",
                exc.time,
            )
        )
        return
    bounds = f"[{limits.f_min:g}, {limits.f_max:g}]"
    report.table.append((label, _range(own), f"{_ticks(int(clamped.sum()))} clamped to {bounds}"))
    if not clamped.any():
        return
    first = int(np.argmax(clamped))
    why = "as the plant needs"
    if not short.any():
        why = (
            f"although the massive plant's own model needs commands within them "
            f"({_range(needed)} N): "
        )
        why += (
            f"the {kind} controller's model of the cables does not fit this robot "
            "(docs/workspace.md)"
            if kind in COMPENSATING
            else f"the {kind} controller's own commands leave them where the motion need not"
        )
    report.findings.append(
        Finding(
            "infeasible-controller",
            True,
            f"the {kind} controller, replayed on the reference, finds no commands within "
            f"{bounds} N from t = {times[first]:.3f} s ({_ticks(int(clamped.sum()))}, clamped "
            f"there), {why}",
            float(times[first]),
        )
    )


def _named(scenario) -> str:
    return f"the {scenario.controller.kind} controller"


def _range(commands) -> str:
    return f"{commands.min():.0f} … {commands.max():.0f}"


def _farthest(commands, limits) -> float:
    """The command farthest outside [f_min, f_max] [N]."""
    low, high = commands.min(), commands.max()
    return low if limits.f_min - low >= high - limits.f_max else high


def needed_scenario(scenario):
    """The scenario whose controller inverts the massive plant's own model: the model-based
    controller with the plant's cables, modes and length law, clamping where no commands
    within the limits exist (a scenario's ``infeasible = "error"`` would stop the Python
    face's inversion at the first such tick; the compiled replay never stops)."""
    return scenario.override(
        {
            "controller.kind": "model-based",
            "controller.infeasible": "clamp",
            "controller.model.EA": None,
            "controller.model.rhoA": None,
            "controller.model.length_law": None,
            "controller.model.modes": scenario.massive.modes,
        }
    )


def needed_commands(scenario, times) -> tuple[np.ndarray, np.ndarray]:
    """The commands [N] (ticks, n) that make the massive plant follow the reference of
    ``scenario`` at ``times`` [s] (``needed_scenario``, replayed), and the ticks (ticks,) where
    they leave [f_min, f_max]; there the commands are those of the limits widened
    (``WIDENED``): unclamped."""
    from .plausibility import needs_by_python_face
    from .system import build

    system = build(needed_scenario(scenario), "massive")
    python = needs_by_python_face(len(times))
    commands, short = replayed_commands(system, times, python=python)
    if short.any():
        spread = WIDENED * (scenario.cables.f_max - scenario.cables.f_min)
        wide, _ = replayed_commands(system, times, widen=spread, python=python)
        commands = np.where(short[:, None], wide, commands)
    return commands, short


def replayed_commands(
    system, times, widen: float = 0.0, python: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Forces [N] (ticks, n) and infeasibility flags (ticks,) of ``system``'s controller when
    the EE follows the reference exactly: its compiled step (``kernels.replay``; on an uncached
    copy when its types hold a user's classes, as the loop's: ``engine.compiled.cacheable``),
    or its Python ``command`` where it has no compiled face or ``python`` holds. ``widen``
    [N]: the tension limits of a compensating controller's inversion widened by that on each
    side. A controller that fails on the reference (its step raises, or commands not one
    finite force per cable) raises ``ControllerError``, its ``time`` the tick's [s]."""
    from .engine.compiled import cacheable
    from .engine.reference import CHUNK, References
    from .kernels.replay import replay, replay_uncached

    controller = system.controller
    ts, ticks, n = system.recording.sample_time, len(times) - 1, system.robot.n_cables
    rows = References(system.trajectory, ts, controller.reference_offsets, ticks)
    references = np.concatenate([rows.chunk(k) for k in range(0, ticks + 1, CHUNK)])
    if python and widen:  # a copy whose inversion has the limits widened
        import copy
        from dataclasses import replace

        controller, lim = copy.copy(controller), controller.limits
        controller.limits = replace(lim, f_min=lim.f_min - widen, f_max=lim.f_max + widen)
    if python or not hasattr(controller, "compiled"):
        return _python_commands(controller, times, references, n)
    forces = np.zeros((len(times), n))
    feasible = np.zeros(len(times), dtype=np.bool_)
    face = controller.compiled().face()
    params = face.params
    if widen:
        from .kernels.inversion import Limits

        lim = params.limits
        params = params._replace(
            limits=Limits(lim.f_min - widen, lim.f_max + widen, lim.EA, lim.paper_law)
        )
    poses = np.ascontiguousarray(references[:, 0, 0])
    velocities = np.ascontiguousarray(references[:, 0, 1])
    times = np.ascontiguousarray(times, dtype=float)
    kernel = replay if cacheable(params) else replay_uncached
    arguments = (times, poses, velocities, references, forces, feasible)
    failed = kernel(face.step, params, face.state, face.checks, *arguments)
    if failed >= 0:
        raise _step_failure(controller.compiled(), face.checks, times, references, forces, failed)
    return forces, ~feasible


def _python_commands(controller, times, references, n) -> tuple[np.ndarray, np.ndarray]:
    """``replayed_commands`` of a controller with only a Python face: its ``command`` tick by
    tick, on read-only copies of the pose, velocity and reference (as the Python loop gives
    them); ``reset`` first where it has one (it is optional, as in ``cdpr.simulate``)."""
    from .controllers import ControllerError
    from .controllers.checked import forces_message, raised_message, read_only

    name = getattr(controller, "name", type(controller).__name__)
    forces = np.zeros((len(times), n))
    feasible = np.zeros(len(times), dtype=np.bool_)
    if hasattr(controller, "reset"):
        controller.reset()
    for k, t in enumerate(times):
        row = read_only(references[k])
        try:
            command = controller.command(float(t), row[0, 0], row[0, 1], row)
            commanded = np.asarray(command.forces, dtype=float)
            feasible[k] = bool(command.feasible)
            wrong = forces_message(name, float(t), commanded, n)
        except Exception as exc:  # noqa: BLE001 - a user's code may raise anything: a finding
            message = raised_message(name, float(t), exc, part="command")
            raise _failed_at(ControllerError(message), float(t)) from exc
        if wrong is not None:
            raise _failed_at(ControllerError(wrong), float(t))
        forces[k] = commanded
    return forces, ~feasible


def _step_failure(controller, flags, times, references, forces, tick: int) -> Exception:
    """The ``ControllerError`` of a checked compiled step that failed at ``tick`` of the
    replay: a non-finite force, or what the step raised, found by calling it from Python
    (``CompiledController.command``, which keeps the exception) from the first tick to that
    one; the compiled wrapper cannot tell which exception it caught."""
    from .controllers import ControllerError
    from .controllers.checked import NOT_FINITE, forces_message, raised_message

    t = float(times[tick])
    if flags[0] == NOT_FINITE:
        failure = ControllerError(forces_message(controller.name, t, forces[tick]))
    else:
        failure = ControllerError(raised_message(controller.name, t))
        controller.reset()
        try:
            for k in range(tick + 1):
                row = references[k]
                controller.command(float(times[k]), row[0, 0], row[0, 1], row)
        except ControllerError as raised:
            failure = raised
    return _failed_at(failure, t)


def _failed_at(failure: Exception, t: float) -> Exception:
    """``failure`` with the time [s] of the tick its controller failed at (``time``)."""
    failure.time = t
    return failure


def _path_hull(report, path, poses, times) -> None:
    """A waypoint path outside its waypoints' convex hull (a spline's overshoot), and whether
    the infeasible tensions found start there."""
    from .hull import outside_hull
    from .waypoints import WaypointPath, hull_advice

    if not isinstance(path, WaypointPath):
        return
    distance = outside_hull(np.array(path.points), poses[:, : path.dimension])
    worst = int(np.argmax(distance))
    if distance[worst] <= path.hull_tolerance:
        return
    where = poses[worst, : path.dimension]
    message = f"{hull_advice(distance[worst], where)} (t = {times[worst]:.3f} s)"
    outside = distance > path.hull_tolerance
    starts = [
        f.time
        for f in report.findings
        if f.kind.startswith("infeasible") and outside[np.searchsorted(times, f.time)]
    ]
    if starts:
        message += (
            f"; the tensions outside the limits from t = {min(starts):.3f} s come where the "
            "path is outside the hull"
        )
    report.findings.append(
        Finding("path-hull", False, message, float(times[worst]), value=float(distance[worst]))
    )


def _frequencies(report, scenario, poses, times) -> None:
    from .plants import PlantError, make_plant
    from .plants.equilibrium import EquilibriumError
    from .workspace.frequencies import own_modes

    plant = make_plant(scenario, "massive")
    picks = np.unique(np.linspace(0, len(poses) - 1, FREQUENCY_POSES).round().astype(int))
    ee, cable = [], []
    for k in picks:
        try:
            ee_hertz, cable_hertz = own_modes(plant, plant.equilibrium(poses[k]))
        except (EquilibriumError, PlantError):
            continue  # no static equilibrium, or one the plant cannot evaluate
        ee.append((ee_hertz[0], times[k]))
        lowest = int(np.argmin(cable_hertz[:, 0]))
        cable.append((cable_hertz[lowest, 0], times[k], lowest + 1))
    if not ee:
        return
    bandwidth = scenario.controller.bandwidth() / (2 * np.pi)  # [Hz]
    against = _bandwidth_named(scenario)
    for label, values in (("EE on quasi-static cables", ee), ("cables, EE held", cable)):
        hertz, t, *which = min(values)
        where = f"t = {t:.3f} s" + (f", cable {which[0]}" if which else "")
        report.table.append((f"lowest natural frequency, {label} [Hz]", f"{hertz:.3g}", where))
        if hertz < RESONANCE * bandwidth:
            report.findings.append(
                Finding(
                    "resonance",
                    False,
                    f"the lowest mode of the {label} ({hertz:.3g} Hz at {where}) is within "
                    f"{RESONANCE:g}× {against}: the loop will excite it",
                    float(t),
                    which[0] if which else None,
                    float(hertz),
                )
            )


def _bandwidth_named(scenario) -> str:
    """The bandwidth the modes are held against, named: a built-in controller's, or for a
    user's (``python:``) the scenario's key, which the user's code may or may not follow."""
    from .controllers.user import is_user_kind

    c = scenario.controller
    if not is_user_kind(c.kind):
        return f"the bandwidth of {_named(scenario)}, {c.bandwidth_text()}"
    key = "controller.kp" if c.kp is not None else "controller.natural_frequency"
    return f"the scenario's {key}, {c.bandwidth_text()}, if {_named(scenario)} follows it"
