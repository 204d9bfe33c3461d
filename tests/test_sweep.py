"""Sweeps: specs, the robot scale, local and remote Dask runs, resuming after a kill."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import dask_cluster

import cdpr
from cdpr.plots.sweep import plot_sweep, series_by_name
from cdpr.sweep import SweepError, make_spec, parse_vary

SHORT = {"simulation.duration": 0.3}


def test_specs_parse_lists_ranges_and_log_ranges():
    assert parse_vary("controller.natural_frequency=2,3,5").values == (2, 3, 5)
    assert parse_vary("robot.scale=0.5:2:4").values == (0.5, 1.0, 1.5, 2.0)
    log = parse_vary("robot.scale=log:0.125:2:5")
    assert log.log and log.values == (0.125, 0.25, 0.5, 1.0, 2.0)
    assert parse_vary("trajectory.direction=cw,ccw").values == ("cw", "ccw")
    assert parse_vary("trajectory.center=[20, 5],[21, 5]").values == ([20, 5], [21, 5])


def test_a_list_of_values_holding_colons_is_a_list_not_a_range():
    kinds = ("pid", "python:my_controller:make")
    assert parse_vary("controller.kind=pid,python:my_controller:make").values == kinds
    assert parse_vary('controller.kind="pid","python:my_controller:make"').values == kinds
    assert parse_vary("controller.kind=python:a.b:make").values == ("python:a.b:make",)


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("robot.scale", "expected KEY=SPEC"),
        ("robot.scale=", "give values"),
        ("robot.scale=log:0:1:3", "log range needs start > 0"),
        ("robot.scale=1:2", "start:stop:count"),
        ("robot.scale=log:1:2", "start:stop:count"),
        ("robot.scale=1:2:3:4", "start:stop:count"),
        ("robot.scale=0.5:2:x", "count an integer"),
        ("robot.scale=log:a:2:3", "start and stop must be numbers"),
        ("robot.scale=1:2:0", "count must be between 1"),
        ("robot.scale=1,,2", "empty value"),
        ("robot.scale=1,1", "values repeat"),
    ],
)
def test_bad_specs_are_one_line_errors(text, fragment):
    with pytest.raises(SweepError, match=fragment):
        parse_vary(text)


def test_bad_grid_points_are_refused_before_any_work():
    s = cdpr.load("paper-case1")
    with pytest.raises(SweepError, match="unknown key"):
        make_spec(s, [parse_vary("robot.colour=1,2")])
    with pytest.raises(SweepError, match="grid point trajectory.radius=30"):
        make_spec(s, [parse_vary("trajectory.radius=1,30")])
    with pytest.raises(SweepError, match="--plant"):
        make_spec(s, [parse_vary("robot.scale=1")], plant="rigid")


def test_scale_quarter_is_case2_up_to_the_papers_rounding():
    scaled = cdpr.load("paper-case1").override({"robot.scale": 0.25})
    case2 = cdpr.load("paper-case2")
    np.testing.assert_array_equal(scaled.make_robot().anchors, case2.make_robot().anchors)
    np.testing.assert_array_equal(scaled.make_robot().attachments, case2.make_robot().attachments)
    a, b = scaled.make_trajectory(), case2.make_trajectory()
    assert a.path == b.path and a.orientation == b.orientation and a.hold == b.hold
    assert (a.law.v_max, a.law.a_max, a.law.j_max) == (3.0, 6.75, 30.5)
    assert (b.law.v_max, b.law.a_max, b.law.j_max) == (3.0, 6.9, 30.6)
    # with the paper's a and j the two give the same run
    same = case2.override({"trajectory.a_max": 6.75, "trajectory.j_max": 30.5, **SHORT})
    r1 = cdpr.simulate(scaled.override(SHORT), "massive")
    r2 = cdpr.simulate(same, "massive")
    np.testing.assert_allclose(r1.pose, r2.pose, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r1.tensions_end, r2.tensions_end, rtol=0, atol=1e-8)


def cdpr_cli(*args, cwd, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "cdpr", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
        **kwargs,
    )


def summary(directory: Path) -> list[dict]:
    """The journal's rows in grid order, without the wall time (which differs per run)."""
    lines = (directory / "rows.jsonl").read_text().splitlines()
    rows = sorted((json.loads(line) for line in lines), key=lambda r: (r["index"], r["plant"]))
    for row in rows:
        row.pop("wall_time")
    return rows


GRID = [
    "paper-case2",
    "--vary",
    "controller.natural_frequency=5,10",
    "--set",
    "simulation.duration=0.3",
    "--plant",
    "both",
]


LOCAL_SWEEP = pytest.mark.xdist_group("local-sweep")
"""Mark of the tests that read ``local_sweep`` (one pytest-xdist worker computes it once)."""


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("local") / "sweep"
    options = ["--keep-series", "--metric", "rms_tracking_error"]  # threads: one per core
    done = cdpr_cli("sweep", *GRID, *options, "--out", str(out), cwd=out.parent)
    assert done.returncode == 0, done.stderr
    return out


@LOCAL_SWEEP
def test_local_sweep_writes_points_summary_and_figure(local_sweep):
    rows = summary(local_sweep)
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    for name in ("summary.csv", "rows.jsonl", "sweep.json", "sweep-rms_tracking_error.png"):
        assert (local_sweep / name).is_file()  # the figure of --metric, and only it
    assert not (local_sweep / "sweep-max_tracking_error.png").exists()
    grid = cdpr.open_sweep(local_sweep)  # one dimension per swept key, and the plant
    assert grid.max_tracking_error.dims == ("controller.natural_frequency", "plant")
    assert grid.max_tracking_error.attrs["units"] == "m"
    assert (grid.status.values == 1).all()
    for row in rows:
        cell = grid.sel({"controller.natural_frequency": row["controller.natural_frequency"]})
        assert cell.max_tracking_error.sel(plant=row["plant"]).values == row["max_tracking_error"]
    # each point's stored result is the direct simulate result
    point = next(
        r for r in rows if r["plant"] == "massive" and r["controller.natural_frequency"] == 5
    )
    direct = cdpr.simulate(
        cdpr.load("paper-case2").override(
            {"simulation.duration": 0.3, "controller.natural_frequency": 5}
        ),
        "massive",
    )
    # exact, across processes: each loads the kernels the session's warm-up
    # cached (conftest), so the compile state is part of the set-up
    assert point["max_tracking_error"] == direct.max_tracking_error
    assert point["rms_tracking_error"] == direct.rms_tracking_error
    stored = cdpr.Result.load(local_sweep / "series" / f"{point['index']:04d}-massive.nc")
    np.testing.assert_array_equal(stored.pose, direct.pose)


@pytest.mark.slow
@LOCAL_SWEEP
def test_sweep_on_a_separate_scheduler_and_worker_gives_the_same_table(local_sweep, tmp_path):
    with dask_cluster(tmp_path) as address:
        out = tmp_path / "remote"
        done = cdpr_cli(
            "sweep", *GRID, "--keep-series", "--out", str(out), "--scheduler", address, cwd=tmp_path
        )
        assert done.returncode == 0, done.stderr
        # exact, across processes: each loads the kernels the session's warm-up
        # cached (conftest), so the compile state is part of the set-up
        assert summary(out) == summary(local_sweep)


@pytest.mark.slow
def test_a_killed_sweep_resumes_and_ends_with_the_same_table(tmp_path):
    grid = [
        "paper-case1",
        "--vary",
        "controller.natural_frequency=4:12:9",
        "--set",
        "simulation.duration=2.0",
        "--set",
        "massive.modes=16",
        "--plant",
        "massive",
        "--workers",
        "1",
        "--keep-series",
    ]
    out = tmp_path / "sweep"
    process = subprocess.Popen(
        [sys.executable, "-m", "cdpr", "sweep", *grid, "--out", str(out)],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    journal = out / "rows.jsonl"
    deadline = time.time() + 300
    while time.time() < deadline and (not journal.exists() or journal.read_text().count("\n") < 2):
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    rows = [json.loads(line) for line in journal.read_text().splitlines()]
    finished = {f"{r['index']:04d}-{r['plant']}" for r in rows}
    assert 2 <= len(finished) < 9  # interrupted for real
    for name in finished:  # every finished point is complete and loads
        assert all(r["status"] == "ok" for r in rows)
        cdpr.Result.load(out / "series" / f"{name}.nc")
    done = cdpr_cli("sweep", *grid, "--out", str(out), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert f"{9 - len(finished)} computed now" in done.stdout
    fresh = tmp_path / "fresh"
    done = cdpr_cli("sweep", *grid, "--out", str(fresh), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    # exact, across processes: each loads the kernels the session's warm-up
    # cached (conftest), so the compile state is part of the set-up
    assert summary(out) == summary(fresh)


@LOCAL_SWEEP
def test_a_different_sweep_refuses_the_directory(local_sweep, tmp_path):
    done = cdpr_cli(
        "sweep",
        "paper-case2",
        "--vary",
        "controller.natural_frequency=5,11",
        "--set",
        "simulation.duration=0.3",
        "--out",
        str(local_sweep),
        cwd=tmp_path,
    )
    assert done.returncode == 2 and "holds a different sweep" in done.stderr


def test_python_api_sweep_without_a_directory():
    s = cdpr.load("paper-case2").override(SHORT)
    result = cdpr.sweep(
        s, {"controller.natural_frequency": [5.0, 10.0]}, plant="massless", workers=1
    )
    assert [r["controller.natural_frequency"] for r in result.rows] == [5.0, 10.0]
    errors = result.values("max_tracking_error", "massless")
    assert errors[1] < errors[0]  # a stiffer controller tracks better


def test_a_key_of_names_gives_one_line_per_name(tmp_path):
    s = cdpr.load("paper-case2").override(SHORT)
    vary = {"controller.kind": ["pid", "compensated"], "controller.natural_frequency": [5.0, 10.0]}
    result = cdpr.sweep(s, vary, plant="massless", workers=1)
    axis, names, series = series_by_name(result, "max_tracking_error")
    assert axis.key == "controller.natural_frequency" and names.key == "controller.kind"
    for kind in ("pid", "compensated"):  # each line holds that kind's rows, in axis order
        rows = [r for r in result.rows if r["controller.kind"] == kind]
        rows.sort(key=lambda r: r["controller.natural_frequency"])
        expected = [r["max_tracking_error"] for r in rows]
        np.testing.assert_array_equal(series["massless", kind], expected)
    assert not np.array_equal(series["massless", "pid"], series["massless", "compensated"])
    written = plot_sweep(result, tmp_path, formats=("png",))
    assert [p.name for p in written] == ["sweep-max_tracking_error.png"]


def test_a_plain_script_sweeps_without_a_main_guard(tmp_path):
    """The README's Python sweep pasted into a file, no ``if __name__ == "__main__"``: the
    local sweep runs on threads, so nothing re-imports the script."""
    script = tmp_path / "sweep_script.py"
    script.write_text(
        "import cdpr\n"
        "s = cdpr.load('paper-case2').override({'simulation.duration': 0.3})\n"
        "r = cdpr.sweep(s, {'robot.scale': [0.25, 0.5]}, plant='massless', workers=2)\n"
        "print(len(r.rows), r.rows[0]['status'])\n"
    )
    done = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["2", "ok"]


def test_the_journal_survives_foreign_lines_and_leftovers(tmp_path):
    """A journal line that is not a row ([1], torn, another sweep's index) is skipped and its
    point computed again; temporary files a killed writer left are removed; a deleted series
    file beside an 'ok' row is computed again."""
    s = cdpr.load("paper-case2").override(SHORT)
    vary = {"controller.natural_frequency": [5.0, 10.0]}
    out = tmp_path / "sweep"
    first = cdpr.sweep(s, vary, plant="massless", out=out, workers=1, keep_series=True)
    lines = (out / "rows.jsonl").read_text().splitlines()
    (out / "rows.jsonl").write_text(
        "\n".join([lines[0], "[1]", '{"index": 7, "plant": "massless", "status": "ok"}', '{"ind'])
    )
    (out / ".summary.csv.abcd.tmp.csv").write_text("left by a kill")
    again = cdpr.sweep(s, vary, plant="massless", out=out, workers=1, keep_series=True)
    assert again.computed == 1 and not list(out.glob(".*.tmp*"))
    assert [r["max_tracking_error"] for r in again.rows] == [
        r["max_tracking_error"] for r in first.rows
    ]
    (out / "series" / "0000-massless.nc").unlink()
    third = cdpr.sweep(s, vary, plant="massless", out=out, workers=1, keep_series=True)
    assert third.computed == 1 and (out / "series" / "0000-massless.nc").is_file()


def test_one_writer_at_a_time_and_a_corrupt_description_is_a_clear_error(tmp_path):
    from cdpr.sweep import SweepStore

    spec = make_spec(cdpr.load("paper-case2"), {"controller.natural_frequency": [5.0]}, "massless")
    out = tmp_path / "sweep"
    with SweepStore(out, spec):
        with pytest.raises(SweepError, match="in use by another cdpr sweep"):
            SweepStore(out, spec).open()
    (out / "sweep.json").write_text("{not json")
    done = cdpr_cli(
        "sweep", "paper-case2", "--vary", "controller.natural_frequency=5", "--plant",
        "massless", "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 2 and "is not a sweep description" in done.stderr
    assert "Traceback" not in done.stderr


def test_failed_and_pending_points_are_marked_in_the_grid(tmp_path):
    """A point whose run fails (tension limits 500–600 N cannot hold the EE, and the
    controller's policy is to stop) is 'failed' with its error in the grid, and the same
    sweep run again computes it again, alone; a grid without rows marks every point
    'pending'."""
    from cdpr.sweep.summary import grid_dataset

    s = cdpr.load("paper-case2").override(SHORT | {"controller.infeasible": "error"})
    vary = {"cables.f_max": [4000.0, 600.0]}
    result = cdpr.sweep(s, vary, plant="massless", out=tmp_path / "sweep", workers=2)
    grid = cdpr.open_sweep(tmp_path / "sweep").sel(plant="massless")
    assert list(grid.status.values) == [1, 2]
    assert "infeasible" in str(grid.error.values[1]) and grid.error.values[0] == ""
    assert [r["status"] for r in result.rows] == ["ok", "failed"]
    again = cdpr.sweep(s, vary, plant="massless", out=tmp_path / "sweep", workers=2)
    assert again.computed == 1 and [r["status"] for r in again.rows] == ["ok", "failed"]
    journal = [json.loads(line) for line in (tmp_path / "sweep" / "rows.jsonl").open()]
    assert sorted(r["status"] for r in journal) == ["failed", "failed", "ok"]  # as they finish
    empty = grid_dataset(result.spec, [])
    assert (empty.status.values == 0).all() and np.isnan(empty.max_tracking_error).all()


def test_dry_run_prints_size_time_and_storage_and_runs_nothing(tmp_path):
    done = cdpr_cli(
        "sweep", "paper-case2", "--vary", "controller.natural_frequency=log:2:20:100",
        "--vary", "robot.scale=0.2,0.25", "--set", "simulation.duration=0.3",
        "--plant", "both", "--workers", "3", "--dry-run", "--out", str(tmp_path / "sweep"),
        cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "400 points (200 grid points × 2 plants)" in done.stdout
    assert "estimated wall time on 3 worker thread(s)" in done.stdout
    assert "storage: summary" in done.stdout
    assert not (tmp_path / "sweep").exists()


def test_a_dask_sweep_keeps_few_tasks_at_the_scheduler_and_gives_the_threads_table(
    monkeypatch,
):
    """One batch per point, one in flight per worker thread: twelve batches pass through a
    scheduler that never holds more than a few of them."""
    from distributed import Client, LocalCluster

    from cdpr.sweep import execute

    monkeypatch.setattr(execute, "MAX_BATCH", 1)
    monkeypatch.setattr(execute, "IN_FLIGHT_PER_THREAD", 1)
    base = cdpr.load("paper-case1").override({"simulation.duration": 0.05})
    vary = {"controller.natural_frequency": list(np.linspace(3.0, 10.0, 12))}
    threads = cdpr.sweep(base, vary, plant="massless", workers=1)
    held = []
    with (
        LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        on_dask = cdpr.sweep(
            base,
            vary,
            plant="massless",
            client=client,
            progress=lambda *_: held.append(len(cluster.scheduler.tasks)),
        )
    assert len(held) == 13 and max(held) <= 2
    metrics = ["max_tracking_error", "tension_commanded_max"]
    assert [[r[m] for m in metrics] for r in on_dask.rows] == [
        [r[m] for m in metrics] for r in threads.rows
    ]


@pytest.mark.parametrize("kept", [True, False])
def test_each_point_is_validated_once_unless_the_grid_is_too_large_to_keep(monkeypatch, kept):
    from cdpr.scenario.schema import ScenarioBase
    from cdpr.sweep import grammar

    if not kept:
        monkeypatch.setattr(grammar, "KEEP_VALIDATED", 2)
    calls = []
    override = ScenarioBase.override
    monkeypatch.setattr(
        ScenarioBase,
        "override",
        lambda self, changes: calls.append(changes) or override(self, changes),
    )
    base = cdpr.load("paper-case1").override({"simulation.duration": 0.02})
    calls.clear()
    vary = {"controller.natural_frequency": [4.0, 6.0, 8.0]}
    done = cdpr.sweep(base, vary, plant=["massless", "massive"], workers=2)
    assert len(done.rows) == 6 and all(r["status"] == "ok" for r in done.rows)
    assert len(calls) == (3 if kept else 3 + 6)
    assert all(done.spec.validated(p) is None for p in done.spec.points())  # not held on to


def test_the_stored_summary_is_what_xarrays_writer_stores(tmp_path, monkeypatch):
    """The gridded summary, written chunk by chunk as points finish, opens (xarray, lazily)
    as the same dataset as xarray's own writer gives for the same rows: values, dtypes,
    attributes and coordinates, for float, integer, string and boolean axes, mid-sweep
    (pending cells) and at the end; chunks of 8 cells make the writes span several chunks."""
    import xarray as xr

    from cdpr.sweep import SweepStore, summary

    vary = {
        "robot.scale": [0.5, 1.0, 2.0],
        "simulation.shape_every": [10, 20],
        "controller.kind": ["pid", "compensated"],
        "robot.suspended": [False, True],
    }
    spec = make_spec(cdpr.load("paper-case1"), vary, "both")
    points = spec.points()
    rng = np.random.default_rng(7)

    def outcome(k):
        failed = k % 5 == 3
        values = {m: float(rng.normal()) for m in summary.METRICS}
        return {
            "status": "failed" if failed else "ok",
            "error": f"point {k} failed: infeasible" if failed else "",
            "summary": {} if failed else values,
        }

    def reference(rows):
        ds = summary.grid_dataset(spec, rows)
        ds.to_zarr(tmp_path / "xarray.zarr", mode="w", consolidated=False, zarr_format=3)
        return xr.open_zarr(tmp_path / "xarray.zarr", consolidated=False, chunks=None)

    def same(ours, theirs):
        xr.testing.assert_identical(ours.load(), theirs.load())
        for name, variable in theirs.variables.items():
            assert ours[name].dtype == variable.dtype, name

    monkeypatch.setattr(summary, "CHUNK_POINTS", 8)
    with SweepStore(tmp_path / "sweep", spec) as store:
        store.write_grid()
        same(cdpr.open_sweep(tmp_path / "sweep"), reference([]))
        for k, point in enumerate(points[:29]):
            store.write(point, outcome(k))
        store.flush()
        mid = cdpr.open_sweep(tmp_path / "sweep")
        assert (mid.status.values == summary.PENDING).sum() == len(points) - 29
        same(mid, reference(store.rows()))
        for point in points[29:]:
            store.write(point, outcome(0))
    same(cdpr.open_sweep(tmp_path / "sweep"), reference(store.rows()))


def test_a_sweep_stores_its_summary_from_a_running_event_loop(tmp_path):
    """In a notebook the calling thread runs an event loop: the summary is written all the
    same (zarr's asynchronous writes then run on a thread of their own)."""
    import asyncio

    base = cdpr.load("paper-case2").override({"simulation.duration": 0.05})

    async def notebook_cell():
        vary = {"controller.natural_frequency": [4.0, 6.0]}
        return cdpr.sweep(base, vary, plant="massless", out=tmp_path / "sweep", workers=1)

    result = asyncio.run(notebook_cell())
    grid = cdpr.open_sweep(tmp_path / "sweep").sel(plant="massless")
    assert list(grid.status.values) == [1, 1]
    assert list(grid.max_tracking_error.values) == [r["max_tracking_error"] for r in result.rows]


def test_two_numeric_keys_draw_a_heat_map_of_the_table(tmp_path, monkeypatch):
    """Two numeric keys (3 bandwidths × 2 robot scales, the first key up the rows): each
    cell of the heat map is its point's error in mm, read from the rows independently of
    the figure's reshaping; the ticks are the values, the axes the keys with their units."""
    import cdpr.plots.sweep as drawing

    s = cdpr.load("paper-case2").override({"simulation.duration": 0.2})
    vary = {"controller.natural_frequency": [5.0, 10.0, 20.0], "robot.scale": [0.5, 1.0]}
    result = cdpr.sweep(s, vary, plant="massless", workers=1)
    drawn = {}
    monkeypatch.setattr(drawing, "save", lambda fig, path, formats: drawn.update(fig=fig))
    plot_sweep(result, tmp_path, "max_tracking_error")
    (ax, _) = drawn["fig"].axes  # the panel and its colour bar
    cells = ax.get_images()[0].get_array()
    for row in result.rows:
        i = vary["controller.natural_frequency"].index(row["controller.natural_frequency"])
        j = vary["robot.scale"].index(row["robot.scale"])
        assert cells[i, j] == pytest.approx(1e3 * row["max_tracking_error"], rel=1e-12)
    assert [t.get_text() for t in ax.get_yticklabels()] == ["5", "10", "20"]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0.5", "1"]
    assert "[rad/s]" in ax.get_ylabel() and "robot.scale" in ax.get_xlabel()
