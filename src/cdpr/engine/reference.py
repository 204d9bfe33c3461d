"""The reference trajectory as the loops receive it: rows of (offsets, 3, POSE_SIZE) per tick
(``Trajectory.sample``).

Both loops take the reference from the same chunks of ``CHUNK`` ticks with fixed boundaries,
sampled by the trajectory object in NumPy, so that they see the same numbers to the last bit
and a rerun gives identical results.
"""

from __future__ import annotations

import numpy as np

CHUNK = 8192
"""Ticks per sampled chunk of the reference (the compiled loop runs one chunk per call; each
call costs ~50 µs of argument typing, so few and long chunks) [-]."""


class References:
    """Reference rows of a run: ``chunk(first)`` for the ticks [first, first + CHUNK)."""

    def __init__(self, trajectory, sample_time: float, offsets, ticks: int) -> None:
        self.trajectory = trajectory
        self.sample_time = float(sample_time)
        self.offsets = np.asarray(offsets, dtype=float)
        self.ticks = ticks
        self._first = -1
        self._rows = np.zeros((0, len(self.offsets), 3, trajectory.pattern.POSE_SIZE))

    def chunk(self, first: int) -> np.ndarray:
        """Rows (k, offsets, 3, POSE_SIZE) of the ticks first ≤ k < min(first + CHUNK, ticks + 1);
        ``first`` is a multiple of CHUNK."""
        if first != self._first:
            last = min(first + CHUNK, self.ticks + 1)
            ticks = np.arange(first, last, dtype=float)
            times = (ticks[:, None] + self.offsets[None, :]) * self.sample_time
            self._rows = np.ascontiguousarray(self.trajectory.sample(times))
            self._first = first
        return self._rows

    def row(self, k: int) -> np.ndarray:
        """The reference of tick k (offsets, 3, POSE_SIZE), a read-only view (a controller that
        wrote into it would change the recorded reference and later ticks')."""
        first = k - k % CHUNK
        row = self.chunk(first)[k - first]
        row.flags.writeable = False
        return row
