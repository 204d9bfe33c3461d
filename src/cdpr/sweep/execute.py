"""Running a sweep's points: locally on threads, or on a Dask cluster in batches.

Locally the points run on a pool of threads in this process: the compiled loop releases the
GIL, so the threads simulate in parallel, with no worker processes to start and warm, no
network port and no ``if __name__ == "__main__"`` guard in a user's script
(``docs/performance.md`` measures it against worker processes). On a Dask cluster
(``client``) the points travel in batches, one task each, and come back as summary rows
(and full results only when the series are kept). Either way only this process writes the
sweep directory, as each point finishes.
"""

from __future__ import annotations

import itertools
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from contextlib import nullcontext
from pathlib import Path
from typing import Any

from ..plants import DEFAULT_COMPARISON
from ..scenario import Scenario, from_toml
from ..workers import resolved
from .grammar import Axis, Point, SweepSpec, make_spec
from .result import SweepResult
from .store import SweepStore, make_row
from .summary import METRICS

Progress = Callable[[int, int, int], None]  # done, failed, total
BATCH_TASKS_PER_WORKER = 8
"""On a Dask cluster, the points are cut into about this many tasks per worker thread (few
round trips to the scheduler, yet a balanced end) [-]."""
MAX_BATCH = 64
"""Most points in one Dask task [-]."""
IN_FLIGHT_PER_THREAD = 2
"""Dask tasks submitted ahead per worker thread: one running, one waiting [-]."""


def run_point(
    scenario: Scenario,
    changes: dict[str, Any],
    plant: str,
    keep: bool,
    validated: Scenario | None = None,
) -> dict:
    """Simulate one point (``validated``: the scenario with the changes, if already made);
    never raises: failures come back as status 'failed' with the error. The outcome holds the
    summary metrics, and the full result only when ``keep``."""
    from ..simulate import SimulationError, simulate

    result = None
    try:
        resolved = scenario.override(changes) if validated is None else validated
        result = simulate(resolved, plant)
        status, error = "ok", ""
    except SimulationError as exc:
        result, status, error = exc.result, "failed", str(exc)
    except Exception as exc:  # noqa: BLE001 - a sweep records every failure and goes on
        status, error = "failed", f"{type(exc).__name__}: {exc}"
    summary = {}
    if result is not None:
        summary = result.summary() | {"wall_time": result.metadata.get("wall_time")}
        summary = {m: summary.get(m) for m in METRICS}
    return {
        "status": status,
        "error": error,
        "summary": summary,
        "result": result if keep else None,
    }


def run_batch(scenario_toml: str, batch: list[tuple[dict, str]], keep: bool) -> list[dict]:
    """The outcomes of a batch of (changes, plant) on one worker (a Dask task)."""
    scenario = from_toml(scenario_toml)
    return [run_point(scenario, changes, plant, keep) for changes, plant in batch]


def sweep(
    scenario: Scenario,
    vary: dict[str, Sequence[Any]] | Sequence[Axis],
    plant: str | Sequence[str] = DEFAULT_COMPARISON,
    client=None,
    out: str | Path | None = None,
    progress: Progress | None = None,
    workers: int | None = None,
    keep_series: bool = False,
) -> SweepResult:
    """Run the grid of ``vary`` (every combination) against ``plant``.

    client: a ``distributed.Client`` (e.g. of a remote cluster); None runs on this machine's
    cores, one thread each (``workers`` threads). out: a directory to store and resume the
    sweep. keep_series: also store (and return) every point's full time series.
    """
    spec = make_spec(scenario, vary, plant)
    return run_spec(spec, client, out, progress, workers, keep_series)


def run_spec(
    spec: SweepSpec,
    client=None,
    out: str | Path | None = None,
    progress: Progress | None = None,
    workers: int | None = None,
    keep_series: bool = False,
) -> SweepResult:
    """Run a validated sweep (``make_spec``); the arguments as in ``sweep``."""
    store = SweepStore(Path(out), spec, keep_series) if out is not None else None
    try:
        with store if store is not None else nullcontext():
            return _run(spec, store, client, progress, workers, keep_series)
    finally:
        spec.forget_run()  # the result keeps the spec: not the 10 kB per point


def _run(spec, store, client, progress, workers, keep) -> SweepResult:
    finished = store.finished() if store else set()
    points = spec.points()
    todo = [p for p in points if p.name not in finished]
    rows: dict[str, dict[str, Any]] = {}
    series: dict[str, Any] = {}
    failed: list[dict[str, Any]] = []
    done = len(points) - len(todo)
    if progress:
        progress(done, 0, len(points))
    started = store.write_grid if store else _nothing  # while the first points compute
    if client is not None:
        outcomes = _on_dask(client, spec, todo, keep, started)
    else:
        outcomes = _on_threads(spec, todo, workers, keep, started)
    with warnings.catch_warnings():  # a point's set-up warnings are in its row, not printed
        warnings.simplefilter("ignore", RuntimeWarning)
        for point, outcome in outcomes:
            row = store.write(point, outcome) if store else make_row(point, outcome)
            rows[point.name] = row
            if keep and outcome["result"] is not None:
                series[point.name] = outcome["result"]
            if row["status"] != "ok":
                failed.append(row)
            done += 1
            if progress:
                progress(done, len(failed), len(points))
    if store is not None:
        store.flush()
        all_rows = store.rows()
    else:
        all_rows = [rows[p.name] for p in points if p.name in rows]
    directory = store.directory if store else None
    return SweepResult(spec, all_rows, directory, len(todo), failed, series)


def _nothing() -> None:
    pass


def _on_threads(spec, todo, workers, keep, started) -> Iterator[tuple[Point, dict]]:
    """Each point a task on a pool of threads, yielded as they finish (``started()`` is
    called once the first are submitted); on an interrupt the points not started are
    cancelled and the running ones are awaited (no thread is killed)."""
    count = resolved(workers)
    pool = ThreadPoolExecutor(max_workers=count, thread_name_prefix="cdpr-sweep")
    pending = set()
    try:
        ahead = iter(todo)
        for point in ahead:  # keep the pool busy without submitting 10 000 futures at once
            pending.add(_submit(pool, spec, point, keep))
            if len(pending) >= 4 * count:
                break
        started()
        while pending:
            ready, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in ready:
                yield future.point, future.result()
                following = next(ahead, None)
                if following is not None:
                    pending.add(_submit(pool, spec, following, keep))
    finally:
        for future in pending:
            future.cancel()
        pool.shutdown(wait=True)


def _submit(pool, spec, point, keep):
    future = pool.submit(
        run_point, spec.scenario, dict(point.changes), point.plant, keep, spec.validated(point)
    )
    future.point = point
    return future


def _on_dask(client, spec, todo, keep, started) -> Iterator[tuple[Point, dict]]:
    """Batches of points as Dask tasks, yielded point by point as the batches finish. At most
    ``IN_FLIGHT_PER_THREAD`` batches per worker thread are at the scheduler at any time (the
    next is submitted as one finishes), so that its memory does not grow with the grid."""
    from distributed import as_completed

    threads = max(1, sum(client.nthreads().values()))
    size = max(1, min(MAX_BATCH, len(todo) // (BATCH_TASKS_PER_WORKER * threads) or 1))
    toml = spec.scenario.to_toml()
    began = time.time_ns()
    batches = enumerate(todo[k : k + size] for k in range(0, len(todo), size))
    futures: dict[Any, list[Point]] = {}

    def submit(k: int, batch: list[Point]):
        future = client.submit(
            run_batch,
            toml,
            [(dict(p.changes), p.plant) for p in batch],
            keep,
            pure=False,
            key=f"cdpr-{spec.fingerprint}-{began}-{k}",
        )
        futures[future] = batch
        return future

    finished = as_completed(
        [submit(k, batch) for k, batch in itertools.islice(batches, IN_FLIGHT_PER_THREAD * threads)]
    )
    started()
    try:
        for future in finished:
            batch = futures.pop(future)
            following = next(batches, None)
            if following is not None:
                finished.add(submit(*following))
            try:
                outcomes = future.result()
            except Exception as exc:  # noqa: BLE001 - a lost worker fails its batch only
                error = f"{type(exc).__name__}: {exc}"
                outcomes = [{"status": "failed", "error": error, "summary": {}, "result": None}]
                outcomes *= len(batch)
            yield from zip(batch, outcomes, strict=True)
    finally:
        for future in futures:
            future.cancel()
