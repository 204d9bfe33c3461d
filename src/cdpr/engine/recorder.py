"""Preallocated arrays for the recorded ticks of a run (time along axis 0), and the Result."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..geometry import planar
from ..kernels.loop import Records
from ..results import Result


class Recorder:
    """The recorded ticks (``rows``) and cable shapes (``shape_rows``) of one run."""

    def __init__(
        self, rows: int, n: int, shape_rows: int, shape_points: int, pattern=planar
    ) -> None:
        """Arrays for ``rows`` ticks of n cables and ``shape_rows`` shapes of ``shape_points``
        points, poses of the motion pattern ``pattern`` (``cdpr.geometry``)."""
        self.k = 0
        self.ks = 0
        self.arrays = Records(
            t=np.zeros(rows),
            pose=np.zeros((rows, pattern.POSE_SIZE)),
            velocity=np.zeros((rows, pattern.DOF)),
            reference=np.zeros((rows, pattern.POSE_SIZE)),
            commanded=np.zeros((rows, n)),
            end=np.zeros((rows, n)),
            lowest=np.zeros((rows, n)),
            highest=np.zeros((rows, n)),
            feasible=np.ones(rows, dtype=bool),
            slack=np.zeros((rows, n), dtype=bool),
            shape_time=np.zeros(shape_rows),
            shapes=np.zeros((shape_rows, n, shape_points, pattern.DIMENSION)),
        )

    @classmethod
    def for_system(cls, system) -> Recorder:
        rec = system.recording
        robot = system.robot
        return cls(rec.rows, robot.n_cables, rec.shape_rows, rec.shape_points, robot.pattern)

    def add(self, t, pose, velocity, reference, commanded, feasible, outputs) -> None:
        a, k = self.arrays, self.k
        a.t[k], a.pose[k], a.velocity[k], a.reference[k] = t, pose, velocity, reference
        a.commanded[k], a.feasible[k] = commanded, feasible
        a.end[k], a.lowest[k], a.slack[k], a.highest[k] = (
            outputs.end_tensions,
            outputs.min_tensions,
            outputs.slack,
            outputs.max_tensions,
        )
        self.k += 1

    def add_shape(self, t: float, shape: np.ndarray) -> None:
        self.arrays.shape_time[self.ks], self.arrays.shapes[self.ks] = t, shape
        self.ks += 1

    def result(self, metadata: dict[str, Any]) -> Result:
        a, k, ks = self.arrays, self.k, self.ks
        return Result(
            t=a.t[:k],
            pose=a.pose[:k],
            velocity=a.velocity[:k],
            reference=a.reference[:k],
            tensions_commanded=a.commanded[:k],
            tensions_end=a.end[:k],
            tensions_min=a.lowest[:k],
            feasible=a.feasible[:k],
            slack=a.slack[:k],
            shape_time=a.shape_time[:ks],
            shapes=a.shapes[:ks],
            metadata=metadata,
            tensions_max=a.highest[:k],
        )
