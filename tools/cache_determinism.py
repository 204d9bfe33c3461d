"""Results from freshly compiled kernels against results from the same kernels loaded from
numba's cache: both paper cases on both plants for 1 s, in two processes sharing a new cache
directory (the first compiles and fills it, the second loads it). Prints the largest relative
difference of poses and end tensions per run. ``python tools/cache_determinism.py``."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

RUNS = [
    (case, plant) for case in ("paper-case1", "paper-case2") for plant in ("massless", "massive")
]

CHILD = """
import sys, numpy as np, cdpr
RUNS = eval(sys.argv[2])
out = {}
for case, plant in RUNS:
    r = cdpr.simulate(cdpr.load(case).override({"simulation.duration": 1.0}), plant)
    out[f"{case} {plant}"] = np.concatenate([r.pose.ravel(), r.tensions_end.ravel()])
np.savez(sys.argv[1], **out)
"""


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        env = os.environ | {"NUMBA_CACHE_DIR": str(Path(tmp) / "cache")}
        files = [Path(tmp) / "fresh.npz", Path(tmp) / "cached.npz"]
        for path in files:
            command = [sys.executable, "-c", CHILD, str(path), repr(RUNS)]
            subprocess.run(command, env=env, check=True)
        fresh, cached = (np.load(path) for path in files)
        for key in fresh:
            a, b = fresh[key], cached[key]
            rel = np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b)))
            print(f"{key:24s} identical {np.array_equal(a, b)!s:5s}  largest difference {rel:.1e}")


if __name__ == "__main__":
    main()
