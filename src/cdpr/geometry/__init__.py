"""Motion patterns: the geometry of a cable robot's end-effector, one module each.

A pattern alone knows the number of degrees of freedom. Each module gives:

- ``NAME``, ``DOF`` (the size of a rate, a wrench and a pose error), ``DIMENSION`` (the
  coordinates of a point), ``POSE_SIZE``;
- ``rotation(pose)``, ``attachment_vectors(pose, attachments)``,
  ``structure_matrix(pose, anchors, attachments)`` (DOF, n), ``force_wrenches(r, forces)``
  (DOF, n: the wrenches of forces at points of the EE), ``cable_planes(chords)`` (the
  vertical plane each sagging cable hangs in; ``in_space`` here turns vectors in those
  planes back into the fixed frame), ``point_velocities(r, rate)`` and
  ``point_accelerations(r, rate, acceleration)`` (of the EE's points at r);
- the rigid body: ``mass_matrix(body, pose)``, ``bias_wrench(body, pose, rate)``,
  ``gravity_wrench(body, pose, gravity)``, ``accelerations(body, pose, rate, wrench,
  gravity)`` (Newton–Euler) and its inverse ``inertial_wrench(body, pose, rate,
  acceleration, gravity)`` (the wrench the cables must supply; ``inertial_wrenches``: the
  same over many rows at once);
- ``pose_error(target, pose)`` (DOF,), ``pose_derivative(pose, rate)`` (POSE_SIZE,),
  ``normalised(pose)``, ``displaced(pose, offset)`` (moved by a rate-sized step),
  ``rest_pose(position)``.

These are the readable (NumPy) faces; ``cdpr.kernels`` holds the compiled ones and the tests
hold each pair to agree (``force_wrenches``, ``cable_planes`` and the points' velocities and
accelerations, which only the sag margin and the massive plant's readable face use, have no
compiled face yet). Adding a pattern is a module here and a line in ``PATTERNS``.
"""

from __future__ import annotations

from types import ModuleType
from typing import NamedTuple

import numpy as np

from . import planar, spatial

PATTERNS: dict[str, ModuleType] = {planar.NAME: planar, spatial.NAME: spatial}
"""The registered motion patterns by name."""


class Body(NamedTuple):
    """The end-effector as a rigid body.

    mass [kg]; inertia [kg·m²]: about the centre of mass, in the EE frame (planar: the moment
    J about x, a float; spatial: the tensor, (3, 3)); com [m]: the centre of mass from the
    pose's point P, EE frame, (DIMENSION,)."""

    mass: float
    inertia: float | np.ndarray
    com: np.ndarray


def pattern(name: str) -> ModuleType:
    """The motion pattern called ``name``; a ValueError naming the registered ones if none."""
    try:
        return PATTERNS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"motion pattern = {name!r}: not one of {', '.join(map(repr, PATTERNS))}"
        ) from None


def pattern_of(points: np.ndarray) -> ModuleType:
    """The pattern whose points have the last axis of ``points`` (anchors (n, 2) or (n, 3))."""
    return pattern_by_dimension(np.shape(points)[-1])


def pattern_by_dimension(size: int) -> ModuleType:
    """The pattern whose points have ``size`` coordinates."""
    for module in PATTERNS.values():
        if module.DIMENSION == size:
            return module
    sizes = ", ".join(str(m.DIMENSION) for m in PATTERNS.values())
    raise ValueError(
        f"points with {size} coordinates: no motion pattern has them (allowed: {sizes})"
    )


def in_space(axes: np.ndarray, in_plane) -> np.ndarray:
    """Vectors (n, 2) given in the cables' vertical planes (their axes (n, 2, d), rows e_h and
    e_z: a pattern's ``cable_planes``), in the fixed frame (n, d)."""
    return np.einsum("ni,nid->nd", np.asarray(in_plane), axes)
