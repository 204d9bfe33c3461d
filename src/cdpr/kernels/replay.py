"""A controller's compiled step driven by given states, outside the closed loop.

The pre-flight check asks what a controller commands when the EE follows its reference
exactly: ``replay`` calls the step once per tick on those states. Reference: calling the
controller's Python ``command`` tick by tick (``tests/test_preflight.py`` checks they agree).
"""

from numba import njit

from .protocol import call, failed


@njit(cache=True, error_model="numpy")
def replay(step, params, state, checks, times, poses, velocities, references, forces, feasible):
    """For each tick k: the step at (times[k], poses[k], velocities[k], references[k]); its
    forces into forces[k] [N] and its feasibility flag into feasible[k]. ``state`` carries
    the controller's memory from tick to tick; ``checks``: a checked step's flags (None for an
    unchecked one), read after each call as the loop reads them. Returns the tick at which a
    checked step failed (it raised or wrote a non-finite force), or -1."""
    for k in range(times.shape[0]):
        feasible[k] = call(
            step, params, state, times[k], poses[k], velocities[k], references[k], forces[k]
        )
        if failed(checks):
            return k
    return -1


replay_uncached = njit(error_model="numpy")(replay.py_func)
"""``replay`` without numba's on-disk cache, for steps whose types hold a user's classes
(``cdpr.engine.compiled.cacheable``): compiled once in each process that needs it, and not
stored (a user's class in the cache's index breaks every later process that cannot import
it)."""
