"""How far points lie outside the convex hull of others (a path against its waypoints)."""

from __future__ import annotations

import numpy as np

CHUNK = 4096
"""Positions measured against the hull's edges at a time [-] (bounds the memory used)."""


def outside_hull(points: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Distance [m] of each of ``positions`` (N, d) from the convex hull of ``points`` (k, d)
    [m], 0 inside it; d = 2 or 3 (``outside_hull_3d``). Points on one line have a segment for
    their hull."""
    if np.shape(points)[-1] == 3:
        return outside_hull_3d(points, positions)
    return _outside_hull_2d(points, positions)


def outside_hull_3d(points: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """``outside_hull`` in space. Points in a plane (or on a line): the distance in their
    plane (from the plane's hull) and off it, combined. Points spanning space: the largest
    distance beyond a face's plane, which is the distance where the nearest point of the hull
    lies inside a face and less than it near an edge or corner (a lower bound there)."""
    from scipy.spatial import ConvexHull

    points = np.asarray(points, dtype=float)
    positions = np.asarray(positions, dtype=float).reshape(-1, 3)
    centre = points.mean(axis=0)
    _, sizes, axes = np.linalg.svd(points - centre)
    if sizes[-1] > 1e-9 * max(sizes[0], 1e-300):
        hull = ConvexHull(points)
        normals, offsets = hull.equations[:, :3], hull.equations[:, 3]
        return np.maximum((positions @ normals.T + offsets).max(axis=1), 0.0)
    in_plane = (positions - centre) @ axes[:2].T
    off = (positions - centre) @ axes[2]
    inside = _outside_hull_2d((points - centre) @ axes[:2].T, in_plane)
    return np.sqrt(inside**2 + off**2)


def _outside_hull_2d(points: np.ndarray, positions: np.ndarray) -> np.ndarray:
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
