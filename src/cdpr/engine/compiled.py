"""Driver of the compiled loop: hands the System's compiled faces to ``cdpr.kernels.loop``,
runs it a slice of ticks per call (progress, and a Ctrl-C between calls), and turns its status
into the Python loop's exceptions.

Slices: the reference comes in chunks of ``reference.CHUNK`` ticks, and a call runs at most
the rest of a chunk and about ``SLICE`` seconds of ticks, by the time per tick the earlier
calls took; the first call of a loop with a step not cdpr's own runs ``FIRST`` ticks (its
cost is unknown). A KeyboardInterrupt (Ctrl-C) is raised between calls, as numba's compiled
code does not look for signals: a step that never returns cannot be interrupted. How the ticks
are sliced changes no number: each call carries the loop's state on (``kernels.loop``).
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ..controllers import ControllerError, InfeasibleWrenchError
from ..controllers.checked import NOT_FINITE, forces_message, raised_message
from ..kernels import loop as kernel
from ..kernels.pattern import MARKERS
from ..kernels.protocol import as_pointer, controller_signature, is_direct, plant_signatures
from ..kernels.status import Status
from ..plants.base import PlantError
from .python import runaway_message
from .reference import CHUNK, References

SLICE = 0.2
"""Wall time a call of the loop should take at most, once the time per tick is known [s]:
the longest a Ctrl-C waits for a step that returns."""
FIRST = 64
"""Ticks in the first call of a loop whose steps are not all cdpr's own [-]."""


def _has_face(plant) -> bool:
    return callable(getattr(plant, "compiled", None))


def supports(system) -> bool:
    """Whether the compiled loop can run this system (both parts have a compiled face: a
    ``compiled`` method)."""
    return (
        system.controller is not None
        and callable(getattr(system.controller, "compiled", None))
        and _has_face(system.plant)
    )


@dataclass(frozen=True)
class Prepared:
    """What the compiled loop runs: the controller, its face and the plant's, the loop's
    functions and data, settings and counters, the reference stream, and the loop kernel
    itself (``kernel.run``, or ``kernel.run_uncached``: see ``prepare``). Preparing compiles
    what is not cached yet."""

    controller: object
    controller_face: object
    plant_face: object
    steps: kernel.Steps
    controller_data: kernel.ControllerData
    plant_data: kernel.PlantData
    settings: kernel.LoopSettings
    state: kernel.LoopState
    references: References
    loop: Callable = kernel.run
    own: bool = True
    """Whether every step is one of cdpr's kernels (known to be fast: the first call may run
    a whole chunk)."""

    def kernel_arguments(self, records) -> tuple:
        """The loop's arguments after (first, last, y, references)."""
        return (
            self.steps,
            self.controller_data,
            self.plant_data,
            self.settings,
            records,
            self.state,
        )


def prepare(system) -> Prepared:
    """The compiled faces and settings of a system (``supports(system)`` must hold)."""
    recording = system.recording
    controller = system.controller.compiled()
    settings = kernel.LoopSettings(
        ticks=recording.ticks,
        sample_time=recording.sample_time,
        record_every=recording.every,
        shape_every=recording.shape_every,
        stop_infeasible=bool(controller.stop_on_infeasible),
        box=np.asarray(system.limits.box, dtype=float),
        pattern=MARKERS[system.robot.pattern.NAME],
    )
    state = kernel.LoopState(
        np.zeros(1, np.int64),
        np.zeros(1, np.int64),
        np.zeros(1, np.int64),
        np.zeros(system.robot.n_cables),
    )
    references = References(
        system.trajectory, recording.sample_time, controller.reference_offsets, recording.ticks
    )
    control, plant = controller.face(), system.plant.compiled(recording.sigma)
    steps = kernel.Steps(control.step, plant.advance, plant.evaluate, plant.shapes)
    controller_data = kernel.ControllerData(control.params, control.state, control.checks)
    plant_data = kernel.PlantData(plant.params, plant.work, plant.outputs, plant.failure)
    loop = kernel.run
    if not all(map(is_direct, steps)) and not cacheable(controller_data, plant_data):
        steps, loop = _through_pointers(steps, control, plant), kernel.run_uncached
    return Prepared(
        controller,
        control,
        plant,
        steps,
        controller_data,
        plant_data,
        settings,
        state,
        references,
        loop,
        own=all(map(_is_cdprs_kernel, steps)),
    )


def _is_cdprs_kernel(step) -> bool:
    """Whether a loop step (a marker or a first-class function) is one of cdpr's kernels."""
    if is_direct(step):
        return True
    cres = getattr(step, "cres", None)  # a first-class function (protocol.StepPointer)
    module = getattr(getattr(cres, "fndesc", None), "modname", "")
    return module.startswith("cdpr.kernels.")


def cacheable(*values) -> bool:
    """Whether a loop compiled for these values may go into numba's on-disk cache: only when
    every NamedTuple class in them is cdpr's own. The cache's index keys hold the argument
    types, and a NamedTuple's type holds its class. A class numba pickles by value (one defined
    in ``__main__``, in a function, or in a module loaded from a path, as a script's) comes
    back as another class, so its key never matches and every process would add an entry; a
    class pickled by reference (a user's importable module) makes every later process that
    cannot import that module fail while loading the index, whatever it runs."""
    for value in values:
        if isinstance(value, tuple):
            if hasattr(type(value), "_fields") and not _is_cdprs(type(value)):
                return False
            if not cacheable(*value):
                return False
    return True


def _is_cdprs(cls: type) -> bool:
    """Whether ``cls`` is defined at the top of one of cdpr's modules."""
    name = cls.__module__
    module = sys.modules.get(name)
    if module is None or not (name == "cdpr" or name.startswith("cdpr.")):
        return False
    return getattr(module, cls.__qualname__, None) is cls


def _through_pointers(steps: kernel.Steps, control, plant) -> kernel.Steps:
    """Every step as a first-class function, for a loop that is compiled in every process
    (its types hold a user's classes, which stay out of numba's cache: ``cacheable``): calling
    cdpr's own steps through pointers keeps that compilation small (about 5 s instead of 20 s with
    the massive plant inlined; benchmarks/run.py measures what the pointers cost a run)."""
    controller = as_pointer(steps.controller, controller_signature(control.params), "controller")
    return kernel.Steps(controller, *plant_pointers(plant))


def plant_pointers(plant) -> tuple:
    """A ``PlantFace``'s advance, evaluate and shapes as first-class functions (compiled for its
    params and work where they are cdpr's kernels)."""
    signatures = plant_signatures(plant.params, plant.work, plant.outputs, plant.failure)
    steps = {"advance": plant.advance, "evaluate": plant.evaluate, "shapes": plant.shapes}
    return tuple(
        as_pointer(step, signature, f"plant {name}")
        for (name, step), signature in zip(steps.items(), signatures, strict=True)
    )


def load_loop(prepared: Prepared, state: np.ndarray, recorder) -> None:
    """Compile (or load from the cache) the loop for these faces, running no tick, so that a
    run's wall time measures the loop alone."""
    rows = prepared.references.chunk(0)[:0]
    y = np.array(state, dtype=float)
    prepared.loop(0, 0, y, rows, *prepared.kernel_arguments(recorder.arrays))


HELD_SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""Signals held while the loop is called and delivered between two calls."""


@contextmanager
def signals_between_calls() -> Iterator[Callable[[], None]]:
    """Ctrl-C and SIGTERM held while a call of the compiled loop is dispatched and runs, and
    delivered by the returned function between two calls: a KeyboardInterrupt raised inside
    numba's dispatcher (between its type checks) leaves it broken ("_get_wrapper_address()
    missing 1 required positional argument"). Only Python handlers are held (the default
    Ctrl-C handler, the CLI's SIGTERM); a signal that came after the last delivery is raised
    again once the handlers are back. In the main thread only (where handlers run)."""
    if threading.current_thread() is not threading.main_thread():
        yield lambda: None
        return
    caught: list[int] = []
    handlers = {sig: signal.getsignal(sig) for sig in HELD_SIGNALS}
    handlers = {sig: h for sig, h in handlers.items() if callable(h)}

    def deliver() -> None:
        if caught:
            sig = caught[0]
            caught.clear()
            handlers[sig](sig, None)

    for sig in handlers:
        signal.signal(sig, lambda sig, frame: caught.append(sig))
    try:
        yield deliver
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
        if caught:
            signal.raise_signal(caught[0])


def run(
    system,
    prepared: Prepared,
    state: np.ndarray,
    recorder,
    progress: Callable[[int, int], None] | None,
) -> np.ndarray:
    """Run all ticks into ``recorder``; returns the final state. Raises InfeasibleWrenchError
    or PlantError with the messages of the Python loop; ``error.time`` is the tick's time."""
    ts, ticks = system.recording.sample_time, system.recording.ticks
    controller, controller_face, plant_face = (
        prepared.controller,
        prepared.controller_face,
        prepared.plant_face,
    )
    loop_state, references = prepared.state, prepared.references
    y = np.array(state, dtype=float)
    arguments = prepared.kernel_arguments(recorder.arrays)
    status = Status.OK
    first = 0
    per_tick = 0.0 if prepared.own else None  # [s]; None: not known yet
    try:
        with signals_between_calls() as deliver:
            while status == Status.OK:
                start = first - first % CHUNK
                rows = references.chunk(start)
                end = start + len(rows)
                if per_tick is None:
                    last = min(end, first + FIRST)
                elif per_tick * (end - first) <= SLICE:
                    last = end
                else:
                    last = min(end, first + max(1, int(SLICE / per_tick)))
                if first != start or last != end:
                    rows = rows[first - start : last - start]
                began = time.perf_counter()
                status = prepared.loop(first, last, y, rows, *arguments)
                per_tick = (time.perf_counter() - began) / (last - first)
                first = last
                recorder.k, recorder.ks = int(loop_state.rows[0]), int(loop_state.shape_rows[0])
                if progress is not None:
                    progress(min(first, ticks), ticks)
                deliver()  # a Ctrl-C or SIGTERM held during the call
    finally:  # a Ctrl-C between calls: what the loop recorded is kept
        recorder.k, recorder.ks = int(loop_state.rows[0]), int(loop_state.shape_rows[0])
    if status == Status.DONE:
        return y
    tick = int(loop_state.tick[0])
    t = tick * ts
    geometry = system.robot.pattern
    error: Exception
    if status == Status.CONTROLLER_FAILED:
        flags, forces = controller_face.checks, loop_state.forces
        message = (
            forces_message(controller.name, t, forces)
            if flags[0] == NOT_FINITE
            else raised_message(controller.name, t)
        )
        error = ControllerError(message)
    elif status == Status.INFEASIBLE:
        error = InfeasibleWrenchError(
            controller.infeasible_message(t, y[: geometry.POSE_SIZE].copy(), controller_face.state)
        )
    elif status == Status.OVERFLOW:
        raise RuntimeError(f"internal error: record arrays too small at tick {tick}")
    elif status == Status.EE_NOT_FINITE:
        error = PlantError("the end-effector state is not finite")
    elif status == Status.RUNAWAY:
        error = PlantError(runaway_message(y[: geometry.DIMENSION]))
    else:
        error = system.plant.failure(status, plant_face.failure)
    error.time = t
    raise error
