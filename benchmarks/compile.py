"""Cold and warm start-up: what numba's compilation costs a first run, and what a later one pays.

    python benchmarks/compile.py                      # this source, 3 rounds
    python benchmarks/compile.py --against OLD/src    # and another version's source, interleaved
    python benchmarks/compile.py --kernels-only       # the per-kernel table alone

Each command runs as a fresh process. Cold: with an empty numba cache (a new
``NUMBA_CACHE_DIR``); warm: the same command again on the cache the cold run filled. The
versions alternate within each round (A B A B ...), so that the machine's slow minutes hit
both alike; figures are the median and range over the rounds, and the ratios are taken pair
by pair within a round. The per-kernel table is the compilation time of each kernel alone
(numba's compile events, the time of the kernels it calls taken out), from the warm-up run in
one process.

Commands: every built-in kernel (``python -m cdpr.warmup``), ``cdpr run`` (case 1, massless,
with the pre-flight check and figures), ``cdpr run --plant massive`` (with the check),
``cdpr reproduce`` (``--reproduce``: minutes), and the first simulated tick of a script
(``import cdpr; cdpr.simulate(...)``, from the process's start).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

FIRST_TICK = (
    "import time; t0 = time.perf_counter(); import cdpr; "
    "s = cdpr.load('paper-case1').override({'simulation.duration': 0.002}); "
    "first = []; cdpr.simulate(s, 'massless', progress=lambda d, n: "
    "first.append(time.perf_counter())); print(first[0] - t0)"
)

KERNELS = """
import json, sys, time
from numba.core import event

records = []


def name(ev):
    f = ev.data["dispatcher"].py_func
    return f"{f.__module__}.{f.__name__}"


class Listener(event.Listener):
    def on_start(self, ev):
        records.append((True, name(ev), time.perf_counter()))

    def on_end(self, ev):
        records.append((False, name(ev), time.perf_counter()))


event.register("numba:compile", Listener())
from cdpr.warmup import warm_up
try:
    warm_up(parallel=False)
except TypeError:  # a version whose warm-up runs in one process anyway
    warm_up()
stack, alone = [], {}
for start, kernel, t in records:
    if start:
        stack.append([kernel, t, 0.0])
        continue
    kernel, began, inner = stack.pop()
    alone[kernel] = alone.get(kernel, 0.0) + (t - began) - inner
    if stack:
        stack[-1][2] += t - began
json.dump(alone, sys.stdout)
"""


def commands(out: Path, reproduce: bool) -> dict[str, list[str]]:
    python = sys.executable
    cdpr = [python, "-m", "cdpr"]
    table = {
        "every built-in kernel (python -m cdpr.warmup)": [python, "-m", "cdpr.warmup"],
        "cdpr run (case 1, massless, check, figures)": [*cdpr, "run", "--out", str(out / "a")],
        "cdpr run --plant massive (check, figures)": [
            *cdpr,
            "run",
            "--plant",
            "massive",
            "--out",
            str(out / "b"),
        ],
        "first tick of cdpr.simulate (from the process start)": [python, "-c", FIRST_TICK],
    }
    if reproduce:
        table["cdpr reproduce"] = [*cdpr, "reproduce", "--out", str(out / "r")]
    return table


def timed(command: list[str], env: dict[str, str]) -> float:
    """Wall time of one process [s] (for the first tick: what it prints)."""
    began = time.perf_counter()
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - began
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{done.stdout}\n{done.stderr}")
    background_compiles_ended()
    return float(done.stdout) if command[-1] == FIRST_TICK else wall


def background_compiles_ended(limit: float = 300.0) -> None:
    """Wait (at most ``limit`` [s]) until no helper of ``cdpr run`` compiles for later runs
    (``python -m cdpr.warmup ... --later``, which outlives its command): the next command,
    the warm one, is then measured alone and finds what the helper compiled."""
    end = time.monotonic() + limit
    while time.monotonic() < end:
        helpers = []
        for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
            try:
                words = cmdline.read_bytes().split(b"\0")
            except OSError:
                continue
            if b"cdpr.warmup" in words and b"--later" in words:
                helpers.append(cmdline)
        if not helpers:
            return
        time.sleep(0.5)


def environment(source: str | None, cache: Path) -> dict[str, str]:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    if source is not None:
        env["PYTHONPATH"] = source
    return env


def start_up(versions: dict[str, str | None], rounds: int, reproduce: bool) -> dict:
    """{command: {version: {"cold": [s], "warm": [s]}}} over the rounds, versions alternating."""
    times: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(rounds):
            for label, source in versions.items():
                out = Path(tmp) / f"out-{label}-{r}"
                for k, (name, command) in enumerate(commands(out, reproduce).items()):
                    # an empty cache of its own for each command: cold, then warm on it
                    env = environment(source, Path(tmp) / f"cache-{label}-{r}-{k}")
                    row = times.setdefault(name, {}).setdefault(label, {"cold": [], "warm": []})
                    row["cold"].append(timed(command, env))
                    row["warm"].append(timed(command, env))
                    print(
                        f"round {r + 1} {label:7s} {name}: cold {row['cold'][-1]:.1f} s, "
                        f"warm {row['warm'][-1]:.2f} s",
                        file=sys.stderr,
                        flush=True,
                    )
    return times


def kernels(source: str | None) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        env = environment(source, Path(tmp) / "cache")
        done = subprocess.run(
            [sys.executable, "-c", KERNELS], env=env, capture_output=True, text=True, check=True
        )
    return json.loads(done.stdout)


def spread(values) -> str:
    v = np.asarray(values, float)
    return f"{np.median(v):.3g} [{v.min():.3g}–{v.max():.3g}]"


def report(times: dict, tables: dict[str, dict[str, float]]) -> str:
    labels = list(next(iter(times.values()))) if times else list(tables)
    lines = []
    if times:
        header = ["command"]
        for label in labels:
            header += [f"{label} cold [s]", f"{label} warm [s]"]
        if len(labels) == 2:
            header += [f"cold {labels[1]}/{labels[0]}", f"warm {labels[1]}/{labels[0]}"]
        lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for name, row in times.items():
            cells = [name]
            for label in labels:
                cells += [spread(row[label]["cold"]), spread(row[label]["warm"])]
            if len(labels) == 2:
                a, b = row[labels[0]], row[labels[1]]
                for phase in ("cold", "warm"):
                    cells.append(spread(np.array(b[phase]) / np.array(a[phase])))
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    names = sorted(
        {k for t in tables.values() for k in t},
        key=lambda k: -max(t.get(k, 0.0) for t in tables.values()),
    )
    lines += ["| kernel | " + " | ".join(f"{label} [s]" for label in tables) + " |"]
    lines.append("|" + "---|" * (len(tables) + 1))
    for k in names:
        if max(t.get(k, 0.0) for t in tables.values()) < 0.3:
            continue
        cells = [f"{t[k]:.1f}" if k in t else "—" for t in tables.values()]
        lines.append(f"| `{k.removeprefix('cdpr.kernels.')}` | " + " | ".join(cells) + " |")
    totals = [f"**{sum(t.values()):.1f}**" for t in tables.values()]
    lines.append("| all kernels, compiling one at a time | " + " | ".join(totals) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--against", metavar="SRC", help="another version's src/ folder")
    parser.add_argument("--reproduce", action="store_true", help="time cdpr reproduce too")
    parser.add_argument("--kernels-only", action="store_true")
    parser.add_argument("--write", help="put the tables into this Markdown file (its section)")
    parser.add_argument("--label", default="another version", help="what --against is")
    args = parser.parse_args()
    versions: dict[str, str | None] = {}
    if args.against:
        versions["before"] = str(Path(args.against).resolve())
    versions["this" if not args.against else "after"] = None
    tables = {label: kernels(source) for label, source in versions.items()}
    times = {} if args.kernels_only else start_up(versions, args.rounds, args.reproduce)
    text = report(times, tables)
    print(text)
    if args.write:
        from compare import write_section

        rounds = f"{args.rounds} rounds" if times else "the per-kernel table only"
        intro = (
            f"Measured by `python benchmarks/compile.py` ({rounds}"
            + (f", against {args.label}" if args.against else "")
            + "): each command a fresh process, cold with an empty numba cache and warm "
            "on the cache it filled; median [range] over the rounds, the versions "
            "alternating within each round, ratios pair by pair. The kernel table: each "
            "kernel's own compilation (the kernels it calls taken out), from a warm-up in one "
            "process."
        )
        write_section(Path(args.write), SECTION, f"{SECTION}\n\n{intro}\n\n{text}\n")


SECTION = "## Cold and warm start"


if __name__ == "__main__":
    main()
