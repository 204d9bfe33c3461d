"""docs/workspace.md's table of the paper's two maps (`cdpr workspace`, case 1 at 0.25 m and
case 2 at 0.05 m), every figure but the wall time recomputed from the map's own functions on
the map's own grid, without evaluating all of it (the command takes 38 and 50 s on two cores):

- the massless rows on every pose (closed form, under a second);
- the sagging rows where sag can change the verdict: the poses whose massless margin is within
  BAND of zero (sag moves the margin by at most 20 N there, and 100 poses sampled beyond
  the band keep their sign: a pose farther out keeps it), and the largest margin among the 30
  poses of largest massless margin (sag moves those by less than half the 35 N between the
  first and the 30th);
- the lowest frequencies at the pose the table names, against its eight neighbours (a local
  check: the map's minimum over all poses is the command's).
Each figure is formatted with the digits the table gives it, so the tolerance is half a unit of
its last digit."""

from pathlib import Path

import numpy as np
import pytest
from helpers import flat_text, rounded_up, table_cells
from map_checks import lowest_at, massless_map, sagging_feasible

import cdpr
from cdpr.workspace.grid import STATICS_MODES, evaluate_poses

WORKSPACE_MD = Path(__file__).parents[1] / "docs" / "workspace.md"
MAPS = [("paper-case1", 0.25, 0), ("paper-case2", 0.05, 1)]


def documented_table() -> dict[str, tuple[str, str]]:
    """{row label: (case 1's cell, case 2's cell)} of the table headed '| | case 1 (0.25 m) |'."""
    text = WORKSPACE_MD.read_text()
    lines = text.split("| | case 1 (0.25 m) | case 2 (0.05 m) |\n", 1)[1].splitlines()
    rows = {}
    for line in lines[1:]:
        if not line.startswith("|"):
            break
        label, one, two = table_cells(line)
        rows[label] = (one, two)
    return rows


@pytest.mark.parametrize(("case", "step", "column"), MAPS)
def test_the_feasible_areas_and_the_largest_margin(case, step, column):
    cells = {label: row[column] for label, row in documented_table().items()}
    scenario, poses, margin = massless_map(case, step)
    cell = step**2
    assert cells["poses"] == str(len(poses))
    if column == 0:  # the README quotes case 1's map too
        readme = flat_text(WORKSPACE_MD.parents[1] / "README.md")
        assert f"Case 1 at {step:g} m ({len(poses)} poses)" in readme
    massless = margin >= 0
    assert cells["feasible, massless cables"] == f"{massless.sum() * cell:.2f} m²"
    sagging, change = sagging_feasible(scenario, poses, margin)
    if column == 0:
        assert f"where it moves the margin by at most {rounded_up(change, 0)} N" in flat_text(
            WORKSPACE_MD
        )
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


def test_the_prose_after_the_table_is_the_tables():
    """The sentences after docs/workspace.md's table of the two maps quote its cells: case 1's
    lowest EE frequency beside the default bandwidth, 10 rad/s / 2π; the largest change of the
    feasible area and the largest share of the area sag moves in or out, rounded up."""
    rows = documented_table()
    text = flat_text(WORKSPACE_MD)
    lowest = rows["lowest EE frequency (quasi-static cables)"][0].split(" Hz at ")[0]
    bandwidth = f"{10 / (2 * np.pi):.2f} Hz"
    assert (
        f"lowest EE frequency, {lowest} Hz, is about the bandwidth of its default "
        f"controller, {bandwidth}" in text
    )
    change, moved = [], []
    for column in (0, 1):
        massless, sagging = (
            float(rows[f"feasible, {kind} cables"][column].removesuffix(" m²"))
            for kind in ("massless", "sagging")
        )
        only = rows["massless only / sagging only"][column].removesuffix(" m²").split(" / ")
        change.append(abs(sagging - massless) / massless)
        moved.append(sum(float(v) for v in only) / massless)
    assert f"Sag changes the feasible area by at most {rounded_up(100 * max(change), 1)} %" in text
    assert f"of the region is at most {rounded_up(100 * max(moved), 1)} % of it" in text


FREQUENCY_ROWS = {
    "lowest coupled frequency": "frequencies",
    "lowest EE frequency (quasi-static cables)": "ee_frequency",
    "lowest cable frequency (EE held)": "cable_frequency",
}


@pytest.mark.parametrize(("case", "step", "column"), MAPS)
def test_the_lowest_frequencies_where_the_table_puts_them(case, step, column):
    """Over the poses feasible with sagging cables, as the map takes its minimum."""
    scenario = cdpr.load(case)
    for label, name in FREQUENCY_ROWS.items():
        cell = documented_table()[label][column]
        hertz, where = cell.split(" Hz at ")
        y, z = (float(v) for v in where.strip("() m").split(", "))
        value = lowest_at(scenario, step, y, z, name)
        assert f"{value:.{len(hertz.partition('.')[2])}f}" == hertz, (label, value)
