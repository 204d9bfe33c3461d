"""Peak memory of ``cdpr check`` on a 64-cable robot (paper case 2 with 64 anchors spread over
its frame and 64 attachments over its EE), and of the exact tension margin along its path.

``python tools/check_memory.py`` runs ``cdpr check`` in a child process and prints its peak
resident memory (``getrusage``; the children's largest so far, so the runs go from small to
large), then the tension margin's peak traced memory (``tracemalloc``) with the wrenches taken
in blocks (``workspace.feasibility.BLOCK_BYTES``). ``--one-block`` adds both in one block, as
before blocks (about 9 GiB: only on a machine with that much free memory)."""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

import cdpr


def perimeter(width: float, height: float, count: int, y0: float, z0: float) -> list:
    """``count`` points spread evenly over a rectangle's edges, counter-clockwise."""
    points = []
    for s in (np.arange(count) + 0.5) / count * 2 * (width + height):
        if s < width:
            points.append([y0 + s, z0])
        elif s < width + height:
            points.append([y0 + width, z0 + s - width])
        elif s < 2 * width + height:
            points.append([y0 + width - (s - width - height), z0 + height])
        else:
            points.append([y0, z0 + height - (s - 2 * width - height)])
    return [[float(y), float(z)] for y, z in points]


def many_cables(count: int = 64) -> cdpr.Scenario:
    return cdpr.load("paper-case2").override(
        {
            "name": f"cables-{count}",
            "robot.anchors": perimeter(10.0, 2.5, count, 0.0, 0.0),
            "robot.attachments": perimeter(0.125, 0.125, count, -0.0625, -0.0625),
        }
    )


def path_wrenches(scenario):
    """Structure matrices and wrenches at every tick of the path, as the check takes them."""
    from cdpr.system import build

    system = build(scenario, "massless")
    robot, ts = system.robot, system.recording.sample_time
    reference = system.trajectory.sample(np.arange(system.recording.ticks + 1) * ts)
    W = np.array([robot.structure_matrix(p) for p in reference[:, 0]])
    a = reference[:, 2]
    g = scenario.simulation.gravity
    w = np.column_stack([robot.mass * a[:, 0], robot.mass * (a[:, 1] + g), robot.inertia * a[:, 2]])
    return W, w


def margin_peak(scenario, one_block: bool) -> tuple[float, float]:
    """Peak traced memory [B] and seconds of the tension margin along the path."""
    from cdpr.workspace import feasibility

    W, w = path_wrenches(scenario)
    saved = feasibility.BLOCK_BYTES
    if one_block:
        feasibility.BLOCK_BYTES = 2**62
    tracemalloc.start()
    began = time.perf_counter()
    try:
        feasibility.tension_margin(W, w, scenario.cables.f_min, scenario.cables.f_max)
        return tracemalloc.get_traced_memory()[1], time.perf_counter() - began
    finally:
        tracemalloc.stop()
        feasibility.BLOCK_BYTES = saved


ONE_BLOCK = """
import sys
from cdpr.workspace import feasibility
feasibility.BLOCK_BYTES = 2**62
from cdpr.cli import main
sys.argv = ["cdpr", "check", sys.argv[1]]
main()
"""


def check_peak(path: Path, one_block: bool) -> tuple[float, float]:
    """Peak resident memory [B] and seconds of ``cdpr check path`` in a child process."""
    code = ["-c", ONE_BLOCK] if one_block else ["-m", "cdpr", "check"]
    began = time.perf_counter()
    subprocess.run([sys.executable, *code, str(path)], capture_output=True)
    seconds = time.perf_counter() - began
    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024, seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--one-block", action="store_true", help="also in one block (~9 GiB)")
    args = parser.parse_args()
    scenario = many_cables(64)
    for one_block in (False, True) if args.one_block else (False,):
        label = "in one block, as before" if one_block else "in blocks"
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "cables-64.toml"
            path.write_text(scenario.to_toml())
            peak, seconds = check_peak(path, one_block)
        print(
            f"cdpr check, 64 cables ({label}): peak resident {peak / 2**20:.0f} MiB, "
            f"{seconds:.0f} s"
        )
        traced, seconds = margin_peak(scenario, one_block)
        print(
            f"tension margin along its path ({label}): peak traced {traced / 2**20:.0f} MiB, "
            f"{seconds:.0f} s"
        )


if __name__ == "__main__":
    main()
