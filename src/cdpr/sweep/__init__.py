"""Parameter sweeps on Dask: a grid of scenario overrides run against one or more plants.

``grammar`` parses ``--vary`` and builds the grid, ``store`` keeps the sweep directory,
``cluster`` runs the points on Dask.
"""

from .cluster import SweepResult, local_cluster, run_spec, sweep
from .grammar import Axis, SweepError, SweepSpec, make_spec, parse_spec, parse_vary
from .store import METRICS, SweepStore

__all__ = [
    "METRICS",
    "Axis",
    "SweepError",
    "SweepResult",
    "SweepSpec",
    "SweepStore",
    "local_cluster",
    "make_spec",
    "parse_spec",
    "parse_vary",
    "run_spec",
    "sweep",
]
