"""The compiled protocol of controllers and plants, and how their steps reach the loop.

Controller face (``ControllerFace``): a compiled step

    step(params, state, t, pose, velocity, reference, forces) -> bool

params: the controller's own NamedTuple (gains, robot, scratch arrays); state (k,) float64:
its memory, updated in place; t [s]; pose (POSE_SIZE,) and velocity (DOF,) of the robot's
motion pattern, measured; reference (offsets, 3, POSE_SIZE): pose, rate and acceleration
references at the tick's reference offsets (the first at t); forces (n,) [N]: written.
Returns whether the forces are feasible. pose, velocity and reference are inputs: a user's
step in checked mode (the default of ``cdpr.CompiledController``,
``cdpr.controllers.checked``) gets them typed read-only (``checked_signature``), and its
failures reach the loop through ``failed``.

Plant face (``PlantFace``): three compiled functions on the plant's params and work

    advance(params, y, u, work, outputs, failure) -> Status   one tick, input u held
    evaluate(params, y, u, work, outputs, failure) -> Status  outputs at y, no step
    shapes(params, y, work, out) -> None                      cable points (n, P, 2) [m]

y: the plant state (pose, pose rate, then the plant's own entries), updated in place;
outputs: the ``Outputs`` at the state where the tick started; failure: where it failed.

How the loop calls a step (``call``): through a first-class function pointer (numba's
``FunctionType``), or directly where the step is one of cdpr's kernels registered here with
a marker (``direct``), so that LLVM optimises across the call. A pointer's step is compiled
once, not into every loop that calls it, and costs about 0.05–0.1 µs a call: cdpr's cheap
steps (the PID, the compensated controller, the massless plant) are direct, its expensive
ones (the massive plant, the model-based controller) and every user's step are pointers. A
loop is compiled once per combination of parameter types, not per function, and its cache
stays valid when a user edits a step; the cache of cdpr's kernels is cleared whenever a
kernel source changes (``cdpr.kernels``).
``CompileResultWAP`` is numba API outside its top-level namespace; ``first_class`` is the one
place that uses it.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import typeof, types
from numba.core.typing.templates import Signature
from numba.extending import overload, typeof_impl

from .status import Status

_DIRECT: dict[type, Any] = {}
"""Marker class → cdpr kernel the loop calls directly."""
_MARKERS: dict[Any, Any] = {}
"""cdpr kernel → its marker (an instance of an empty NamedTuple class)."""


def direct(marker: type, function) -> None:
    """Register one of cdpr's own kernels: a face holding ``marker()`` makes the loop call
    ``function`` directly."""
    _DIRECT[marker] = function
    _MARKERS[function] = marker()


def call(function, *args):
    """In compiled code: ``function(*args)``, for a marker or a first-class function."""
    raise NotImplementedError("call is compiled code only")


@overload(call)
def _call(function, *args):
    if isinstance(function, types.BaseNamedTuple) and function.instance_class in _DIRECT:
        kernel = _DIRECT[function.instance_class]

        def call_direct(function, *args):
            return kernel(*args)

        return call_direct
    if isinstance(function, types.FunctionType):

        def call_pointer(function, *args):
            return function(*args)

        return call_pointer
    return None


def failed(checks) -> bool:
    """In compiled code: whether a checked controller step failed (``checks``: its flags, whose
    first entry is set when it does; ``None`` for an unchecked step: always False, compiled
    away)."""
    raise NotImplementedError("failed is compiled code only")


@overload(failed)
def _failed(checks):
    if isinstance(checks, types.NoneType):

        def never(checks):
            return False

        return never
    if isinstance(checks, types.Array):

        def flagged(checks):
            return checks[0] != 0

        return flagged
    return None


class Outputs(NamedTuple):
    """What a plant reports at the start of a tick, per cable; ``ready`` once it is written."""

    end: np.ndarray  # force magnitude on the EE [N] (n,)
    lowest: np.ndarray  # smallest tension along the cable [N] (n,)
    highest: np.ndarray  # largest tension along the cable [N] (n,)
    slack: np.ndarray  # some part carries no tension (n,) bool
    ready: np.ndarray  # (1,) bool


class Failure(NamedTuple):
    """Where a plant failed: the cable (−1: none), the substep (−1: not in a step) and the
    scheme of that step (a plant's own code; −1: none)."""

    cable: np.ndarray  # (1,) int64
    substep: np.ndarray  # (1,) int64
    scheme: np.ndarray  # (1,) int64


def new_outputs(n: int) -> Outputs:
    return Outputs(
        np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.bool_), np.zeros(1, np.bool_)
    )


def new_failure() -> Failure:
    return Failure(*(np.full(1, -1, dtype=np.int64) for _ in range(3)))


class ControllerFace(NamedTuple):
    """A controller in the compiled loop: its step (first-class), parameters and state; checks:
    the flags of a checked step (``cdpr.controllers.checked``), None for an unchecked one."""

    step: Any
    params: Any
    state: np.ndarray
    checks: np.ndarray | None = None


class PlantFace(NamedTuple):
    """A plant in the compiled loop: its three functions (first-class), parameters, work."""

    advance: Any
    evaluate: Any
    shapes: Any
    params: Any
    work: Any
    outputs: Outputs
    failure: Failure


VECTOR = types.float64[::1]
STATUS = typeof(Status.OK)
READ_ONLY_VECTOR = types.Array(types.float64, 1, "C", readonly=True)
READ_ONLY_REFERENCE = types.Array(types.float64, 3, "C", readonly=True)


def controller_signature(params) -> types.Signature:
    """The signature of a controller step for parameters like ``params``."""
    return types.boolean(
        typeof(params), VECTOR, types.float64, VECTOR, VECTOR, types.float64[:, :, ::1], VECTOR
    )


def checked_signature(params) -> types.Signature:
    """``controller_signature`` with pose, velocity and reference read-only: a step compiled
    for it that writes into them does not compile. numba converts a writable array to its
    read-only type where a call needs it, so such a step takes the loop's arrays."""
    return types.boolean(
        typeof(params),
        VECTOR,
        types.float64,
        READ_ONLY_VECTOR,
        READ_ONLY_VECTOR,
        READ_ONLY_REFERENCE,
        VECTOR,
    )


def plant_signatures(params, work, outputs: Outputs, failure: Failure):
    """Signatures of (advance, evaluate, shapes) for a plant's params and work."""
    p, w, o, f = typeof(params), typeof(work), typeof(outputs), typeof(failure)
    step = STATUS(p, VECTOR, VECTOR, w, o, f)
    return step, step, types.none(p, VECTOR, w, types.float64[:, :, ::1])


class StepPointer(types.CompileResultWAP):
    """A compiled step as a first-class function, its numba type built once: the dispatcher
    types every argument of every loop call, and building a FunctionType from its signature
    took ~150 µs a call."""

    def __init__(self, result) -> None:
        super().__init__(result)
        self.function_type = types.FunctionType(result.signature)


@typeof_impl.register(StepPointer)
def _typeof_step_pointer(value, context):
    return value.function_type


class PluginError(TypeError):
    """A compiled step that does not compile for the protocol's signature."""


class PluginArgumentError(PluginError, ValueError):
    """An argument of a plug-in's constructor that cdpr cannot take: one line naming the
    field, its value and what is allowed."""


def first_class(function, signature, role: str, direct: bool = True):
    """``function`` (a numba dispatcher) compiled for ``signature`` as what the loop calls:
    its marker if it is one of cdpr's kernels (registered by ``direct``) and ``direct`` holds,
    else a first-class function; ``role`` names it in errors. ``signature`` may be a function
    returning it: typing the parameters costs milliseconds, and a marker needs no signature."""
    from numba.core.errors import NumbaError

    if direct and function in _MARKERS:
        return _MARKERS[function]
    if not isinstance(signature, Signature):
        signature = signature()
    if not hasattr(function, "get_compile_result"):
        raise PluginError(
            f"{role}: {function!r} is not a numba-compiled function (decorate it with @njit)"
        )
    if types.FunctionType(signature).signature != signature:
        raise PluginError(
            f"{role}: its parameter types have the names of other, earlier classes in this "
            f"process ({signature}); numba tells first-class functions apart by these names, "
            "so a class redefined (e.g. a module reloaded) cannot be used: restart Python or "
            "rename the class"
        )
    try:
        result = function.get_compile_result(signature)
    except (NumbaError, TypeError) as exc:
        first = str(exc).strip().splitlines()
        raise PluginError(
            f"{role} {getattr(function, '__name__', function)!r} does not compile for "
            f"{signature}: {first[0] if first else type(exc).__name__}"
        ) from exc
    return StepPointer(result)


def as_pointer(step, signature, role: str):
    """A loop step (a marker of one of cdpr's kernels or a first-class function) as a
    first-class function (``signature``: as in ``first_class``)."""
    kernel = _DIRECT.get(type(step))
    return step if kernel is None else first_class(kernel, signature, role, direct=False)


def is_direct(step) -> bool:
    """Whether the loop calls ``step`` directly (a marker of one of cdpr's kernels)."""
    return type(step) in _DIRECT
