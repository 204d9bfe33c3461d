"""A finished sweep in memory: its rows, its grid as xarray, its figure."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .grammar import SweepSpec


@dataclass(repr=False)
class SweepResult:
    """The rows of a sweep (one per grid point and plant, in grid order), where they are
    stored, how many were computed by this call, the failed rows, and the full results
    (by point name) when the series were kept."""

    spec: SweepSpec
    rows: list[dict[str, Any]]
    directory: Path | None = None
    computed: int = 0
    failed: list[dict[str, Any]] = field(default_factory=list)
    series: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        axes = " × ".join(f"{a.key} ({len(a.values)})" for a in self.spec.axes)
        where = f", in {self.directory}" if self.directory else ""
        return (
            f"<SweepResult {axes} × plant ({', '.join(self.spec.plants)}): {len(self.rows)} "
            f"rows, {len(self.failed)} failed, {self.computed} computed now{where}>"
        )

    def values(self, metric: str, plant: str) -> np.ndarray:
        """The metric for one plant, in grid order (NaN where a point failed)."""
        return np.array(
            [
                r.get(metric, np.nan) if r["status"] == "ok" else np.nan
                for r in self.rows
                if r["plant"] == plant
            ],
            dtype=float,
        )

    def to_xarray(self):
        """The sweep as an xarray Dataset: one dimension per swept key and ``plant``."""
        from .summary import grid_dataset

        return grid_dataset(self.spec, self.rows)

    def plot(
        self,
        out_dir: str | Path,
        metric: str = "max_tracking_error",
        formats: Sequence[str] = ("png", "svg"),
    ) -> list[Path]:
        from ..plots.sweep import plot_sweep

        return plot_sweep(self, Path(out_dir), metric, formats)
