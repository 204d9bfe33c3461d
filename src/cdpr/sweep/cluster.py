"""The in-process Dask cluster of ``cdpr sweep --dashboard``."""

from __future__ import annotations

from ..workers import resolved

DASHBOARD = "127.0.0.1:8787"
"""Where the in-process cluster's dashboard listens (Dask's usual port, on loopback)."""


def threaded_cluster(workers: int | None = None):
    """One in-process Dask worker with a thread per core (in-process transport, no worker
    port) and its dashboard on ``DASHBOARD``. Every listener is on loopback: the worker's
    own HTTP server (``/health``, ``/sitemap.json``) on a free port of 127.0.0.1."""
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=1,
        threads_per_worker=resolved(workers),
        processes=False,
        dashboard_address=DASHBOARD,
        worker_dashboard_address="127.0.0.1:0",
        silence_logs=40,
    )
