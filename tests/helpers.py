"""Scenario transformations shared by the tests."""

import contextlib
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest

import cdpr

DOCS = Path(__file__).parents[1] / "docs"


class Importable(NamedTuple):
    """A NamedTuple in an importable module that is not cdpr's (``test_examples``)."""

    a: float


def flat_text(path: Path) -> str:
    """A document's text with its line breaks (any run of white space) as one space: a figure
    quoted across a line break is found."""
    return " ".join(path.read_text().split())


def table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table of string cells, as the docs print them."""
    lines = [markdown_row(header), "|" + "---|" * len(header)]
    return "\n".join(lines + [markdown_row(row) for row in rows])


def markdown_row(cells: list[str]) -> str:
    """One row of a Markdown table: "| a | b |"."""
    return "| " + " | ".join(cells) + " |"


def below(value: float, bound: float) -> str:
    """A round-off level figure as the bound it stays under (its digits change with the
    compiled code's order of operations), or itself where it does not."""
    return f"< {bound:.0e}" if value < bound else f"{value:.1e}"


def assert_documented_row(document: str, cells: list[str], rtol: float = 0.0) -> None:
    """docs/``document`` holds this table row as computed now (a row of a table whose other
    rows other tests compute): word for word, or, with ``rtol`` > 0, its numbers within that
    relative difference [-] (for digits that move with the compiled code's last bits, which
    differ between processors) and the rest word for word."""
    row = markdown_row(cells)
    lines = (DOCS / document).read_text().splitlines()
    if rtol > 0.0:
        rows = [line.strip("|").split("|") for line in lines if line.startswith("|")]
        if any(_cells_near([c.strip() for c in r], cells, rtol) for r in rows):
            return
    assert row in lines, f"docs/{document} does not hold this row as computed now:\n{row}"


def _cells_near(shown: list[str], computed: list[str], rtol: float) -> bool:
    if len(shown) != len(computed):
        return False
    for a, b in zip(shown, computed, strict=True):
        try:
            x, y = float(a), float(b)
        except ValueError:
            if a != b:
                return False
        else:
            if not math.isclose(x, y, rel_tol=rtol):
                return False
    return True


def e_notation(value: float, decimals: int = 0) -> str:
    """A figure in e-notation as the docs write it: 1e-9, 2.9e-7, 1e8 (not 1e-09, 1e+08)."""
    mantissa, _, exponent = f"{value:.{decimals}e}".partition("e")
    return f"{mantissa}e{int(exponent)}"


def spaced(n: int) -> str:
    """A whole number as the docs write it, thousands apart: 10 000."""
    return f"{n:,}".replace(",", " ")


def in_words(n: int) -> str:
    """A count from one to ten as the docs write it in prose."""
    return ("one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")[n - 1]


def rounded_up_figure(value: float) -> str:
    """``value`` > 0 rounded up to two significant digits, as docs/model.md prints a bound
    ("3.5e-7")."""
    exponent = math.floor(math.log10(value))
    mantissa = math.ceil(value / 10**exponent * 10 - 1e-9) / 10
    if mantissa >= 10:
        mantissa, exponent = mantissa / 10, exponent + 1
    return f"{mantissa:.1f}e{exponent}"


def table_cells(line: str) -> list[str]:
    """The cells of one row of a Markdown table ("| a | b |" → ["a", "b"]), stripped."""
    return [cell.strip() for cell in line.strip().strip("|").split("|")]


def decimals(figure: str) -> int:
    """The decimals a document prints a figure with ("2.57" → 2, "156" → 0)."""
    return len(figure.partition(".")[2])


def as_printed(value: float, figure: str) -> bool:
    """``value`` printed with ``figure``'s decimals is ``figure``: they agree to half a unit of
    its last digit."""
    return f"{value:.{decimals(figure)}f}" == figure


def rounded_up(value: float, digits: int) -> str:
    """``value`` rounded up to ``digits`` decimals: the figure a bound "within …" may print."""
    return f"{math.ceil(value * 10**digits - 1e-9) / 10**digits:.{digits}f}"


def rounded_down(value: float, digits: int) -> str:
    """``value`` rounded down to ``digits`` decimals: the figure "at least …" may print."""
    return f"{math.floor(value * 10**digits + 1e-9) / 10**digits:.{digits}f}"


REPRODUCTION = pytest.mark.xdist_group("reproduction")
"""Mark of the tests that read the session's ``reproduction`` (conftest): under
pytest-xdist one worker runs them all, and the reproduction once."""

RESULT_ARRAYS = (
    "t",
    "pose",
    "velocity",
    "reference",
    "tensions_commanded",
    "tensions_end",
    "tensions_min",
    "tensions_max",
    "feasible",
    "slack",
    "shape_time",
    "shapes",
)
"""The array fields of a cdpr.Result."""

TENSION_SCALE = 4000.0
"""The scale of a tension in ``assert_same_run``'s tolerance [N] (the paper's f_max)."""


def assert_same_run(a, b, tol: float, pose_tol: float | None = None) -> None:
    """Two results agree: every recorded array to ``tol`` in SI units (tensions to ``tol`` ×
    ``TENSION_SCALE`` N), and the poses to ``pose_tol`` [m, rad] where given."""
    for name in RESULT_ARRAYS:
        x, y = np.asarray(getattr(a, name), float), np.asarray(getattr(b, name), float)
        assert x.shape == y.shape, name
        scale = TENSION_SCALE if name.startswith("tensions") else 1.0
        worst = np.abs(x - y).max(initial=0.0)
        assert worst <= tol * scale, f"{name}: {worst:.3g} > {tol * scale:.3g}"
    if pose_tol is not None:
        worst = np.abs(np.asarray(a.pose) - np.asarray(b.pose)).max(initial=0.0)
        assert worst <= pose_tol, f"pose: {worst:.3g} > {pose_tol:.3g}"


def made_result(t, pose, reference, cables: int = 4) -> cdpr.Result:
    """A result with the given time, pose and reference, and nothing else recorded."""
    ticks = len(t)
    return cdpr.Result(
        t=t,
        pose=pose,
        velocity=np.zeros((ticks, 3)),
        reference=reference,
        tensions_commanded=np.zeros((ticks, cables)),
        tensions_end=np.zeros((ticks, cables)),
        tensions_min=np.zeros((ticks, cables)),
        feasible=np.ones(ticks, dtype=bool),
        slack=np.zeros((ticks, cables), dtype=bool),
    )


def mirrored(scenario: cdpr.Scenario, axis_y: float) -> cdpr.Scenario:
    """The scenario mirrored about the vertical line y = axis_y (cable order kept)."""
    tr = scenario.trajectory
    anchors = [[2 * axis_y - y, z] for y, z in scenario.robot.anchors]
    attachments = [[-y, z] for y, z in scenario.robot.attachments]
    return scenario.override(
        {
            "robot.anchors": anchors,
            "robot.attachments": attachments,
            "trajectory.center": [2 * axis_y - tr.center[0], tr.center[1]],
            "trajectory.start_angle": np.pi - tr.start_angle,
            "trajectory.direction": "cw" if tr.direction == "ccw" else "ccw",
            "trajectory.orientation": -tr.orientation,
        }
    )


def permuted(scenario: cdpr.Scenario, order) -> cdpr.Scenario:
    """The scenario with cables renumbered: new cable k is old cable order[k]."""
    return scenario.override(
        {
            "robot.anchors": [scenario.robot.anchors[i] for i in order],
            "robot.attachments": [scenario.robot.attachments[i] for i in order],
        }
    )


def invoke(*args: str):
    """``cdpr ARGS`` in this process (Typer's runner; exceptions propagate)."""
    from typer.testing import CliRunner

    from cdpr.cli import app

    return CliRunner().invoke(app, list(args), catch_exceptions=False)


@contextlib.contextmanager
def dask_cluster(folder: Path, worker_folder: Path | None = None):
    """A Dask scheduler and one single-threaded worker, each a process of its own on
    127.0.0.1 (the worker started in ``worker_folder``, default the current one): yields the
    scheduler's address; both are stopped after the block."""
    file = folder / "scheduler.json"
    env = os.environ | {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    quiet = {"env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    cli = [sys.executable, "-m"]
    scheduler = subprocess.Popen(
        [*cli, "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
         "--no-dashboard", "--scheduler-file", str(file)], **quiet
    )  # fmt: skip
    worker = None
    try:
        for _ in range(300):
            if file.exists() and file.read_text().strip():
                break
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        worker = subprocess.Popen(
            [*cli, "distributed.cli.dask_worker", address, "--nthreads", "1",
             "--no-dashboard", "--host", "127.0.0.1"], cwd=worker_folder, **quiet
        )  # fmt: skip
        yield address
    finally:
        for process in (worker, scheduler):
            if process is not None:
                process.terminate()
                process.wait(timeout=30)


def seeded_cache(folder: Path, left_out: tuple[str, ...]) -> tuple[dict[str, str], Path]:
    """An environment whose numba cache (in ``folder``; returned with the folder of the
    kernels' entries in it) holds this session's compiled kernels
    but those of the kernel modules ``left_out`` (names such as "loop", "etd"), and none of
    the stamps: a test of what a command compiles then compiles only those (a cache emptied
    of everything made each such test compile for 30-50 s what it does not look at)."""
    import shutil

    from cdpr.kernels import loop
    from cdpr.kernels.cache import cache_folder

    env = dict(os.environ, NUMBA_CACHE_DIR=str(folder))
    probe = "from cdpr.kernels import loop, cache; print(cache.cache_folder(loop.run))"
    found = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True
    )
    target = Path(found.stdout.strip())
    target.mkdir(parents=True, exist_ok=True)
    for file in cache_folder(loop.run).iterdir():
        if file.suffix in (".nbi", ".nbc") and file.name.split(".")[0] not in left_out:
            shutil.copy2(file, target / file.name)
    return env, target


def assert_drawn_afresh(fig, image, frame) -> None:
    """A blitted frame (a Pillow RGB image) has exactly the pixels of ``fig`` drawn anew as a
    whole (its animated artists set back to plain ones), as matplotlib's movie writers grab
    a frame."""
    import io

    from PIL import Image

    raw = io.BytesIO()
    fig.savefig(raw, format="rgba", dpi=fig.dpi)
    full = Image.frombuffer("RGBA", image.size, raw.getbuffer(), "raw", "RGBA", 0, 1)
    assert np.array_equal(np.asarray(full.convert("RGB")), np.asarray(image)), frame
