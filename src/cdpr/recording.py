"""What a run records: which controller ticks, and the cable shapes at which points (made from
a scenario by ``Recording.of``; used by ``system.build`` and by the scenario's memory
estimate)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Recording:
    """What a run records: one controller tick of ``sample_time`` [s] in ``every``, up to
    tick ``ticks`` (recorded too), and cable shapes at ``shape_points`` points every
    ``shape_every`` ticks."""

    sample_time: float
    ticks: int
    every: int
    shape_every: int
    shape_points: int

    @property
    def rows(self) -> int:
        """Recorded ticks: the multiples of ``every`` and the last."""
        return self.ticks // self.every + 1 + (self.ticks % self.every != 0)

    @property
    def shape_rows(self) -> int:
        return self.ticks // self.shape_every + 1

    @classmethod
    def of(cls, scenario, duration: float) -> Recording:
        """What a run of ``scenario`` lasting ``duration`` [s] records."""
        sim, ts = scenario.simulation, scenario.controller.sample_time
        return cls(
            sample_time=ts,
            ticks=max(1, int(np.ceil(duration / ts - 1e-9))),
            every=sim.record_every,
            shape_every=sim.shape_every,
            shape_points=sim.shape_points,
        )

    @property
    def sigma(self) -> np.ndarray:
        """Positions of the sampled cable points along each cable, 0 (anchor) to 1 (EE) [-]."""
        return np.linspace(0.0, 1.0, self.shape_points)
