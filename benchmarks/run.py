"""Speed of cdpr: one table of wall times, real-time factors and scaling, measured in one run.

    python benchmarks/run.py                 # print the tables (a few minutes)
    python benchmarks/run.py --write docs/performance.md

Times are the best of several repetitions (this is a shared machine); the Python-level loop
(engine="python") is measured in the same run as the baseline of the speed-up column.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import cdpr
from cdpr.kernels.massive_rk4 import make_step_work, massive_step
from cdpr.kernels.protocol import new_failure, new_outputs
from cdpr.provenance import versions
from cdpr.workers import process_pool

CASES = ("paper-case1", "paper-case2")
REPEATS = 5
ROUNDS = 15


def loop_times(runs, rounds=ROUNDS):
    """Loop wall times [s] of each (scenario, plant) in ``runs`` over the rounds (array per
    run) and the last result of each.

    The runs are interleaved (one of each per round), so that the slow phases of a shared
    machine hit every row alike and the rows stay comparable."""
    walls = [[] for _ in runs]
    results = [None] * len(runs)
    for _ in range(rounds):
        for j, (scenario, plant) in enumerate(runs):
            results[j] = cdpr.simulate(scenario, plant)
            walls[j].append(results[j].metadata["wall_time"])
    return [np.array(w) for w in walls], results


def converged_error(case: str) -> float:
    """Maximum tracking error with m = 32 and 4× the RK4 substeps it needs (m, h → ∞, 0)."""
    s = cdpr.load(case).override({"massive.modes": 32})
    auto = cdpr.build(s, "massive").plant
    auto.initial_state(s.make_trajectory()(0.0)[0])
    rk4 = auto.integration.notes["rk4_substeps"]
    fine = s.override({"massive.integrator": "rk4", "simulation.substeps": 4 * rk4})
    return cdpr.simulate(fine, "massive").max_tracking_error


def case_table() -> list[list[str]]:
    rows = []
    for case in CASES:
        base = cdpr.load(case)
        reference = converged_error(case)
        variants = [("massless", {}, "massless")]
        for m in (4, 8, 16):
            for force in ("consistent", "paper"):
                variants.append(
                    (
                        f"massive m = {m}, {force}",
                        {"massive.modes": m, "massive.end_force": force},
                        "massive",
                    )
                )
        variants.append(
            ("massive m = 8, consistent, RK4 only", {"massive.integrator": "rk4"}, "massive")
        )
        runs = [(base.override(changes), plant) for _, changes, plant in variants]
        times, results = loop_times(runs)
        for (label, _, plant), (s, _), all_walls, r in zip(
            variants, runs, times, results, strict=True
        ):
            wall = all_walls.min()
            rtf = r.t[-1] / all_walls
            python_wall = cdpr.simulate(s, plant, engine="python").metadata["wall_time"]
            info = r.metadata["integration"]
            ticks = len(r.t) - 1
            per_rhs = wall / (ticks * info["substeps"] * 4) if plant == "massive" else np.nan
            error = (
                abs(r.max_tracking_error - reference) / reference if plant == "massive" else np.nan
            )
            rows.append(
                [
                    case,
                    label,
                    f"{1e3 * wall:.1f}",
                    f"{r.t[-1] / wall:.0f}",
                    f"{np.median(rtf):.0f} ({rtf.min():.0f}–{rtf.max():.0f})",
                    "" if np.isnan(per_rhs) else f"{1e6 * per_rhs:.2f}",
                    f"{info['scheme']} × {info['substeps']}",
                    f"{python_wall / wall:.0f}×",
                    f"{1e3 * r.max_tracking_error:.3f}",
                    "" if np.isnan(error) else f"{100 * error:.2f} %",
                ]
            )
            print(" | ".join(rows[-1]), flush=True)
    return rows


def generic_robot(n: int) -> cdpr.Scenario:
    """n cables from a 20 × 10 m frame to an EE polygon, a 1 m circle at the centre."""
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False) + np.pi / n
    directions = np.column_stack([np.cos(angles), np.sin(angles)])
    reach = np.minimum(
        10 / np.maximum(np.abs(directions[:, 0]), 1e-12),
        5 / np.maximum(np.abs(directions[:, 1]), 1e-12),
    )
    anchors = np.array([10.0, 5.0]) + reach[:, None] * directions  # on the frame's edge
    attachments = 0.25 * np.column_stack([np.cos(angles), np.sin(angles)])
    return cdpr.load("paper-case1").override(
        {
            "robot.anchors": anchors.tolist(),
            "robot.attachments": attachments.tolist(),
            "trajectory.center": [10.0, 5.0],
            "trajectory.radius": 1.0,
            "simulation.duration": 0.5,
        }
    )


def rhs_cost(scenario: cdpr.Scenario, modes: int) -> float:
    """Cost of one right-hand side inside the compiled RK4 step [s] (best of several)."""
    s = scenario.override({"massive.modes": modes})
    plant = cdpr.make_plant(s, "massive")
    y = plant.initial_state(s.make_trajectory()(0.0)[0])
    u = plant.start.tensions.copy()
    n, params = plant.model.n, plant.model.params
    work = make_step_work(y.size, n, modes, plant.model.basis.quadrature)
    failure, outputs = new_failure(), new_outputs(n)
    steps = max(200, 40000 // (modes * n))
    massive_step(y.copy(), u, 0, 1e-7, 2, params, failure, work, outputs, True)
    best = np.inf
    for _ in range(REPEATS):
        state = y.copy()
        t0 = time.perf_counter()
        massive_step(state, u, 0, 1e-7, steps, params, failure, work, outputs, True)
        best = min(best, (time.perf_counter() - t0) / (4 * steps))
    return best


def scaling_table() -> tuple[list[list[str]], float]:
    rows, costs = [], []
    for n in (4, 6, 8):
        scenario = generic_robot(n) if n != 4 else cdpr.load("paper-case1")
        for m in (2, 4, 8, 16, 32):
            cost = rhs_cost(scenario, m)
            costs.append((m * n, cost))
            rows.append([str(n), str(m), f"{1e6 * cost:.2f}", f"{1e9 * cost / (m * n):.1f}"])
            print(" | ".join(rows[-1]), flush=True)
    mn, c = np.array(costs).T
    slope = np.polyfit(np.log(mn), np.log(c), 1)[0]
    return rows, float(slope)


def pd_example():
    """The user controller of ``examples/pd_gravity.py``."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parents[1] / "examples" / "pd_gravity.py"
    spec = importlib.util.spec_from_file_location("pd_gravity", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def circle_waypoints(scenario: cdpr.Scenario, count: int = 24) -> cdpr.Scenario:
    """The scenario's circle as a closed waypoint spline through ``count`` of its points."""
    tr = scenario.trajectory
    angles = tr.start_angle + np.linspace(0.0, 2 * np.pi, count, endpoint=False)
    points = np.array(tr.center) + tr.radius * np.column_stack([np.cos(angles), np.sin(angles)])
    return scenario.override(
        {
            "trajectory.path": "waypoints",
            "trajectory.center": None,
            "trajectory.radius": None,
            "trajectory.points": points.tolist(),
            "trajectory.closed": True,
            "trajectory.interpolation": "spline",
        }
    )


def plugin_table() -> list[list[str]]:
    """Real-time factor of a user's compiled controller and of a waypoint path against the
    built-in PID on a circle, same plant, interleaved rounds: median and range of the ratio."""
    pd = pd_example()
    rows = []
    for case in CASES:
        for plant in ("massless", "massive"):
            base = cdpr.load(case)
            gains = base.controller_settings().gains
            user = pd.pd_controller(base, kp=gains.kp[0], kd=gains.kd[0])
            unchecked = cdpr.CompiledController(user.step, user.params, checked=False)
            variants = {
                "PID on the circle": (base, None),
                "user PD (examples/pd_gravity.py)": (base, user),
                "the same, checked=False": (base, unchecked),
                "PID on a 24-point waypoint spline": (circle_waypoints(base), None),
            }
            walls = {name: [] for name in variants}
            for _ in range(ROUNDS):
                for name, (scenario, controller) in variants.items():
                    best = np.inf
                    for _ in range(3):  # best of 3: a single 1 ms run is mostly timer noise
                        r = cdpr.simulate(scenario, plant, controller=controller)
                        assert r.metadata["engine"] == "compiled"
                        best = min(best, r.metadata["wall_time"])
                    walls[name].append(best)
            reference = np.array(walls["PID on the circle"])
            for name, wall in walls.items():
                ratio = reference / np.array(wall)  # RTF relative to the PID on the circle
                rows.append(
                    [
                        case,
                        plant,
                        name,
                        f"{1e3 * np.median(wall):.1f}",
                        f"{np.median(ratio):.2f}",
                        f"{ratio.min():.2f}–{ratio.max():.2f}",
                    ]
                )
                print(" | ".join(rows[-1]), flush=True)
    return rows


def _clock():
    """A compiled monotonic clock [ns] (libc's clock_gettime through ctypes)."""
    import ctypes

    from numba import njit

    libc = ctypes.CDLL(None)
    clock_gettime = libc.clock_gettime
    clock_gettime.argtypes = [ctypes.c_int, ctypes.c_void_p]
    clock_gettime.restype = ctypes.c_int

    @njit
    def now(buf):
        clock_gettime(1, buf.ctypes)  # CLOCK_MONOTONIC
        return buf[0] * 1_000_000_000 + buf[1]

    return now


def _replay():
    """A compiled harness: the controller's step on a recorded run's states, each call timed."""
    from numba import njit

    from cdpr.kernels.protocol import call

    now = _clock()

    @njit
    def replay(step, params, state, times, poses, velocities, references, forces, costs):
        buf = np.zeros(2, dtype=np.int64)
        for k in range(poses.shape[0]):
            begin = now(buf)
            call(step, params, state, times[k], poses[k], velocities[k], references[k], forces)
            costs[k] = now(buf) - begin

    @njit
    def clock_cost(count):
        buf = np.zeros(2, dtype=np.int64)
        costs = np.zeros(count, dtype=np.int64)
        for k in range(count):
            begin = now(buf)
            costs[k] = now(buf) - begin
        return costs

    return replay, clock_cost


def _replay_inputs(case: str, kind: str):
    """A controller kind's compiled face and the recorded states of its own massive run."""
    from cdpr.engine.reference import References

    s = cdpr.load(case).override({"controller.kind": kind})
    recorded = cdpr.simulate(s, "massive")
    system = cdpr.build(s, "massive")
    controller = system.controller.compiled()
    ticks = len(recorded.t)
    references = References(system.trajectory, 1e-3, controller.reference_offsets, ticks - 1)
    arrays = (
        np.ascontiguousarray(recorded.t),
        np.ascontiguousarray(recorded.pose),
        np.ascontiguousarray(recorded.velocity),
        references.chunk(0)[:ticks],
        np.zeros(system.robot.n_cables),
    )
    return controller, arrays


def controller_cost_table() -> tuple[list[list[str]], float]:
    """µs per tick of each controller kind's compiled step, replayed on the recorded states of
    a massive run of its own: per round (the kinds interleaved) the median and p99 over the
    ticks; reported as the median over rounds, the range of the medians, and the ratio to the
    PID's median in the same round. Also the clock's own cost [ns]."""
    replay, clock_cost = _replay()
    overhead = float(np.median(clock_cost(100_000)))
    kinds = cdpr.controllers.controller_kinds()
    rows = []
    for case in CASES:
        inputs = {kind: _replay_inputs(case, kind) for kind in kinds}
        medians = {kind: [] for kind in kinds}
        p99 = {kind: [] for kind in kinds}
        for _ in range(ROUNDS):
            for kind, (controller, arrays) in inputs.items():
                face = controller.face()  # a fresh state: the run from its start
                costs = np.zeros(len(arrays[0]), dtype=np.int64)
                replay(face.step, face.params, face.state, *arrays, costs)
                micro = (costs - overhead) / 1e3
                medians[kind].append(np.median(micro))
                p99[kind].append(np.percentile(micro, 99))
        pid = np.array(medians["pid"])
        for kind in kinds:
            ratio = np.array(medians[kind]) / pid
            rows.append(
                [
                    case,
                    kind,
                    f"{np.median(medians[kind]):.2f}",
                    f"{min(medians[kind]):.2f}–{max(medians[kind]):.2f}",
                    f"{np.median(p99[kind]):.2f}",
                    f"{np.median(ratio):.1f}",
                ]
            )
            print(" | ".join(rows[-1]), flush=True)
    return rows, overhead


def batch_job(k: int) -> float:
    s = cdpr.load("paper-case1").override(
        {"controller.natural_frequency": 3.0 + 0.05 * k, "simulation.duration": 1.0}
    )
    return cdpr.simulate(s, "massive").max_tracking_error


def spin(count: int) -> float:
    """A pure compute loop: the machine's own two-process scaling, as a baseline."""
    total = 0.0
    for i in range(count):
        total += i * 0.5
    return total


def throughput(jobs: int = 64) -> tuple[float, float, float, float]:
    """Runs per second on one and two worker processes (best of REPEATS batches), the
    speed-up, and the speed-up of a pure compute loop on the same machine."""
    rates, spins = [], []
    for workers in (1, 2):
        with process_pool(workers) as pool:
            list(pool.map(batch_job, range(workers)))  # warm the workers (JIT cache load)
            best = np.inf
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                list(pool.map(batch_job, range(jobs)))
                best = min(best, time.perf_counter() - t0)
            rates.append(jobs / best)
            best = np.inf
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                list(pool.map(spin, [2_000_000] * 8))
                best = min(best, time.perf_counter() - t0)
            spins.append(best)
    return rates[0], rates[1], rates[1] / rates[0], spins[0] / spins[1]


def first_tick_seconds() -> float:
    """Wall time of a fresh process from start to its first controller tick (JIT cached)."""
    import subprocess
    import sys

    code = (
        "import time; t0 = time.perf_counter(); import cdpr; "
        "s = cdpr.load('paper-case1').override({'simulation.duration': 0.002}); "
        "first = []; cdpr.simulate(s, 'massive', progress=lambda d, n: "
        "first.append(time.perf_counter())); print(first[0] - t0)"
    )
    return min(
        float(
            subprocess.run(
                [sys.executable, "-c", code], capture_output=True, text=True, check=True
            ).stdout
        )
        for _ in range(3)
    )


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if "model name" in line)
    except (OSError, StopIteration):
        pass
    v = versions()
    return (
        f"{cpu}, {os.cpu_count()} cores; Python {v['python']}, numpy {v['numpy']}, "
        f"numba {v['numba']}"
    )


def markdown(cases, plugins, controllers, scaling, slope, rates, first) -> str:
    def table(header, rows):
        return "\n".join(
            ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            + ["| " + " | ".join(r) + " |" for r in rows]
        )

    return (
        "\n\n".join(
            [
                "# Performance",
                f"Measured by `python benchmarks/run.py` on {machine()}. Wall times: best of "
                f"{ROUNDS} runs of the controller loop (and the median and range of the "
                "real-time factor over them), the rows of a case interleaved (setup "
                "such as the start equilibrium not included); 3 s of simulated motion per case "
                "(1.97 s circle + 1 s hold).",
                "## Closed loop per case and plant",
                "Real-time factor = simulated / wall time. The speed-up is over the Python loop "
                '(`engine="python"`) measured in the same run. The error column compares the '
                "maximum tracking error with its converged value (m = 32, 4× smaller steps).",
                table(
                    [
                        "case",
                        "plant",
                        "wall [ms]",
                        "real-time factor",
                        "RTF median (range)",
                        "per RHS [µs]",
                        "scheme × steps",
                        "speed-up",
                        "max error [mm]",
                        "vs converged",
                    ],
                    cases,
                ),
                "## A user's controller and a waypoint path in the compiled loop",
                "Each row's real-time factor relative to the built-in PID on the paper's circle "
                f"(same plant), from {ROUNDS} interleaved rounds (each the best of 3 runs): the "
                "median ratio and its range (1.00: as fast; below 1: slower). The user's PD "
                "runs in checked mode, the default; `checked=False` as cdpr's own controllers "
                "run (the section on checked mode below).",
                table(["case", "plant", "run", "median wall [ms]", "RTF ratio", "range"], plugins),
                "## Cost of each controller's step per tick",
                "The compiled step alone, called on the recorded states of a massive run of "
                "its own (3 s, the paper's defaults), each call timed with a monotonic clock "
                f"(its own cost, {controllers[1]:.0f} ns, subtracted). {ROUNDS} rounds, the "
                "kinds interleaved: the median over rounds of each round's median and p99 "
                "over the ticks, the range of the medians, and the median ratio to the PID's "
                "median in the same round. The model-based controller integrates its own "
                "cable model over one and a half ticks per tick.",
                table(
                    ["case", "controller", "median [µs]", "range", "p99 [µs]", "× PID"],
                    controllers[0],
                ),
                "## Cost of one right-hand side versus modes m and cables n",
                f"Fitted growth: cost ∝ (m·n)^{slope:.2f}.",
                table(["cables n", "modes m", "per RHS [µs]", "per mode·cable [ns]"], scaling),
                "## Throughput and start-up",
                f"64 closed-loop runs of 1 s (case 1, massive, m = 8; set-up included; best of "
                f"{REPEATS} batches): {rates[0]:.1f} runs/s on "
                f"one process, {rates[1]:.1f} runs/s on two: {rates[2]:.2f}× the throughput. "
                f"On the same machine a pure compute loop gains {rates[3]:.2f}× from the second "
                "process (a reference for what this machine gives).",
                f"A new process reaches its first controller tick {first:.2f} s after start "
                "(numba kernels loaded from the on-disk cache).",
            ]
        )
        + "\n"
    )


def keep_section(path: str, heading: str) -> str:
    """The section of an existing Markdown file that another script writes (or '')."""
    try:
        old = open(path).read()
    except OSError:
        return ""
    start = old.find(heading)
    if start < 0:
        return ""
    end = old.find("\n## ", start + len(heading))
    return "\n" + (old[start : end + 1] if end >= 0 else old[start:]).strip("\n") + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", help="also write the tables as Markdown to this file")
    args = parser.parse_args()
    print(machine())
    print("case | plant | wall [ms] | RTF | RTF median (range) | RHS [us] | scheme x steps | ...")
    cases = case_table()
    print("case | plant | run | median wall [ms] | RTF ratio | range")
    plugins = plugin_table()
    print("case | controller | median [us] | range | p99 [us] | x PID")
    controllers = controller_cost_table()
    print("n | m | per RHS [us] | per mode·cable [ns]")
    scaling, slope = scaling_table()
    print(f"cost ~ (m n)^{slope:.2f}")
    rates = throughput()
    print(
        f"throughput: 1 process {rates[0]:.1f}/s, 2 processes {rates[1]:.1f}/s, "
        f"efficiency {rates[2]:.2f}"
    )
    first = first_tick_seconds()
    print(f"first tick of a new process: {first:.2f} s")
    if args.write:
        from cdpr.atomic import atomic_write

        text = markdown(cases, plugins, controllers, scaling, slope, rates, first)
        kept = "".join(  # the prose and the other scripts' sections, as they are
            keep_section(args.write, heading)
            for heading in (
                "## A user's step in checked mode",
                "## Cold and warm start",
                "## What limits speed",
                "## Sweeps",
                "## Against another version",
            )
        )
        atomic_write(args.write, lambda tmp: open(tmp, "w").write(text + kept))


if __name__ == "__main__":
    main()
