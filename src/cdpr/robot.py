"""The robot: anchors, attachment points, the end-effector's mass properties; its geometry
(pose, rotation, structure matrix) is its motion pattern's (``cdpr.geometry``).

A planar robot today: the plane is (y, z) with z up, the pose ``(y, z, θ)`` with θ the
rotation about x [rad] (``cdpr.geometry.planar``).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import numpy as np

from .geometry import Body, planar

GRAVITY = 9.81
"""Standard gravity used throughout the package [m/s²]."""


@dataclass(frozen=True)
class Robot:
    """A planar 3-DOF cable robot with n ≥ 3 cables.

    anchors [m]: (n, 2) cable exits on the frame, fixed frame.
    attachments [m]: (n, 2) cable attachment points in the end-effector frame.
    mass [kg], inertia [kg·m²]: end-effector mass and inertia about its centre of mass.
    suspended: the EE hangs below its anchors (gravity closes the cable system), rather than
    moving inside them (a fully constrained frame).
    """

    anchors: np.ndarray
    attachments: np.ndarray
    mass: float
    inertia: float
    suspended: bool = False

    def __post_init__(self) -> None:
        anchors = np.array(self.anchors, dtype=float)
        attachments = np.array(self.attachments, dtype=float)
        if anchors.ndim != 2 or anchors.shape[1] != 2:
            raise ValueError(f"anchors must have shape (n, 2), got {anchors.shape}")
        if attachments.shape != anchors.shape:
            raise ValueError(
                f"attachments must have the shape of anchors {anchors.shape}, "
                f"got {attachments.shape}"
            )
        if anchors.shape[0] < 3:
            raise ValueError(f"a planar robot needs at least 3 cables, got {anchors.shape[0]}")
        if not (self.mass > 0 and self.inertia > 0):
            raise ValueError(f"mass and inertia must be > 0, got {self.mass}, {self.inertia}")
        anchors.setflags(write=False)
        attachments.setflags(write=False)
        object.__setattr__(self, "anchors", anchors)
        object.__setattr__(self, "attachments", attachments)

    @property
    def n_cables(self) -> int:
        return self.anchors.shape[0]

    @property
    def pattern(self) -> ModuleType:
        """The robot's motion pattern (``cdpr.geometry``)."""
        return planar

    @property
    def body(self) -> Body:
        """The end-effector as a rigid body, its centre of mass at the pose's point."""
        return Body(self.mass, self.inertia, np.zeros(self.pattern.DIMENSION))

    def attachment_vectors(self, pose: np.ndarray) -> np.ndarray:
        """Attachment points relative to the EE centre in the fixed frame, r_i = R(θ) r_i⁰ [m]."""
        return self.pattern.attachment_vectors(pose, self.attachments)

    def cable_vectors(self, pose: np.ndarray) -> np.ndarray:
        """Vectors from each attachment point to its anchor, x_i − p − r_i [m], shape (n, 2)."""
        return self.anchors - pose[:2] - self.attachment_vectors(pose)

    def chord_lengths(self, pose: np.ndarray) -> np.ndarray:
        """Straight-line distances l_i from attachment to anchor [m]."""
        return np.linalg.norm(self.cable_vectors(pose), axis=1)

    def attachment_vectors_along(self, poses: np.ndarray) -> np.ndarray:
        """``attachment_vectors`` at each of the poses (k, 3), vectorised [m], (k, n, 2)."""
        poses = np.asarray(poses, dtype=float)
        c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
        ry, rz = self.attachments[:, 0], self.attachments[:, 1]
        return np.stack([ry * c + rz * -s, ry * s + rz * c], axis=-1)  # R(θ) r⁰

    def chord_lengths_along(self, poses: np.ndarray) -> np.ndarray:
        """``chord_lengths`` at each of the poses (k, 3), vectorised [m], shape (k, n)."""
        poses = np.asarray(poses, dtype=float)
        d = self.anchors - poses[:, None, :2] - self.attachment_vectors_along(poses)
        return np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1])

    def structure_matrices_along(self, poses: np.ndarray) -> np.ndarray:
        """``structure_matrix`` at each of the poses (k, 3), vectorised, shape (k, 3, n)."""
        poses = np.asarray(poses, dtype=float)
        r = self.attachment_vectors_along(poses)
        d = self.anchors - poses[:, None, :2] - r
        u = d / np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1])[..., None]
        return np.concatenate([np.swapaxes(u, 1, 2), planar.cross(r, u)[:, None, :]], axis=1)

    def unit_vectors(self, pose: np.ndarray) -> np.ndarray:
        """Unit vectors u_i from attachment to anchor [-], shape (n, 2)."""
        v = self.cable_vectors(pose)
        return v / np.linalg.norm(v, axis=1)[:, None]

    def structure_matrix(self, pose: np.ndarray) -> np.ndarray:
        """Structure matrix W (3, n): column i is [u_i; r_i × u_i]; cable forces T give W T."""
        return self.pattern.structure_matrix(pose, self.anchors, self.attachments)

    def frame(self) -> np.ndarray:
        """Points whose convex hull is where the EE may be [m]: the anchors, and for a
        suspended robot also the anchors' horizontal span below the lowest anchor, one span
        width down or down to the ground z = 0 when the anchors stand above it."""
        if not self.suspended:
            return self.anchors
        (y0, z0), (y1, _) = self.anchors.min(axis=0), self.anchors.max(axis=0)
        below = z0 - (y1 - y0)
        if z0 > 0:
            below = max(below, 0.0)
        return np.vstack([self.anchors, [[y0, below], [y1, below]]])

    def mirrored(self) -> Robot:
        """The robot mirrored about the vertical axis y = 0 (y → −y, θ → −θ)."""
        flip = np.array([-1.0, 1.0])
        return Robot(
            self.anchors * flip, self.attachments * flip, self.mass, self.inertia, self.suspended
        )

    def permuted(self, order: np.ndarray) -> Robot:
        """The same robot with its cables renumbered: new cable k is old cable ``order[k]``."""
        order = np.asarray(order)
        return Robot(
            self.anchors[order], self.attachments[order], self.mass, self.inertia, self.suspended
        )


def condition_number(robot: Robot, W: np.ndarray) -> np.ndarray:
    """σ_max/σ_min of structure matrices W (..., 3, n) with the moment row divided by the
    EE's radius of gyration √(J/M), so that both rows are forces per unit acceleration [-]
    (inf where W is singular)."""
    scaled = W * np.array([1.0, 1.0, np.sqrt(robot.mass / robot.inertia)])[:, None]
    sigma = np.linalg.svd(scaled, compute_uv=False)
    with np.errstate(divide="ignore"):
        return sigma[..., 0] / sigma[..., -1]


def polygon_contains(vertices: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Whether each point lies strictly inside the convex hull of ``vertices`` [bool]."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(vertices)
    # hull.equations: rows (a, b, c) with a·y + b·z + c ≤ 0 inside
    values = points @ hull.equations[:, :2].T + hull.equations[:, 2]
    return np.all(values < 0.0, axis=-1)
