"""Compile the built-in kernels ahead of their use (numba caches them on disk for later
processes).

``python -m cdpr.warmup`` compiles every kernel a run can reach: a short run of each built-in
controller and plant with each integrator, compiled loop and Python loop, a pre-flight check
(the controller replay, the massive plant's statics and Jacobian), and the plants' steps as
first-class functions (the loop of a script's controller calls them so:
``cdpr.engine.compiled.prepare``). It splits the work into parts that run in two processes
at once where the machine has two cores (``STAGES``; numba compiles one function at a time
in a process, and ``cdpr.kernels.cache`` makes their saves safe side by side).

``compile_ahead(scenario, plants)`` starts a helper process that compiles one run's kernels
while the caller does something else (``cdpr run`` checks the plan meanwhile); the caller
then loads them from the cache. A stamp in numba's cache folder per controller kind and plant
(with the kernels' digest) says that their run's kernels are compiled, so that later runs
start no helper.

Each part runs in a process of its own: numba's freshly compiled code and the code it loads
from its cache can differ in the last bit of a result (they are optimised apart, and the
kernels allow reassociation), so a process that compiled a kernel would not reproduce, to the
bit, the runs of the processes that load it.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import subprocess
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path

from .kernels.cache import cache_folder

STAGES = (
    (("etdrk4", "spatial"), ("rk4", "controllers", "spatial-massive")),
    (("plant", "rest", "check"), ("model-based",)),
)
"""The warm-up's parts, in stages of two processes run side by side (each process runs its
parts in turn); a stage starts when the one before has cached what it needs. Stage 1: the
massive plant's two integrators apart (ETDRK4's tick, then a spatial robot's run and check, in
one process; RK4's, then the controllers on the massless plant, in the other): numba links a
callee it finds cached instead of compiling it, and a tick of either scheme compiled in one
process took ~21 s; then a spatial robot on the massive plant (its own RK4 tick, the loop for
it, the cable statics that ETDRK4's part has cached by then: 25 s alone on an empty cache)
beside the spatial massless part.
Stage 2: the massive plant's run (with the PID), the rest (the compensated controller on the
massive plant, the Python loop) and the pre-flight check (its replays of the model-based
step and of another controller, its natural modes); beside them the model-based
controller's runs (it holds a massive model of its own). Each part alone on an empty cache,
in this order: 31 s beside 3 + 17 s; 11 + 7 + 20 s beside 13 s (the check compiles the
model-based step the other process compiles first); side by side 42-48 s in all, where two
stages of whole runs took 60 s."""
PARTS = tuple(part for stage in STAGES for process in stage for part in process)
SHORT = {"simulation.duration": 0.003, "simulation.shape_every": 1}
"""A run of three ticks that reaches every kernel of a full one (recording shapes too)."""


def side_by_side() -> bool:
    """Whether compiling in two processes at once pays and is safe here: two cores for this
    process, and numba's cache saves under a lock (``cdpr.kernels.SAVES_LOCKED``)."""
    from .kernels import SAVES_LOCKED

    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux: every core of the machine
        cores = os.cpu_count() or 1
    return SAVES_LOCKED and cores >= 2


def warm_up(parallel: bool | None = None) -> float:
    """Compile or load every built-in kernel, two processes at once (``parallel``: by default
    where ``side_by_side()``); returns the time it took [s]. A part that fails raises a
    RuntimeError with the end of what it printed."""
    began = time.perf_counter()
    if parallel is None:
        parallel = side_by_side()
    for stage in STAGES:
        if not parallel:
            for process in stage:
                for part in process:
                    _run_part(part)
            continue
        helpers = [_start([f"--part={part}" for part in process], report=True) for process in stage]
        try:  # communicate reads stderr while it waits: a full pipe cannot stall a part
            printed = [helper.communicate()[1] for helper in helpers]
        finally:
            for helper in helpers:
                _end(helper)
        failed = {
            "+".join(process): text
            for process, helper, text in zip(stage, helpers, printed, strict=True)
            if helper.returncode
        }
        if failed:
            told = "; ".join(f"{part}: {text.strip()[-2000:]}" for part, text in failed.items())
            raise RuntimeError(f"cdpr warm-up: a part failed ({told})")
    return time.perf_counter() - began


def _run_part(part: str) -> None:
    """One part of the warm-up (``STAGES``)."""
    from .preflight import check
    from .scenario import load
    from .simulate import simulate

    cases = [
        load(case).override(SHORT | {"massive.integrator": integrator})
        for case, integrator in (("paper-case1", "rk4"), ("paper-case2", "etdrk4"))
    ]

    def run(kind: str, plant: str, engine: str = "compiled") -> None:
        for scenario in cases:
            simulate(scenario.override({"controller.kind": kind}), plant, engine=engine)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        if part in ("rk4", "etdrk4"):
            _integrator(cases[0], part)
        elif part == "plant":  # its steps are pointers: making its face compiles them
            run("pid", "massive")
        elif part == "controllers":
            run("pid", "massless")
            run("compensated", "massless")
            _plant_pointers(cases[0], "massless")
        elif part == "model-based":
            run("model-based", "massive")
            run("model-based", "massless")
            _stamp(["model-based"], ["massless", "massive"])
        elif part == "spatial":  # the spatial pattern's loop, plant, PID, and check
            spatial = load("ipanema3").override(SHORT)
            for engine in ("compiled", "python"):
                simulate(spatial, "massless", engine=engine)
            check(spatial)
            _stamp(["pid"], ["massless"], "spatial")
        elif part == "spatial-massive":  # the massive plant's spatial face and its loop
            spatial = load("ipanema3").override(SHORT)
            for engine in ("compiled", "python"):
                simulate(spatial, "massive", engine=engine)
            _stamp(["pid"], ["massive"], "spatial")
        elif part == "check":  # it inverts the plant's model by the model-based step and
            # replays the scenario's own controller: both replays, and the natural modes
            check(load("paper-case2").override(SHORT | {"controller.kind": "compensated"}))
        else:
            run("compensated", "massive")
            _stamp(["pid", "compensated"], ["massless", "massive"])
            for plant in ("massless", "massive"):
                for kind in ("pid", "compensated", "model-based"):
                    run(kind, plant, engine="python")


def _integrator(scenario, scheme: str) -> None:
    """One tick of the massive plant's ``scheme`` ("rk4" or "etdrk4") kernel alone, from its
    start equilibrium with its tensions held."""
    import numpy as np

    from .kernels import massive_plant
    from .plants import make_plant

    plant = make_plant(scenario, "massive")
    state = plant.initial_state(scenario.make_trajectory()(0.0)[0])
    params, work, outputs, failure = plant.face_arguments(np.linspace(0.0, 1.0, 2))
    tick = getattr(massive_plant, f"{scheme}_tick")
    held = np.array(plant.start.tensions)  # writable, as the loop's: the signature the face types
    tick(params, state, held, work, outputs, failure)


def _plant_pointers(scenario, plant: str) -> None:
    """Compile a built-in plant's three steps as first-class functions."""
    from .engine.compiled import plant_pointers
    from .system import build

    system = build(scenario, plant)
    system.plant.initial_state(system.start)
    plant_pointers(system.plant.compiled(system.recording.sigma))


def _run_scenario(text: str, plants: Sequence[str], later: bool = False) -> None:
    """The Jacobian of the pre-flight check's natural modes first (the check reaches it last,
    while it compiles its first parts and the statics it needs itself), at a straight-cable
    state of the massive plant (no equilibrium needed); then three ticks of the scenario
    (TOML text) on each plant: what its run needs. Then "ready" on stdout; ``later``: then
    the check's model-based replay (``_check_replay``), for the runs after this one."""
    import numpy as np

    from .plants import PlantError, make_plant
    from .scenario import from_toml
    from .simulate import SimulationError, simulate

    scenario = from_toml(text).override(SHORT)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if scenario.pattern.NAME == "planar":  # the check's massive rows: planar only
            massive = make_plant(scenario, "massive")
            model, pose = massive.model, scenario.make_trajectory()(0.0)[0]
            modes = np.zeros((model.n, model.m, 2))
            chords = np.linalg.norm(model.chords(pose), axis=1)
            try:
                massive.jacobian(model.join(pose, np.zeros(3), modes, modes), 0.999 * chords)
            except PlantError:  # the check will say why
                pass
        for plant in plants:
            try:
                simulate(scenario, plant)
            except SimulationError:  # a run that fails may have compiled nothing: no stamp
                continue
            _stamp([scenario.controller.kind], [plant], scenario.pattern.NAME)
        print("ready", flush=True)
        if later:  # the caller may be gone before this ends: its own session, no stdout
            with contextlib.suppress(OSError):  # already a session's leader: as it is
                os.setsid()
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            _check_replay(scenario)


def _check_replay(scenario) -> None:
    """The model-based step and its replay, as the pre-flight check inverts the massive
    plant's model by them (on a cache without them it takes the Python face instead:
    ``plausibility.needs_by_python_face``)."""
    import numpy as np

    from .plants import PlantError
    from .plants.equilibrium import EquilibriumError
    from .preflight import needed_scenario, replayed_commands
    from .system import build

    try:
        system = build(needed_scenario(scenario), "massive")
        ticks = system.recording.ticks
        replayed_commands(system, np.arange(ticks + 1) * system.recording.sample_time)
    except (PlantError, EquilibriumError, ArithmeticError, ValueError):
        pass  # a scenario the check cannot invert: nothing to compile for it


def _stamps(
    kinds: Sequence[str], plants: Sequence[str], pattern: str = "planar"
) -> list[Path] | None:
    """The stamps saying that the runs of these controller kinds and plants on a robot of the
    motion pattern ``pattern`` are compiled, or None where numba's cache folder cannot be
    told."""
    from .kernels import loop

    folder = cache_folder(loop.run)
    if folder is None:
        return None
    return [
        folder / f"cdpr-run-{kind}-{plant}-{pattern}.compiled" for kind in kinds for plant in plants
    ]


def _stamp(kinds: Sequence[str], plants: Sequence[str], pattern: str = "planar") -> None:
    from .kernels import compiled_for

    for path in _stamps(kinds, plants, pattern) or []:
        try:
            path.write_text(compiled_for())
        except OSError:  # no cache to write to: numba caches nothing there either
            return


def compiled_already(kind: str, plants: Sequence[str], pattern: str = "planar") -> bool:
    """Whether runs of the controller ``kind`` on ``plants`` (a robot of the motion pattern
    ``pattern``) find their kernels compiled: a stamp for each, written for these sources,
    files, numba, Python and processor."""
    from .kernels import compiled_for

    stamps = _stamps([kind], plants, pattern)
    if stamps is None:
        return False
    try:
        key = compiled_for()
        return all(path.read_text() == key for path in stamps)
    except OSError:
        return False


def _start(
    arguments: list[str], piped: bool = False, report: bool = False, ready: bool = False
) -> subprocess.Popen:
    """``python -m cdpr.warmup ARGUMENTS``; ``piped``: its stdin takes bytes; ``report``: its
    stderr is kept (text) for a failure's message; ``ready``: its stdout is read (bytes)."""
    return subprocess.Popen(
        [sys.executable, "-m", "cdpr.warmup", *arguments],
        stdin=subprocess.PIPE if piped else subprocess.DEVNULL,
        stdout=subprocess.PIPE if ready else subprocess.DEVNULL,
        stderr=subprocess.PIPE if report else subprocess.DEVNULL,
        text=report,
        errors="replace" if report else None,
    )


def _end(process: subprocess.Popen) -> None:
    if process.poll() is None:
        process.kill()
        process.wait()


class AheadOfTime:
    """A helper process compiling a run's kernels; ``wait()`` before the run (``with``: ends
    it on the way out, whatever happened). Where the pre-flight check's model-based step is
    not in numba's cache, the helper then compiles it for the runs after this one, and goes
    on after ``wait()`` and after the command has returned (in a session of its own from
    then on: a terminal's Ctrl-C does not reach it; about half a minute; before, ending the
    run ends it). No helper where compiling side by side does not pay or is not safe
    (``side_by_side``), where there is nothing to compile, for a user's controller
    (``python:`` kinds: a loop that holds one is compiled in each process, and the helper
    would import its code again), or where one cannot be started: the run then compiles what
    it needs itself."""

    def __init__(self, scenario, plants: Sequence[str]) -> None:
        from .controllers.user import is_user_kind
        from .kernels.cache import has_entries
        from .kernels.model_based import model_based_step

        self.process, self.later, self.detached = None, False, False
        kind = scenario.controller.kind
        if is_user_kind(kind) or not side_by_side():
            return
        pattern = scenario.pattern.NAME
        needed = [] if compiled_already(kind, plants, pattern) else list(plants)
        self.later = pattern == "planar" and not has_entries(model_based_step)
        if not (needed or self.later):
            return
        try:
            text = scenario.to_toml().encode("utf-8")
            arguments = ["--scenario", "-", "--plant", *needed] + (["--later"] * self.later)
            self.process = _start(arguments, piped=True, ready=True)
            self.process.stdin.write(text)
            self.process.stdin.close()
        except Exception:  # noqa: BLE001 - no helper at all is always a safe outcome
            self.stop()

    def wait(self, timeout: float = 300.0) -> None:
        """Wait until the helper has compiled the run's kernels (at most ``timeout`` [s]; then
        the run compiles); one that goes on to compile for later runs is left to it."""
        if self.process is None:
            return
        import threading

        ready = threading.Event()

        def read() -> None:
            try:
                for line in self.process.stdout:
                    if line.strip() == b"ready":
                        ready.set()
                        return
            except (OSError, ValueError):
                pass

        reader = threading.Thread(target=read, daemon=True)
        reader.start()
        reader.join(timeout)
        if ready.is_set() and self.later:
            self.detached = True
        elif ready.is_set():
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.stop()
        else:
            self.stop()

    def stop(self) -> None:
        if self.process is None:
            return
        if self.detached:  # compiling for later runs: left to finish
            self.process.stdout.close()
        else:
            _end(self.process)

    def __enter__(self) -> AheadOfTime:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def compile_ahead(scenario, plants: Sequence[str]) -> AheadOfTime:
    """Start compiling, in a helper process, what running ``scenario`` on ``plants`` needs."""
    return AheadOfTime(scenario, plants)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m cdpr.warmup", description=__doc__)
    parser.add_argument(
        "--part",
        action="append",
        choices=PARTS,
        help="compile one part of the kernels (repeat: in turn)",
    )
    parser.add_argument("--scenario", help="'-': compile one run of the TOML on stdin")
    parser.add_argument("--plant", nargs="*", default=["massless"])
    parser.add_argument(
        "--later", action="store_true", help="then the check's model-based step (--scenario)"
    )
    args = parser.parse_args(argv)
    if args.scenario == "-":
        _run_scenario(sys.stdin.buffer.read().decode("utf-8"), args.plant, args.later)
    elif args.part:
        for part in args.part:
            _run_part(part)
    else:
        print(f"cdpr kernels compiled or loaded in {warm_up():.1f} s")


if __name__ == "__main__":
    main()
