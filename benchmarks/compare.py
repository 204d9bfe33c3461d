"""Speed of this cdpr against another version of it, measured in one run.

    python benchmarks/compare.py --baseline PATH     # PATH: the src/ folder of the other version

The two versions run in alternating subprocesses (interleaved, so that the slow phases of a
shared machine hit both alike); each subprocess times every case several times (best of a
few runs of the controller loop, set-up excluded, from the result's ``wall_time``). Printed:
per case the median wall time of each version and the median and range of the ratio
baseline / this (above 1: this version is faster). Uses only the public API, so any two
versions can be compared.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

CASES = [
    ("paper-case1", "massless", {}),
    ("paper-case1", "massive", {}),
    ("paper-case1", "massive", {"massive.modes": 16}),
    ("paper-case2", "massless", {}),
    ("paper-case2", "massive", {}),
    ("paper-case2", "massive", {"massive.integrator": "rk4"}),
]
PROBE = """
import json, sys, warnings
import cdpr
warnings.simplefilter("ignore")
cases, repeats = json.loads(sys.argv[1]), int(sys.argv[2])
out = []
for case, plant, changes in cases:
    s = cdpr.load(case).override(changes)
    cdpr.simulate(s, plant)  # compile or load the kernels
    out.append(min(cdpr.simulate(s, plant).metadata["wall_time"] for _ in range(repeats)))
print(json.dumps(out))
"""


def measure(source: Path, repeats: int) -> list[float]:
    env = os.environ | {"PYTHONPATH": str(source)}
    done = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(CASES), str(repeats)],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, type=Path, help="src/ of the other version")
    parser.add_argument("--rounds", type=int, default=8, help="alternating rounds [-]")
    parser.add_argument("--repeats", type=int, default=5, help="runs per case and round [-]")
    args = parser.parse_args()
    this = Path(__file__).resolve().parents[1] / "src"
    base, new = [], []
    for _ in range(args.rounds):
        base.append(measure(args.baseline.resolve(), args.repeats))
        new.append(measure(this, args.repeats))
    base, new = np.array(base), np.array(new)
    ratio = base / new
    print(f"{args.rounds} alternating rounds, best of {args.repeats} runs each")
    print("| case | plant | options | baseline [ms] | this [ms] | ratio (median) | range |")
    print("|---|---|---|---|---|---|---|")
    for k, (case, plant, changes) in enumerate(CASES):
        options = ", ".join(f"{key} = {v}" for key, v in changes.items()) or "defaults"
        print(
            f"| {case} | {plant} | {options} | {1e3 * np.median(base[:, k]):.2f} | "
            f"{1e3 * np.median(new[:, k]):.2f} | {np.median(ratio[:, k]):.2f} | "
            f"{ratio[:, k].min():.2f}–{ratio[:, k].max():.2f} |"
        )


if __name__ == "__main__":
    main()
