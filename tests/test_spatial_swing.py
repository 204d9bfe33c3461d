"""A suspended spatial robot's small motions under held tensions against its linearisation:
the EE on massless cables at rest at a pose, released along each eigenvector of
K v = ω² M v (K: minus the derivative of the cables' and gravity's wrench with the pose, by
central differences of the readable structure matrix; M: the readable mass matrix, its
centre of mass off P) moves in that mode alone, at that frequency, and a mode of negative
stiffness grows as cosh(λ t)."""

import numpy as np
from helpers import DOCS, flat_text, rounded_up_figure
from scipy.linalg import eig
from scipy.spatial.transform import Rotation

import cdpr
from cdpr.distribution import improved_closed_form
from cdpr.plants.massless import MasslessPlant

COGIRO = cdpr.load("cogiro")
REST = np.array([0.5, -0.3, 2.0, 0.0, 0.0, 0.0, 1.0])
"""CoGiRo's platform off-centre, level [m, -]."""
AMPLITUDE = 1e-5
"""Largest entry of the released displacement [m, rad]: small enough to stay linear."""


def moved(delta: np.ndarray) -> np.ndarray:
    """REST displaced by (δp, δφ) [m, rad], δφ a rotation vector in the fixed frame."""
    turned = Rotation.from_rotvec(delta[3:]) * Rotation.from_quat(REST[3:])
    return np.concatenate([REST[:3] + delta[:3], turned.as_quat()])


def offsets(states: np.ndarray) -> np.ndarray:
    """(δp, δφ) of states (k, 13) from REST."""
    turn = Rotation.from_quat(states[:, 3:7]) * Rotation.from_quat(REST[3:]).inv()
    return np.column_stack([states[:, :3] - REST[:3], turn.as_rotvec()])


def modes(robot, tensions):
    """(ω² (6,) ascending, eigenvectors (6, 6) as columns) of the linearisation at REST."""
    geometry = robot.pattern

    def wrench(delta):
        pose = moved(delta)
        return robot.structure_matrix(pose) @ tensions + geometry.gravity_wrench(
            robot.body, pose, 9.81
        )

    h = 1e-6
    K = -np.column_stack([(wrench(h * e) - wrench(-h * e)) / (2 * h) for e in np.eye(6)])
    values, vectors = eig(K, geometry.mass_matrix(robot.body, REST))
    order = np.argsort(values.real)
    return values.real[order], vectors.real[:, order]


def released(robot, tensions, vector, seconds) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] and states of the EE released at rest along ``vector``, tensions held."""
    plant = MasslessPlant(robot, 1e-3, substeps=1)
    state = plant.initial_state(moved(AMPLITUDE * vector / np.abs(vector).max()))
    states = [state]
    for _ in range(int(round(seconds / 1e-3))):
        state = plant.advance(state, tensions)
        states.append(state)
    return np.arange(len(states)) * 1e-3, np.array(states)


def test_each_mode_of_a_suspended_robot_swings_at_its_linearised_frequency():
    """Held by the least-norm tensions that balance its weight (330-393 N, all six ω² > 0,
    ω = 1.15 to 2.84 rad/s), each mode's coordinate follows cos(ω t) over two periods within
    3.5e-7 of its amplitude (docs/model.md's figure, rounded up from the measured 3.47e-7:
    RK4's error at 1 ms and the motion's nonlinearity) and the other modes stay below 1e-5
    of it (measured 8.3e-6); the document's figures to their printed digits."""
    robot = COGIRO.make_robot()
    weight = robot.pattern.gravity_wrench(robot.body, REST, 9.81)
    tensions = np.linalg.pinv(robot.structure_matrix(REST)) @ -weight
    squares, vectors = modes(robot, tensions)
    assert squares.min() > 0
    left = np.linalg.inv(vectors)
    own_worst = 0.0
    for k in range(6):
        omega = np.sqrt(squares[k])
        t, states = released(robot, tensions, vectors[:, k], 2 * 2 * np.pi / omega)
        coordinates = offsets(states) @ left.T
        own = coordinates[:, k] / coordinates[0, k]
        own_worst = max(own_worst, np.abs(own - np.cos(omega * t)).max())
        others = np.delete(coordinates, k, axis=1) / coordinates[0, k]
        assert np.abs(others).max() < 1e-5, k
    omega = np.sqrt(squares)
    assert (
        f"by the least-norm tensions that balance its weight ({tensions.min():.0f}–"
        f"{tensions.max():.0f} N)"
    ) in flat_text(DOCS / "model.md")
    assert (
        f"follows cos ωt within {rounded_up_figure(own_worst)} of its amplitude over two "
        f"periods (ω = {omega.min():.2f} to {omega.max():.2f} rad/s), the other modes below 1e-5"
    ) in flat_text(DOCS / "model.md")


def test_pretension_can_make_a_mode_unstable_and_it_grows_as_linearised():
    """Held by Pott's ICF tensions instead (nearer the middle of [100, 5000] N: more
    internal force), the lowest ω² is negative: released along its vector, the EE runs away
    as cosh(λ t), λ = √−ω², to 1e-5 over 3/λ seconds (the growth a factor of 10)."""
    robot = COGIRO.make_robot()
    weight = robot.pattern.gravity_wrench(robot.body, REST, 9.81)
    icf = improved_closed_form(robot.structure_matrix(REST), -weight, 100.0, 5000.0)
    squares, vectors = modes(robot, icf.forces)
    assert squares[0] < 0 < squares[1]
    rate = np.sqrt(-squares[0])
    t, states = released(robot, icf.forces, vectors[:, 0], 3 / rate)
    coordinate = (offsets(states) @ np.linalg.inv(vectors).T)[:, 0]
    np.testing.assert_allclose(coordinate / coordinate[0], np.cosh(rate * t), rtol=1e-5)
    assert coordinate[-1] / coordinate[0] > 9.9  # it ran away: cosh(3) = 10.07
