"""The motion patterns in compiled code: a marker per pattern, resolved when a kernel
compiles (like the plants' direct steps, ``cdpr.kernels.protocol``), so that a kernel written
once serves every pattern and pays no call through a pointer.

A kernel that holds a marker (``MARKERS[name]``) in its parameters calls, e.g.,
``structure_matrix(params.pattern, pose, anchors, attachments, W)``; numba compiles the
pattern's own function there. The laws (``LAWS``) and their arguments:

- ``structure_matrix(pattern, pose, anchors, attachments, W)``: W (DOF, n);
- ``cable_wrench(pattern, pose, anchors, attachments, tensions, out)``: W T (DOF,), no W
  stored (the plants' right-hand sides);
- ``attachment_points(pattern, pose, attachments, out)``: p + R r_i⁰ (n, DIMENSION);
- ``accelerations(pattern, pose, rate, wrench, mass, inertia, com, gravity, out)`` (DOF,);
- ``inertial_wrench(pattern, pose, rate, acceleration, mass, inertia, com, gravity, out)``
  (DOF,): the wrench the cables must supply for the accelerations, gravity included;
- ``pose_error(pattern, target, pose, out)`` (DOF,);
- ``pose_derivative(pattern, pose, rate, out)`` (POSE_SIZE,);
- ``normalise(pattern, pose)``: in place;
- ``distribute(pattern, W, w, f_min, f_max, forces, work)`` -> feasible: Pott's ICF
  (``work``: ``cdpr.kernels.distribution.distribution_work``).

Called from Python they run the pattern's compiled function too.
"""

from __future__ import annotations

from types import ModuleType
from typing import NamedTuple

from numba import types
from numba.extending import overload

from . import planar, spatial


class Planar(NamedTuple):
    """Marker of the planar pattern (``cdpr.geometry.planar``)."""


class Spatial(NamedTuple):
    """Marker of the spatial pattern (``cdpr.geometry.spatial``)."""


FACES: dict[type, ModuleType] = {Planar: planar, Spatial: spatial}
"""Marker class → the module of the pattern's compiled functions."""
MARKERS = {"planar": Planar(), "spatial": Spatial()}
"""Pattern name (``cdpr.geometry.PATTERNS``) → its marker."""
LAWS = (
    "structure_matrix", "cable_wrench", "attachment_points", "accelerations", "inertial_wrench",
    "pose_error", "pose_derivative", "normalise", "distribute",
)  # fmt: skip


def _law(name: str):
    """The dispatcher of the law ``name``: in Python it calls the marker's function; in
    compiled code numba compiles the marker's function in its place."""

    def law(pattern, *args):
        return getattr(FACES[type(pattern)], name)(*args)

    @overload(law)
    def _compiled(pattern, *args):
        if isinstance(pattern, types.BaseNamedTuple) and pattern.instance_class in FACES:
            kernel = getattr(FACES[pattern.instance_class], name)

            def direct(pattern, *args):
                return kernel(*args)

            return direct
        return None

    law.__name__ = law.__qualname__ = name
    law.__doc__ = f"The pattern's ``{name}`` (module docstring)."
    return law


def _constant(name: str, doc: str):
    """The pattern's size ``name`` (``DOF``, ``POSE_SIZE``, ``DIMENSION``); in compiled code a
    constant, so that the loops over the axes unroll (a size read from an array at run time
    cost the PID a third of its time)."""

    def size(pattern) -> int:
        return getattr(FACES[type(pattern)], name)

    @overload(size, inline="always")
    def _compiled(pattern):
        if isinstance(pattern, types.BaseNamedTuple) and pattern.instance_class in FACES:
            value = getattr(FACES[pattern.instance_class], name)

            def constant(pattern):
                return value

            return constant
        return None

    size.__name__ = size.__qualname__ = name.lower()
    size.__doc__ = doc
    return size


dof = _constant("DOF", "The pattern's degrees of freedom: the size of a rate and a wrench.")
pose_size = _constant("POSE_SIZE", "The entries of the pattern's pose.")
dimension = _constant("DIMENSION", "The coordinates of a point in the pattern.")


structure_matrix = _law("structure_matrix")
cable_wrench = _law("cable_wrench")
attachment_points = _law("attachment_points")
accelerations = _law("accelerations")
inertial_wrench = _law("inertial_wrench")
pose_error = _law("pose_error")
pose_derivative = _law("pose_derivative")
normalise = _law("normalise")
distribute = _law("distribute")
