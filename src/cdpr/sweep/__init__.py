"""Parameter sweeps: a grid of scenario overrides run against one or more plants.

``grammar`` parses ``--vary`` and builds the grid, ``execute`` runs the points (threads here,
or a Dask cluster), ``store`` keeps the sweep directory and ``summary`` its gridded dataset,
``result`` holds a finished sweep, ``estimate`` answers ``--dry-run``.
"""

from .cluster import threaded_cluster
from .execute import run_spec, sweep
from .grammar import Axis, SweepError, SweepSpec, make_spec, parse_spec, parse_vary
from .result import SweepResult
from .store import SweepStore
from .summary import METRICS, open_sweep

__all__ = [
    "METRICS",
    "Axis",
    "SweepError",
    "SweepResult",
    "SweepSpec",
    "SweepStore",
    "make_spec",
    "open_sweep",
    "parse_spec",
    "parse_vary",
    "run_spec",
    "sweep",
    "threaded_cluster",
]
