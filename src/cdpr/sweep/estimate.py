"""What a sweep will cost before it runs (``cdpr sweep --dry-run``): points, time, storage.

The time comes from measured points: the first grid point of each plant, run once to load
its kernels and once more timed; the sweep's wall time is that per-point time over the
points, divided by the worker threads times the measured parallel efficiency of the local
pool (``PARALLEL_EFFICIENCY``). The storage counts the gridded summary's variables, the
journal's rows, and, with the series kept, the measured point's NetCDF file per point.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from .execute import run_point
from .grammar import SweepSpec
from .store import make_row
from .summary import METRICS

PARALLEL_EFFICIENCY = 0.85
"""Throughput of the local thread pool per thread against one thread alone, measured on two
cores for massive runs of case 1 (docs/performance.md) [-]."""


@dataclass(frozen=True)
class Estimate:
    points: int
    per_plant: dict[str, float]  # measured wall time of one point [s]
    workers: int
    seconds: float
    summary_bytes: int
    series_bytes: int

    def lines(self) -> list[str]:
        measured = ", ".join(f"{plant} {1e3 * s:.0f} ms" for plant, s in self.per_plant.items())
        lines = [
            f"{self.points} points ({self.points // len(self.per_plant)} grid points × "
            f"{len(self.per_plant)} plants)",
            f"one point, measured: {measured}",
            f"estimated wall time on {self.workers} worker thread(s): {_duration(self.seconds)}",
            f"storage: summary {_size(self.summary_bytes)}"
            + (f", series {_size(self.series_bytes)}" if self.series_bytes else ""),
        ]
        return lines


def estimate(spec: SweepSpec, workers: int, keep_series: bool) -> Estimate:
    """Measure the first grid point of each plant and extrapolate to the grid."""
    combos = len(spec.combinations())
    first = [p for p in spec.points() if p.index == 0]
    per_plant, series = {}, 0
    for point in first:
        run_point(spec.scenario, dict(point.changes), point.plant, False)  # load the kernels
        began = time.perf_counter()
        outcome = run_point(spec.scenario, dict(point.changes), point.plant, keep_series)
        per_plant[point.plant] = time.perf_counter() - began
        if keep_series and outcome["result"] is not None:
            series += combos * _netcdf_bytes(outcome["result"])
        row = json.dumps(make_row(point, outcome), default=str)
    efficiency = 1.0 if workers == 1 else PARALLEL_EFFICIENCY
    seconds = combos * sum(per_plant.values()) / (workers * efficiency)
    cells = combos * len(spec.plants)
    summary = cells * (8 * len(METRICS) + 1 + 8) + cells * (len(row) + 1)  # grid + journal
    return Estimate(cells, per_plant, workers, seconds, summary, series)


def _netcdf_bytes(result) -> int:
    with tempfile.TemporaryDirectory() as folder:
        path = result.to_netcdf(Path(folder) / "point.nc")
        return os.path.getsize(path)


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def _size(count: float) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if count < 1000:
            return f"{count:.0f} {unit}"
        count /= 1000
    return f"{count:.0f} TB"
