"""Test session settings: NumPy raises on invalid operations instead of producing NaN silently;
every built-in kernel is compiled once, in a process of its own, before any test: the session
and every process it starts then load the same code from numba's cache (freshly compiled code
can differ from cached code in the last bit). With pytest-xdist (the default, ``-n auto``) the
controller compiles before it starts the workers; the tests that read the session's
reproduction share the group ``helpers.REPRODUCTION``, so that one worker runs it once."""

import os
import subprocess
import sys
import time

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")


def pytest_sessionstart(session):
    if hasattr(session.config, "workerinput"):  # a pytest-xdist worker: the controller did it
        return
    began = time.perf_counter()
    subprocess.run([sys.executable, "-m", "cdpr.warmup"], check=True, capture_output=True)
    session.config.stash[WARM_UP] = time.perf_counter() - began


WARM_UP = pytest.StashKey[float]()


def pytest_collection_modifyitems(items):
    """The long tests first (marked slow, or in a group one worker runs, such as the session's
    reproduction), so that pytest-xdist's workers do not end the session on a long test each
    started last; the order within each part stays."""

    def long(item) -> bool:
        return any(item.get_closest_marker(m) for m in ("slow", "xdist_group"))

    items.sort(key=lambda item: not long(item))


def pytest_report_header(config):
    return "cdpr: kernels compiled or loaded before the tests"


def pytest_terminal_summary(terminalreporter, config):
    seconds = config.stash.get(WARM_UP, None)
    if seconds is not None:
        terminalreporter.write_line(f"cdpr kernels compiled or loaded in {seconds:.1f} s")


@pytest.fixture(scope="session")
def reproduction(tmp_path_factory):
    """The output folder of ``cdpr reproduce`` (the README's first command, as written: 150
    runs, about 20 s of CPU), run once for the session in-process; docs/control.md's tables
    that come from it are checked against its ``results.json``."""
    from typer.testing import CliRunner

    from cdpr.cli import app

    out = tmp_path_factory.mktemp("reproduce")
    done = CliRunner().invoke(app, ["reproduce", "--out", str(out)])
    assert done.exit_code == 0, done.output + done.stderr
    return out


@pytest.fixture(autouse=True)
def strict_numpy():
    old = np.seterr(invalid="raise", divide="raise", over="raise")
    yield
    np.seterr(**old)
