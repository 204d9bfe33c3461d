"""Massless, inelastic cables: straight strings that apply the commanded forces to the EE.

For any motion pattern: the planar robot's step is ``cdpr.kernels.massless`` (the plane's RK4
in scalars), any other pattern's ``cdpr.kernels.rigid_body`` (the same law through the
pattern's compiled laws)."""

from __future__ import annotations

import numpy as np

from ..geometry import planar
from ..kernels import massless as kernel
from ..kernels import rigid_body
from ..kernels.pattern import MARKERS
from ..kernels.protocol import PlantFace, new_failure, new_outputs
from ..robot import GRAVITY, Robot
from .base import IntegrationInfo, PlantError, PlantOutputs, checked_step, compiled_face


def rhs_reference(state: np.ndarray, tensions: np.ndarray, robot: Robot, gravity: float):
    """Readable right-hand side: the pose's rate and Newton–Euler under the cables' wrench
    W T and gravity (planar: M p̈ = (W T)₁₂ − M g e_z, J θ̈ = (W T)₃) [SI]."""
    geometry = robot.pattern
    pose, rate = state[: geometry.POSE_SIZE], state[geometry.POSE_SIZE :]
    wrench = robot.structure_matrix(pose) @ tensions
    acc = geometry.accelerations(robot.body, pose, rate, wrench, gravity)
    return np.concatenate([geometry.pose_derivative(pose, rate), acc])


class MasslessPlant:
    """Rigid end-effector on massless cables, integrated with RK4 (``substeps`` per tick)."""

    name = "massless"
    label = "MSC (massless cables)"
    color = "tab:blue"

    def __init__(
        self, robot: Robot, sample_time: float, substeps: int = 1, gravity: float = GRAVITY
    ) -> None:
        if substeps < 1:
            raise ValueError(f"substeps must be ≥ 1, got {substeps}")
        self.robot = robot
        self.gravity = gravity
        self.sample_time = sample_time
        self.integration = IntegrationInfo("rk4", substeps, sample_time / substeps)
        geometry = robot.pattern
        self._sizes = (geometry.POSE_SIZE, geometry.POSE_SIZE + geometry.DOF)
        if geometry is planar:
            self.params = kernel.MasslessParams(
                robot.anchors,
                robot.attachments,
                float(robot.mass),
                float(robot.inertia),
                float(gravity),
                float(self.integration.step),
                int(substeps),
            )
        else:
            self.params = rigid_body.RigidParams(
                MARKERS[geometry.NAME],
                robot.anchors,
                robot.attachments,
                float(robot.mass),
                np.ascontiguousarray(robot.inertia),
                robot.com,
                float(gravity),
                float(self.integration.step),
                int(substeps),
            )
            self._step_work = self._work(np.zeros(0))  # the Python face's scratch

    def initial_state(self, pose: np.ndarray) -> np.ndarray:
        pose_size, size = self._sizes
        return np.concatenate([np.asarray(pose, dtype=float), np.zeros(size - pose_size)])

    def advance(self, state: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        """The state after one tick with the forces ``tensions`` [N] held."""
        state, tensions = self._checked(state, tensions)
        new = state.copy()
        if isinstance(self.params, kernel.MasslessParams):
            kernel.massless_step(new, tensions, self.params)
        else:
            rigid_body.rigid_step(new, tensions, self.params, self._step_work)
        return new

    def _checked(self, state, tensions):
        return checked_step("massless", state, self._sizes[1], tensions, self.robot.n_cables)

    def _work(self, sigma: np.ndarray) -> rigid_body.RigidWork:
        geometry = self.robot.pattern
        return rigid_body.rigid_work(
            self.robot.n_cables, geometry.DOF, geometry.POSE_SIZE, geometry.DIMENSION, sigma
        )

    def pose_velocity(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pose_size, size = self._sizes
        return state[:pose_size].copy(), state[pose_size:size].copy()

    def outputs(self, state: np.ndarray, tensions: np.ndarray) -> PlantOutputs:
        _, t = self._checked(state, tensions)
        return PlantOutputs(t.copy(), t.copy(), np.zeros(t.shape, dtype=bool), t.copy())

    def cable_shapes(self, state: np.ndarray, points: int) -> np.ndarray:
        d = self.robot.pattern.DIMENSION
        ends = state[:d] + self.robot.attachment_vectors(state[: self._sizes[0]])
        frac = np.linspace(0.0, 1.0, points)[None, :, None]
        anchors = self.robot.anchors[:, None, :]
        return anchors + frac * (ends[:, None, :] - anchors)

    def compiled(self, sigma: np.ndarray) -> PlantFace:
        outputs, failure = new_outputs(self.robot.n_cables), new_failure()
        if isinstance(self.params, kernel.MasslessParams):
            work = kernel.MasslessWork(np.ascontiguousarray(sigma, dtype=float))
            kernels = (kernel.advance, kernel.evaluate, kernel.shapes)
        else:
            work = self._work(sigma)
            kernels = (rigid_body.advance, rigid_body.evaluate, rigid_body.shapes)
        return compiled_face(kernels, self.params, work, outputs, failure, "massless")

    def failure(self, status: int, where=None) -> PlantError:
        return PlantError(f"massless plant: kernel status {status}")

    def setup_events(self) -> list[dict]:
        return []

    def events(self, result) -> list[dict]:
        return []

    def notes(self) -> dict[str, float | str]:
        return {}
