"""The massless plant on any motion pattern: a spatial robot's compiled step (RK4 through the
pattern's laws) against SciPy's DOP853 of the readable right-hand side, the generic step on
the plane against the plane's own, its cable shapes, and a spatial robot's checks."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation
from spatial_helpers import BOX, spatial_robot

from cdpr import Robot
from cdpr.distribution import improved_closed_form
from cdpr.kernels import rigid_body
from cdpr.kernels.pattern import MARKERS
from cdpr.plants.massless import MasslessPlant, rhs_reference


def moving_start(robot):
    """A pose, and tensions that hold it against gravity plus a push and a twist [N]."""
    pose = np.array([0.2, -0.1, 0.1, *Rotation.from_rotvec([0.05, 0.1, -0.08]).as_quat()])
    W = robot.structure_matrix(pose)
    push = np.array([5.0, -3.0, 10.0 * 9.81 + 4.0, 0.5, -0.4, 0.3])
    icf = improved_closed_form(W, push, 10.0, 1000.0)
    assert icf.feasible
    return pose, icf.forces


def test_a_spatial_robots_step_is_dop853_of_the_readable_equations():
    """0.5 s of flight under held tensions (1 ms ticks, 2 RK4 substeps each): the compiled
    state agrees with SciPy's DOP853 (rtol 1e-12) of ``rhs_reference`` within 1e-9 (m, -,
    m/s, rad/s), the quaternion of unit length to 1e-15; the EE moved over 1 cm and turned."""
    robot = spatial_robot()
    plant = MasslessPlant(robot, 1e-3, substeps=2)
    pose, tensions = moving_start(robot)
    state = plant.initial_state(pose)
    for _ in range(500):
        state = plant.advance(state, tensions)
    ref = solve_ivp(
        lambda t, y: rhs_reference(y, tensions, robot, 9.81), (0.0, 0.5),
        plant.initial_state(pose), method="DOP853", rtol=1e-12, atol=1e-13,
    ).y[:, -1]  # fmt: skip
    np.testing.assert_allclose(state, ref / [1, 1, 1, *[np.linalg.norm(ref[3:7])] * 4,
                                             1, 1, 1, 1, 1, 1], atol=1e-9)  # fmt: skip
    assert abs(np.linalg.norm(state[3:7]) - 1.0) < 1e-15
    assert np.linalg.norm(state[:3] - pose[:3]) > 0.01
    assert (Rotation.from_quat(state[3:7]) * Rotation.from_quat(pose[3:7]).inv()).magnitude() > 0.01


def test_the_generic_step_on_the_plane_is_the_planes_own():
    """The paper's robot, 1000 ticks under tensions that move it: the generic RK4 (arrays,
    the pattern's laws) and the plane's step in scalars agree to 1e-12 (m, rad, m/s, rad/s)."""
    import cdpr

    robot = cdpr.load("paper-case1").make_robot()
    plant = MasslessPlant(robot, 1e-3, substeps=2)
    pose = np.array([7.5, 5.0, 0.02])
    W = robot.structure_matrix(pose)
    tensions = improved_closed_form(W, [30.0, robot.mass * 9.81 - 20.0, 3.0], 10.0, 5000.0).forces
    p = plant.params
    generic = rigid_body.RigidParams(
        MARKERS["planar"], p.anchors, p.attachments, p.mass, p.inertia, np.zeros(2),
        p.gravity, p.step, p.substeps,
    )  # fmt: skip
    work = rigid_body.rigid_work(robot.n_cables, 3, 3, 2, np.zeros(0))
    own, other = plant.initial_state(pose), plant.initial_state(pose)
    for _ in range(1000):
        own = plant.advance(own, tensions)
        rigid_body.rigid_step(other, tensions, generic, work)
    assert np.abs(own - plant.initial_state(pose)).max() > 0.01
    np.testing.assert_allclose(other, own, rtol=0, atol=1e-12)


def test_a_spatial_robots_compiled_shapes_are_its_straight_cables():
    robot = spatial_robot()
    plant = MasslessPlant(robot, 1e-3)
    pose, _ = moving_start(robot)
    face = plant.compiled(np.linspace(0.0, 1.0, 5))
    out = np.zeros((8, 5, 3))
    rigid_body.shapes(face.params, plant.initial_state(pose), face.work, out)
    np.testing.assert_allclose(out, plant.cable_shapes(plant.initial_state(pose), 5), atol=1e-14)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"anchors": BOX[:5], "attachments": BOX[:5] * 0.05}, "needs at least 6 cables, got 5"),
        ({"inertia": np.diag([1.0, 1.0, -1.0])}, "principal moments"),
        ({"inertia": np.diag([1.0, 1.0, 3.0])}, "at most the sum of the other two"),
        ({"inertia": [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}, "must be symmetric"),
        ({"inertia": 0.3}, "a finite (3, 3) tensor"),
        ({"com": [0.0, 0.1]}, "com: a spatial robot's is a finite (3,) vector"),
        ({"mass": 0.0}, "mass must be > 0, got 0.0"),
    ],
)  # fmt: skip
def test_a_spatial_robots_mass_properties_are_checked(changes, message):
    given = {"anchors": BOX, "attachments": BOX * 0.05, "mass": 1.0,
             "inertia": np.eye(3), "com": None} | changes  # fmt: skip
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        Robot(**given)


def test_a_planar_robots_centre_of_mass_is_its_pose_point():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="com: a planar robot's centre of mass"):
        Robot(square, square * 0.1, 1.0, 0.1, com=[0.1, 0.0])
