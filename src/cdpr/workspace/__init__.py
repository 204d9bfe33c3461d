"""Workspace maps: where a robot can hold its EE, with massless and with sagging cables, how
much tension margin it has there and how low its natural frequencies are.

``workspace(scenario, step=0.25)`` evaluates a grid of EE poses (``grid``) in batches, on
worker processes of this machine (or a Dask cluster's, or in this process with
``workers=1``), and returns a
``WorkspaceResult`` holding one xarray dataset (dims theta, z, y).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from ..workers import resolved
from .feasibility import Margin, tension_margin
from .grid import STATICS_MODES, Grid, evaluate_poses, make_grid
from .result import WorkspaceResult

__all__ = [
    "Grid",
    "Margin",
    "WorkspaceResult",
    "load_workspace",
    "make_grid",
    "tension_margin",
    "workspace",
]

BATCH = 64
"""Poses per task on the cluster [-]."""
POOL_PAYS = 5.0
"""Estimated work [s] of a map below which its default local workers are this process alone:
two spawned workers each take 1-3 s to start (imports, kernels), so a pool of two gains only
on work well beyond twice that (measured: a 351-pose planar map with frequencies, 8.4 s of
work, ran in 5.0 s on two workers; a 12 810-pose spatial map, 4.3 s of work, took 5.1 s on
two and 4.3 s here; measured once, on 2 cores). An explicit ``workers`` is used as given."""
POSE_SECONDS = {True: 0.02, False: 0.01}
"""Work of a planar map's pose in this process, with and without its natural frequencies
[s] (measured 18-24 ms with, sag statics alone about half; a rough, machine-dependent
estimate: it decides only whether a pool pays)."""

Progress = Callable[[int, int], None]  # poses done, total


def workspace(
    scenario,
    step: float | None = None,
    orientation: float | Sequence[float] = 0.0,
    region=None,
    frequencies: bool = True,
    statics_modes: int = STATICS_MODES,
    client=None,
    workers: int | None = None,
    progress: Progress | None = None,
) -> WorkspaceResult:
    """Map the workspace of ``scenario``'s robot (its cables, limits and massive options).

    step [m]: grid spacing (default ``grid.default_step``); orientation [rad]: one EE
    orientation or several; region: ((y0, y1), (z0, z1)) [m] (default: the frame);
    frequencies: also the natural modes;
    client: a ``distributed.Client``; workers: local worker processes (1: this process).
    """
    from ..workers import check_workers

    check_workers(workers)
    grid = make_grid(scenario.make_robot(), step, orientation, region)  # checked first
    started = time.perf_counter()

    def local(batch):
        return evaluate_poses(scenario, batch, statics_modes, frequencies)

    values = evaluated(
        scenario, grid.poses(), local, client, workers, progress, statics_modes, frequencies,
        pose_seconds=POSE_SECONDS[bool(frequencies)],
    )  # fmt: skip
    return WorkspaceResult.assemble(
        scenario, grid, values, grid.step, statics_modes, time.perf_counter() - started
    )


def evaluated(
    scenario, poses, local, client, workers, progress,
    statics_modes=None, frequencies=None, remote=None, *, pose_seconds: float,
) -> dict:  # fmt: skip
    """What a map stores at each of ``poses``, concatenated over batches of ``BATCH``:
    ``local(batch)`` on each in this process (``workers`` 1, no ``client``), else
    ``remote(toml, batch, statics_modes, frequencies)`` on workers (``_on_workers``;
    default: the planar map's). Local workers are no more than the batches: a map of one
    batch runs in this process (a worker would add only its start-up, 1-3 s), and so does
    one whose estimated work, ``pose_seconds`` [s] a pose, is below ``POOL_PAYS`` where
    ``workers`` is left to its default (None)."""
    batches = [poses[k : k + BATCH] for k in range(0, len(poses), BATCH)]
    if client is None:
        if workers is None and len(poses) * pose_seconds < POOL_PAYS:
            workers = 1
        workers = min(resolved(workers), len(batches))
    if client is None and workers == 1:
        parts, done = [], 0
        for batch in batches:
            parts.append(local(batch))
            done += len(batch)
            if progress:
                progress(done, len(poses))
    else:
        parts = _on_workers(
            scenario, batches, statics_modes, frequencies, client, workers, progress, remote
        )
    return {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}


def _on_workers(
    scenario, batches, statics_modes, frequencies, client, workers, progress, evaluate=None
):
    """The batches on ``client``'s cluster, or on ``workers`` spawned worker processes of this
    machine (pipes only: no port, no HTTP server) when there is none (``evaluated`` counts
    them); the parts in batch order.
    ``evaluate(toml, poses, statics_modes, frequencies)``: what a worker runs on a batch
    (default: the planar map's)."""
    evaluate = _evaluate_toml if evaluate is None else evaluate
    from contextlib import ExitStack

    toml = scenario.to_toml()
    total, done, parts = sum(len(b) for b in batches), 0, {}
    with ExitStack() as stack:
        if client is None:
            from concurrent.futures import as_completed

            from ..workers import process_pool

            pool = stack.enter_context(process_pool(workers))
            submit = pool.submit
        else:
            from distributed import as_completed

            def submit(*arguments):
                return client.submit(*arguments, pure=False)

        futures = {
            submit(evaluate, toml, batch, statics_modes, frequencies): k
            for k, batch in enumerate(batches)
        }
        try:
            for future in as_completed(futures):
                k = futures[future]
                parts[k] = future.result()  # a worker's error is raised here, as it was
                done += len(batches[k])
                if progress:
                    progress(done, total)
        except BaseException:  # an error, Ctrl-C or SIGTERM: the batches not started are
            if client is None:  # dropped here (shutdown's cancel_futures can be undone by
                for future in futures:  # the second shutdown of the pool's exit), the
                    future.cancel()  # running ones finish
            else:
                client.cancel(list(futures))
            raise
    return [parts[k] for k in range(len(batches))]


def _evaluate_toml(toml: str, poses: np.ndarray, statics_modes: int, frequencies: bool):
    from ..scenario import from_toml

    return evaluate_poses(from_toml(toml), poses, statics_modes, frequencies)


def load_workspace(path: str | Path) -> WorkspaceResult:
    """A workspace map written by ``WorkspaceResult.to_netcdf``."""
    return WorkspaceResult.load(path)
