"""Status codes of every kernel, in one namespace (kernels return them; the engine explains).

The loop returns OK when a chunk of ticks ended (call again) and DONE after the final tick;
any other code stops the run. Plants return OK or one of their own failure codes, which their
Python face turns into a message naming the cable and the substep.
"""

from enum import IntEnum


class Status(IntEnum):
    OK = 0
    """The step, tick or chunk completed."""
    DONE = 1
    """The loop recorded the final tick."""
    INFEASIBLE = 2
    """The controller found no feasible cable forces and its policy is to stop."""
    EE_NOT_FINITE = 3
    """The end-effector state is not finite (checked by the loop after each tick)."""
    RUNAWAY = 4
    """The end-effector left the frame's box."""
    OVERFLOW = 5
    """The record arrays are too small (a driver bug; nothing is written past them)."""
    STATE_NOT_FINITE = 6
    """Plant: an entry of the state became NaN or infinite (the integration diverged)."""
    NON_POSITIVE_LENGTH = 7
    """Massive plant: the length law gave L ≤ 0 (tension ≥ EA)."""
    DEGENERATE_CABLE = 8
    """Massive plant: |∂p/∂σ| = 0 somewhere (the cable folded onto a point)."""
    STRAIN_LIMIT = 9
    """Massive plant: the strain passed the runaway limit (a cable twice its length)."""
    SLACK = 10
    """Massive plant, internal: a cable is slack at the start of an ETD step (use RK4)."""
    CONTROLLER_FAILED = 11
    """A checked controller step raised or wrote a non-finite force (its flags say which)."""


class Scheme(IntEnum):
    """The integrator of a plant's failing step (``Failure.scheme``)."""

    RK4 = 0
    ETDRK4 = 1
