"""Parameter sweeps on Dask: a grid of scenario overrides, run against one or both plants.

Workers only compute; the client writes each point atomically as it finishes (its NetCDF
result and a JSON summary row), so a sweep on a remote cluster needs no shared file system,
and an interrupted sweep loses nothing finished. Rerunning the same sweep into the same
directory computes only the missing or failed points.

Directory layout: ``sweep.json`` (what is swept), ``points/NNNN-PLANT.json`` and ``.nc``,
``summary.csv`` and ``summary.nc`` (one row per point and plant), figures.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .results import Result, atomic_write
from .scenario import Scenario, ScenarioError, from_toml, parse_assignment
from .workers import SINGLE_THREAD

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
PLANT_CHOICES = ("massless", "massive", "both")


class SweepError(ValueError):
    """A sweep that cannot start: a bad --vary key or spec, or a foreign output directory."""


@dataclass(frozen=True)
class Axis:
    """One varied key and its values; ``log`` marks a logarithmic range (for figures)."""

    key: str
    values: tuple[Any, ...]
    log: bool = False


def parse_spec(key: str, spec: str) -> Axis:
    """KEY=SPEC values: a list ``2,3,5``, a range ``a:b:n`` (n values) or ``log:a:b:n``."""
    text = spec.strip()
    where = f"--vary {key}={spec}"
    if not text:
        raise SweepError(f"{where}: give values, e.g. 2,3,5 or 0.5:2:4 or log:0.125:2:9")
    if ":" in text and not text.startswith("["):
        parts = text.split(":")
        log = parts[0] == "log"
        numbers = parts[1:] if log else parts
        if len(numbers) != 3:
            raise SweepError(f"{where}: a range is start:stop:count or log:start:stop:count")
        try:
            start, stop = float(numbers[0]), float(numbers[1])
            count = int(numbers[2])
        except ValueError:
            raise SweepError(f"{where}: start and stop must be numbers, count an integer") from None
        if count < 1 or count > 10_000:
            raise SweepError(f"{where}: count must be between 1 and 10000, got {count}")
        if not (np.isfinite(start) and np.isfinite(stop)):
            raise SweepError(f"{where}: start and stop must be finite")
        if log and (start <= 0 or stop <= 0):
            raise SweepError(f"{where}: a log range needs start > 0 and stop > 0")
        values = np.geomspace(start, stop, count) if log else np.linspace(start, stop, count)
        return Axis(key, tuple(float(f"{v:.12g}") for v in values), log)  # 0.25, not 0.25000…6
    values = []
    for item in _split_list(text):
        values.append(parse_assignment(f"{key}={item}")[1])
    if len(set(map(repr, values))) != len(values):
        raise SweepError(f"{where}: values repeat")
    return Axis(key, tuple(values))


def _split_list(text: str) -> list[str]:
    """Split at commas outside brackets, so that 2,3 and [1, 2],[3, 4] both work."""
    items, depth, current = [], 0, ""
    for char in text:
        depth += char == "["
        depth -= char == "]"
        if char == "," and depth == 0:
            items.append(current)
            current = ""
        else:
            current += char
    items.append(current)
    if any(not i.strip() for i in items):
        raise SweepError(f"--vary ...={text}: empty value in the list")
    return [i.strip() for i in items]


def parse_vary(text: str) -> Axis:
    """Parse one ``--vary KEY=SPEC``."""
    key, sep, spec = text.partition("=")
    if not sep or not key.strip():
        raise SweepError(f"--vary {text}: expected KEY=SPEC, e.g. robot.scale=log:0.125:2:9")
    return parse_spec(key.strip(), spec)


@dataclass(frozen=True)
class Point:
    """One grid point run against one plant."""

    index: int
    changes: tuple[tuple[str, Any], ...]
    plant: str

    @property
    def name(self) -> str:
        return f"{self.index:04d}-{self.plant}"


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs: the base scenario, the axes of the grid, the plants."""

    scenario: Scenario
    axes: tuple[Axis, ...]
    plants: tuple[str, ...]

    def combinations(self) -> list[dict[str, Any]]:
        keys = [a.key for a in self.axes]
        return [
            dict(zip(keys, values, strict=True))
            for values in itertools.product(*(a.values for a in self.axes))
        ]

    def points(self) -> list[Point]:
        return [
            Point(i, tuple(c.items()), plant)
            for i, c in enumerate(self.combinations())
            for plant in self.plants
        ]

    def describe(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario.to_toml(),
            "axes": [{"key": a.key, "values": list(a.values), "log": a.log} for a in self.axes],
            "plants": list(self.plants),
        }

    @property
    def fingerprint(self) -> str:
        text = json.dumps(self.describe(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:12]

    def validate(self) -> None:
        """Every grid point must be a valid scenario; the first bad one is the error."""
        for combination in self.combinations():
            try:
                self.scenario.override(combination)
            except ScenarioError as exc:
                shown = ", ".join(f"{k}={v!r}" for k, v in combination.items())
                raise SweepError(f"grid point {shown}: {exc}") from None


def make_spec(
    scenario: Scenario,
    vary: dict[str, Sequence[Any]] | Sequence[Axis],
    plant: str | Sequence[str] = "both",
) -> SweepSpec:
    """A validated SweepSpec from {key: values} (or Axis objects) and a plant choice."""
    if isinstance(vary, dict):
        axes = tuple(Axis(k, tuple(v)) for k, v in vary.items())
    else:
        axes = tuple(vary)
    if not axes:
        raise SweepError("a sweep needs at least one --vary KEY=SPEC")
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise SweepError(f"--vary: each key once, got {', '.join(keys)}")
    for a in axes:
        if not a.values:
            raise SweepError(f"--vary {a.key}: no values")
    if isinstance(plant, str):
        if plant not in PLANT_CHOICES:
            raise SweepError(f"--plant = {plant!r}: choose massless, massive or both")
        plants = ("massless", "massive") if plant == "both" else (plant,)
    else:
        plants = tuple(plant)
    spec = SweepSpec(scenario, axes, plants)
    spec.validate()
    return spec


# -- the work (runs on Dask workers) --------------------------------------------------------
def run_point(scenario_toml: str, changes: dict[str, Any], plant: str) -> dict[str, Any]:
    """Simulate one point; never raises: failures come back as status 'failed' with the error."""
    from .simulate import SimulationError, simulate

    try:
        scenario = from_toml(scenario_toml).override(changes)
        result = simulate(scenario, plant)
        return {"status": "ok", "error": "", "result": result}
    except SimulationError as exc:
        return {"status": "failed", "error": str(exc), "result": exc.result}
    except Exception as exc:  # noqa: BLE001 - a sweep records every failure and goes on
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}", "result": None}


# -- files ----------------------------------------------------------------------------------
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
        lines = [",".join(columns)]
        for row in rows:
            lines.append(",".join(_csv(row.get(c, "")) for c in columns))
        text = "\n".join(lines) + "\n"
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


def _csv(value) -> str:
    text = repr(value) if isinstance(value, float) else str(value)
    if any(c in text for c in ',"\n'):
        text = '"' + text.replace('"', '""') + '"'
    return text


# -- orchestration ----------------------------------------------------------------------------
@dataclass
class SweepResult:
    """The rows of a sweep (one per grid point and plant) and where they are stored."""

    spec: SweepSpec
    rows: list[dict[str, Any]]
    directory: Path | None = None
    computed: int = 0
    failed: list[dict[str, Any]] = field(default_factory=list)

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

    def plot(
        self,
        out_dir: str | Path,
        metric: str = "max_tracking_error",
        formats: Sequence[str] = ("png", "svg"),
    ) -> list[Path]:
        from .sweep_plots import plot_sweep

        return plot_sweep(self, Path(out_dir), metric, formats)


Progress = Callable[[int, int, int], None]  # done, failed, total


def local_cluster(workers: int | None = None, dashboard: bool = False):
    """A Dask cluster on this machine, listening on loopback only, one thread per worker."""
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=workers or os.cpu_count() or 1,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address="127.0.0.1:8787" if dashboard else None,
        silence_logs=40,
        env=dict(SINGLE_THREAD),
    )


def sweep(
    scenario: Scenario,
    vary: dict[str, Sequence[Any]] | Sequence[Axis],
    plant: str | Sequence[str] = "both",
    client=None,
    out: str | Path | None = None,
    progress: Progress | None = None,
    workers: int | None = None,
) -> SweepResult:
    """Run the grid of ``vary`` (every combination) against ``plant`` on Dask.

    client: a ``distributed.Client`` (e.g. of a remote cluster); None starts a local cluster
    on loopback with one worker per core. out: a directory to store and resume the sweep.
    """
    return run_spec(make_spec(scenario, vary, plant), client, out, progress, workers)


def run_spec(
    spec: SweepSpec,
    client=None,
    out: str | Path | None = None,
    progress: Progress | None = None,
    workers: int | None = None,
) -> SweepResult:
    """Run a validated sweep (``make_spec``); the arguments as in ``sweep``."""
    store = SweepStore(Path(out), spec) if out is not None else None
    finished = store.finished() if store else set()
    todo = [p for p in spec.points() if p.name not in finished]
    rows: dict[str, dict[str, Any]] = {}
    failed: list[dict[str, Any]] = []
    total = len(spec.points())
    done = total - len(todo)
    if progress:
        progress(done, 0, total)
    if todo:
        if client is None:
            from distributed import Client

            with local_cluster(workers) as cluster, Client(cluster) as own:
                _run_all(own, spec, todo, store, rows, failed, progress, done, total)
        else:
            _run_all(client, spec, todo, store, rows, failed, progress, done, total)
    if store is not None:
        store.write_summary()
        all_rows = store.rows()
    else:
        all_rows = [rows[p.name] for p in spec.points() if p.name in rows]
    return SweepResult(spec, all_rows, store.directory if store else None, len(todo), failed)


def _run_all(client, spec, todo, store, rows, failed, progress, done, total) -> None:
    from distributed import as_completed

    toml = spec.scenario.to_toml()
    futures = {
        client.submit(
            run_point,
            toml,
            dict(p.changes),
            p.plant,
            pure=False,
            key=f"cdpr-{spec.fingerprint}-{p.name}",
        ): p
        for p in todo
    }
    for future in as_completed(futures):
        point = futures[future]
        try:
            outcome = future.result()
        except Exception as exc:  # noqa: BLE001 - a lost worker fails this point only
            outcome = {"status": "failed", "error": f"{type(exc).__name__}: {exc}", "result": None}
        row = store.write(point, outcome) if store else make_row(point, outcome)
        rows[point.name] = row
        if row["status"] != "ok":
            failed.append(row)
        done += 1
        if progress:
            progress(done, len(failed), total)
