"""A sweep's gridded summary: one dimension per swept key and ``plant``, metrics as variables.

The sweep keeps the grid in memory (a few bytes per cell beside the journal's rows) and
writes it to ``summary.zarr``: the store is created at the start with every array (cells not
computed read as their fill value: NaN, status pending, no error), and later writes replace
whole chunks, only those that received points since the last write. Nothing is read back,
and each write is one pass of zarr's asynchronous API over every array, which takes about
half the time of xarray's writer going array by array (``docs/performance.md``). What it
writes is what xarray writes for ``dataset()`` (tests/test_sweep.py compares the two), so
``xarray.open_zarr`` (``open_sweep``) opens it lazily, also mid-sweep.
"""

from __future__ import annotations

import asyncio
import json
import os
import shutil
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import writing
from .grammar import SweepSpec

UNITS = {
    "max_tracking_error": ("m", "largest distance of the EE from its reference"),
    "rms_tracking_error": ("m", "RMS distance of the EE from its reference"),
    "max_orientation_error": ("rad", "largest |θ − θ*|"),
    "tension_commanded_min": ("N", "smallest commanded tension"),
    "tension_commanded_max": ("N", "largest commanded tension"),
    "tension_end_min": ("N", "smallest tension at the EE end"),
    "tension_end_max": ("N", "largest tension at the EE end"),
    "tension_along_min": ("N", "smallest tension along any cable"),
    "infeasible_ticks": ("1", "ticks without feasible tensions"),
    "slack_events": ("1", "slack events"),
    "wall_time": ("s", "wall time of the run's loop"),
}
METRICS = tuple(UNITS)
"""The summary's metrics, in the order of its variables and of the CSV's columns."""
PENDING, OK, FAILED = 0, 1, 2
"""Values of the summary's ``status`` variable."""
STATUS_ATTRS = {
    "long_name": "state of the point",
    "flag_values": [PENDING, OK, FAILED],
    "flag_meanings": "pending ok failed",
}
CHUNK_POINTS = 8192
"""Grid cells per chunk of the gridded summary (along the trailing dimensions) [-]."""


class GriddedSummary:
    """The grid of ``spec`` filled with ``rows`` (and later ones, ``add``), and its store."""

    def __init__(self, spec: SweepSpec, rows: list[dict[str, Any]]) -> None:
        self.spec = spec
        self.dims = (*(a.key for a in spec.axes), "plant")
        self.shape = (*(len(a.values) for a in spec.axes), len(spec.plants))
        self.chunks = _chunks(self.shape)
        self.data = {name: np.full(self.shape, np.nan) for name in METRICS}
        self.data["status"] = np.full(self.shape, PENDING, dtype=np.int8)
        self.data["error"] = np.full(self.shape, "", dtype=object)
        self._dirty: set[tuple[int, ...]] = set()
        self.add(rows)

    def add(self, rows: list[dict[str, Any]]) -> None:
        """Put finished rows into their cells (written at the next ``write``)."""
        if not rows:
            return
        where = _cells(self.spec, rows)
        for name, values in _columns(rows).items():
            self.data[name][where] = values
        corners = np.stack(where, axis=1) // np.array(self.chunks)
        self._dirty.update(map(tuple, corners.tolist()))

    def attrs(self) -> dict[str, str]:
        return {
            "sweep": json.dumps(self.spec.describe(), default=str),
            "fingerprint": self.spec.fingerprint,
        }

    def variable_attrs(self, name: str) -> dict[str, Any]:
        if name in UNITS:
            units, long_name = UNITS[name]
            return {"units": units, "long_name": long_name}
        return dict(STATUS_ATTRS) if name == "status" else {"long_name": "why the point failed"}

    def coordinate_attrs(self, key: str) -> dict[str, str]:
        return {} if key == "plant" else {"long_name": key}

    def coordinates(self) -> dict[str, np.ndarray]:
        coords = {a.key: _coordinate(a.values) for a in self.spec.axes}
        return coords | {"plant": np.array(self.spec.plants, dtype=object)}

    def dataset(self):
        """The grid as an xarray Dataset (NaN where not computed, ``status`` 0 pending,
        1 ok, 2 failed, ``error``)."""
        import xarray as xr

        variables = {
            name: (self.dims, values.copy(), self.variable_attrs(name))
            for name, values in self.data.items()
        }
        status = variables["status"][2]
        status["flag_values"] = np.array(status["flag_values"], np.int8)  # the variable's dtype
        coords = {k: (k, v, self.coordinate_attrs(k)) for k, v in self.coordinates().items()}
        return xr.Dataset(variables, coords=coords, attrs=self.attrs())

    def create(self, path: Path) -> None:
        """Write a new store at ``path`` holding the grid (atomically renamed into place)."""
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        shutil.rmtree(tmp, ignore_errors=True)
        try:
            with writing(path):
                _run(self._create(tmp))
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        _replace_directory(tmp, path)

    def write(self, path: Path) -> None:
        """Write the chunks that received rows since the last write into the store."""
        if self._dirty:
            with writing(path):
                _run(self._write(path))
            self._dirty = set()  # kept if a write failed: the next one tries them again

    async def _create(self, path: Path) -> None:
        import zarr.api.asynchronous as za

        group = await za.open_group(store=str(path), mode="w", zarr_format=3)
        await group.update_attributes(self.attrs())
        coords = self.coordinates()
        made = [
            self._array(group, key, v, (key,), v.shape, self.coordinate_attrs(key))
            for key, v in coords.items()
        ]
        made += [
            self._array(group, name, v, self.dims, self.chunks, self.variable_attrs(name))
            for name, v in self.data.items()
        ]
        arrays = dict(zip([*coords, *self.data], await asyncio.gather(*made), strict=True))
        filled = [arrays[key].setitem(..., v) for key, v in coords.items()]
        await asyncio.gather(*filled, *self._chunk_writes(arrays))
        self._dirty = set()

    async def _array(self, group, name, values, dims, chunks, attrs):
        if values.dtype == object:
            dtype, fill = "str", ""
        else:
            dtype, fill = values.dtype, np.nan if values.dtype.kind == "f" else values.dtype.type(0)
        return await group.create_array(
            name,
            shape=values.shape,
            chunks=chunks,
            dtype=dtype,
            fill_value=fill,
            dimension_names=dims,
            attributes=attrs,
        )

    async def _write(self, path: Path) -> None:
        import zarr.api.asynchronous as za

        group = await za.open_group(store=str(path), mode="r+")
        arrays = await asyncio.gather(*(group.getitem(name) for name in self.data))
        await asyncio.gather(*self._chunk_writes(dict(zip(self.data, arrays, strict=True))))

    def _chunk_writes(self, arrays) -> list:
        """Coroutines writing each dirty chunk of every variable (zarr ≥ 3.1.3 replaces each
        chunk file atomically: a reader sees a chunk before or after a write)."""
        writes = []
        for corner in sorted(self._dirty):
            cells = tuple(
                slice(c * size, (c + 1) * size) for c, size in zip(corner, self.chunks, strict=True)
            )
            writes += [arrays[name].setitem(cells, self.data[name][cells]) for name in self.data]
        return writes


def grid_dataset(spec: SweepSpec, rows: list[dict[str, Any]]):
    """The sweep as an xarray Dataset (``GriddedSummary.dataset``)."""
    return GriddedSummary(spec, rows).dataset()


def open_sweep(directory: str | Path):
    """The gridded summary of a sweep directory, opened lazily (xarray on Zarr)."""
    import xarray as xr

    path = Path(directory) / "summary.zarr"
    if not path.is_dir():
        raise FileNotFoundError(f"{directory}: no summary.zarr (not a sweep directory)")
    return xr.open_zarr(path, consolidated=False, chunks=None)  # lazy, without dask


def _run(coroutine) -> None:
    """Run a coroutine of zarr's asynchronous API to its end, also when this thread already
    runs an event loop (a notebook): then on a thread of its own."""
    try:
        asyncio.get_running_loop()
    except RuntimeError:
        asyncio.run(coroutine)
        return
    with ThreadPoolExecutor(1) as pool:
        pool.submit(asyncio.run, coroutine).result()


def _cells(spec: SweepSpec, rows) -> tuple[np.ndarray, ...]:
    """The rows' cells in the grid: one index array per swept key, then the plant's."""
    axes = tuple(len(a.values) for a in spec.axes)
    index = np.unravel_index(np.array([int(r["index"]) for r in rows]), axes)
    return (*index, np.array([spec.plants.index(r["plant"]) for r in rows]))


def _columns(rows) -> dict[str, np.ndarray]:
    columns = {
        name: np.array([_number(r.get(name)) for r in rows], dtype=float) for name in METRICS
    }
    columns["status"] = np.array([OK if r["status"] == "ok" else FAILED for r in rows], np.int8)
    columns["error"] = np.array([str(r.get("error", "")) for r in rows], dtype=object)
    return columns


def _number(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _coordinate(values) -> np.ndarray:
    if all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return np.array(values)
    return np.array([v if isinstance(v, str) else json.dumps(v) for v in values], dtype=object)


def _chunks(shape: tuple[int, ...]) -> tuple[int, ...]:
    """Chunks of about CHUNK_POINTS cells: whole trailing dimensions, then part of one."""
    chunks, size = [1] * len(shape), 1
    for axis in range(len(shape) - 1, -1, -1):
        if size * shape[axis] <= CHUNK_POINTS:
            chunks[axis] = shape[axis]
            size *= shape[axis]
        else:
            chunks[axis] = max(1, CHUNK_POINTS // size)
            break
    return tuple(chunks)


def _replace_directory(new: Path, target: Path) -> None:
    """Move directory ``new`` to ``target``, replacing it (old one renamed away first)."""
    if target.exists():
        old = target.with_name(f".{target.name}.{os.getpid()}.tmp.old")
        os.replace(target, old)
        os.replace(new, target)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(new, target)
