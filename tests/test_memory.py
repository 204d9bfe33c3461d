"""A run's memory: estimated before it allocates, refused when it will not fit, and the
estimate an upper bound of what a run really takes (issue 16, finding 4)."""

import subprocess
import sys
import textwrap

import pytest
from helpers import DOCS, flat_text, invoke, spaced

import cdpr
from cdpr import memory
from cdpr.scenario import ScenarioError

GIB = 2**30


@pytest.fixture
def eight_gib_free(monkeypatch):
    monkeypatch.setattr(memory, "available_bytes", lambda: 8 * GIB)


@pytest.mark.parametrize(
    ("changes", "key"),
    [
        (
            {
                "simulation.duration": 10_000.0,
                "simulation.shape_points": 1000,
                "simulation.shape_every": 1,
            },
            "simulation.shape_every = 1",
        ),
        (
            {"simulation.duration": 9_000.0, "simulation.shape_every": 10_000_000},
            "simulation.record_every = 1",
        ),
    ],
)
def test_a_run_that_will_not_fit_is_refused_naming_the_estimate_and_the_key(
    changes, key, eight_gib_free
):
    with pytest.raises(ScenarioError, match="free") as caught:
        cdpr.load("paper-case1").override(changes)
    message = str(caught.value)
    assert key in message and "8.0 GiB this machine has free" in message
    if "shape_points" in str(changes):  # 2 copies of 1e7 shapes of 4 × 1000 points × 16 B
        assert "cable shapes 1.2 TiB" in message


def test_the_cli_refuses_it_with_exit_2_before_running(tmp_path, eight_gib_free):
    done = invoke(
        "run",
        "paper-case1",
        "--set",
        "simulation.duration=9000",
        "--set",
        "simulation.shape_every=10000000",
        "--out",
        str(tmp_path / "o"),
    )
    assert done.exit_code == 2 and "simulation.record_every" in done.output
    assert not (tmp_path / "o" / "massless.nc").exists()


def test_both_plants_held_at_once_count_twice(tmp_path, monkeypatch):
    scenario = cdpr.load("paper-case1").override(
        {"simulation.duration": 20.0, "simulation.shape_points": 400, "simulation.shape_every": 1}
    )
    one = memory.estimate(4, 20_001, 20_001, 400)
    monkeypatch.setattr(memory, "available_bytes", lambda: int(1.5 * one.total / 0.8))
    assert scenario.memory_problem(1) is None
    assert "on 2 plants" in str(scenario.memory_problem(2))


MIB = 2**20


@pytest.fixture
def six_hundred_mib_free(monkeypatch):
    """A small machine (or a busy one): 600 MiB available, whatever this one has."""
    monkeypatch.setattr(memory, "available_bytes", lambda: 600 * MIB)


def test_a_default_scenario_loads_and_runs_with_600_mib_free(tmp_path, six_hundred_mib_free):
    """Its recording is a few MiB (2 976 ticks × 5 copies × 213 B, 149 shapes): the 512 MiB
    fixed part alone was compared with 80 % of the free memory (480 MiB) and refused it."""
    scenario = cdpr.load("paper-case1")
    assert scenario.memory_problem(2) is None
    done = invoke("run", "paper-case1", "--no-figures", "--out", str(tmp_path / "o"))
    assert done.exit_code == 0, done.output
    assert (tmp_path / "o" / "massless.nc").is_file()


def test_with_600_mib_free_the_key_named_lets_the_run_load(six_hundred_mib_free):
    """300 001 ticks of 4 cables: 5 copies × 213 B = 305 MiB recorded, beyond the 256 MiB
    that is never refused, and 817 MiB in all against 480 MiB usable: refused, naming
    simulation.record_every; keeping one tick in two (152 MiB recorded) loads."""
    long = {"simulation.duration": 300.0, "simulation.shape_every": 10_000_000}
    with pytest.raises(ScenarioError, match=r"simulation\.record_every = 1") as caught:
        cdpr.load("paper-case1").override(long)
    assert "recorded ticks 305 MiB" in str(caught.value)
    assert "600 MiB this machine has free" in str(caught.value)
    cdpr.load("paper-case1").override(long | {"simulation.record_every": 2})


def test_size_like_keys_are_bounded():
    with pytest.raises(ScenarioError, match="quadrature_points = 1000000"):
        cdpr.load("paper-case1").override({"massive.quadrature_points": 1_000_000})
    with pytest.raises(ScenarioError, match="shape_every"):
        cdpr.load("paper-case1").override({"simulation.shape_every": 10**12})


PEAK = textwrap.dedent(
    """
    import os, sys
    from helpers import invoke
    from cdpr import memory
    from cdpr.recording import Recording
    import cdpr

    def resident(field):
        with open("/proc/self/status") as file:
            for line in file:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) * 1024

    def run(out, plant, changes):
        args = ["run", "paper-case1", "--plant", plant, "--no-check", "--out", out]
        for key, value in changes.items():
            args += ["--set", f"{key}={value}"]
        assert invoke(*args).exit_code == 0

    plant, changes = sys.argv[1], eval(sys.argv[2])
    run(sys.argv[3] + "/warm", plant, {"simulation.duration": 0.5})
    with open("/proc/self/clear_refs", "w") as file:  # the peak restarts from the present
        file.write("5")
    base = resident("VmRSS")
    run(sys.argv[3] + "/big", plant, changes)
    highest = resident("VmHWM")  # the kernel's own peak: exact, whatever the machine's load
    scenario = cdpr.load("paper-case1").override(changes)
    rec = Recording.of(scenario, scenario.duration)
    need = memory.estimate(4, rec.rows, rec.shape_rows, rec.shape_points)
    need = need.times(2 if plant == "both" else 1)
    print(highest - base, need.ticks + need.shapes)
    """
)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("plant", "changes"),
    [
        (
            "both",
            {
                "simulation.duration": 12.0,
                "simulation.shape_points": 200,
                "simulation.shape_every": 1,
            },
        ),
        ("massless", {"simulation.duration": 100.0, "simulation.shape_every": 1_000_000}),
    ],
)
def test_a_run_takes_no_more_than_its_estimate(plant, changes, tmp_path):
    """Peak resident memory of a large run (its files and figures included; the kernel's
    high-water mark, reset before the run), above the resident memory before it (after a
    small run, numba's compiling done): at most the estimate of what it records, at least a
    third of it (measured 0.71–0.73: the estimate is not vacuous)."""
    done = subprocess.run(
        [sys.executable, "-c", PEAK, plant, repr(changes), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        cwd=str(__import__("pathlib").Path(__file__).parent),
    )
    assert done.returncode == 0, done.stderr[-2000:]
    growth, estimate = map(int, done.stdout.split()[-2:])
    assert estimate / 3 < growth <= estimate, (growth, estimate)


def test_the_reliability_notes_figures_that_follow_from_the_code():
    """docs/reliability.md's figures that the code fixes (its measured peaks and times are
    records of the commands it names): the 1 mm grid of case 1 and its size, the orientation
    count, the worker bound, the map estimates of the three measured maps (1 KiB a pose plus
    256 MiB), the vector-cell limit, the facet normals of 64 planar cables, the 3 MiB of
    case 1's recorded ticks, and case 2's check of 2 971 ticks."""
    import math
    import re

    import numpy as np

    from cdpr.plots.workspace import VECTOR_CELLS
    from cdpr.workers import WORKERS_PER_CORE
    from cdpr.workspace.feasibility import _normals
    from cdpr.workspace.grid import MAX_POSES, GridPlan, plan_grid

    text = flat_text(DOCS / "reliability.md")
    case1, case2 = cdpr.load("paper-case1"), cdpr.load("paper-case2")
    with pytest.raises(ValueError) as refused:  # the 1 mm grid of case 1, refused
        plan_grid(case1.make_robot(), 0.001, np.array([0.0]))
    said = str(refused.value).split(": ", 1)[1].removesuffix(" (or a smaller region)")
    assert f"(`--step = 0.001: {said}`)" in text
    total, y, z = (int(n.replace(" ", "")) for n in re.findall(r"[\d ]*\d", said)[:3])
    assert total == y * z and f"more than the {spaced(MAX_POSES)} a map may have" in said
    done = invoke("workspace", "paper-case1", "--orientation=0:0.1:182", "--no-frequencies")
    assert done.exit_code == 2 and "between 1 and 181" in done.output
    assert "within (−π/2, π/2), at most 181;" in text
    assert f"a whole number from 1 to {WORKERS_PER_CORE} × this machine's cores" in text
    plans = [GridPlan(((0.0, 1.0), (0.0, 1.0)), 1.0, np.zeros(1), (n, 1)) for n in MEASURED_MAPS]
    estimates = [plan.memory / 2**20 for plan in plans]  # the map's own estimate
    told = f"against estimates of {estimates[0]:.0f} MiB, {estimates[1]:.0f} MiB and "
    assert told + f"{estimates[2] / 1024:.1f} GiB" in text
    assert f"Maps of more than {spaced(VECTOR_CELLS)} cells" in text
    W = np.random.default_rng(0).normal(size=(3, 64))
    assert f"{spaced(_normals(W)[0].shape[-2])} facet normals × 64 cables" in text
    ticks = math.ceil(case1.duration / case1.controller.sample_time) + 1
    recorded = 5 * ticks * (8 * (10 + 4 * 4) + 1 + 4)  # five copies of every tick's numbers
    assert f"the {recorded / 2**20:.0f} MiB of ticks blamed" in text
    steps = math.ceil(case2.duration / case2.controller.sample_time) + 1
    assert f"(paper case 2 with 64 anchors and attachments, {spaced(steps)} ticks)" in text


MEASURED_MAPS = (151_081, 602_361, 938_125)
"""The poses of the three maps whose traced peaks docs/reliability.md records."""
