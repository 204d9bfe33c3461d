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
import sys
import tempfile
from pathlib import Path

from compile import environment, spread, timed  # its process timing, caches, median [range]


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", metavar="SRC", required=True, help="another version's src/")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--reproduce", action="store_true", help="time cdpr reproduce --fast too")
    args = parser.parse_args()
    versions = {"before": args.against, "after": str(Path(__file__).parents[1] / "src")}
    times: dict[str, dict[str, list[float]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        envs = {v: environment(s, Path(tmp) / f"cache-{v}") for v, s in versions.items()}
        for env in envs.values():
            timed([sys.executable, "-m", "cdpr.warmup"], env)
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
        cells = [spread(by["before"]), spread(by["after"]), spread(ratios)]
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
