"""Massless, inelastic cables: straight strings that apply the commanded forces to the EE."""

from __future__ import annotations

import numpy as np

from ..kernels import massless as kernel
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
        self.params = kernel.MasslessParams(
            robot.anchors,
            robot.attachments,
            float(robot.mass),
            float(robot.inertia),
            float(gravity),
            float(self.integration.step),
            int(substeps),
        )

    def initial_state(self, pose: np.ndarray) -> np.ndarray:
        return np.concatenate([np.asarray(pose, dtype=float), np.zeros(3)])

    def advance(self, state: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        """The state after one tick with the forces ``tensions`` [N] held."""
        state, tensions = checked_step("massless", state, 6, tensions, self.robot.n_cables)
        new = state.copy()
        kernel.massless_step(new, tensions, self.params)
        return new

    def pose_velocity(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return state[:3].copy(), state[3:6].copy()

    def outputs(self, state: np.ndarray, tensions: np.ndarray) -> PlantOutputs:
        _, t = checked_step("massless", state, 6, tensions, self.robot.n_cables)
        return PlantOutputs(t.copy(), t.copy(), np.zeros(t.shape, dtype=bool), t.copy())

    def cable_shapes(self, state: np.ndarray, points: int) -> np.ndarray:
        ends = state[:2] + self.robot.attachment_vectors(state[:3])
        frac = np.linspace(0.0, 1.0, points)[None, :, None]
        anchors = self.robot.anchors[:, None, :]
        return anchors + frac * (ends[:, None, :] - anchors)

    def compiled(self, sigma: np.ndarray) -> PlantFace:
        work = kernel.MasslessWork(np.ascontiguousarray(sigma, dtype=float))
        outputs, failure = new_outputs(self.robot.n_cables), new_failure()
        kernels = (kernel.advance, kernel.evaluate, kernel.shapes)
        return compiled_face(kernels, self.params, work, outputs, failure, "massless")

    def failure(self, status: int, where=None) -> PlantError:
        return PlantError(f"massless plant: kernel status {status}")

    def setup_events(self) -> list[dict]:
        return []

    def events(self, result) -> list[dict]:
        return []

    def notes(self) -> dict[str, float | str]:
        return {}
