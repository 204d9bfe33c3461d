"""Checked mode of a user's compiled controller step: ``CompiledController(checked=True)``,
the default (cdpr's own controllers run unchecked).

What it adds, in the compiled loop and in the Python loop alike:

- bounds checks: the step is compiled again from its Python source with numba's
  ``boundscheck=True``, so that an index out of range in the step's own code raises an
  IndexError instead of reading or writing past the array (functions it calls keep their own
  options: cdpr's kernels, say; ``NUMBA_BOUNDSCHECK=1`` turns the checks on everywhere);
- read-only inputs: the step is compiled for pose, velocity and reference typed read-only
  (``protocol.checked_signature``): a step that writes into them does not compile, and the
  PluginError names the line;
- the forces checked finite after every call.

In the compiled loop the step runs inside ``wrapped``, a small compiled function that catches
what the step raises (numba's exception handling cannot cross a first-class function
pointer: a step called through one that raises prints "Exception ignored" and returns
garbage) and checks the forces; it sets ``flags`` (``CheckedParams``) and the loop stops with
``Status.CONTROLLER_FAILED``. The driver raises ``ControllerError`` naming the tick's time;
``cdpr.simulate`` turns it into a failed run with the partial result. In the Python loop
``CompiledController.command`` calls the checked step directly and does the same checks, with
the step's own exception in the message (numba's compiled code cannot tell which exception
it caught).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import njit, typeof

from ..kernels.options import NO_REFCOUNTS
from ..kernels.protocol import PluginError, checked_signature

RAISED, NOT_FINITE = 1, 2
"""``flags[0]`` of a failed checked step: it raised an exception, or wrote a non-finite force
(the cable in ``flags[1]``)."""


class CheckedParams(NamedTuple):
    """The parameters ``wrapped`` gets: the user's own and the flags it sets on a failure."""

    user: Any
    flags: np.ndarray  # (2,) int64: what failed (0: nothing), the cable of a non-finite force


_COMPILED: dict[tuple, tuple[Any, Any]] = {}
"""(step, numba type of its params) → (the step compiled checked, its wrapper for the loop)."""


def checked_step(step, params, role: str):
    """The user's ``step`` compiled with bounds checks and read-only inputs for parameters
    like ``params``, and the compiled wrapper that calls it in the loop (compiled once per
    step and parameter type in a process)."""
    key = (step, typeof(params))
    if key not in _COMPILED:
        inner = _compile(step, params, role)
        _COMPILED[key] = (inner, _wrap(inner))
    return _COMPILED[key]


def _compile(step, params, role: str):
    # cache stays off: numba's cache keys hold no compile options, so a checked copy cached
    # under the user's function could be loaded for the unchecked one, and the other way round
    options = {
        k: v for k, v in step.targetoptions.items() if k not in ("cache", "boundscheck", "nopython")
    }
    signature = checked_signature(params)
    name = getattr(step, "__name__", "step")
    try:
        return njit(signature, boundscheck=True, **options)(step.py_func)
    except Exception as exc:  # noqa: BLE001 - numba raises many kinds; one line for each
        text = str(exc)
        if "Cannot modify readonly array" in text:
            raise PluginError(
                f"{role}: step {name!r} writes into its pose, velocity or reference"
                f"{_where(text)}; they are inputs (read-only in checked mode): keep what the "
                "step changes in its params or state"
            ) from None
        first = text.strip().splitlines()
        raise PluginError(
            f"{role} {name!r} does not compile for {signature}: "
            f"{first[0] if first else type(exc).__name__}"
        ) from exc


def _where(text: str) -> str:
    """' (FILE line N: CODE)' of the first source location in a numba error, or ''."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        stripped = line.strip()
        if stripped.startswith('File "') and stripped.endswith(":") and ", line " in stripped:
            place = stripped[len("File ") : -1].replace('"', "")
            code = ""
            for j in range(i + 1, len(lines) - 1):
                if lines[j + 1].strip() == "^":
                    code = lines[j].strip()
                    break
            return f" ({place}: {code})" if code else f" ({place})"
    return ""


def _wrap(inner):
    """The loop's face of a checked step: calls it, catches what it raises and checks the
    forces; on a failure it sets ``params.flags`` and returns False. Compiled without reference
    counts (it allocates nothing; the step keeps its own): counting the references it hands
    the step cost more than all the checks (0.16 of 0.23 µs a call, examples/pd_gravity.py)."""

    @njit(**NO_REFCOUNTS)
    def wrapped(params, state, t, pose, velocity, reference, forces):
        flags = params.flags
        try:
            feasible = inner(params.user, state, t, pose, velocity, reference, forces)
        except Exception:  # numba matches no narrower class
            flags[0] = RAISED
            return False
        for i in range(forces.shape[0]):
            if not np.isfinite(forces[i]):
                flags[0] = NOT_FINITE
                flags[1] = i
                return False
        return feasible

    return wrapped


def new_flags() -> np.ndarray:
    return np.zeros(2, dtype=np.int64)


def raised_message(
    name: str, t: float, exc: BaseException | None = None, part: str = "step"
) -> str:
    """Why a run stopped when a checked step raised at the tick starting at t [s]; exc: what
    it raised (known in the Python loop only); part: what of the controller raised ("step",
    or "command" for a Python controller's)."""
    if exc is None:
        return (
            f"controller {name}: its step raised an exception at t = {t:.4f} s (in checked mode "
            "bounds checks are on: most likely an index out of range; the compiled loop cannot "
            "tell which exception, engine='python' shows it)"
        )
    what = str(exc).strip().splitlines()
    detail = f": {what[0]}" if what else ""
    return f"controller {name}: its {part} raised {type(exc).__name__} at t = {t:.4f} s{detail}"


def forces_message(name: str, t: float, forces: np.ndarray, n: int | None = None) -> str | None:
    """Why a run stops on these forces commanded at t [s] (not one finite force per cable
    of n), or None when they are fine."""
    if n is not None and forces.shape != (n,):
        return (
            f"controller {name}: it commanded forces of shape {forces.shape} at t = {t:.4f} s; "
            f"give one force per cable ({n},) [N]"
        )
    bad = np.flatnonzero(~np.isfinite(forces))
    if bad.size == 0:
        return None
    cable = int(bad[0])
    return (
        f"controller {name}: it commanded a non-finite force at t = {t:.4f} s: cable "
        f"{cable + 1} = {forces[cable]} N"
    )


def read_only(array) -> np.ndarray:
    """A read-only float copy of ``array`` (C order)."""
    out = np.array(array, dtype=float, order="C")
    out.flags.writeable = False
    return out
