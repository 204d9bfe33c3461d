"""Result files: NetCDF and CSV round trips, format version, atomic writes."""

import json

import numpy as np
import pytest
from helpers import RESULT_ARRAYS, made_result

import cdpr
from cdpr.results import FORMAT_VERSION, Result, ResultFileError, _jsonable, atomic_write


@pytest.fixture(scope="module")
def result():
    s = cdpr.load("paper-case1").override({"simulation.duration": 0.2})
    return cdpr.simulate(s, "massless")


def test_netcdf_round_trip_keeps_arrays_and_metadata(result, tmp_path):
    path = result.to_netcdf(tmp_path / "r.nc")
    back = Result.load(path)
    for name in RESULT_ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(result, name), err_msg=name)
    assert back.metadata == result.metadata
    assert back.max_tracking_error == result.max_tracking_error
    assert cdpr.scenario.from_toml(back.metadata["scenario"]) == cdpr.load("paper-case1").override(
        {"simulation.duration": 0.2}
    )


def test_a_result_xarray_wrote_reads_back_with_its_fill_values_as_nan(result, tmp_path):
    """Result.load reads h5py alone; a file xarray wrote (a user's own re-save, here with a
    fill value of -999 for the pose and a gap in it) gives the arrays xarray reads."""
    import xarray as xr

    ds = result.to_xarray().copy(deep=True)  # the module's result is shared
    ds["pose"][5, 1] = np.nan
    ds.to_netcdf(tmp_path / "x.nc", engine="h5netcdf", encoding={"pose": {"_FillValue": -999.0}})
    back = Result.load(tmp_path / "x.nc")
    with xr.open_dataset(tmp_path / "x.nc", engine="h5netcdf") as read:
        np.testing.assert_array_equal(back.pose, read["pose"].values)
    assert np.isnan(back.pose[5, 1]) and np.isnan(back.pose).sum() == 1
    for name in set(RESULT_ARRAYS) - {"pose"}:
        np.testing.assert_array_equal(getattr(back, name), getattr(result, name), err_msg=name)


def _h5_objects(data) -> dict:
    """Every dataset of an HDF5 file's bytes: dtype, shape, fill value, storage, values and
    attributes in their order (references named by what they point to), as text."""
    import io

    import h5py

    with h5py.File(io.BytesIO(bytes(data)), "r") as file:
        objects = {"/": repr({k: v for k, v in file.attrs.items()})}

        def named(key, value):
            if key == "DIMENSION_LIST":
                return [[file[ref].name for ref in row] for row in value]
            if key == "REFERENCE_LIST":
                return sorted((file[ref].name, int(index)) for ref, index in value)
            return value

        def visit(name, node):
            if isinstance(node, h5py.Dataset):
                attrs = [(k, named(k, v)) for k, v in node.attrs.items()]
                storage = (node.dtype, node.shape, node.fillvalue, node.chunks, node.compression)
                objects[name] = repr((storage, node[()].tolist(), attrs))

        file.visititems(visit)
    return objects


def _dataset_by_hand(result):
    """The run's dataset built in xarray from its arrays (as ``to_xarray`` built it before
    ``to_netcdf`` wrote without xarray): the reference the file is held to."""
    import xarray as xr

    from cdpr.results import AXES, VARIABLES

    n = result.tensions_commanded.shape[1]
    by_tick = {"pose": "axis", "velocity": "axis", "reference": "axis", "tracking_error": None}
    data = {k: (("time", a) if a else ("time",), getattr(result, k)) for k, a in by_tick.items()}
    for name in ("tensions_commanded", "tensions_end", "tensions_min", "tensions_max"):
        data[name] = (("time", "cable"), getattr(result, name))
    data["feasible"] = (("time",), result.feasible.astype(np.int8))
    data["slack"] = (("time", "cable"), result.slack.astype(np.int8))
    data["shapes"] = (("shape_time", "cable", "point", "coord"), result.shapes)
    coords = {"time": result.t, "axis": list(AXES), "cable": np.arange(1, n + 1)}
    coords |= {"shape_time": result.shape_time, "coord": ["y", "z"]}
    ds = xr.Dataset(data, coords=coords)
    for name in ds.variables:
        units, long_name = VARIABLES[name]
        ds[name].attrs.update({"long_name": long_name} | ({"units": units} if units else {}))
    ds.attrs["format_version"] = FORMAT_VERSION
    ds.attrs["Conventions"] = "CF-1.10"
    ds.attrs["title"] = f"cdpr run of {result.name} on the {result.plant} plant"
    ds.attrs["metadata"] = json.dumps(result.metadata, default=_jsonable)
    return ds


@pytest.mark.parametrize("plant", ["massless", "massive"])
def test_the_netcdf_file_is_the_one_xarray_writes(plant, tmp_path):
    """``to_netcdf`` writes through h5netcdf alone (a run imports neither xarray nor Dask):
    the file has every object, value, fill value and attribute of the file xarray's own
    writer makes of the run's dataset built by hand, and xarray reads the two as identical;
    ``to_xarray`` is that dataset."""
    import io

    import xarray as xr

    from cdpr.atomic import netcdf_bytes

    result = cdpr.simulate(cdpr.load("paper-case1").override({"simulation.duration": 0.05}), plant)
    reference = _dataset_by_hand(result)
    assert result.to_xarray().identical(reference)
    ours = result.to_netcdf(tmp_path / "r.nc").read_bytes()
    theirs = netcdf_bytes(reference)
    assert _h5_objects(ours) == _h5_objects(theirs)
    read = [xr.open_dataset(io.BytesIO(bytes(b)), engine="h5netcdf") for b in (ours, theirs)]
    assert read[0].identical(read[1])


def test_a_run_imports_neither_xarray_nor_dask(tmp_path):
    """Importing them took 1.1 s of a ``cdpr run`` that only writes its result."""
    import subprocess
    import sys

    code = (
        "import sys; from cdpr.cli import main\n"
        "try: main()\n"
        "except SystemExit as done: assert not done.code, done.code\n"
        "print(sorted(m for m in ('xarray', 'dask', 'distributed') if m in sys.modules))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, "run", "paper-case2", "--duration", "0.1", "--out", "o"],
        cwd=tmp_path, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"
    assert (tmp_path / "o" / "massless.nc").is_file()


def test_importing_cdpr_imports_no_scipy_module_it_does_not_need():
    """``import cdpr`` alone loads none of scipy's spatial, linear algebra or optimisation
    modules (scipy.spatial took 0.3-0.5 s of every process's start): each is imported where
    it is used."""
    import subprocess
    import sys

    code = (
        "import sys, cdpr\n"
        "print(sorted(m for m in ('scipy.spatial', 'scipy.linalg', 'scipy.optimize') "
        "if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_csv_round_trip_keeps_the_time_series(result, tmp_path):
    back = Result.load(result.to_csv(tmp_path / "r.csv"))
    np.testing.assert_array_equal(back.pose, result.pose)
    np.testing.assert_array_equal(back.tensions_commanded, result.tensions_commanded)
    assert back.metadata["plant"] == "massless"


def test_csv_reads_as_is_in_pandas_with_units_in_its_sidecar(result, tmp_path):
    import json

    import pandas as pd

    path = result.to_csv(tmp_path / "r.csv")
    table = pd.read_csv(path)
    n = result.tensions_commanded.shape[1]
    assert len(table.columns) == 1 + 3 * 3 + 2 + 5 * n and len(table) == len(result.t)
    np.testing.assert_array_equal(table["t"], result.t)  # full precision through text
    np.testing.assert_array_equal(table[["y", "z", "theta"]], result.pose)
    np.testing.assert_array_equal(table["v_z"], result.velocity[:, 1])
    np.testing.assert_array_equal(table[f"T_end_{n}"], result.tensions_end[:, -1])
    assert table["feasible"].dtype.kind == "i"
    sidecar = json.loads((tmp_path / "r.csv-metadata.json").read_text())
    described = {c["name"]: c for c in sidecar["tableSchema"]["columns"]}
    assert list(described) == list(table.columns)
    assert described["t"]["unit"] == "s" and described["T_cmd_1"]["unit"] == "N"
    assert described["theta"]["unit"] == "rad" and "unit" not in described["slack_1"]
    assert sidecar["url"] == "r.csv" and sidecar["cdpr:metadata"]["plant"] == "massless"
    np.testing.assert_array_equal(Result.load(path).velocity, result.velocity)


def test_the_csv_is_the_bytes_pandas_writes_of_the_same_table(result, tmp_path, monkeypatch):
    """The CSV writer's own formatting against pandas' (an independent writer), with a NaN,
    an infinity, a negative zero and extreme magnitudes planted in the table; and in blocks
    smaller than the table."""
    import dataclasses

    from cdpr import results

    planted = dataclasses.replace(
        result,
        pose=result.pose.copy(),
        velocity=result.velocity.copy(),
        tensions_end=result.tensions_end.copy(),
    )
    planted.pose[3, 1], planted.tensions_end[5, 0] = np.nan, np.inf
    planted.velocity[7, 2], planted.velocity[8, 0], planted.velocity[9, 1] = -0.0, 1e-300, 1e17
    for each in (result, planted):
        written = each.to_csv(tmp_path / "ours.csv").read_bytes()
        each.to_dataframe().to_csv(tmp_path / "pandas.csv", index=False, lineterminator="\n")
        assert written == (tmp_path / "pandas.csv").read_bytes()
    monkeypatch.setattr(results, "CSV_ROWS", 7)
    assert planted.to_csv(tmp_path / "blocks.csv").read_bytes() == written


def test_every_netcdf_variable_has_a_long_name_and_dimensional_ones_units(result, tmp_path):
    import xarray as xr

    with xr.open_dataset(result.to_netcdf(tmp_path / "r.nc"), engine="h5netcdf") as ds:
        for name in list(ds.data_vars) + list(ds.coords):
            assert ds[name].attrs.get("long_name"), name
        dimensionless = {"feasible", "slack", "cable", "axis", "coord", "point"}
        for name in set(ds.data_vars) | {"time", "shape_time"}:
            assert (name in dimensionless) != ("units" in ds[name].attrs), name
        assert ds["tensions_end"].attrs["units"] == "N" and ds.attrs["Conventions"]


def test_dataframe_holds_every_recorded_tick(result):
    frame = result.to_dataframe()
    np.testing.assert_array_equal(frame["tracking_error"], result.tracking_error)
    np.testing.assert_array_equal(frame[["y_ref", "z_ref", "theta_ref"]], result.reference)
    assert frame["slack_1"].dtype == np.int8


def test_other_format_versions_and_truncated_files_are_refused(result, tmp_path):
    ds = result.to_xarray()
    ds.attrs["format_version"] = FORMAT_VERSION + 1
    ds.to_netcdf(tmp_path / "future.nc", engine="h5netcdf")
    with pytest.raises(ResultFileError, match="format version"):
        Result.load(tmp_path / "future.nc")
    good = result.to_netcdf(tmp_path / "good.nc").read_bytes()
    (tmp_path / "cut.nc").write_bytes(good[: len(good) // 2])
    with pytest.raises(ResultFileError, match="not a readable"):
        Result.load(tmp_path / "cut.nc")


def test_atomic_write_leaves_nothing_behind_on_failure(tmp_path):
    target = tmp_path / "x.txt"
    target.write_text("old")

    def broken(tmp):
        with open(tmp, "w") as f:
            f.write("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(target, broken)
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]


@pytest.mark.slow
@pytest.mark.parametrize("sig", ["SIGTERM", "SIGKILL"])
def test_a_run_stopped_while_it_writes_its_csv_leaves_no_temporary(sig, tmp_path):
    """Issue 24: a run's hidden '.massless.*.tmp.csv' stayed after it was stopped. The
    temporary now has no name while it is written (O_TMPFILE): nothing stays, even after a
    SIGKILL, which no handler sees (before, a SIGKILL left the named temporary). The signal
    is sent once the CSV's metadata file, written just before the CSV, is in place; the CSV
    itself must then be missing (the signal did land during its write)."""
    import signal
    import subprocess
    import sys
    import time

    from cdpr.atomic import _unnamed

    if _unnamed(tmp_path) is None:
        pytest.skip("this file system has no unnamed temporary files (O_TMPFILE)")
    out = tmp_path / "r"
    command = [sys.executable, "-m", "cdpr", "run", "paper-case1", "--duration", "300"]
    process = subprocess.Popen(
        [*command, "--no-check", "--no-figures", "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    sidecar = out / "massless.csv-metadata.json"
    deadline = time.monotonic() + 300
    while not sidecar.exists() and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.01)
    time.sleep(0.2)
    process.send_signal(getattr(signal, sig))
    _, stderr = process.communicate(timeout=120)
    expected = 128 + signal.SIGTERM if sig == "SIGTERM" else -signal.SIGKILL
    assert process.returncode == expected, stderr
    assert (out / "massless.nc").is_file() and not (out / "massless.csv").exists()
    assert sorted(p.name for p in out.iterdir()) == ["massless.csv-metadata.json", "massless.nc"]


def test_the_error_metrics_of_a_known_error():
    """An error of 3 sin(2πt / 0.5 s) mm in y and 4 mm in z over four whole periods, θ 0.06 rad
    behind: |e|² = 9 sin² + 16 mm², so its rms is √(9/2 + 16) mm (the mean of sin² over whole
    periods is 1/2, exactly on equally spaced samples) and its largest value 5 mm (at the
    samples where sin = ±1); the orientation error is θ* − θ = +0.06 rad and takes no part
    in the position metrics."""
    t = np.arange(2000) * 1e-3
    reference = np.column_stack([10.0 + t, np.full_like(t, 5.0), np.full_like(t, 0.1)])
    error = np.column_stack(
        [3e-3 * np.sin(2 * np.pi * t / 0.5), np.full_like(t, 4e-3), 0.06 + 0 * t]
    )
    r = made_result(t, reference - error, reference)
    assert r.rms_tracking_error == pytest.approx(np.sqrt(4.5 + 16.0) * 1e-3, rel=1e-12)
    assert r.max_tracking_error == pytest.approx(5e-3, rel=1e-12)
    np.testing.assert_allclose(r.orientation_error, 0.06, rtol=0, atol=1e-15)
    empty = made_result(np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)))
    assert np.isnan(empty.rms_tracking_error) and np.isnan(empty.max_tracking_error)


def test_the_recorded_reference_is_the_papers_circle_under_its_motion_law():
    """Case 1's recorded reference: on the circle of radius 2.5 m about (20, 5) m at every tick
    (1e-12 m), from the start angle 0 once round counter-clockwise back to (22.5, 5) m, at
    constant orientation 0; along the path its speed reaches and keeps within v_max = 12 m/s,
    its acceleration within a_max = 27 m/s² and its jerk within j_max = 122 m/s³, and across
    it v_max²/r at the cruise (finite differences of the 1 ms record, whose own error is about
    1e-6 of each: 1e-3 allowed)."""
    r = cdpr.simulate(cdpr.load("paper-case1"), "massless")
    p, theta = r.reference[:, :2], r.reference[:, 2]
    np.testing.assert_allclose(np.linalg.norm(p - [20.0, 5.0], axis=1), 2.5, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p[0], [22.5, 5.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(p[-1], [22.5, 5.0], rtol=0, atol=1e-9)
    assert np.all(theta == 0.0)
    angle = np.unwrap(np.arctan2(p[:, 1] - 5.0, p[:, 0] - 20.0))
    assert np.all(np.diff(angle) >= -1e-12)  # counter-clockwise, never back
    assert angle[-1] - angle[0] == pytest.approx(2 * np.pi, abs=1e-9)
    dt = 1e-3
    np.testing.assert_allclose(np.diff(r.t), dt, rtol=1e-9)
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / dt
    assert 12.0 * (1 - 1e-3) <= speed.max() <= 12.0 * (1 + 1e-3)  # it cruises at v_max
    along = np.diff(speed) / dt  # the path's own acceleration and jerk: the law's
    assert np.abs(along).max() <= 27.0 * (1 + 1e-3)
    assert np.abs(np.diff(along)).max() / dt <= 122.0 * (1 + 1e-3)
    whole = np.linalg.norm(np.diff(p, 2, axis=0), axis=1) / dt**2
    assert whole.max() == pytest.approx(12.0**2 / 2.5, rel=1e-3)  # v_max² / r at the cruise
