"""Plausibility of a scenario before any work: what its run will take, and scales that point to
a unit slip.

``plan`` estimates the run: simulated time, controller ticks, recorded rows, memory (the
estimate of ``cdpr.memory``) and the size of its files (NetCDF and CSV) against the free memory
and the free disk of the output folder. ``unlikely`` flags scales no cable robot has, each
physical bound below stated with where it comes from, and names the likely slip:

- the frame: a cable of length l and weight w = ρA g per metre, pulled at its upper limit
  f_max, sags by w l² / (8 f_max) at mid-span; beyond ``SAG_SHARE`` of its length the robot is
  no longer held by taut cables. Its cables outweigh the EE ``CABLE_WEIGHT_RATIO`` times over.
  The EE's inertia J is that of a uniform plate √(6 J / M) across; attachments that span
  ``SIZE_RATIO`` times more (or less) do not belong to that body;
- the motion: longer than ``LONG_MOTION`` (the cables' modes and the loop settle in seconds);
- the tensions: at the start pose, all cables at most at f_max (those pulling down at f_min)
  lift less than the EE's weight M g: no tensions within the limits can hold it.

``check_stride`` bounds the pre-flight check's work: a long run is checked at every k-th tick.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import memory
from .recording import Recording

SAG_SHARE = 0.05
"""Mid-span sag of the longest cable at f_max, as a share of its length, above which the frame
is flagged [-]: w l / (8 f_max); the paper's case 1 has 2.9e-4."""
CABLE_WEIGHT_RATIO = 10.0
"""Weight of the cables (straight, at the start pose) over the EE's above which the frame is
flagged [-]; the paper's case 1 has 0.17."""
SIZE_RATIO = 30.0
"""Span of the attachments over the size of the plate of the EE's inertia, √(6 J / M), beyond
which (or below whose inverse) the EE is flagged [-]; the paper's EE has 1.0."""
LONG_MOTION = 3600.0
"""Simulated time above which the run is flagged [s]: an hour, 3.6 million ticks at 1 ms."""
NETCDF_HEADER_BYTES = 64 * 2**10
"""Bound on a result file's header, attributes and metadata [B] (26 kB measured)."""
CSV_FLOAT_BYTES = 25
"""Bound on one number of the CSV with its comma [B]: a float64's longest shortest repr,
'-1.2345678901234567e-100' (19 characters measured on the paper's case 1)."""
CHECK_TICKS = 50_000
"""Most controller ticks of four cables the pre-flight check replays [-] (of n > 4 cables,
4/n of it: a tick's work grows with n, 1.6 ms a tick for 16 cables against 0.35 ms for 4);
a longer run is checked at every k-th tick. About 25 s; the examples' runs (22 100 ticks at
most) are checked at every tick."""
CHECK_SECONDS = 8.0
"""Wall time of a first pre-flight check whatever its length [s], its kernels not yet in
numba's cache: compiling them, the natural frequencies at 9 poses (measured on two busy
cores: 9 s for 2 976 ticks of 4 cables)."""
CHECK_TICK_SECONDS = 0.35e-3
"""Wall time of a first pre-flight check per tick of 4 cables [s] (measured on two busy
cores: 9 s for 2 976 ticks, 18 s for 30 001); scaled by the number of cables over 4."""
PYTHON_FACE_TICKS = 10_000
"""Ticks up to which the plant's needs are inverted by the model-based controller's Python
face while its compiled step is not in numba's cache (``kernels.cache.has_entries``) [-]:
compiling the step costs a first check some 25 s, the Python face about 0.6 ms a tick
(1.5–2 s for case 1), the commands the same to 1e-8 N (a test compares)."""
CACHED_CHECK_SECONDS = 1.0
"""Wall time of a pre-flight check whatever its length [s], its kernels in numba's cache
(measured on an idle machine: 0.5 s, and twice that on two busy cores)."""
CACHED_CHECK_TICK_SECONDS = 0.08e-3
"""Its wall time per tick of 4 cables [s] (idle: 0.04 ms; 1.2 s for 30 000 ticks of case 1,
1.5 s of case 2; twice that on two busy cores)."""
PYTHON_FACE_TICK_SECONDS = 1.1e-3
"""Wall time per tick of 4 cables of inverting the plant's needs by the model-based
controller's Python face, where its compiled step is not cached
(``needs_by_python_face``) [s] (idle: 0.55 ms; twice that on two busy cores)."""
UNITS = ((300.0, "millimetres", 1e-3), (30.0, "centimetres", 1e-2))
"""(ratio, unit, metres per unit): lengths that exceed plausible ones by more than the ratio
are taken for lengths in that unit [-, -, m]."""


@dataclass(frozen=True)
class Flag:
    """An implausible value: the key most likely wrong, and a sentence naming the slip."""

    key: str
    message: str


@dataclass(frozen=True)
class Plan:
    """What a run will take: ``duration`` [s], ``ticks``, recorded ``rows``, ``memory`` (the
    estimate), ``netcdf`` and ``csv`` sizes [B] of its files, the ``free_memory`` and the
    ``free_disk`` of ``folder`` [B] (None when not known)."""

    duration: float
    ticks: int
    rows: int
    memory: memory.MemoryEstimate
    netcdf: int
    csv: int
    folder: Path
    free_memory: int | None
    free_disk: int | None

    def lines(self) -> list[tuple[str, str]]:
        """(label, text): the ticks and time, the memory, the files, against what is free."""
        size = memory.size_text
        free_memory = "" if self.free_memory is None else f" of {size(self.free_memory)} free"
        free_disk = "" if self.free_disk is None else f" of {size(self.free_disk)} free"
        return [
            ("ticks:", f"{self.ticks:,} ({self.duration:.4g} s simulated, {self.rows:,} recorded)"),
            ("memory:", f"{self.memory.describe()}{free_memory}"),
            (
                "files:",
                f"up to {size(self.netcdf)} NetCDF + {size(self.csv)} CSV{free_disk} in "
                f"{self.folder}",
            ),
        ]

    def disk_problem(self) -> str | None:
        """Why the files will not fit on the output folder's disk, or None."""
        need = self.netcdf + self.csv
        if self.free_disk is None or need <= self.free_disk:
            return None
        return (
            f"{self.folder}: the run's files would take up to {memory.size_text(need)} "
            f"({memory.size_text(self.netcdf)} NetCDF + {memory.size_text(self.csv)} CSV), "
            f"more than the {memory.size_text(self.free_disk)} free there; raise "
            "simulation.record_every or simulation.shape_every, shorten the run, or give "
            "--out on another disk"
        )


ROW_FLOATS = {2: 11, 3: 22}
"""Floats of a recorded tick besides its cables', by the points' coordinates: time, pose,
rate, reference and the tracking error (planar 1 + 3 + 3 + 3 + 1, spatial 1 + 7 + 6 + 7 + 1)
[-]."""


def plan(scenario, folder: str | Path, plants: int = 1) -> Plan:
    """The estimate of a run of ``scenario`` on ``plants`` plants writing into ``folder``."""
    duration = scenario.duration
    recording = Recording.of(scenario, duration)
    n, d = len(scenario.robot.anchors), scenario.robot.dimension
    shapes = recording.shape_rows * (n * recording.shape_points * d * 8 + 8)
    floats = ROW_FLOATS[d] + 4 * n  # a recorded tick's floats in the files
    netcdf = NETCDF_HEADER_BYTES + recording.rows * (8 * floats + 1 + n) + shapes
    csv = 1024 + recording.rows * (CSV_FLOAT_BYTES * floats + 2 * (1 + n))
    need = memory.estimate(n, recording.rows, recording.shape_rows, recording.shape_points, d)
    return Plan(
        duration=duration,
        ticks=recording.ticks,
        rows=recording.rows,
        memory=need.times(plants),
        netcdf=plants * netcdf,
        csv=plants * csv,
        folder=Path(folder),
        free_memory=memory.available_bytes(),
        free_disk=free_disk(folder),
    )


def free_disk(folder: str | Path) -> int | None:
    """Free bytes of the disk ``folder`` is on, or would be once created [B]; None if unknown."""
    path = Path(folder).absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    try:
        return shutil.disk_usage(path).free
    except OSError:
        return None


def unlikely(scenario) -> list[Flag]:
    """The scenario's implausible scales (see the module docstring), each with its slip."""
    robot, trajectory = scenario.make_robot(), scenario.make_trajectory()
    start = trajectory(np.zeros(1))[0][0]
    with np.errstate(all="ignore"):  # a cable of zero length at the start: no ratio, no flag
        flags = [
            _frame(scenario, robot, start),
            _motion(scenario, trajectory),
            _tensions(scenario, robot, start),
        ]
    return [flag for flag in flags if flag is not None]


def _slip(ratio: float) -> tuple[str, float] | None:
    """The unit and its length [m] that lengths ``ratio`` times too large were given in."""
    for bound, unit, metres in UNITS:
        if ratio >= bound:
            return unit, metres
    return None


def _frame(scenario, robot, start) -> Flag | None:
    cables, gravity = scenario.cables, scenario.simulation.gravity
    lengths = robot.chord_lengths(start)
    sag = cables.rhoA * gravity * lengths.max() / (8 * cables.f_max)
    weight_ratio = cables.rhoA * lengths.sum() / robot.mass
    size = float(np.ptp(robot.attachments, axis=0).max())
    moments = np.linalg.eigvalsh(np.atleast_2d(robot.inertia))  # planar: J alone
    plate = math.sqrt(6 * float(moments.mean()) / robot.mass)  # a square's (cube's) side
    size_ratio = size / plate
    span = np.ptp(robot.anchors, axis=0)
    spans = " × ".join(f"{x:.6g}" for x in span)
    seen = []
    if gravity > 0 and sag > SAG_SHARE:
        seen.append(f"the longest cable sags {100 * sag:.3g} % of its length even at f_max")
    if weight_ratio > CABLE_WEIGHT_RATIO:
        seen.append(
            f"the cables weigh {cables.rhoA * lengths.sum():.4g} kg, {weight_ratio:.3g} times "
            f"the {robot.mass:g} kg EE"
        )
    odd_size = not 1 / SIZE_RATIO <= size_ratio <= SIZE_RATIO
    if odd_size:
        body = "plate" if len(moments) == 1 else "cube"
        inertia = ", ".join(f"{m:g}" for m in moments)
        seen.append(
            f"the EE is {size:.4g} m across but its inertia ({inertia} kg·m²) is a "
            f"{plate:.3g} m {body}'s"
        )
    if not seen:
        return None
    frame = f"the frame spans {spans} m"
    slip = _slip(size_ratio if odd_size else float(span.max()) / 10.0)
    if slip is not None:
        unit, metres = slip
        converted = " × ".join(f"{x * metres:.4g}" for x in span)
        named = (
            f"lengths in {unit}? cdpr reads metres ({converted} m if so; robot.scale = "
            f"{metres:g} converts the lengths and v_max, a_max, j_max at once)"
        )
        return Flag("robot.anchors", f"{frame}; {'; '.join(seen)}: {named}")
    if odd_size:
        return Flag("robot.inertia", f"{'; '.join(seen)}: robot.inertia in other units?")
    return Flag(
        "cables.rhoA",
        f"{frame}; {'; '.join(seen)}: cables.rhoA = {cables.rhoA:g} kg/m in g/m? "
        f"(or cables.f_max = {cables.f_max:g} N in kN?)",
    )


def _motion(scenario, trajectory) -> Flag | None:
    duration = scenario.duration
    if duration <= LONG_MOTION:
        return None
    lasts = f"the run lasts {duration:.6g} s ({duration / 3600:.3g} h)"
    given = scenario.simulation.duration
    if given is not None and given > trajectory.duration:
        return Flag("simulation.duration", f"{lasts}: simulation.duration in milliseconds?")
    hold = scenario.trajectory.hold
    if hold > trajectory.motion_duration:
        return Flag("trajectory.hold", f"{lasts}, {hold:g} s of it held: hold in milliseconds?")
    length, v_max = trajectory.law.distance, trajectory.law.v_max
    span = float(np.ptp(scenario.make_robot().anchors, axis=0).max())
    slip = _slip(span / 10.0)
    if slip is not None:
        return Flag(
            "robot.anchors",
            f"{lasts}: its path is {length:.6g} m long, in a frame of {span:.6g} m: lengths "
            f"in {slip[0]}?",
        )
    return Flag(
        "trajectory.v_max",
        f"{lasts}: its {length:.4g} m path at trajectory.v_max = {v_max:g} m/s: v_max too low?",
    )


def _tensions(scenario, robot, start) -> Flag | None:
    cables, gravity = scenario.cables, scenario.simulation.gravity
    weight = robot.mass * gravity
    up = robot.unit_vectors(start)[:, -1]  # z, the vertical, is the last coordinate
    lift = float(np.sum(np.where(up > 0, cables.f_max, cables.f_min) * up))
    if gravity == 0 or not lift < weight:  # no weight to hold, or a cable of zero length
        return None
    n = robot.n_cables
    slip = (
        f"robot.mass = {robot.mass:g} kg in grams?"
        if robot.mass >= 1000 and weight / 1000 <= lift
        else f"cables.f_max = {cables.f_max:g} N in kN?"
    )
    return Flag(
        "cables.f_max",
        f"at the start pose the {n} cables lift at most {lift:.4g} N (those pulling up at "
        f"f_max = {cables.f_max:g} N, the others at f_min), less than the EE's weight "
        f"{weight:.4g} N ({robot.mass:g} kg; a share of {weight / n:.4g} N a cable): no "
        f"tensions within the limits hold it; {slip}",
    )


def check_stride(scenario) -> int:
    """Every how many controller ticks the pre-flight check of ``scenario`` replays [-]: 1, or
    enough that at most ``CHECK_TICKS`` remain, 4/n of it for n > 4 cables (within
    controller.sample_time's 1 s)."""
    ticks = Recording.of(scenario, scenario.duration).ticks
    budget = max(1, CHECK_TICKS * 4 // max(4, len(scenario.robot.anchors)))
    wanted = -(-ticks // budget)
    return max(1, min(wanted, int(1.0 / scenario.controller.sample_time + 1e-9)))


def checked(scenario):
    """The scenario the pre-flight check replays: ``scenario``, or for a long run the same at
    every ``check_stride``-th tick (controller.sample_time that many times longer)."""
    stride = check_stride(scenario)
    if stride == 1:
        return scenario
    return scenario.override({"controller.sample_time": stride * scenario.controller.sample_time})


def needs_by_python_face(ticks: int) -> bool:
    """Whether the plant's needs over ``ticks`` ticks are inverted by the model-based
    controller's Python face (``PYTHON_FACE_TICKS``), not by its compiled step."""
    from .kernels.cache import has_entries
    from .kernels.model_based import model_based_step

    return ticks <= PYTHON_FACE_TICKS and not has_entries(model_based_step)


def check_seconds(replayed: int, cables: int, kind: str = "pid") -> float:
    """About how long a pre-flight check of ``replayed`` ticks of ``cables`` cables takes
    [s] for a ``kind`` controller: ``CACHED_CHECK_SECONDS`` and ``CACHED_CHECK_TICK_SECONDS``
    a tick where numba's cache holds what it runs (the replay, the massive plant's Jacobian,
    the controller's step, and the model-based step where the plant's needs are not
    inverted by its Python face: ``needs_by_python_face``), the Python face's time
    added where they are; else, or for a user's controller (compiled in each process or run
    in Python), ``CHECK_SECONDS`` and ``CHECK_TICK_SECONDS`` a tick."""
    from .controllers.user import is_user_kind
    from .kernels.cache import has_entries
    from .kernels.compensated import compensated_step
    from .kernels.massive import jacobian
    from .kernels.model_based import model_based_step
    from .kernels.pid import pid_step
    from .kernels.replay import replay

    scale = max(1.0, cables / 4)
    python_face = needs_by_python_face(replayed)
    steps = {"pid": pid_step, "compensated": compensated_step, "model-based": model_based_step}
    needed = [replay, jacobian] + ([steps[kind]] if kind in steps else [])
    if not python_face:  # the needs by the compiled model-based step
        needed.append(model_based_step)
    if is_user_kind(kind) or not all(map(has_entries, needed)):
        return CHECK_SECONDS + replayed * CHECK_TICK_SECONDS * scale
    seconds = CACHED_CHECK_SECONDS + replayed * CACHED_CHECK_TICK_SECONDS * scale
    return seconds + (replayed * PYTHON_FACE_TICK_SECONDS * scale if python_face else 0.0)


def check_plan(scenario) -> str:
    """One line: what the pre-flight check will replay and about how long it will take
    (``check_seconds``)."""
    ticks = Recording.of(scenario, scenario.duration).ticks
    stride = check_stride(scenario)
    replayed = ticks // stride + 1
    seconds = check_seconds(replayed, len(scenario.robot.anchors), scenario.controller.kind)
    sampling = (
        f"{replayed:,} ticks"
        if stride == 1
        else f"one tick in {stride} of {ticks + 1:,} ({replayed:,} ticks; the compensated "
        f"tensions with controller.sample_time = {stride * scenario.controller.sample_time:.4g}"
        " s)"
    )
    return f"checks {sampling}: about {seconds:.0f} s"
