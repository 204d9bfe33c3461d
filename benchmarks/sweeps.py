"""Sweep throughput against a plain loop, measured in one run.

    python benchmarks/sweeps.py                  # 64 and 1024 massive points, a few minutes
    python benchmarks/sweeps.py --quick          # 64 points only
    python benchmarks/sweeps.py --massless 10000 # also the 10 000-point massless sweep
    python benchmarks/sweeps.py --only-1024      # 1024 points alone (rounds / 2 of them)

Each round runs, interleaved (this machine's speed swings by up to 2× between minutes): the
plain loop (``simulate`` on every point in one thread, nothing stored), ``cdpr.sweep`` into a
fresh directory on 1 and on 2 threads, the compiled loops alone of the same points on 1 and 2
threads (built beforehand, untimed: what two cores give this code at best), and for 64 points
the previous design's Dask cluster of 2 worker processes (started in the round). Then the
plain loop and the 2-thread sweep of the 64 points each as the first work of a fresh process
(alternating), as a script or ``cdpr sweep`` meets them. Reported:
the plain loop's points/s, each variant's speed-up over the plain loop of the same round
(median and range over the rounds), the peak Python memory of a sweep (tracemalloc) per grid
point, and the resident memory of a separate Dask scheduler through sweeps of growing size.
"""

from __future__ import annotations

import argparse
import itertools
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

import cdpr

CASE = "paper-case1"


def grid(count: int) -> dict[str, list[float]]:
    """count points: robot scale × bandwidth (8 × count/8)."""
    return {
        "robot.scale": list(np.geomspace(0.125, 1.0, 8)),
        "controller.natural_frequency": list(np.linspace(3.0, 10.0, count // 8)),
    }


def plain_loop(base, vary, plant) -> float:
    began = time.perf_counter()
    for values in itertools.product(*vary.values()):
        try:
            cdpr.simulate(base.override(dict(zip(vary, values, strict=True))), plant)
        except cdpr.SimulationError:
            pass
    return time.perf_counter() - began


def threaded_sweep(base, vary, plant, workers) -> float:
    with tempfile.TemporaryDirectory() as folder:
        began = time.perf_counter()
        cdpr.sweep(base, vary, plant=plant, out=f"{folder}/sweep", workers=workers)
        return time.perf_counter() - began


def compiled_alone(base, vary, plant, workers, block=64) -> float:
    """Wall time of the compiled loops of every point on ``workers`` threads, without the
    per-point Python around them (systems built ``block`` at a time, untimed)."""
    from concurrent.futures import ThreadPoolExecutor

    from cdpr.engine import compiled
    from cdpr.engine.recorder import Recorder

    def prepared(changes):
        system = cdpr.build(base.override(changes), plant)
        state = system.plant.initial_state(system.start)
        recorder = Recorder.for_system(system)
        ready = compiled.prepare(system)
        compiled.load_loop(ready, state, recorder)
        return lambda: _quietly(compiled.run, system, ready, state, recorder, None)

    points = [dict(zip(vary, values, strict=True)) for values in itertools.product(*vary.values())]
    total = 0.0
    with ThreadPoolExecutor(workers) as pool:
        for k in range(0, len(points), block):
            runs = [prepared(changes) for changes in points[k : k + block]]
            began = time.perf_counter()
            list(pool.map(lambda run: run(), runs))
            total += time.perf_counter() - began
    return total


def _quietly(function, *args):
    try:
        function(*args)
    except Exception:  # noqa: BLE001 - a failing point (tensions infeasible) ends its run
        pass


def process_sweep(base, vary, plant, workers) -> float:
    """The previous design: a Dask cluster of worker processes, started for the sweep."""
    import logging

    from distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.CRITICAL)  # teardown heartbeat noise

    from cdpr.workers import SINGLE_THREAD

    began = time.perf_counter()
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=40,
        env=dict(SINGLE_THREAD),
    )
    with cluster, Client(cluster) as client:
        cdpr.sweep(base, vary, plant=plant, client=client, workers=workers)
    return time.perf_counter() - began


def measure(count: int, plant: str, rounds: int, processes: bool) -> dict[str, np.ndarray]:
    base = cdpr.load(CASE)
    vary = grid(count)
    cdpr.simulate(base, plant)  # kernels loaded
    times: dict[str, list[float]] = {"plain": [], "1 thread": [], "2 threads": []}
    times |= {"compiled loops alone, 1 thread": [], "compiled loops alone, 2 threads": []}
    if processes:
        times["2 processes (Dask)"] = []
    for _ in range(rounds):
        times["plain"].append(plain_loop(base, vary, plant))
        times["1 thread"].append(threaded_sweep(base, vary, plant, 1))
        times["2 threads"].append(threaded_sweep(base, vary, plant, 2))
        for workers in (1, 2):
            name = f"compiled loops alone, {workers} thread{'s' * (workers > 1)}"
            times[name].append(compiled_alone(base, vary, plant, workers))
        if processes:
            times["2 processes (Dask)"].append(process_sweep(base, vary, plant, 2))
    return {name: np.array(values) for name, values in times.items()}


FRESH = """
import sys, tempfile, time
import cdpr
sys.path.insert(0, sys.argv[2])
from sweeps import CASE, grid, plain_loop
base, vary = cdpr.load(CASE), grid(int(sys.argv[3]))
cdpr.simulate(base, "massive")  # kernels loaded
if sys.argv[1] == "plain":
    print(plain_loop(base, vary, "massive"))
else:
    with tempfile.TemporaryDirectory() as folder:
        began = time.perf_counter()
        cdpr.sweep(base, vary, plant="massive", out=f"{folder}/sweep", workers=2)
        print(time.perf_counter() - began)
"""


def fresh_processes(count: int, rounds: int) -> dict[str, np.ndarray]:
    """The plain loop and the 2-thread sweep, each the first work of a fresh process after
    ``import cdpr`` and its kernels loaded (as a script or ``cdpr sweep`` runs it: the sweep
    pays zarr's import and the store's first use), in alternating processes."""
    import subprocess
    import sys

    here = str(Path(__file__).parent)
    times: dict[str, list[float]] = {"plain": [], "2 threads, fresh process": []}
    for k in range(rounds):
        for kind in ("plain", "sweep")[:: 1 if k % 2 == 0 else -1]:
            run = [sys.executable, "-c", FRESH, kind, here, str(count)]
            seconds = float(subprocess.run(run, capture_output=True, text=True).stdout)
            times["plain" if kind == "plain" else "2 threads, fresh process"].append(seconds)
    return {name: np.array(values) for name, values in times.items()}


def peak_memory(count: int, plant: str) -> float:
    """Peak traced Python memory of a sweep [bytes per grid point]."""
    base = cdpr.load(CASE).override({"simulation.duration": 0.05})
    with tempfile.TemporaryDirectory() as folder:
        tracemalloc.start()
        cdpr.sweep(base, grid(count), plant=plant, out=f"{folder}/sweep", workers=2)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return peak / count


def big_massless(count: int) -> tuple[float, float, float, dict[str, int]]:
    """Wall time of a count-point massless sweep (validation included), of importing xarray
    where the process has not yet (the sweep does not need it), of opening its summary and
    reading one metric [s]; the bytes on disk of its directory's parts."""
    side = int(round(count**0.5))
    vary = {
        "controller.natural_frequency": list(np.geomspace(1.0, 30.0, side)),
        "robot.scale": list(np.geomspace(0.125, 2.0, count // side)),
    }
    with tempfile.TemporaryDirectory() as folder:
        began = time.perf_counter()
        cdpr.sweep(cdpr.load(CASE), vary, plant="massless", out=f"{folder}/sweep")
        wall = time.perf_counter() - began
        began = time.perf_counter()
        import xarray  # noqa: F401 - timed apart: a fresh process pays it once

        importing = time.perf_counter() - began
        began = time.perf_counter()
        values = cdpr.open_sweep(f"{folder}/sweep").max_tracking_error.values
        opening = time.perf_counter() - began
        assert np.isfinite(values).all()
        return wall, importing, opening, disk_usage(Path(folder) / "sweep")


def disk_usage(directory: Path) -> dict[str, int]:
    """Bytes of each entry of a directory (a folder's files summed)."""
    sizes = {}
    for entry in sorted(directory.iterdir()):
        files = entry.rglob("*") if entry.is_dir() else [entry]
        sizes[entry.name] = sum(f.stat().st_size for f in files if f.is_file())
    return sizes


def scheduler_memory(counts: list[int], at_once: bool) -> list[tuple[int, float, float]]:
    """A separate Dask scheduler (and a worker of 2 threads) through massless sweeps of each
    size: (points, scheduler RSS before and at its peak [MB]), sampled every 64 points.
    at_once: submit every batch at the start (the previous design) instead of a few ahead."""
    import json
    import os
    import subprocess
    import sys

    import psutil
    from distributed import Client

    from cdpr.sweep import execute

    env = os.environ | {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env}
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        file = f"{folder}/scheduler.json"
        scheduler = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1"]
            + ["--port", "0", "--no-dashboard", "--scheduler-file", file],
            **quiet,
        )
        worker = None
        try:
            while not (os.path.exists(file) and open(file).read().strip()):
                time.sleep(0.1)
            address = json.load(open(file))["address"]
            worker = subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", address]
                + ["--nthreads", "2", "--no-dashboard", "--host", "127.0.0.1"],
                **quiet,
            )
            process = psutil.Process(scheduler.pid)
            base = cdpr.load(CASE).override({"simulation.duration": 0.02})
            window = execute.IN_FLIGHT_PER_THREAD
            execute.IN_FLIGHT_PER_THREAD = 10**9 if at_once else window
            with Client(address) as client:
                client.wait_for_workers(1)
                for count in counts:
                    before = process.memory_info().rss
                    peak = [before]

                    def sample(done, failed, total, peak=peak):
                        if done % 64 == 0:
                            peak.append(process.memory_info().rss)

                    vary = {"controller.natural_frequency": list(np.linspace(3.0, 10.0, count))}
                    cdpr.sweep(base, vary, plant="massless", client=client, progress=sample)
                    rows.append((count, before / 1e6, max(peak) / 1e6))
            execute.IN_FLIGHT_PER_THREAD = window
        finally:
            for child in (worker, scheduler):
                if child is not None:
                    child.terminate()
                    child.wait(timeout=30)
    return rows


def report(count: int, plant: str, times: dict[str, np.ndarray]) -> list[str]:
    plain = times["plain"]
    rows = [
        f"{count} {plant} points: plain loop {count / np.median(plain):.1f} points/s "
        f"(median of {len(plain)} rounds, {count / plain.max():.1f}–{count / plain.min():.1f})"
    ]
    for name, values in times.items():
        if name != "plain":
            ratio = plain / values
            rows.append(
                f"  {name}: {np.median(ratio):.2f}× the plain loop "
                f"[{ratio.min():.2f}–{ratio.max():.2f}], {count / np.median(values):.1f} points/s"
            )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="64 points only")
    parser.add_argument("--rounds", type=int, default=5, help="rounds of 64 (half for 1024)")
    parser.add_argument("--massless", type=int, default=0, help="also a massless sweep of N")
    parser.add_argument("--only-1024", action="store_true", help="the 1024 points alone")
    args = parser.parse_args()
    plans = [] if args.only_1024 else [(64, True)]
    plans += [] if args.quick else [(1024, False)]
    for count, processes in plans:
        rounds = args.rounds if count <= 64 else max(1, args.rounds // 2)
        for line in report(count, "massive", measure(count, "massive", rounds, processes)):
            print(line, flush=True)
    if args.only_1024:
        return
    for line in report(64, "massive", fresh_processes(64, args.rounds)):
        print(line.replace("plain loop", "plain loop (fresh processes)", 1), flush=True)
    for count in (64, 1024):
        per_point = peak_memory(count, "massless") / 1e3
        print(f"peak Python memory of a {count}-point sweep: {per_point:.1f} kB per point")
    for at_once in (False, True):
        how = "every batch submitted at once" if at_once else "two batches per thread ahead"
        for count, before, peak in scheduler_memory([64, 1024, 10240], at_once):
            print(
                f"separate Dask scheduler ({how}), {count}-point sweep: {before:.0f} MB "
                f"before, {peak:.0f} MB at its peak"
            )
    if args.massless:
        wall, importing, opening, sizes = big_massless(args.massless)
        print(
            f"{args.massless}-point massless sweep: {wall:.1f} s; its summary opened and one "
            f"metric read in {opening:.2f} s (after importing xarray: {importing:.2f} s)"
        )
        stored = ", ".join(f"{name} {size / 1e3:.0f} kB" for name, size in sizes.items())
        print(f"  its directory on disk: {stored}")


if __name__ == "__main__":
    main()
