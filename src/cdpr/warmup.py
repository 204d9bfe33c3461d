"""Compile every built-in kernel once (numba caches them on disk for later processes).

A short run of each built-in controller and plant with each integrator, compiled loop and
Python loop, a pre-flight check (the controller replay, the massive plant's statics and
Jacobian), and the plants' steps as first-class functions (the loop of a script's controller
calls them so: ``cdpr.engine.compiled.prepare``) cover the kernels a run can reach;
processes started afterwards (sweep and reproduction workers, the CLI) load them from the
cache instead of compiling them side by side.

Run it in a process of its own (``python -m cdpr.warmup``): numba's freshly compiled code and
the code it loads from its cache can differ in the last bit of a result (they are optimised
apart, and the kernels allow reassociation), so a process that compiled a kernel would not
reproduce, to the bit, the runs of the processes that load it.
"""

from __future__ import annotations

import time
import warnings


def warm_up() -> float:
    """Compile or load every built-in kernel; returns the time it took [s]."""
    from .controllers import controller_kinds
    from .preflight import check
    from .scenario import load
    from .simulate import simulate

    began = time.perf_counter()
    short = {"simulation.duration": 0.003, "simulation.shape_every": 1}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for case, integrator in (("paper-case1", "rk4"), ("paper-case2", "etdrk4")):
            scenario = load(case).override(short | {"massive.integrator": integrator})
            for kind in controller_kinds():
                for plant in ("massless", "massive"):
                    for engine in ("compiled", "python"):
                        simulate(scenario.override({"controller.kind": kind}), plant, engine=engine)
            for plant in ("massless", "massive"):
                _plant_pointers(scenario, plant)
        check(load("paper-case2").override(short))
    return time.perf_counter() - began


def _plant_pointers(scenario, plant: str) -> None:
    """Compile a built-in plant's three steps as first-class functions."""
    from .engine.compiled import plant_pointers
    from .system import build

    system = build(scenario, plant)
    system.plant.initial_state(system.start)
    plant_pointers(system.plant.compiled(system.recording.sigma))


if __name__ == "__main__":
    print(f"cdpr kernels compiled or loaded in {warm_up():.1f} s")
