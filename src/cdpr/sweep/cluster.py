"""Running a sweep on Dask: the work of one point, the local cluster, the orchestration.

Workers only compute; the client writes each point atomically as it finishes (its NetCDF
result and a JSON summary row), so a sweep on a remote cluster needs no shared file system,
and an interrupted sweep loses nothing finished. Rerunning the same sweep into the same
directory computes only the missing or failed points.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..plants import DEFAULT_COMPARISON
from ..scenario import Scenario, from_toml
from ..workers import SINGLE_THREAD
from .grammar import Axis, SweepSpec, make_spec
from .store import SweepStore, make_row


def run_point(scenario_toml: str, changes: dict[str, Any], plant: str) -> dict[str, Any]:
    """Simulate one point; never raises: failures come back as status 'failed' with the error."""
    from ..simulate import SimulationError, simulate

    try:
        scenario = from_toml(scenario_toml).override(changes)
        result = simulate(scenario, plant)
        return {"status": "ok", "error": "", "result": result}
    except SimulationError as exc:
        return {"status": "failed", "error": str(exc), "result": exc.result}
    except Exception as exc:  # noqa: BLE001 - a sweep records every failure and goes on
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}", "result": None}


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
        from ..plots.sweep import plot_sweep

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
    plant: str | Sequence[str] = DEFAULT_COMPARISON,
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
