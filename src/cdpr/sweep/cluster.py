"""Dask clusters on this machine: processes for the workspace maps, threads for a sweep that
shows its dashboard."""

from __future__ import annotations

import os

from ..workers import SINGLE_THREAD


def local_cluster(workers: int | None = None, dashboard: bool = False):
    """Worker processes on this machine, listening on loopback only, one thread each."""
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


def threaded_cluster(workers: int | None = None):
    """One in-process Dask worker with a thread per core (in-process transport, no worker
    port) and its dashboard on 127.0.0.1:8787: what ``cdpr sweep --dashboard`` runs on."""
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=1,
        threads_per_worker=workers or os.cpu_count() or 1,
        processes=False,
        dashboard_address="127.0.0.1:8787",
        silence_logs=40,
    )
