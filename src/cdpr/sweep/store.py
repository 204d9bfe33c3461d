"""The sweep directory: what is swept, one file pair per finished point, summary tables.

Layout: ``sweep.json`` (the spec and its fingerprint), ``points/NNNN-PLANT.json`` and
``.nc``, ``summary.csv`` and ``summary.nc`` (one row per point and plant), figures.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_write
from ..results import Result
from .grammar import Point, SweepError, SweepSpec

METRICS = (
    "max_tracking_error",
    "rms_tracking_error",
    "max_orientation_error",
    "tension_commanded_min",
    "tension_commanded_max",
    "tension_end_min",
    "tension_end_max",
    "tension_along_min",
    "infeasible_ticks",
    "slack_events",
    "wall_time",
)


class SweepStore:
    """The sweep directory: spec, one file pair per finished point, summary tables."""

    def __init__(self, directory: Path, spec: SweepSpec) -> None:
        self.directory = Path(directory)
        self.spec = spec
        self.points_dir = self.directory / "points"
        marker = self.directory / "sweep.json"
        description = spec.describe() | {"fingerprint": spec.fingerprint}
        if marker.exists():
            held = json.loads(marker.read_text())
            if held.get("fingerprint") != spec.fingerprint:
                raise SweepError(
                    f"{self.directory} holds a different sweep (fingerprint "
                    f"{held.get('fingerprint')}, this one {spec.fingerprint}); "
                    "choose another --out"
                )
        else:
            atomic_write(
                marker,
                lambda tmp: Path(tmp).write_text(json.dumps(description, indent=1, default=str)),
            )
        self.points_dir.mkdir(parents=True, exist_ok=True)

    def row_path(self, point: Point) -> Path:
        return self.points_dir / f"{point.name}.json"

    def finished(self) -> set[str]:
        """Names of points stored with status 'ok'."""
        done = set()
        for path in self.points_dir.glob("*.json"):
            try:
                if json.loads(path.read_text()).get("status") == "ok":
                    done.add(path.stem)
            except (OSError, json.JSONDecodeError):
                continue
        return done

    def write(self, point: Point, outcome: dict[str, Any]) -> dict[str, Any]:
        """Store one finished point (result file first, then its row) and return the row."""
        result: Result | None = outcome.get("result")
        row = make_row(point, outcome)
        if result is not None and len(result.t):
            result.to_netcdf(self.points_dir / f"{point.name}.nc")
        atomic_write(
            self.row_path(point), lambda tmp: Path(tmp).write_text(json.dumps(row, default=_plain))
        )
        return row

    def rows(self) -> list[dict[str, Any]]:
        out = []
        for point in self.spec.points():
            path = self.row_path(point)
            if path.exists():
                out.append(json.loads(path.read_text()))
        return out

    def columns(self) -> list[str]:
        """Columns of the summary tables."""
        return ["index", "plant", *(a.key for a in self.spec.axes), "status", *METRICS, "error"]

    def write_summary(self) -> list[Path]:
        rows = self.rows()
        columns = self.columns()
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row.get(c, "")) for c in columns])
        text = buffer.getvalue()
        files = [
            atomic_write(self.directory / "summary.csv", lambda tmp: Path(tmp).write_text(text))
        ]
        files.append(self._write_netcdf(rows))
        return files

    def _write_netcdf(self, rows) -> Path:
        import xarray as xr

        data = {}
        for column in self.columns():
            values = [row.get(column) for row in rows]
            if column in METRICS:
                values = np.array([np.nan if v is None else v for v in values], dtype=float)
            elif column == "index":
                values = np.array(values, dtype=np.int64)
            else:
                values = np.array([str(v) if not isinstance(v, int | float) else v for v in values])
            data[column] = ("row", values)
        ds = xr.Dataset(data)
        ds.attrs["sweep"] = json.dumps(self.spec.describe(), default=str)
        target = self.directory / "summary.nc"
        return atomic_write(target, lambda tmp: ds.to_netcdf(tmp, engine="h5netcdf"))


def make_row(point: Point, outcome: dict[str, Any]) -> dict[str, Any]:
    """The summary row of a finished point: index, plant, varied values, status, metrics."""
    result: Result | None = outcome.get("result")
    summary = result.summary() if result is not None else {}
    row: dict[str, Any] = {
        "index": point.index,
        "plant": point.plant,
        **dict(point.changes),
        "status": outcome["status"],
        "error": outcome["error"],
    }
    row |= {m: summary.get(m, float("nan")) for m in METRICS if m != "wall_time"}
    row["wall_time"] = result.metadata.get("wall_time", np.nan) if result is not None else np.nan
    return row


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    return str(value)


def _cell(value) -> str:
    """A summary value as CSV text (floats in full precision)."""
    return repr(value) if isinstance(value, float) else str(value)
