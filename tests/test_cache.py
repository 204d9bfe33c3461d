"""numba's cache of the kernels filled from several processes: saves under a lock, and the
stamps that say which runs find their kernels compiled."""

import json
import os
import subprocess
import sys

import pytest
from helpers import seeded_cache

import cdpr
from cdpr import kernels, warmup

fcntl = pytest.importorskip("fcntl")


def test_numbas_cache_saves_hold_a_lock_on_this_numba(tmp_path):
    """While numba writes an entry's index (where two processes could pick the same data
    file), the lock beside the index is taken: another descriptor cannot take it."""
    from numba.core.caching import IndexDataCacheFile

    assert kernels.SAVES_LOCKED
    cache = IndexDataCacheFile(str(tmp_path), "probe-1.py311", ("stamp", 1))
    seen = []
    write_index = cache._save_index

    def probing(overloads):
        other = os.open(f"{cache._index_path}.lock", os.O_RDONLY)
        try:
            fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
            seen.append("free")
        except BlockingIOError:
            seen.append("held")
        finally:
            os.close(other)
        write_index(overloads)

    cache._save_index = probing
    cache.save("key", {"a": 1})
    assert seen == ["held"]
    assert cache.load("key") == {"a": 1}


def test_a_lock_file_that_cannot_be_made_leaves_the_save_to_numba(tmp_path):
    from numba.core.caching import IndexDataCacheFile

    cache = IndexDataCacheFile(str(tmp_path), "probe-1.py311", ("stamp", 1))
    os.mkdir(f"{cache._index_path}.lock")  # a folder where the lock file would go
    cache.save("key", [1, 2])
    assert cache.load("key") == [1, 2]


def test_without_the_lock_nothing_compiles_side_by_side(monkeypatch):
    monkeypatch.setattr(kernels, "SAVES_LOCKED", False)
    assert not warmup.side_by_side()
    ahead = warmup.compile_ahead(cdpr.load("paper-case1"), ["massless"])
    assert ahead.process is None


def test_a_kernel_has_cache_entries_once_compiled_and_none_in_an_empty_cache(tmp_path):
    """``has_entries`` (whether the check may replay the model-based step compiled): true in
    this session's cache, which the warm-up filled; false in an empty one."""
    from cdpr.kernels.cache import has_entries
    from cdpr.kernels.model_based import model_based_step

    assert has_entries(model_based_step)
    probe = (
        "from cdpr.kernels.cache import has_entries\n"
        "from cdpr.kernels.model_based import model_based_step\n"
        "print(has_entries(model_based_step))\n"
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    found = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True
    )
    assert found.stdout.strip() == "False"


@pytest.mark.slow
def test_cdpr_runs_helper_compiles_its_kernels_ahead_then_the_checks_step_for_later_runs(
    tmp_path,
):
    """In a cache without the run's loop and the model-based step, cdpr run's helper compiles
    the loop while the check runs (its stamp, and the loop in numba's index, are there after
    the run; the stamp holds what the cache was filled for, so another numba or processor
    would not trust it), and the check goes through the step's Python face; then the helper
    compiles the step, on after the command has returned: the cache holds it a little later,
    so the next check replays it compiled. One cold run for both (each costs seconds)."""
    import time

    env, cache = seeded_cache(tmp_path / "cache", left_out=("loop", "model_based", "replay"))
    done = subprocess.run(
        [sys.executable, "-m", "cdpr", "run", "--no-figures", "--out", str(tmp_path / "o")],
        env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert list(cache.glob("loop.run-*.nbi"))
    probe = (
        "import json, cdpr.warmup as w, cdpr.kernels as k\n"
        "print(json.dumps([w.compiled_already('pid', ['massless']),\n"
        "                  w.compiled_already('pid', ['massive']), k.compiled_for()]))\n"
    )
    found = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True
    )
    massless, massive, key = json.loads(found.stdout)
    assert massless and not massive
    import numba

    assert kernels.SOURCES in key.splitlines() and numba.__version__ in key.splitlines()
    deadline = time.monotonic() + 300  # the helper takes some 10 s here; a hang fails
    while not list(cache.glob("model_based.model_based_step-*.nbi")):
        assert time.monotonic() < deadline, "the helper compiled nothing for later runs"
        time.sleep(0.5)
    while not list(cache.glob("replay.replay-*.nbi")):
        assert time.monotonic() < deadline, "the helper compiled no replay"
        time.sleep(0.5)
