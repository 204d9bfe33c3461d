"""Former home of the planar compiled geometry, kept so that code written against cdpr 2
still imports: it moved to ``cdpr.kernels.planar`` (the planar motion pattern's compiled
face). Importing this module warns; it will go in a later version."""

import warnings

from .planar import straight_cables, structure_matrix

__all__ = ["straight_cables", "structure_matrix"]

warnings.warn(
    "cdpr.kernels.geometry moved to cdpr.kernels.planar (the planar motion pattern's "
    "compiled face); import structure_matrix and straight_cables from there",
    DeprecationWarning,
    stacklevel=2,
)
