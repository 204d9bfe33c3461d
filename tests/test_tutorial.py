"""docs/tutorial.md runs as written, in order, in an empty folder: its TOML blocks are saved
under the name on their first line, its shell lines run as `cdpr` commands, its Python blocks
run in one namespace; the numbers it quotes are the numbers the runs give."""

import math
import re
import shlex
from pathlib import Path

import numpy as np
import pytest
from helpers import flat_text, invoke

import cdpr

pytestmark = pytest.mark.xdist_group("tutorial")  # one worker walks it once

TUTORIAL = Path(__file__).parents[1] / "docs" / "tutorial.md"


def steps() -> list[tuple[str, str]]:
    return re.findall(r"```(toml|sh|python)\n(.*?)```", TUTORIAL.read_text(), flags=re.S)


@pytest.fixture(scope="module")
def walked(tmp_path_factory):
    """The folder after every step of the tutorial."""
    import os

    folder = tmp_path_factory.mktemp("tutorial")
    cwd = os.getcwd()
    os.chdir(folder)
    namespace: dict = {}
    try:
        for language, text in steps():
            if language == "toml":
                name = text.splitlines()[0].lstrip("# ").strip()
                Path(name).write_text(text)
            elif language == "sh":
                for line in text.splitlines():
                    args = shlex.split(line, comments=True)
                    assert args[0] == "cdpr", line
                    done = invoke(*args[1:])
                    # 0 for each: its two checks find no problem, as the text says (a
                    # check that finds one exits 1)
                    assert done.exit_code == 0, (line, done.output[-2000:])
            else:
                exec(compile(text, str(TUTORIAL), "exec"), namespace)
    finally:
        os.chdir(cwd)
    return folder


@pytest.mark.slow
def test_the_tutorial_runs_and_writes_what_it_says(walked):
    assert (walked / "three-cables-map" / "workspace-feasible.png").is_file()
    for name in ("comparison-path.png", "comparison-shapes.png", "massive.csv-metadata.json"):
        assert (walked / "cdpr-out" / "three-cables" / name).is_file(), name
    assert (walked / "three-cables-error.png").is_file()
    assert (walked / "rhoA" / "summary.csv").is_file()


def _error_mm(path: Path) -> float:
    return 1e3 * cdpr.Result.load(path).max_tracking_error


@pytest.mark.slow
@pytest.mark.parametrize(
    ("result", "quoted"),
    [
        ("cdpr-out/three-cables/massless.nc", "about 0.03 mm on massless cables"),
        ("cdpr-out/three-cables/massive.nc", "29 mm\non massive ones"),
        ("three-cables-mb/massive.nc", "about 0.06 mm"),
        ("cdpr-out/six-cables/massless.nc", "0.16 mm massless"),
        ("cdpr-out/six-cables/massive.nc", "6.7 mm massive"),
        ("six-cables-compensated/massive.nc", "compensated controller's\n0.03 mm"),
    ],
)
def test_the_numbers_the_tutorial_quotes(walked, result, quoted):
    text = TUTORIAL.read_text()
    assert quoted in text
    value = float(re.search(r"(\d+(\.\d+)?) mm", quoted).group(1))
    digits = len(quoted.split(" mm")[0].split(".")[-1]) if "." in quoted.split(" mm")[0] else 0
    assert round(_error_mm(walked / result), digits) == pytest.approx(value)


@pytest.mark.slow
def test_what_the_tutorial_says_of_the_spatial_robot(walked):
    """Section 8: the tracking and orientation errors it quotes on both plants, the 20° turn,
    the cable-shape figure and the map's clearance."""
    folder = walked / "cdpr-out" / "hall-camera"
    result = cdpr.Result.load(folder / "massless.nc")
    massive = cdpr.Result.load(folder / "massive.nc")
    text = flat_text(TUTORIAL)
    assert "circle to 0.16 mm and the orientation to 0.05° while the platform turns its 20°" in text
    assert round(1e3 * result.max_tracking_error, 2) == 0.16
    assert round(float(np.degrees(result.orientation_error.max())), 2) == 0.05
    error, angle = 1e3 * massive.max_tracking_error, np.degrees(massive.orientation_error.max())
    assert f"out of it) to {error:.1f} mm and {angle:.1f}°." in text
    assert (folder / "comparison-shapes.png").is_file()
    from cdpr.orientation import rpy_deg

    assert rpy_deg(result.pose[-1, 3:])[0, 2] == pytest.approx(20.0, abs=0.05)
    from cdpr.workspace.spatial import SpatialMap

    summary = SpatialMap.load(walked / "hall-camera-map" / "workspace.nc").summary()
    assert summary["interfering_poses"] == 0 and round(summary["cable_distance"], 2) == 0.01
    assert (walked / "hall-camera-map" / "workspace-levels.png").is_file()


def test_what_the_tutorial_says_of_the_compensated_controller():
    """Section 5: the compensated controller's error on the three-cable robot's massive
    plant, its clamped ticks, and the ticks the check finds it clamping on the reference."""
    from cdpr.preflight import check

    block = next(text for language, text in steps() if language == "toml")
    scenario = cdpr.scenario.from_toml(block).override({"controller.kind": "compensated"})
    run = cdpr.simulate(scenario, "massive")
    (clamped,) = [r[2] for r in check(scenario, frequencies=False).table if "compensated" in r[0]]
    text = flat_text(TUTORIAL)
    assert f"gets {1e3 * run.max_tracking_error:.0f} mm on this robot" in text
    assert f"clamp at f_min on {run.infeasible_ticks} ticks of the run" in text
    assert f"finds {clamped.split()[0]} on the reference" in text


def test_what_the_tutorial_says_of_the_checks_frequencies():
    """Section 1: both lowest natural frequencies [Hz] of the three-cable robot are above 3×
    its loop's bandwidth, ωn = 3 rad/s = 3 / 2π = 0.477 Hz, the EE's is the 2.2 Hz the
    tutorial quotes, and the check does not warn."""
    from cdpr.preflight import check

    block = next(text for language, text in steps() if language == "toml")
    report = check(cdpr.scenario.from_toml(block))
    text = flat_text(TUTORIAL)
    assert "2.2 Hz, is well above the loop's bandwidth (ωn = 3 rad/s, 0.48 Hz)" in text
    rows = {row[0]: float(row[1]) for row in report.table if "[Hz]" in row[0]}
    assert len(rows) == 2 and min(rows.values()) > 3 * 3 / (2 * math.pi)
    assert round(rows["lowest natural frequency, EE on quasi-static cables [Hz]"], 1) == 2.2
    assert all(f.kind != "resonance" for f in report.findings)
