"""The robot: anchors, attachment points, the end-effector's mass properties; its geometry
(pose, rotation, structure matrix) is its motion pattern's (``cdpr.geometry``).

Planar: the plane is (y, z) with z up, the pose ``(y, z, θ)`` with θ the rotation about x
[rad] (``cdpr.geometry.planar``); spatial: the pose (x, y, z, q) with q a unit quaternion
(``cdpr.geometry.spatial``).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from .geometry import Body, pattern_of, planar

GRAVITY = 9.81
"""Standard gravity used throughout the package [m/s²]."""


@dataclass(frozen=True)
class Robot:
    """A cable robot: planar 3-DOF (points (y, z), n ≥ 3 cables) or spatial 6-DOF (points
    (x, y, z), n ≥ 6 cables), its motion pattern found by the anchors' coordinates.

    anchors [m]: (n, d) cable exits on the frame, fixed frame.
    attachments [m]: (n, d) cable attachment points in the end-effector frame.
    mass [kg]; inertia [kg·m²]: about the EE's centre of mass, in its frame: planar the
    moment J about x (a float), spatial the tensor (3, 3), symmetric positive definite.
    suspended: the EE hangs below its anchors (gravity closes the cable system), rather than
    moving inside them (a fully constrained frame).
    com [m]: spatial only, the centre of mass from the EE frame's origin, EE frame (3,);
    None for the origin (planar: always the origin).
    """

    anchors: np.ndarray
    attachments: np.ndarray
    mass: float
    inertia: float | np.ndarray
    suspended: bool = False
    com: np.ndarray | None = None

    def __post_init__(self) -> None:
        anchors = np.array(self.anchors, dtype=float)
        attachments = np.array(self.attachments, dtype=float)
        if anchors.ndim != 2 or anchors.shape[1] not in (2, 3):
            raise ValueError(f"anchors must have shape (n, 2) or (n, 3), got {anchors.shape}")
        if attachments.shape != anchors.shape:
            raise ValueError(
                f"attachments must have the shape of anchors {anchors.shape}, "
                f"got {attachments.shape}"
            )
        geometry = pattern_of(anchors)
        if anchors.shape[0] < geometry.DOF:
            raise ValueError(
                f"a {geometry.NAME} robot needs at least {geometry.DOF} cables, "
                f"got {anchors.shape[0]}"
            )
        inertia, com = mass_properties(geometry, self.mass, self.inertia, self.com)
        for name, value in (("anchors", anchors), ("attachments", attachments), ("com", com)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "inertia", inertia)

    @property
    def n_cables(self) -> int:
        return self.anchors.shape[0]

    @property
    def pattern(self) -> ModuleType:
        """The robot's motion pattern (``cdpr.geometry``)."""
        return pattern_of(self.anchors)

    @property
    def body(self) -> Body:
        """The end-effector as a rigid body."""
        return Body(self.mass, self.inertia, self.com)

    def attachment_vectors(self, pose: np.ndarray) -> np.ndarray:
        """Attachment points relative to the EE frame's origin, fixed frame, r_i = R r_i⁰ [m]."""
        return self.pattern.attachment_vectors(pose, self.attachments)

    def cable_vectors(self, pose: np.ndarray) -> np.ndarray:
        """Vectors from each attachment point to its anchor, x_i − p − r_i [m], shape (n, d)."""
        d = self.pattern.DIMENSION
        return self.anchors - pose[:d] - self.attachment_vectors(pose)

    def chord_lengths(self, pose: np.ndarray) -> np.ndarray:
        """Straight-line distances l_i from attachment to anchor [m]."""
        return np.linalg.norm(self.cable_vectors(pose), axis=1)

    def attachment_vectors_along(self, poses: np.ndarray) -> np.ndarray:
        """``attachment_vectors`` at each of the poses (k, POSE_SIZE), vectorised [m],
        (k, n, d)."""
        poses = np.asarray(poses, dtype=float)
        if self.pattern is not planar:
            from scipy.spatial.transform import Rotation

            rotations = Rotation.from_quat(poses[:, 3:7]).as_matrix()
            return np.einsum("kab,nb->kna", rotations, self.attachments)
        c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
        ry, rz = self.attachments[:, 0], self.attachments[:, 1]
        return np.stack([ry * c + rz * -s, ry * s + rz * c], axis=-1)  # R(θ) r⁰

    def _cable_vectors_along(self, poses: np.ndarray):
        """(r, d): attachment vectors and attachment-to-anchor vectors (k, n, d) [m]."""
        poses = np.asarray(poses, dtype=float)
        r = self.attachment_vectors_along(poses)
        return r, self.anchors - poses[:, None, : self.pattern.DIMENSION] - r

    def chord_lengths_along(self, poses: np.ndarray) -> np.ndarray:
        """``chord_lengths`` at each of the poses (k, POSE_SIZE), vectorised [m], (k, n)."""
        _, d = self._cable_vectors_along(poses)
        squared = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]
        if d.shape[-1] == 3:
            squared = squared + d[..., 2] * d[..., 2]
        return np.sqrt(squared)

    def structure_matrices_along(self, poses: np.ndarray) -> np.ndarray:
        """``structure_matrix`` at each of the poses (k, POSE_SIZE), vectorised, (k, DOF, n)."""
        r, d = self._cable_vectors_along(poses)
        if self.pattern is not planar:
            u = d / np.linalg.norm(d, axis=-1)[..., None]
            return np.concatenate([np.swapaxes(u, 1, 2), np.swapaxes(np.cross(r, u), 1, 2)], 1)
        u = d / np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1])[..., None]
        return np.concatenate([np.swapaxes(u, 1, 2), planar.cross(r, u)[:, None, :]], axis=1)

    def unit_vectors(self, pose: np.ndarray) -> np.ndarray:
        """Unit vectors u_i from attachment to anchor [-], shape (n, d)."""
        v = self.cable_vectors(pose)
        return v / np.linalg.norm(v, axis=1)[:, None]

    def structure_matrix(self, pose: np.ndarray) -> np.ndarray:
        """Structure matrix W (DOF, n): column i is [u_i; r_i × u_i]; cable forces T give
        W T."""
        return self.pattern.structure_matrix(pose, self.anchors, self.attachments)

    def frame(self) -> np.ndarray:
        """Points whose convex hull is where the EE may be [m]: the anchors, and for a
        suspended robot also the corners of the anchors' horizontal extent below the lowest
        anchor, one span (the widest) down or down to the ground z = 0 when the anchors
        stand above it."""
        if not self.suspended:
            return self.anchors
        low, high = self.anchors.min(axis=0), self.anchors.max(axis=0)
        below = low[-1] - (high[:-1] - low[:-1]).max()
        if low[-1] > 0:
            below = max(below, 0.0)
        extent = [(low[a], high[a]) for a in range(len(low) - 1)]
        corners = [[*corner, below] for corner in itertools.product(*extent)]
        return np.vstack([self.anchors, corners])

    def mirrored(self) -> Robot:
        """The robot mirrored about the vertical plane through the origin normal to the first
        axis (planar: y → −y, θ → −θ; spatial: x → −x, the inertia's products with x turn)."""
        flip = np.ones(self.pattern.DIMENSION)
        flip[0] = -1.0
        inertia = self.inertia
        if np.ndim(inertia) == 2:
            inertia = inertia * np.outer(flip, flip)
        return Robot(
            self.anchors * flip, self.attachments * flip, self.mass, inertia, self.suspended,
            None if self.pattern is planar else self.com * flip,
        )  # fmt: skip

    def permuted(self, order: np.ndarray) -> Robot:
        """The same robot with its cables renumbered: new cable k is old cable ``order[k]``."""
        order = np.asarray(order)
        return Robot(
            self.anchors[order], self.attachments[order], self.mass, self.inertia, self.suspended,
            None if self.pattern is planar else self.com,
        )  # fmt: skip


SINGULAR_CONDITION = 1e8
"""Condition number of W (``condition_number``) that counts as singular when W is not
square [-] (a square W is singular where its determinant changes sign)."""


def condition_number(robot: Robot, W: np.ndarray) -> np.ndarray:
    """σ_max/σ_min of structure matrices W (..., DOF, n) with the moment rows divided by the
    EE's radius of gyration √(J/M) (in space J the mean principal moment, trace(I)/3), so
    that all rows are forces per unit acceleration [-] (inf where W is singular)."""
    if robot.pattern is planar:
        rows = np.array([1.0, 1.0, np.sqrt(robot.mass / robot.inertia)])
    else:
        gyration = np.sqrt(robot.mass / (np.trace(robot.inertia) / 3))
        rows = np.array([1.0, 1.0, 1.0, gyration, gyration, gyration])
    scaled = W * rows[:, None]
    sigma = np.linalg.svd(scaled, compute_uv=False)
    with np.errstate(divide="ignore"):
        return sigma[..., 0] / sigma[..., -1]


def polygon_contains(vertices: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Whether each point (..., d) lies strictly inside the convex hull of ``vertices``
    (k, d) [bool]."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(vertices)
    # hull.equations: rows (normal, offset) with normal · x + offset ≤ 0 inside
    values = points @ hull.equations[:, :-1].T + hull.equations[:, -1]
    return np.all(values < 0.0, axis=-1)


def mass_properties(geometry, mass, inertia, com) -> tuple:
    """(inertia, com) checked and as arrays: a float J and com zero (2,) in the plane; a
    symmetric positive definite (3, 3) tensor and com (3,) in space (com None: zero)."""
    size = geometry.DIMENSION
    if geometry is planar:
        if com is not None and np.any(np.asarray(com, dtype=float) != 0):
            raise ValueError(f"com: a planar robot's centre of mass is its pose's point, got {com}")
        if not (np.ndim(inertia) == 0 and mass > 0 and inertia > 0):
            raise ValueError(f"mass and inertia must be > 0, got {mass}, {inertia}")
        return inertia, np.zeros(size)
    if not (np.isfinite(mass) and mass > 0):
        raise ValueError(f"mass must be > 0, got {mass}")
    tensor = np.array(inertia, dtype=float)
    if tensor.shape != (3, 3) or not np.isfinite(tensor).all():
        raise ValueError(f"inertia: a spatial robot's is a finite (3, 3) tensor, got {inertia}")
    if np.abs(tensor - tensor.T).max() > 1e-9 * np.abs(tensor).max():
        raise ValueError(f"inertia: the tensor must be symmetric, got {tensor.tolist()}")
    moments = np.linalg.eigvalsh(tensor)
    if not (moments[0] > 0 and moments[2] <= moments[0] + moments[1] * (1 + 1e-9)):
        raise ValueError(
            f"inertia: principal moments {moments.tolist()} are not a body's (each must be "
            "> 0 and at most the sum of the other two)"
        )
    offset = np.zeros(size) if com is None else np.array(com, dtype=float)
    if offset.shape != (size,) or not np.isfinite(offset).all():
        raise ValueError(f"com: a spatial robot's is a finite (3,) vector, got {com}")
    tensor.setflags(write=False)
    return tensor, offset
