"""Pre-flight check of a planned run: what the trajectory asks of the robot, before simulating.

Along the reference, at every controller tick of the run:

- the structure matrix: where it is singular (for three cables, where det W changes sign:
  the cable lines meet in a point) and its condition number (the moment row divided by the
  EE's radius of gyration √(J/M));
- with massless cables, the exact tension margin of the wrench the motion needs,
  w = (M p̈*_y, M (p̈*_z + g), J θ̈*) (``workspace.feasibility``);
- with massive cables, the tensions the compensated controller computes on the reference
  (perfect tracking: the length law, the sagging cables' end force, their inertia; all terms),
  whether they stay within the limits, and how far they are from the massless ones: a PID
  meets that difference as a disturbance, of order |ΔF| / (M ωn²) in position;
- at poses along the path, the lowest natural frequencies of the massive plant (the EE on its
  quasi-static cables and the cables with the EE held) against the controller's bandwidth.

A finding is a problem (the plan is not sound: ``cdpr check`` exits 1) or advice.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

CONDITION_ADVICE = 20.0
"""Condition number of W above which the tensions amplify wrench errors enough to mention [-]."""
SINGULAR_CONDITION = 1e8
"""Condition number of W that counts as singular when W is not square [-]."""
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
MASSLESS_TICKS = 3000
"""Most ticks at which the massless tensions are compared with the massive ones (every k-th
tick of a longer run) [-]."""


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
    reference = system.trajectory.sample(times)  # (ticks, 3, 3): pose, rate, acceleration
    poses, accelerations = reference[:, 0], reference[:, 2]
    gravity = scenario.simulation.gravity
    wrench = np.column_stack(
        [
            robot.mass * accelerations[:, 0],
            robot.mass * (accelerations[:, 1] + gravity),
            robot.inertia * accelerations[:, 2],
        ]
    )
    W = np.array([robot.structure_matrix(p) for p in poses])
    report = Preflight(scenario.name)
    _geometry(report, robot, W, times)
    _stiffness(report, scenario)
    _length_law(report, scenario)
    _massless(report, W, wrench, times, system.limits)
    _massive(report, scenario, W, times, reference)
    if frequencies:
        _frequencies(report, scenario, poses, times)
    return report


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
                "law L = l (1 − T/EA) holds for T ≪ EA only; raise cables.EA or lower "
                "cables.f_max",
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


def _geometry(report, robot, W, times) -> None:
    from .robot import condition_number

    condition = condition_number(robot, W)
    worst = int(np.argmax(condition))
    report.table.append(
        ("largest condition number of W", f"{condition[worst]:.3g}", f"t = {times[worst]:.3f} s")
    )
    crossings = []
    if W.shape[-1] == 3:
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
                "(the cable lines meet in a point: no tensions can resist a moment about it, "
                "and the controller loses authority nearby)",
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
                "there cost that many times more tension",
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


def _massless(report, W, wrench, times, limits) -> None:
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
            f"the limits by {-margin.margin[worst]:.0f} N ({', '.join(outside) or 'singular'})",
            float(times[first]),
            value=float(margin.margin[worst]),
        )
    )


def _massive(report, scenario, W, times, reference) -> None:
    """The compensated controller's tensions on the reference (perfect tracking)."""
    from .controllers.options import TERMS
    from .distribution import improved_closed_form
    from .system import build

    compensated = scenario.override(
        {"controller.kind": "compensated", "controller.terms": list(TERMS)}
    )
    system = build(compensated, "massive")
    robot, limits = system.robot, system.limits
    needed, infeasible = compensated_tensions(system, times)
    gravity = scenario.simulation.gravity
    stride = -(-len(times) // MASSLESS_TICKS)
    change = []
    for k in range(0, len(times), stride):
        accel = reference[k, 2]
        w = np.array(
            [robot.mass * accel[0], robot.mass * (accel[1] + gravity), robot.inertia * accel[2]]
        )
        massless = improved_closed_form(W[k], w, limits.f_min, limits.f_max)
        change.append(W[k][:2] @ (needed[k] - massless.forces))
    force = np.linalg.norm(np.array(change), axis=1)
    outside = int(infeasible.sum())
    counted = _ticks(outside)
    worst = int(np.argmax(force))
    when = times[stride * worst]
    report.table.append(
        (
            "tensions needed, massive cables [N]",
            f"{needed.min():.0f} … {needed.max():.0f}",
            f"{counted} outside [{limits.f_min:g}, {limits.f_max:g}]",
        )
    )
    report.table.append(
        (
            "force the cables' mass adds [N]",
            f"{force[worst]:.3g}",
            f"t = {when:.3f} s",
        )
    )
    if infeasible.any():
        first = int(np.argmax(infeasible))
        report.findings.append(
            Finding(
                "infeasible-massive",
                True,
                f"with massive cables the motion needs tensions outside "
                f"[{limits.f_min:g}, {limits.f_max:g}] N from t = {times[first]:.3f} s "
                f"({counted}; the cables' weight, sag and inertia included)",
                float(times[first]),
            )
        )
    bandwidth = scenario.controller.bandwidth()
    estimate = force[worst] / (robot.mass * bandwidth**2)
    report.table.append(
        (
            "PID error from ignoring the cables' mass, estimate [mm]",
            f"{1e3 * estimate:.3g}",
            f"|ΔF| / (M ωn²), ωn = {bandwidth:g} rad/s",
        )
    )
    feasible = not any(f.kind.startswith("infeasible") for f in report.findings)
    if scenario.controller.kind == "pid" and estimate > ERROR_ADVICE and feasible:
        report.findings.append(
            Finding(
                "controller",
                False,
                f"the cables' mass changes the force the motion needs by up to "
                f"{force[worst]:.3g} N (t = {when:.3f} s); the PID, designed for "
                f"massless cables, meets it as a disturbance: expect errors of order "
                f"{1e3 * estimate:.3g} mm at ωn = {bandwidth:g} rad/s. controller.kind = "
                '"compensated" or "model-based" model it (docs/control.md)',
                float(when),
                value=float(estimate),
            )
        )


def compensated_tensions(system, times) -> tuple[np.ndarray, np.ndarray]:
    """Forces [N] (ticks, n) and feasibility flags (ticks,) of ``system``'s controller when the
    EE follows the reference exactly, by its compiled step (``kernels.replay``)."""
    from .engine.reference import CHUNK, References
    from .kernels.replay import replay

    controller = system.controller.compiled()
    face = controller.face()
    ts, ticks = system.recording.sample_time, len(times) - 1
    rows = References(system.trajectory, ts, controller.reference_offsets, ticks)
    references = np.concatenate([rows.chunk(k) for k in range(0, ticks + 1, CHUNK)])
    poses = np.ascontiguousarray(references[:, 0, 0])
    velocities = np.ascontiguousarray(references[:, 0, 1])
    forces = np.zeros((len(times), system.robot.n_cables))
    feasible = np.zeros(len(times), dtype=np.bool_)
    times = np.ascontiguousarray(times, dtype=float)
    state = face.state
    replay(face.step, face.params, state, times, poses, velocities, references, forces, feasible)
    return forces, ~feasible


def _frequencies(report, scenario, poses, times) -> None:
    from .plants import PlantError, make_plant
    from .plants.equilibrium import EquilibriumError
    from .workspace.frequencies import natural_modes

    plant = make_plant(scenario, "massive")
    picks = np.unique(np.linspace(0, len(poses) - 1, FREQUENCY_POSES).round().astype(int))
    ee, cable = [], []
    for k in picks:
        try:
            modes = natural_modes(plant, plant.equilibrium(poses[k]))
        except (EquilibriumError, PlantError):
            continue  # no static equilibrium, or one the plant cannot evaluate
        ee.append((2 * np.pi * modes.ee_frequencies[0], times[k]))
        lowest = int(np.argmin(modes.cable_frequencies[:, 0]))
        cable.append((2 * np.pi * modes.cable_frequencies[lowest, 0], times[k], lowest + 1))
    if not ee:
        return
    bandwidth = scenario.controller.bandwidth()
    for label, values in (("EE on quasi-static cables", ee), ("cables, EE held", cable)):
        omega, t, *which = min(values)
        where = f"t = {t:.3f} s" + (f", cable {which[0]}" if which else "")
        report.table.append((f"lowest natural frequency, {label} [rad/s]", f"{omega:.3g}", where))
        if omega < RESONANCE * bandwidth:
            report.findings.append(
                Finding(
                    "resonance",
                    False,
                    f"the lowest mode of the {label} ({omega:.3g} rad/s, {omega / 2 / np.pi:.3g}"
                    f" Hz at {where}) is within {RESONANCE:g}× the controller's bandwidth "
                    f"ωn = {bandwidth:g} rad/s: the loop will excite it",
                    float(t),
                    which[0] if which else None,
                    float(omega),
                )
            )
