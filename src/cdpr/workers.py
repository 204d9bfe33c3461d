"""Worker processes for batches of runs (reproduction, sweeps, benchmarks).

cdpr uses BLAS only on tiny matrices, where its threads cost more than they give; with
several worker processes on few cores they also oversubscribe the machine. Workers are
therefore spawned (not forked) with one BLAS/OpenMP thread each.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

SINGLE_THREAD = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
}


WORKERS_PER_CORE = 4
"""Most workers (processes or threads) per core of this machine [-]: cdpr's work is compute
bound, so more only cost memory (each worker process loads numpy, scipy and the kernels)."""


def resolved(workers: int | None) -> int:
    """The workers to use: ``workers``, or one per core where it is None (the default) [-]."""
    return workers or os.cpu_count() or 1


def max_workers() -> int:
    """The most workers a pool may have on this machine: ``WORKERS_PER_CORE`` per core."""
    return WORKERS_PER_CORE * (os.cpu_count() or 1)


def check_workers(workers, label: str = "workers") -> int | None:
    """``workers`` (None: the default) if it is a whole number from 1 to ``max_workers()``,
    else a ``FieldProblem`` naming ``label`` and what is allowed."""
    from .sections import FieldProblem

    if workers is None:
        return None
    most = max_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= most:
        raise FieldProblem(
            label,
            workers,
            f"give a whole number from 1 to {most} ({WORKERS_PER_CORE} × this machine's "
            f"{os.cpu_count() or 1} cores)",
        )
    return workers


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes that each use one thread."""
    check_workers(workers)
    for key, value in SINGLE_THREAD.items():  # inherited by the spawned children
        os.environ.setdefault(key, value)
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
