"""A spatial robot for the tests: the IPAnema-class fully constrained 8-cable robot."""

import numpy as np
from scipy.spatial.transform import Rotation

from cdpr import Robot

BOX = np.array([[sx * 2.0, sy * 1.5, sz * 1.3] for sz in (-1, 1) for sy in (-1, 1)
                for sx in (-1, 1)])  # fmt: skip
"""The frame: anchors on the corners of a 4 × 3 × 2.6 m box [m]."""
ATTACHMENTS = (BOX * [0.05, 0.05, 0.04])[[1, 0, 3, 2, 5, 4, 7, 6]]
"""The corners of a 0.2 × 0.15 × 0.104 m platform, each cable crossed along x [m]."""


def spatial_robot() -> Robot:
    """The 8 cables to a platform carrying a tool: 10 kg, a full inertia tensor (principal
    moments 1.0–1.5 kg·m²), its centre of mass off the EE frame's origin."""
    axes = Rotation.from_rotvec([0.1, -0.2, 0.3]).as_matrix()
    return Robot(
        BOX, ATTACHMENTS, 10.0, axes @ np.diag([1.0, 1.2, 1.5]) @ axes.T,
        com=np.array([0.01, -0.02, 0.03]),
    )  # fmt: skip


def pose_of(position, rpy_deg) -> np.ndarray:
    """The spatial pose at ``position`` [m] turned by roll-pitch-yaw ``rpy_deg`` [deg]
    (extrinsic x, y, z), by scipy's rotations."""
    quaternion = Rotation.from_euler("xyz", rpy_deg, degrees=True).as_quat()
    return np.concatenate([position, quaternion])
