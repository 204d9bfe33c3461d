"""A spatial end-effector's orientation along its path: held, or turned from one orientation
to another by spherical linear interpolation (slerp) under the path's double-S law.

The turn is R(λ) = exp(λ φ [k]×) R_0 with φ k the rotation vector of R_1 R_0ᵀ (the shorter
way, φ ≤ π) and λ = s / L the share of the path travelled (s the arc length [m], L the path's
length [m]). The axis k is fixed in the fixed frame, so the angular velocity and acceleration
are exactly ω = λ̇ φ k and α = λ̈ φ k (λ̇ = ṡ / L, λ̈ = s̈ / L): the orientation starts and stops
with the motion, at rest, under the same bounds on rate, acceleration and jerk.

Orientations are given readably (``from_angles``): roll-pitch-yaw (extrinsic x, y, z: the EE
turned by roll about the fixed x axis, then pitch about y, then yaw about z) in degrees or
radians, or a rotation vector [rad]; scipy's ``Rotation`` does the algebra (imported where
it is used: it costs ~0.4 s, and ``import cdpr`` need not pay it).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

CONVENTIONS = ("rpy_deg", "rpy", "rotvec")
"""How an orientation may be written: roll-pitch-yaw [deg] or [rad], a rotation vector [rad]."""
DEFAULT_ANGLES = "rpy_deg"
"""How a scenario's orientations are written when ``trajectory.angles`` is unset."""
IDENTITY = (0.0, 0.0, 0.0, 1.0)
"""The quaternion (x, y, z, w) of the EE frame aligned with the fixed frame."""


def from_angles(convention: str, values) -> np.ndarray:
    """The unit quaternion (x, y, z, w) of an orientation written as ``convention``
    (``CONVENTIONS``) with three ``values``; a ValueError naming what is allowed else."""
    from scipy.spatial.transform import Rotation

    values = np.asarray(values, dtype=float)
    if convention not in CONVENTIONS:
        raise ValueError(f"orientation {convention!r}: not one of {', '.join(CONVENTIONS)}")
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise ValueError(f"orientation {convention}: three finite numbers, got {values.tolist()}")
    if convention == "rotvec":
        return Rotation.from_rotvec(values).as_quat()
    return Rotation.from_euler("xyz", values, degrees=convention == "rpy_deg").as_quat()


def rpy_deg(quaternion) -> np.ndarray:
    """Roll, pitch, yaw [deg] (extrinsic x, y, z) of unit quaternions (..., 4)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(np.reshape(quaternion, (-1, 4))).as_euler("xyz", degrees=True)


@dataclass(frozen=True)
class Turn:
    """The orientation from ``start`` to ``end`` (unit quaternions (x, y, z, w)) by slerp
    along the path (module docstring); start == end holds it."""

    start: tuple[float, float, float, float] = IDENTITY
    end: tuple[float, float, float, float] = IDENTITY

    @cached_property
    def _start(self) -> Rotation:
        from scipy.spatial.transform import Rotation

        return Rotation.from_quat(self.start)

    @cached_property
    def rotation_vector(self) -> np.ndarray:
        """φ k (3,) [rad]: the rotation vector of R_1 R_0ᵀ, the shorter way."""
        from scipy.spatial.transform import Rotation

        return (Rotation.from_quat(self.end) * self._start.inv()).as_rotvec()

    @property
    def angle(self) -> float:
        """φ [rad]: the angle turned."""
        return float(np.linalg.norm(self.rotation_vector))

    def _turned(self, fraction: np.ndarray, out: np.ndarray) -> None:
        """exp(λ φ [k]×) R_0 as quaternions into out (..., 4): (k sin(λφ/2), cos(λφ/2)) ⊗ q_0,
        written out entry by entry (scipy's ``Rotation`` on a loop's chunk of samples cost
        half the spatial loop's tick; a test holds it to scipy's ``Slerp``)."""
        half = 0.5 * self.angle * fraction
        sine, cosine = np.sin(half), np.cos(half)
        kx, ky, kz = self.rotation_vector / self.angle
        qx, qy, qz, qw = self._start.as_quat()
        # (p_v, p_w) ⊗ (q_v, q_w) = (p_w q_v + q_w p_v + p_v × q_v, p_w q_w − p_v · q_v)
        out[..., 0] = cosine * qx + sine * (qw * kx + ky * qz - kz * qy)
        out[..., 1] = cosine * qy + sine * (qw * ky + kz * qx - kx * qz)
        out[..., 2] = cosine * qz + sine * (qw * kz + kx * qy - ky * qx)
        out[..., 3] = cosine * qw - sine * (kx * qx + ky * qy + kz * qz)

    def fill(self, fraction, rate, acceleration, out: np.ndarray) -> None:
        """Orientation references at path shares ``fraction`` λ [-] and their rates λ̇ [1/s],
        λ̈ [1/s²] into out (..., 3, 4): [..., 0, :] the quaternion (x, y, z, w), [..., 1, :3]
        ω [rad/s], [..., 2, :3] α [rad/s²] (fixed frame); [..., 1:, 3] = 0."""
        phi = self.rotation_vector
        fraction = np.asarray(fraction, dtype=float)
        if self.angle == 0.0:
            quaternion = self._start.as_quat()
            for axis in range(4):  # one long loop per entry: numpy is slow on rows of 4
                out[..., 0, axis] = quaternion[axis]
            out[..., 1:, :] = 0.0
            return
        self._turned(fraction, out[..., 0, :])
        rate, acceleration = np.asarray(rate, dtype=float), np.asarray(acceleration, dtype=float)
        for axis in range(3):
            np.multiply(rate, phi[axis], out=out[..., 1, axis])
            np.multiply(acceleration, phi[axis], out=out[..., 2, axis])
        out[..., 1:, 3] = 0.0
