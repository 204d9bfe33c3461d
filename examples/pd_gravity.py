"""A user's own controller: PD with gravity compensation, written from scratch and compiled.

    python examples/pd_gravity.py
    cdpr run paper-case2 --controller examples.pd_gravity:make --plant massive

The step below follows cdpr's controller protocol (``cdpr.kernels.protocol``): it gets the
measured pose and velocity and the reference, writes one force per cable and says whether they
are feasible. ``cdpr.CompiledController`` wraps it; ``cdpr.simulate(controller=...)`` runs it in
the compiled loop (as fast as the built-in PID) or, with ``engine="python"``, step by step from
Python. The script runs both on the massive plant and prints how far apart they are. ``make``
is its factory for ``controller.kind = "python:examples.pd_gravity:make"``, the form the
command line, sweeps and ``cdpr run --from`` take.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

import cdpr
from cdpr.kernels.distribution import improved_closed_form
from cdpr.kernels.planar import structure_matrix


class PDParams(NamedTuple):
    """What the step needs: gains, the robot, the tension limits and scratch arrays."""

    kp: float  # [1/s²]
    kd: float  # [1/s]
    mass: float  # [kg]
    inertia: float  # [kg·m²]
    gravity: float  # [m/s²]
    anchors: np.ndarray  # (n, 2) [m]
    attachments: np.ndarray  # (n, 2) [m]
    f_min: float  # [N]
    f_max: float  # [N]
    structure: np.ndarray  # scratch (3, n)
    free: np.ndarray  # scratch (n,) bool
    wrench: np.ndarray  # scratch (3,)


@njit
def pd_step(params, state, t, pose, velocity, reference, forces):
    """a = a* + Kp (p* − p) + Kd (ṗ* − ṗ); w = (M a_y, M (a_z + g), J α); Pott's ICF."""
    target, rate, acceleration = reference[0, 0], reference[0, 1], reference[0, 2]
    for axis in range(3):
        desired = (
            params.kp * (target[axis] - pose[axis])
            + params.kd * (rate[axis] - velocity[axis])
            + acceleration[axis]
        )
        params.wrench[axis] = desired
    params.wrench[0] = params.mass * params.wrench[0]
    params.wrench[1] = params.mass * (params.wrench[1] + params.gravity)  # gravity compensation
    params.wrench[2] = params.inertia * params.wrench[2]
    structure_matrix(pose, params.anchors, params.attachments, params.structure)
    return improved_closed_form(
        params.structure, params.wrench, params.f_min, params.f_max, forces, params.free
    )


def pd_controller(scenario: cdpr.Scenario, kp: float, kd: float) -> cdpr.CompiledController:
    """The PD controller for a scenario's robot and tension limits."""
    robot = scenario.make_robot()
    n = robot.n_cables
    params = PDParams(
        kp=float(kp),
        kd=float(kd),
        mass=float(robot.mass),
        inertia=float(robot.inertia),
        gravity=float(scenario.simulation.gravity),
        anchors=robot.anchors,
        attachments=robot.attachments,
        f_min=float(scenario.cables.f_min),
        f_max=float(scenario.cables.f_max),
        structure=np.empty((3, n)),
        free=np.empty(n, dtype=np.bool_),
        wrench=np.empty(3),
    )
    return cdpr.CompiledController(pd_step, params, name="pd-gravity")


def make(scenario: cdpr.Scenario, robot, trajectory) -> cdpr.CompiledController:
    """The factory of ``controller.kind = "python:examples.pd_gravity:make"``: the PD with the
    scenario's gains, Kp = ωn² [1/s²] and Kd = 2ζωn [1/s] of ``controller.natural_frequency``
    and ``damping_ratio`` (or of the y axis of explicit kp, kd)."""
    gains = scenario.controller.gains()
    return pd_controller(scenario, kp=gains.kp[0], kd=gains.kd[0])


def main() -> None:
    scenario = cdpr.load("paper-case2").override({"simulation.duration": 1.0})
    controller = pd_controller(scenario, kp=100.0, kd=20.0)
    fast = cdpr.simulate(scenario, "massive", controller=controller)
    slow = cdpr.simulate(scenario, "massive", controller=controller, engine="python")
    gap = np.abs(fast.pose - slow.pose).max()
    print(
        f"max tracking error {1e3 * fast.max_tracking_error:.3f} mm; compiled loop "
        f"{fast.metadata['wall_time']:.3f} s, Python loop {slow.metadata['wall_time']:.3f} s; "
        f"largest pose difference {gap:.1e} m"
    )


if __name__ == "__main__":
    main()
