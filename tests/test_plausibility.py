"""Plausibility before work (issue 24): what a run will take, printed by validate and check
against the free memory and disk; scales that point to a unit slip flagged with the slip
named; the pre-flight check bounded in time and saying how long it takes."""

import math
import time

import numpy as np
import pytest
from helpers import DOCS, e_notation, flat_text, in_words, invoke, spaced

import cdpr
from cdpr import memory, plausibility
from cdpr.robot import GRAVITY

GIB = 2**30

FACADE_MM = """
name = "facade-mm"
description = "a facade robot of 12 × 8 m, written in millimetres"

[robot]
anchors = [[0.0, 0.0], [12000.0, 0.0], [12000.0, 8000.0], [0.0, 8000.0]]
attachments = [[-250.0, -250.0], [250.0, -250.0], [250.0, 250.0], [-250.0, 250.0]]
mass = 20.0
inertia = 0.833

[cables]
EA = 150360.0
rhoA = 4.19e-2
f_min = 500.0
f_max = 4000.0

[trajectory]
path = "line"
start = [3000.0, 2000.0]
end = [9000.0, 6000.0]
v_max = 1.2
a_max = 2.0
j_max = 10.0
"""


@pytest.fixture
def facade_mm(tmp_path):
    path = tmp_path / "facade-mm.toml"
    path.write_text(FACADE_MM)
    return path


@pytest.fixture
def eight_gib_free(monkeypatch):
    monkeypatch.setattr(memory, "available_bytes", lambda: 8 * GIB)


def warnings_of(output: str) -> list[str]:
    return [line for line in output.splitlines() if line.startswith("warning: ")]


@pytest.mark.parametrize("free_gib", [16, 8])
def test_the_millimetre_frame_is_flagged_or_refused_at_validate_within_a_second(
    facade_mm, free_gib, monkeypatch
):
    """The longest cable at the start pose runs from (3250, 2250) to the anchor (12000, 8000):
    10 469 m; it sags w l / (8 f_max) = 0.0419 · 9.81 · 10 469 / 32 000 = 13.4 % of itself.
    The EE's inertia is that of a plate √(6 · 0.833 / 20) = 0.5 m across, the attachments
    span 500 m: a factor 1000, millimetres."""
    monkeypatch.setattr(memory, "available_bytes", lambda: free_gib * GIB)
    began = time.perf_counter()
    done = invoke("validate", str(facade_mm))
    elapsed = time.perf_counter() - began
    assert elapsed < 1.0, (elapsed, done.output)  # the promise; measured 0.02-0.16 s idle
    if free_gib == 8:  # 6 011 054 ticks × 5 copies × 213 B = 6.0 GiB, 7.2 GiB in all
        assert done.exit_code == 2 and "recorded ticks 6.0 GiB" in done.output
        assert "more than the 8.0 GiB this machine has free" in done.output
        assert "; first see robot.anchors: the frame spans 12000 × 8000 m" in done.output
        assert "lengths in millimetres?" in done.output
        return
    assert done.exit_code == 0, done.output
    (frame, motion) = warnings_of(done.output)
    longest = math.hypot(12000 - 3250, 8000 - 2250)
    sag = 4.19e-2 * GRAVITY * longest / (8 * 4000)
    assert frame.startswith("warning: robot.anchors: the frame spans 12000 × 8000 m")
    assert f"sags {100 * sag:.3g} % of its length" in frame
    assert "lengths in millimetres? cdpr reads metres (12 × 8 m if so" in frame
    assert "0.5 m plate's" in frame and "robot.scale = 0.001" in frame
    assert "lengths in millimetres?" in motion and "1.67 h" in motion
    scenario = cdpr.load(facade_mm)  # the cables' weight: ρA Σ l at the start pose
    robot, start = scenario.make_robot(), scenario.make_trajectory()(0.0)[0]
    lengths = np.linalg.norm(robot.anchors - start[:2] - robot.attachments, axis=1)
    weight = 4.19e-2 * lengths.sum()
    assert f"the cables weigh {weight:.0f} kg, {weight / 20:.1f} times the 20 kg EE" in frame
    assert "the EE is 500 m across" in frame  # the attachments' square, 500 m a side
    assert " ".join(frame.split()) in flat_text(DOCS / "workspace.md")  # the doc's example


def test_the_paper_case_1_figures_beside_each_scale_warning():
    """docs/workspace.md gives case 1's value of each frame scale it warns on: the longest
    cable's sag at f_max, ρA g l / (8 f_max), as a share of its length; the cables' weight
    over the EE's, ρA Σ l / M; the attachments' extent over the side of the plate of the EE's
    inertia, √(6 J / M); each computed here from the chords at the start pose."""
    scenario = cdpr.load("paper-case1")
    robot, start = scenario.make_robot(), scenario.make_trajectory()(0.0)[0]
    lengths = np.linalg.norm(robot.anchors - start[:2] - robot.attachments, axis=1)
    rho_a, mass = scenario.cables.rhoA, scenario.robot.mass
    sag = rho_a * GRAVITY * lengths.max() / (8 * scenario.cables.f_max)
    weight = rho_a * lengths.sum() / mass
    extent = np.ptp(robot.attachments, axis=0).max()
    size = extent / math.sqrt(6 * scenario.robot.inertia / mass)
    text = flat_text(DOCS / "workspace.md")
    assert f"(the paper's case 1: {100 * sag:.2f} %)" in text
    assert f"(case 1: {weight:.2f})" in text and f"(case 1: {size:.1f})" in text


def test_the_documented_thresholds_and_the_facades_check_stride(facade_mm):
    """docs/workspace.md's thresholds are the code's, and the facade robot's check replays
    one tick in ceil(steps / 50 000), its ticks one at t = 0 and one per 1 ms step after it
    until the end of its duration."""
    from cdpr.preflight import CONDITION_ADVICE, FREQUENCY_POSES
    from cdpr.robot import SINGULAR_CONDITION

    text = flat_text(DOCS / "workspace.md")
    assert f"where the condition number passes {e_notation(SINGULAR_CONDITION)}" in text
    assert f"above {CONDITION_ADVICE:.0f} it is reported as advice" in text
    assert f"the check has at most {spaced(plausibility.PYTHON_FACE_TICKS)} ticks" in text
    assert f"At {in_words(FREQUENCY_POSES)} poses along the path" in text
    scenario = cdpr.load(facade_mm)
    steps = math.ceil(scenario.duration / scenario.controller.sample_time)  # ticks after t = 0
    ticks, stride = steps + 1, -(-steps // plausibility.CHECK_TICKS)
    assert plausibility.check_stride(scenario) == stride
    assert f"{spaced(ticks)} ticks, checks one tick in {stride}," in text


def test_a_run_warns_of_the_same_slips_before_it_starts(facade_mm, tmp_path, monkeypatch):
    """A run of 1 s of the millimetre frame (the warning is the frame's, not the motion's)."""
    monkeypatch.setattr(memory, "available_bytes", lambda: 16 * GIB)
    out = tmp_path / "o"
    done = invoke("run", str(facade_mm), "--duration", "1", "--no-check", "--out", str(out))
    assert done.exit_code == 0, done.output
    (frame,) = warnings_of(done.output)
    assert frame.startswith("warning: robot.anchors: the frame spans 12000 × 8000 m")


def test_too_many_ticks_name_the_slip_too(facade_mm):
    """At v_max = 0.5 m/s the 7 211 m path takes 14 422 s: 1.4e7 ticks, beyond 1e7."""
    with pytest.raises(cdpr.ScenarioError, match="at most 1e[+]07 are allowed; first see robot"):
        cdpr.load(str(facade_mm)).override({"trajectory.v_max": 0.5})


def test_the_same_robot_in_metres_raises_no_flag(facade_mm):
    mm = cdpr.load(str(facade_mm))
    metres = {
        "robot.anchors": (np.array(mm.robot.anchors) / 1000).tolist(),
        "robot.attachments": (np.array(mm.robot.attachments) / 1000).tolist(),
        "trajectory.start": [3.0, 2.0],
        "trajectory.end": [9.0, 6.0],
    }
    assert plausibility.unlikely(mm.override(metres)) == []
    for name in ("paper-case1", "paper-case2", "examples/waypoints.toml"):
        assert plausibility.unlikely(cdpr.load(name)) == [], name


@pytest.mark.parametrize(
    ("changes", "key", "slip"),
    [
        (  # 4 cables of about 20.6 m at 41.9 kg/m: 3 450 kg, 172 times the 20 kg EE
            {"cables.rhoA": 41.9},
            "cables.rhoA",
            "cables.rhoA = 41.9 kg/m in g/m?",
        ),
        (  # √(6 · 833 000 / 20) = 500 m, for an EE of 0.5 m
            {"robot.inertia": 833_000.0},
            "robot.inertia",
            "is a 500 m plate's: robot.inertia in other units?",
        ),
        (  # a frame of 4 000 × 1 000 m and an EE of 50 m, 100 times its plate: centimetres
            {"robot.scale": 100.0},
            "robot.anchors",
            "lengths in centimetres? cdpr reads metres (40 × 10 m if so; robot.scale = 0.01",
        ),
    ],
)
def test_a_frame_slip_is_named_by_what_disagrees(changes, key, slip):
    (flag,) = plausibility.unlikely(cdpr.load("paper-case1").override(changes))
    assert flag.key == key and slip in flag.message, flag


@pytest.mark.parametrize(
    ("changes", "key", "slip"),
    [
        ({"trajectory.hold": 4000.0}, "trajectory.hold", "hold in milliseconds?"),
        ({"simulation.duration": 5000.0}, "simulation.duration", "in milliseconds?"),
        (
            {"trajectory.v_max": 0.004},
            "trajectory.v_max",
            "15.71 m path at trajectory.v_max = 0.004 m/s: v_max too low?",
        ),
    ],
)
def test_a_motion_of_hours_is_flagged_naming_its_cause(changes, key, slip, eight_gib_free):
    """Paper case 1's circle is 2π · 2.5 = 15.71 m long; each change makes the run last
    more than an hour (3 600 s)."""
    (flag,) = plausibility.unlikely(cdpr.load("paper-case1").override(changes))
    assert flag.key == key and slip in flag.message, flag


def test_a_motion_of_just_under_an_hour_is_not_flagged(eight_gib_free):
    """The circle takes 1.975 s: with 3 598.5 s of hold the run lasts 3 600.475 s, with
    3 597.5 s 3 599.475 s."""
    case1 = cdpr.load("paper-case1")
    assert plausibility.unlikely(case1.override({"trajectory.hold": 3598.5}))
    assert not plausibility.unlikely(case1.override({"trajectory.hold": 3597.5}))


@pytest.mark.parametrize(("f_max", "flagged"), [(400.0, True), (500.0, False)])
def test_tensions_that_cannot_hold_the_ee_are_flagged(f_max, flagged):
    """Paper case 1 at its start pose (22.5, 5): the upper cables leave (22.75, 5.25) and
    (22.25, 5.25) for (40, 10) and (0, 10), with vertical shares 4.75/17.89 and 4.75/22.75;
    the lower ones point down by as much. At most (f_max − f_min) · 0.4743 N lift the EE:
    187.8 N for f_max = 400 N, f_min = 4 N, below its 196.2 N weight; 235 N for 500 N."""
    lift = (f_max - 4.0) * (4.75 / math.hypot(17.25, 4.75) + 4.75 / math.hypot(22.25, 4.75))
    scenario = cdpr.load("paper-case1").override({"cables.f_max": f_max, "cables.f_min": 4.0})
    flags = plausibility.unlikely(scenario)
    assert bool(flags) is flagged
    if flagged:
        (flag,) = flags
        assert flag.key == "cables.f_max"
        assert f"lift at most {lift:.4g} N" in flag.message, flag.message
        assert "weight 196.2 N" in flag.message and "in kN?" in flag.message


def test_validate_prints_ticks_memory_and_files_against_what_is_free(tmp_path, monkeypatch):
    """Paper case 1: 2.975 s at 1 ms, 2 975 ticks; the estimates bound the files a run
    writes (measured here: the CSV is about 75 % of its bound)."""
    monkeypatch.setattr(memory, "available_bytes", lambda: 8 * GIB)
    monkeypatch.setattr(plausibility, "free_disk", lambda folder: 50 * GIB)
    done = invoke("validate", "paper-case1")
    assert done.exit_code == 0 and not warnings_of(done.output), done.output
    lines = done.output.splitlines()
    assert lines[1] == "ticks: 2,975 (2.975 s simulated, 2,976 recorded)"
    assert lines[2].startswith("memory: about 515 MiB") and lines[2].endswith("of 8.0 GiB free")
    assert lines[3].startswith("files: up to ") and "of 50 GiB free in cdpr-out" in lines[3]
    scenario = cdpr.load("paper-case1")
    planned = plausibility.plan(scenario, tmp_path)
    result = cdpr.simulate(scenario)
    netcdf = result.to_netcdf(tmp_path / "r.nc").stat().st_size
    csv = result.to_csv(tmp_path / "r.csv").stat().st_size
    assert 0.5 * planned.netcdf < netcdf <= planned.netcdf
    assert 0.5 * planned.csv < csv <= planned.csv


def test_files_that_will_not_fit_the_disk_are_refused_with_the_estimate(tmp_path, monkeypatch):
    monkeypatch.setattr(plausibility, "free_disk", lambda folder: 2**20)
    done = invoke("validate", "paper-case1")
    assert done.exit_code == 2
    assert "the run's files would take up to " in done.output and "1.0 MiB free" in done.output
    out = tmp_path / "o"
    done = invoke("run", "paper-case1", "--no-check", "--out", str(out))
    assert done.exit_code == 2 and "--out on another disk" in done.output
    assert not (out / "massless.nc").exists()


def test_a_long_check_replays_a_bounded_number_of_ticks_and_says_so(monkeypatch, eight_gib_free):
    """3 000 s at 1 ms: 3 000 001 ticks; ⌈3 000 000 / 50 000⌉ = 60, so one tick in 60 is
    checked: 50 001 ticks at 0.06 s (the check of all ticks took about 17 minutes here)."""
    from cdpr.workspace import feasibility

    seen = []
    margin = feasibility.tension_margin

    def counted(W, *args, **kwargs):
        seen.append(len(W))
        return margin(W, *args, **kwargs)

    monkeypatch.setattr(feasibility, "tension_margin", counted)
    began = time.perf_counter()
    done = invoke("check", "paper-case1", "--duration", "3000")
    elapsed = time.perf_counter() - began
    assert done.exit_code in (0, 1), done.output
    assert "checks one tick in 60 of 3,000,001 (50,001 ticks" in done.output
    assert "controller.sample_time = 0.06 s): about " in done.output
    assert seen == [50_001]
    assert elapsed < 180, elapsed  # measured 30 s on two busy cores


def test_the_check_of_more_cables_replays_fewer_ticks():
    """A tick's work grows with the cables: 50 000 ticks of 4 cables, 25 000 of 8. For
    120 000 ticks: one in ⌈120 000 / 50 000⌉ = 3 for paper case 1, ⌈120 000 / 25 000⌉ = 5
    for the gallery's eight cables."""
    for name, stride in (("paper-case1", 3), ("examples/gallery/eight-cables.toml", 5)):
        scenario = cdpr.load(name)
        seconds = 120_000 * scenario.controller.sample_time
        longer = scenario.override({"simulation.duration": seconds})
        assert plausibility.check_stride(longer) == stride


@pytest.mark.parametrize(
    ("kind", "cached", "seconds"),
    [
        # 2 976 ticks of case 1 (4 cables): a first check compiles, 8 s + 0.35 ms a tick
        ("pid", (), 8.0 + 2976 * 0.35e-3),
        # its kernels cached: 1 s + 0.08 ms a tick, the needs by the Python face 1.1 ms a tick
        ("pid", ("replay", "jacobian", "pid_step"), 1.0 + 2976 * (0.08e-3 + 1.1e-3)),
        ("pid", ("replay", "jacobian", "pid_step", "model_based_step"), 1.0 + 2976 * 0.08e-3),
        # the scenario's own controller not compiled yet: the check compiles it
        ("compensated", ("replay", "jacobian", "pid_step"), 8.0 + 2976 * 0.35e-3),
        ("model-based", ("replay", "jacobian", "pid_step"), 8.0 + 2976 * 0.35e-3),
        # a user's controller: compiled in each process (or run in Python)
        ("python:ctl:make", ("replay", "jacobian", "model_based_step"), 8.0 + 2976 * 0.35e-3),
    ],
)
def test_the_checks_time_is_estimated_by_what_numbas_cache_holds(
    monkeypatch, kind, cached, seconds
):
    """The plan line says what a check will take by what it will compile: a warm check of
    case 1 took 0.6 s here, a first one 9 s on two busy cores (the constants' docstrings)."""
    from cdpr.kernels import cache

    monkeypatch.setattr(cache, "has_entries", lambda kernel: kernel.py_func.__name__ in cached)
    assert plausibility.check_seconds(2976, 4, kind) == pytest.approx(seconds, rel=1e-12)
    if kind == "pid":
        line = plausibility.check_plan(cdpr.load("paper-case1"))
        assert line.endswith(f"about {seconds:.0f} s"), line


def test_the_csv_bound_holds_case_1s_longest_number(tmp_path):
    """docs/workspace.md: the CSV's 25 characters a number bound the longest number of case 1's
    massless result (each cell counted; the separators are the bound's slack)."""
    result = cdpr.simulate(cdpr.load("paper-case1"), "massless")
    path = result.to_csv(tmp_path / "case1.csv")
    lines = path.read_text().splitlines()[1:]
    longest = max(len(cell) for line in lines for cell in line.split(","))
    assert longest <= plausibility.CSV_FLOAT_BYTES
    told = f"longest numbers took {longest} in the paper's case 1 on the massless plant"
    assert told in flat_text(DOCS / "workspace.md")
