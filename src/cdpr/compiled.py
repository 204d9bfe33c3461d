"""Driver of the compiled closed loop: packs parameters, runs the kernel in chunks, explains.

Used by ``cdpr.simulate`` for the built-in controller and plants (``engine="compiled"``);
the Python loop in ``cdpr.simulate`` is the reference it is tested against.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .cable import CableProperties
from .control import InfeasiblePolicy, InfeasibleWrenchError
from .kernels import closed_loop as kernel
from .plants.base import PlantError
from .plants.galerkin import GalerkinBasis
from .plants.massive import MassivePlant
from .plants.massive_model import MassiveModel
from .plants.massless import MasslessPlant
from .trajectory import CirclePath, Trajectory

CHUNK = 500
"""Ticks per kernel call between progress reports [-]."""


def supports(plant) -> bool:
    """Whether the compiled loop can run this plant object."""
    return type(plant) in (MasslessPlant, MassivePlant)


def trajectory_args(traj: Trajectory) -> tuple:
    law, path = traj.law, traj.path
    if isinstance(path, CirclePath):
        kind = 0
        data = np.array([*path.center, path.radius, path.start_angle, float(path.direction)])
    else:
        kind = 1
        data = np.array([*path.start, *path.end, 0.0])
    return (
        law.breaks,
        law.segment_start,
        law.jerks,
        float(law.distance),
        kind,
        data,
        float(traj.orientation),
    )


def controller_args(settings, f_min: float, f_max: float) -> tuple:
    g = settings.gains
    return (
        np.asarray(g.kp, float),
        np.asarray(g.kd, float),
        np.asarray(g.ki, float),
        bool(settings.feedforward),
        float(settings.integral_limit),
        float(settings.sample_time),
        settings.infeasible is InfeasiblePolicy.ERROR,
        float(f_min),
        float(f_max),
    )


def plant_args(plant) -> tuple:
    """(params, massless, length-law kind, modes) for the kernel."""
    if isinstance(plant, MassivePlant):
        return plant.model.kernel_args(), False, int(plant.kind), plant.model.m
    # the massless plant uses the first five entries (geometry, mass, inertia, gravity)
    stand_in = MassiveModel(
        plant.robot, CableProperties(1.0, 1.0), GalerkinBasis.build(1, 2), plant.gravity
    )
    return stand_in.kernel_args(), True, 0, 1


def run_loop(
    plant,
    state,
    trajectory,
    settings,
    f_min,
    f_max,
    ticks,
    every,
    shape_every,
    sigma,
    recorder,
    box,
    progress: Callable[[int, int], None] | None,
):
    """Run all ticks of the closed loop into ``recorder``; returns the final state.

    Raises InfeasibleWrenchError or PlantError with the same messages as the Python loop."""
    params, massless, kind, modes = plant_args(plant)
    basis = GalerkinBasis.build(modes, 2 * modes + 4)
    sines = np.ascontiguousarray(basis.sines(sigma))
    y = np.array(state, dtype=float)
    memory = np.array([0.0, 0.0, 0.0, 1.0])
    counters = np.zeros(2, dtype=np.int64)
    info = np.zeros(4, dtype=np.int64)
    failure = np.zeros(6)
    records = (
        recorder.t,
        recorder.pose,
        recorder.velocity,
        recorder.reference,
        recorder.commanded,
        recorder.end,
        recorder.min,
        recorder.max,
        recorder.feasible,
        recorder.slack,
        recorder.shape_time,
        recorder.shapes,
    )
    traj, ctrl = trajectory_args(trajectory), controller_args(settings, f_min, f_max)
    integration = plant.integration
    # ticks that ETDRK4 handed to RK4 count on the plant, as in its Python-level tick
    fallbacks = plant._fallbacks if isinstance(plant, MassivePlant) else np.zeros(1, np.int64)
    stepping = (
        float(integration.step),
        int(integration.substeps),
        integration.scheme == "etdrk4",
        int(integration.notes.get("rk4_substeps", integration.substeps)),
        fallbacks,
    )
    work = kernel.make_loop_work(y, params[0].shape[0], modes, params[8].shape[0])
    status = kernel.CONTINUE
    first = 0
    while status == kernel.CONTINUE:
        last = min(first + CHUNK, ticks + 1)
        status = kernel.run(
            first,
            last,
            ticks,
            y,
            memory,
            traj,
            ctrl,
            params,
            massless,
            kind,
            stepping,
            box,
            every,
            shape_every,
            sigma,
            sines,
            records,
            counters,
            info,
            failure,
            work,
        )
        recorder.k, recorder.ks = int(counters[0]), int(counters[1])
        if progress is not None:
            progress(min(last, ticks), ticks)
        first = last
    if status == kernel.DONE:
        return y
    error: Exception
    if status == kernel.INFEASIBLE:
        error = InfeasibleWrenchError(
            f"infeasible wrench at t = {info[3] * settings.sample_time:.4f} s: pose = "
            f"{np.array2string(failure[3:], precision=4)}, "
            f"wrench = {np.array2string(failure[:3], precision=2)} N, N·m, "
            f"limits [{f_min:g}, {f_max:g}] N"
        )
    elif status == kernel.PLANT_FAILED:
        error = plant.failure(int(info[1]), int(info[2]), None if info[0] < 0 else int(info[0]))
    elif status == kernel.OVERFLOW:
        raise RuntimeError(f"internal error: record arrays too small at tick {info[3]}")
    elif status == kernel.NOT_FINITE:
        error = PlantError("the end-effector state is not finite")
    else:
        error = PlantError(
            f"the end-effector left the frame (runaway): at ({y[0]:.4g}, {y[1]:.4g}) m"
        )
    error.time = info[3] * settings.sample_time
    raise error
