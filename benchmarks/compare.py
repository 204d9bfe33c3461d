"""Speed of this cdpr against another version of it, measured in one run.

    python benchmarks/compare.py --baseline PATH     # PATH: the src/ folder of the other version
    python benchmarks/compare.py --baseline PATH --only cogiro,ipanema3   # some cases alone
    python benchmarks/compare.py --baseline PATH --write docs/performance.md --label "..."

The two versions run in alternating subprocesses (interleaved, so that the slow phases of a
shared machine hit both alike); each subprocess times every case several times (best of a
few runs of the controller loop, set-up excluded, from the result's ``wall_time``). Printed:
per case the median wall time of each version and the median and range of the ratio
baseline / this (above 1: this version is faster). Uses only the public API, so any two
versions can be compared; a case a version cannot load (a robot it does not have) is left out.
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
    ("paper-case1", "massless", {"controller.kind": "compensated"}),
    ("paper-case1", "massive", {"controller.kind": "compensated"}),
    ("paper-case1", "massive", {"controller.kind": "model-based"}),
    ("paper-case2", "massive", {"controller.kind": "model-based"}),
    ("cogiro", "massless", {}),
    ("ipanema3", "massless", {}),
]
PROBE = """
import json, sys, warnings
import cdpr
warnings.simplefilter("ignore")
cases, repeats = json.loads(sys.argv[1]), int(sys.argv[2])
out = []
for case, plant, changes in cases:
    if case not in cdpr.builtin_names():  # a version without this built-in robot
        out.append(None)
        continue
    s = cdpr.load(case).override(changes)
    cdpr.simulate(s, plant)  # compile or load the kernels
    out.append(min(cdpr.simulate(s, plant).metadata["wall_time"] for _ in range(repeats)))
print(json.dumps(out))
"""


def measure(source: Path, repeats: int, cases: list) -> list[float]:
    env = os.environ | {"PYTHONPATH": str(source)}
    done = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(cases), str(repeats)],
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
    parser.add_argument("--write", help="put the table into this Markdown file (its own section)")
    parser.add_argument("--label", default="another version", help="what the baseline is")
    parser.add_argument("--only", help="the cases of these scenario names alone (a,b)")
    args = parser.parse_args()
    cases = [c for c in CASES if args.only is None or c[0] in args.only.split(",")]
    if not cases:
        parser.error(f"--only {args.only}: no case of {sorted({c[0] for c in CASES})}")
    this = Path(__file__).resolve().parents[1] / "src"
    base, new = [], []
    for _ in range(args.rounds):
        base.append(measure(args.baseline.resolve(), args.repeats, cases))
        new.append(measure(this, args.repeats, cases))
    base, new = np.array(base, dtype=float), np.array(new, dtype=float)  # None: NaN
    ratio = base / new
    lines = [
        SECTION,
        "",
        f"Measured by `python benchmarks/compare.py` against {args.label}: {args.rounds} "
        f"alternating rounds of a fresh process per version, each the best of {args.repeats} "
        "runs of the controller loop per case (set-up excluded). Ratio = the other version's "
        "wall time / this version's (above 1: this version is faster); median and range over "
        "the rounds.",
        "",
        "| case | plant | options | other [ms] | this [ms] | ratio (median) | range |",
        "|---|---|---|---|---|---|---|",
    ]
    for k, (case, plant, changes) in enumerate(cases):
        if np.isnan(ratio[:, k]).any():
            continue
        options = ", ".join(f"{key} = {v}" for key, v in changes.items()) or "defaults"
        lines.append(
            f"| {case} | {plant} | {options} | {1e3 * np.median(base[:, k]):.2f} | "
            f"{1e3 * np.median(new[:, k]):.2f} | {np.median(ratio[:, k]):.2f} | "
            f"{ratio[:, k].min():.2f}–{ratio[:, k].max():.2f} |"
        )
    absent = sorted({case for k, (case, _, _) in enumerate(cases) if np.isnan(ratio[:, k]).any()})
    if absent:
        lines += ["", f"Left out, not built into the other version: {', '.join(absent)}."]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.write:
        write_section(Path(args.write), SECTION, text)


SECTION = "## Against another version"


def write_section(path: Path, heading: str, text: str) -> None:
    """Replace the section under ``heading`` of a Markdown file with ``text`` (or append it)."""
    from cdpr.atomic import atomic_write

    old = path.read_text() if path.exists() else ""
    start = old.find(heading)
    if start < 0:
        new = old.rstrip() + "\n\n" + text
    else:
        end = old.find("\n## ", start + len(heading))
        new = old[:start] + text + (old[end + 1 :] if end >= 0 else "")
    atomic_write(path, lambda tmp: Path(tmp).write_text(new))


if __name__ == "__main__":
    main()
