"""The sweep directory: what is swept, a journal of finished points, the gridded summary.

Layout:

- ``sweep.json``: the spec and its fingerprint (a directory holds one sweep);
- ``sweep.lock``: held (``flock``) by the one process that writes the directory;
- ``rows.jsonl``: the journal, one JSON row per finished point and plant, appended and flushed
  as each point finishes (a killed sweep loses no finished point; a torn or foreign line is
  skipped and its point computed again). The journal is the record; everything else is
  derived from it;
- ``summary.zarr``: the gridded dataset (one dimension per swept key and ``plant``, metrics as
  variables, ``status`` pending / ok / failed; the ``summary`` module), created at the start
  and written chunk by chunk as points finish; ``xarray.open_zarr`` (``cdpr.open_sweep``)
  opens it lazily, also mid-sweep;
- ``summary.csv``: one row per point and plant, for spreadsheets (at the end);
- ``series/NNNN-PLANT.nc``: each point's full time series, only with ``keep_series``.
"""

from __future__ import annotations

import csv
import fcntl
import io
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import FolderError, atomic_write, writable_folder, writing
from ..owned import FileRefusedError, check_entry, open_owned, owned_folder, read_whole
from ..results import Result
from ..usertext import spreadsheet_cell
from .grammar import Point, SweepError, SweepSpec
from .summary import METRICS, GriddedSummary

ENTRIES = {"sweep.json": False, "sweep.lock": False, "rows.jsonl": False, "summary.csv": False,
           "summary.zarr": True, "series": True}  # fmt: skip
"""What cdpr keeps in a sweep directory: name → whether it is a folder. Each must be what cdpr
made it (no links, no FIFOs: ``cdpr.owned``), or the sweep is refused before it writes."""
ROW_BYTES = 64 * 2**10
"""A bound on one journal row [B] (a row is a few hundred bytes); the journal of a sweep may
hold at most two rows per point and plant (a failed point computed again)."""
MARKER_BYTES = 16 * 2**20
"""A bound on ``sweep.json`` [B]."""

FLUSH_SECONDS = 2.0
"""Finished points are written into the gridded summary at most this often [s] (and at the end);
the journal gets each at once."""


class SweepStore:
    """The sweep directory of ``spec`` (see module docstring); ``open()`` takes the lock."""

    def __init__(self, directory: Path, spec: SweepSpec, keep_series: bool = False) -> None:
        self.directory = Path(directory)
        self.spec = spec
        self.keep_series = keep_series
        self.journal_path = self.directory / "rows.jsonl"
        self.zarr_path = self.directory / "summary.zarr"
        self.series_dir = self.directory / "series"
        self.skipped = 0  # journal lines that were not rows of this sweep
        self._lock = None
        self._journal = None
        self._buffer: list[dict[str, Any]] = []
        self._flushed = time.monotonic()
        self._rows: dict[str, dict[str, Any]] = {}
        self._summary: GriddedSummary | None = None

    # -- opening and closing --------------------------------------------------------------
    def open(self) -> SweepStore:
        """Check the directory holds this sweep (or none), take its lock, clean what a killed
        writer left, read the journal. ``write_grid`` then writes the gridded summary (the
        sweep calls it while the first points compute)."""
        self._check_directory()
        marker = self.directory / "sweep.json"
        if self.keep_series:
            owned_folder(self.series_dir)
        description = self.spec.describe() | {"fingerprint": self.spec.fingerprint}
        if marker.exists():
            held = _read_marker(marker)
            if held.get("fingerprint") != self.spec.fingerprint:
                raise SweepError(
                    f"{self.directory} holds a different sweep (fingerprint "
                    f"{held.get('fingerprint')}, this one {self.spec.fingerprint}); "
                    "choose another --out"
                )
        self._take_lock()
        if not marker.exists():
            atomic_write(
                marker,
                lambda tmp: Path(tmp).write_text(json.dumps(description, indent=1, default=str)),
            )
        _remove_leftovers(self.directory)
        self._rows = self._read_journal()
        self._journal = open_owned(self.journal_path, "a")
        if _ends_torn(self.journal_path):  # a killed writer's last line: end it, skip it
            with writing(self.journal_path):
                self._journal.write("\n")
        self._summary = None
        return self

    def close(self) -> None:
        """Write what is buffered, the CSV summary, and release the lock."""
        try:
            if self._journal is not None:
                self.flush()
                self._journal.close()
                self._journal = None
                self.write_csv()
        finally:
            if self._lock is not None:
                self._lock.close()  # releases the flock
                self._lock = None

    def __enter__(self) -> SweepStore:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    def _check_directory(self) -> None:
        try:
            writable_folder(self.directory)
            for name, folder in ENTRIES.items():
                check_entry(self.directory / name, folder)
        except FolderError as exc:
            raise SweepError(str(exc)) from None

    def _take_lock(self) -> None:
        lock = open_owned(self.directory / "sweep.lock", "a")
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.close()
            raise SweepError(
                f"{self.directory} is in use by another cdpr sweep; wait for it to end or "
                "choose another --out"
            ) from None
        self._lock = lock

    # -- the journal ----------------------------------------------------------------------
    def _read_journal(self) -> dict[str, dict[str, Any]]:
        names = {p.name: p for p in self.spec.points()}
        rows: dict[str, dict[str, Any]] = {}
        if not self.journal_path.exists():
            return rows
        limit = 2 * len(names) * ROW_BYTES
        if self.journal_path.stat().st_size > limit:
            raise SweepError(
                f"{self.journal_path}: larger than a journal of {len(names)} points can be "
                f"({limit // 2**10} KiB); it is not this sweep's: remove it or choose another --out"
            )
        with open_owned(self.journal_path) as journal:
            for line in journal:
                try:
                    row = json.loads(line)
                    name = f"{int(row['index']):04d}-{row['plant']}"
                    if name not in names or row.get("status") not in ("ok", "failed"):
                        raise ValueError(name)
                except (ValueError, TypeError, KeyError, RecursionError):
                    self.skipped += 1
                    continue
                rows[name] = row
        return rows

    def finished(self) -> set[str]:
        """Names of the points stored with status 'ok' (and their series, if kept)."""
        return {
            name
            for name, row in self._rows.items()
            if row["status"] == "ok"
            and (not self.keep_series or (self.series_dir / f"{name}.nc").is_file())
        }

    def write(self, point: Point, outcome: dict[str, Any]) -> dict[str, Any]:
        """Store one finished point (its series first, then its journal row) and return the
        row; the gridded summary gets it at the next flush."""
        result: Result | None = outcome.get("result")
        row = make_row(point, outcome)
        if self.keep_series and result is not None and len(result.t):
            series = self.series_dir / f"{point.name}.nc"
            try:
                check_entry(series)  # a folder or a link planted there: refused, not replaced
            except FileRefusedError as exc:
                raise SweepError(str(exc)) from None
            result.to_netcdf(series)
        with writing(self.journal_path):
            self._journal.write(json.dumps(row, default=_plain) + "\n")
            self._journal.flush()  # in the kernel's hands: survives a killed process
        self._rows[point.name] = row
        self._buffer.append(row)
        if time.monotonic() - self._flushed > FLUSH_SECONDS:
            self.flush()
        return row

    def flush(self) -> None:
        """Write the buffered rows into the gridded summary, by chunk; sync the journal."""
        if self._journal is not None:
            with writing(self.journal_path):
                os.fsync(self._journal.fileno())
        if self._summary is None:
            self.write_grid()  # holds every row so far
        else:
            self._summary.add(self._buffer)
            self._summary.write(self.zarr_path)
        self._buffer = []
        self._flushed = time.monotonic()

    def rows(self) -> list[dict[str, Any]]:
        """The stored rows in grid order."""
        return [self._rows[p.name] for p in self.spec.points() if p.name in self._rows]

    # -- derived tables -------------------------------------------------------------------
    def write_grid(self) -> None:
        """Create the gridded summary holding the rows so far (``summary`` module)."""
        self._summary = GriddedSummary(self.spec, list(self._rows.values()))
        self._summary.create(self.zarr_path)
        self._buffer = []

    def columns(self) -> list[str]:
        """Columns of the CSV summary."""
        return ["index", "plant", *(a.key for a in self.spec.axes), "status", *METRICS, "error"]

    def write_csv(self) -> Path:
        columns = self.columns()
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow([spreadsheet_cell(c) for c in columns])
        for row in self.rows():
            writer.writerow([spreadsheet_cell(row.get(c, "")) for c in columns])
        text = buffer.getvalue()
        return atomic_write(self.directory / "summary.csv", lambda tmp: Path(tmp).write_text(text))


def make_row(point: Point, outcome: dict[str, Any]) -> dict[str, Any]:
    """The summary row of a finished point: index, plant, varied values, status, metrics."""
    summary = outcome.get("summary") or {}
    row: dict[str, Any] = {
        "index": point.index,
        "plant": point.plant,
        **dict(point.changes),
        "status": outcome["status"],
        "error": outcome["error"],
    }
    row |= {m: summary.get(m, float("nan")) for m in METRICS}
    return row


def _ends_torn(path: Path) -> bool:
    """Whether the file is non-empty and its last byte is not a newline."""
    with open_owned(path) as text:
        file = text.buffer
        file.seek(0, os.SEEK_END)
        if file.tell() == 0:
            return False
        file.seek(-1, os.SEEK_END)
        return file.read(1) != b"\n"


def _read_marker(marker: Path) -> dict[str, Any]:
    try:
        held = json.loads(read_whole(marker, MARKER_BYTES, "a sweep description", follow=False))
    except FileRefusedError as exc:
        raise SweepError(str(exc)) from None
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise SweepError(
            f"{marker} is not a sweep description ({type(exc).__name__}); delete it or choose "
            "another --out"
        ) from None
    if not isinstance(held, dict):
        raise SweepError(f"{marker} is not a sweep description; delete it or choose another --out")
    return held


def _remove_leftovers(directory: Path) -> None:
    """Temporary files of an interrupted writer (``atomic_write`` names them .NAME.*.tmp*)."""
    import shutil

    for folder in (directory, directory / "series"):
        if check_entry(folder, folder=True).is_dir():  # never through a link
            for path in folder.glob(".*.tmp*"):
                if path.is_dir():
                    shutil.rmtree(path, ignore_errors=True)
                else:
                    path.unlink(missing_ok=True)


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    return str(value)
