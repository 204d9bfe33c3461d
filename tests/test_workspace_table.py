"""docs/workspace.md's table of the paper's two maps (`cdpr workspace`, case 1 at 0.25 m and
case 2 at 0.05 m), every figure but the wall time recomputed from the map's own functions on
the map's own grid, without evaluating all of it (the command takes 38 and 50 s on two cores):

- the massless rows on every pose (closed form, under a second);
- the sagging rows where sag can change the verdict: the poses whose massless margin is within
  BAND of zero (sag moves the margin by at most 19 N there, measured below, so a pose farther
  out keeps its sign), and the largest margin among the 30 poses of largest massless margin
  (sag moves those by at most 11 N, less than the 35 N between the first and the 30th);
- the lowest frequencies at the pose the table names, against its eight neighbours (a local
  check: the map's minimum over all poses is the command's).
Each figure is formatted with the digits the table gives it, so the tolerance is half a unit of
its last digit."""

from pathlib import Path

import numpy as np
import pytest

import cdpr
from cdpr.workspace import tension_margin
from cdpr.workspace.grid import SHORTEST_CHORD, STATICS_MODES, evaluate_poses, make_grid

WORKSPACE_MD = Path(__file__).parents[1] / "docs" / "workspace.md"
BAND = 50.0  # [N]
MAPS = [("paper-case1", 0.25, 0), ("paper-case2", 0.05, 1)]


def documented_table() -> dict[str, tuple[str, str]]:
    """{row label: (case 1's cell, case 2's cell)} of the table headed '| | case 1 (0.25 m) |'."""
    text = WORKSPACE_MD.read_text()
    lines = text.split("| | case 1 (0.25 m) | case 2 (0.05 m) |\n", 1)[1].splitlines()
    rows = {}
    for line in lines[1:]:
        if not line.startswith("|"):
            break
        label, one, two = (cell.strip() for cell in line.strip().strip("|").split("|"))
        rows[label] = (one, two)
    return rows


def massless_map(case: str, step: float):
    """The map's grid, its poses and the massless tension margin at each [N] (NaN where a
    cable is too short to evaluate, as the map does)."""
    scenario = cdpr.load(case)
    robot = scenario.make_robot()
    poses = make_grid(robot, step, 0.0).poses()
    span = np.ptp(robot.anchors, axis=0).max()
    reach = robot.chord_lengths_along(poses).min(axis=1) >= SHORTEST_CHORD * span
    W = np.array(
        [
            robot.structure_matrix(p) if ok else np.eye(3, robot.n_cables)
            for p, ok in zip(poses, reach, strict=True)
        ]
    )
    wrench = np.array([0.0, robot.mass * scenario.simulation.gravity, 0.0])
    margin = tension_margin(W, wrench, scenario.cables.f_min, scenario.cables.f_max).margin
    return scenario, poses, np.where(reach, margin, np.nan)


@pytest.mark.parametrize(("case", "step", "column"), MAPS)
def test_the_feasible_areas_and_the_largest_margin(case, step, column):
    cells = {label: row[column] for label, row in documented_table().items()}
    scenario, poses, margin = massless_map(case, step)
    cell = step**2
    assert cells["poses"] == str(len(poses))
    massless = margin >= 0
    assert cells["feasible, massless cables"] == f"{massless.sum() * cell:.2f} m²"
    band = np.abs(margin) < BAND
    sag = evaluate_poses(scenario, poses[band], STATICS_MODES, False)["margin_massive"]
    assert np.nanmax(np.abs(sag - margin[band])) < BAND / 2  # the band holds every change
    sagging = massless.copy()
    sagging[band] = sag >= 0
    assert cells["feasible, sagging cables"] == f"{sagging.sum() * cell:.2f} m²"
    only = cells["massless only / sagging only"].removesuffix(" m²").split(" / ")
    decimals = len(only[0].partition(".")[2])
    assert only == [
        f"{(massless & ~sagging).sum() * cell:.{decimals}f}",
        f"{(sagging & ~massless).sum() * cell:.{decimals}f}",
    ]
    top = np.argsort(-np.nan_to_num(margin, nan=-np.inf))[:30]
    sag_top = evaluate_poses(scenario, poses[top], STATICS_MODES, False)["margin_massive"]
    assert np.abs(sag_top - margin[top]).max() < (margin[top[0]] - margin[top[-1]]) / 2
    assert cells["largest tension margin, sagging cables"] == f"{sag_top.max():.0f} N"


FREQUENCY_ROWS = {
    "lowest coupled frequency": "frequencies",
    "lowest EE frequency (quasi-static cables)": "ee_frequency",
    "lowest cable frequency (EE held)": "cable_frequency",
}


@pytest.mark.parametrize(("case", "step", "column"), MAPS)
def test_the_lowest_frequencies_where_the_table_puts_them(case, step, column):
    """Over the poses feasible with sagging cables, as the map takes its minimum."""
    scenario = cdpr.load(case)
    poses = make_grid(scenario.make_robot(), step, 0.0).poses()
    for label, name in FREQUENCY_ROWS.items():
        cell = documented_table()[label][column]
        hertz, where = cell.split(" Hz at ")
        y, z = (float(v) for v in where.strip("() m").split(", "))
        near = (np.abs(poses[:, 0] - y) < 1.01 * step) & (np.abs(poses[:, 1] - z) < 1.01 * step)
        found = evaluate_poses(scenario, poses[near], STATICS_MODES, True)
        values = found[name][:, 0] if name == "frequencies" else found[name]
        feasible = found["margin_massive"] >= 0
        (at,) = np.flatnonzero((poses[near][:, 0] == y) & (poses[near][:, 1] == z))
        assert feasible[at], label
        assert f"{values[at]:.{len(hertz.partition('.')[2])}f}" == hertz, (label, values[at])
        assert values[at] <= values[feasible].min(), (label, values[feasible])
