"""Warm start-up: what a command pays when numba's cache already holds every kernel (its
imports, its pre-flight check, its result files and figures), against another version.

    python benchmarks/warm.py --against OLD/src [--rounds 5] [--reproduce]

Each version's kernels are compiled first (``python -m cdpr.warmup``, each in a cache of its
own); then every round times each command once per version, the versions alternating, so
that the machine's drift falls on both. Prints the median [range] over the rounds and the
ratio after/before pair by pair.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def commands(out: Path, reproduce: bool) -> dict[str, list[str]]:
    cdpr = [sys.executable, "-m", "cdpr"]
    table = {
        "import cdpr.cli": [sys.executable, "-c", "import cdpr.cli"],
        "cdpr validate paper-case1": [*cdpr, "validate", "paper-case1"],
        "cdpr run (case 1, massless, check, figures)": [*cdpr, "run", "--out", str(out / "a")],
        "cdpr run --plant massive (check, figures)": [*cdpr, "run", "--plant", "massive"]
        + ["--out", str(out / "b")],
    }
    if reproduce:
        table["cdpr reproduce --fast"] = [*cdpr, "reproduce", "--fast", "--out", str(out / "r")]
    return table


def timed(command: list[str], env: dict[str, str]) -> float:
    """Wall time of one process [s]."""
    began = time.perf_counter()
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - began
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{done.stdout}\n{done.stderr}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", metavar="SRC", required=True, help="another version's src/")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--reproduce", action="store_true", help="time cdpr reproduce --fast too")
    args = parser.parse_args()
    versions = {"before": args.against, "after": str(Path(__file__).parents[1] / "src")}
    times: dict[str, dict[str, list[float]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        envs = {}
        for label, source in versions.items():
            envs[label] = dict(
                os.environ, PYTHONPATH=source, NUMBA_CACHE_DIR=str(Path(tmp) / f"cache-{label}")
            )
            timed([sys.executable, "-m", "cdpr.warmup"], envs[label])
        for r in range(args.rounds):
            for label in versions:
                out = Path(tmp) / f"out-{label}-{r}"
                for name, command in commands(out, args.reproduce).items():
                    seconds = timed(command, envs[label])
                    times.setdefault(name, {}).setdefault(label, []).append(seconds)
                    print(f"round {r + 1} {label:6s} {name}: {seconds:.2f} s", file=sys.stderr)
    print("| command (warm) | before [s] | after [s] | after/before |")
    print("|---|---|---|---|")
    for name, by in times.items():
        ratios = [a / b for a, b in zip(by["after"], by["before"], strict=True)]
        cells = [_spread(by["before"]), _spread(by["after"]), _spread(ratios)]
        print(f"| {name} | " + " | ".join(cells) + " |")


def _spread(values: list[float]) -> str:
    """Median [min–max]."""
    return f"{statistics.median(values):.3g} [{min(values):.3g}–{max(values):.3g}]"


if __name__ == "__main__":
    main()
