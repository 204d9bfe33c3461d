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


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes that each use one thread."""
    for key, value in SINGLE_THREAD.items():  # inherited by the spawned children
        os.environ.setdefault(key, value)
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
