"""Builders for massive-plant tests."""

import numpy as np

import cdpr
from cdpr.cable import CableProperties
from cdpr.kernels.massive import make_rhs_work, massive_rhs
from cdpr.kernels.protocol import new_failure
from cdpr.kernels.status import Status
from cdpr.plants.galerkin import GalerkinBasis
from cdpr.plants.massive_model import MassiveModel

PAPER_CABLE = CableProperties(150360.0, 4.19e-2, 0.0)


def model_for(
    robot=None,
    modes=8,
    consistent=True,
    tension_only=True,
    damping=0.0,
    quadrature=None,
    EA=PAPER_CABLE.EA,
    rhoA=PAPER_CABLE.rhoA,
):
    robot = robot or cdpr.load("paper-case1").make_robot()
    cable = CableProperties(EA, rhoA, damping)
    return MassiveModel(
        robot, cable, GalerkinBasis.build(modes, quadrature), 9.81, tension_only, consistent
    )


def random_state(model, rng, spread=0.01):
    n, m = model.n, model.m
    return np.concatenate(
        [
            [rng.uniform(18, 24), rng.uniform(3, 7), rng.uniform(-0.2, 0.2)],
            rng.normal(size=3),
            rng.normal(size=2 * n * m) * spread,
            rng.normal(size=2 * n * m) * 0.1,
        ]
    )


def planar_kernel(model, y, u, kind):
    """The planar compiled right-hand side at y: (ẏ, end forces (n, 2) [N], (lowest, highest
    tension) (n, 2) [N], slack (n,)); it must report no failure."""
    n, m = model.n, model.m
    out, forces = np.empty_like(y), np.empty((n, 2))
    lowest, slack = np.empty(n), np.empty(n, dtype=bool)
    work = make_rhs_work(n, m, model.basis.quadrature)
    status = massive_rhs(
        y, u, int(kind), model.params, out, forces, lowest, slack, work, new_failure()
    )
    assert status == Status.OK
    return out, forces, np.column_stack([lowest, work.ends[:, 5]]), slack


def spatial_kernel(model, y, u, kind):
    """The spatial compiled right-hand side at y: (ẏ, end forces (n, 3) [N], (lowest,
    highest tension) (n, 2) [N], slack (n,)); it must report no failure."""
    from cdpr.kernels.massive_spatial import make_spatial_rhs_work, spatial_massive_rhs

    n, m = model.n, model.m
    robot = model.robot
    out, forces = np.empty_like(y), np.empty((n, 3))
    lowest, slack = np.empty(n), np.empty(n, dtype=bool)
    work = make_spatial_rhs_work(n, m, model.basis.quadrature)
    status = spatial_massive_rhs(
        y, np.asarray(u, dtype=float), int(kind), model.params,
        np.asarray(robot.inertia, dtype=float), np.asarray(robot.com, dtype=float),
        out, forces, lowest, slack, work, new_failure(),
    )  # fmt: skip
    assert status == Status.OK
    return out, forces, np.column_stack([lowest, work.ends[:, 7]]), slack
