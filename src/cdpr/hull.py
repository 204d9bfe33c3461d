"""How far points lie outside the convex hull of others (a path against its waypoints)."""

from __future__ import annotations

import numpy as np

CHUNK = 4096
"""Positions measured against the hull's edges at a time [-] (bounds the memory used)."""


def outside_hull(points: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Distance [m] of each of ``positions`` (N, 2) from the convex hull of ``points`` (k, 2)
    [m], 0 inside it. Points on one line have a segment for their hull."""
    from scipy.spatial import ConvexHull, QhullError

    points = np.asarray(points, dtype=float)
    positions = np.asarray(positions, dtype=float).reshape(-1, 2)
    try:
        hull = ConvexHull(points)
    except QhullError:  # collinear: the segment between the two extreme points
        direction = np.linalg.svd(points - points.mean(axis=0))[2][0]
        along = points @ direction
        corners = points[[np.argmin(along), np.argmax(along)]]
        inside = np.zeros(len(positions), dtype=bool)
    else:
        corners = points[hull.vertices]  # counter-clockwise
        normals, offsets = hull.equations[:, :2], hull.equations[:, 2]
        inside = (positions @ normals.T + offsets).max(axis=1) <= 0.0
    starts = corners
    edges = np.roll(corners, -1, axis=0) - corners
    squared = np.maximum(np.einsum("ij,ij->i", edges, edges), 1e-300)
    distance = np.zeros(len(positions))
    for first in range(0, len(positions), CHUNK):
        chunk = positions[first : first + CHUNK]
        offset = chunk[:, None, :] - starts[None]
        fraction = np.clip(np.einsum("nij,ij->ni", offset, edges) / squared, 0.0, 1.0)
        gap = offset - fraction[..., None] * edges
        distance[first : first + CHUNK] = np.sqrt(np.einsum("nij,nij->ni", gap, gap).min(axis=1))
    return np.where(inside, 0.0, distance)
