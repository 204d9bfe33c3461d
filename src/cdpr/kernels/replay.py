"""A controller's compiled step driven by given states, outside the closed loop.

The pre-flight check asks what a controller commands when the EE follows its reference
exactly: ``replay`` calls the step once per tick on those states. Reference: calling the
controller's Python ``command`` tick by tick (``tests/test_preflight.py`` checks they agree).
"""

from numba import njit

from .protocol import call


@njit(cache=True, error_model="numpy")
def replay(step, params, state, times, poses, velocities, references, forces, feasible):
    """For each tick k: the step at (times[k], poses[k], velocities[k], references[k]); its
    forces into forces[k] [N] and its feasibility flag into feasible[k]. ``state`` carries
    the controller's memory from tick to tick."""
    for k in range(times.shape[0]):
        feasible[k] = call(
            step, params, state, times[k], poses[k], velocities[k], references[k], forces[k]
        )
