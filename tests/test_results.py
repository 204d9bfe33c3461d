"""Result files: NetCDF and CSV round trips, format version, atomic writes."""

import numpy as np
import pytest
from helpers import RESULT_ARRAYS

import cdpr
from cdpr.results import FORMAT_VERSION, Result, ResultFileError, atomic_write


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


def test_csv_round_trip_keeps_the_time_series(result, tmp_path):
    back = Result.load(result.to_csv(tmp_path / "r.csv"))
    np.testing.assert_array_equal(back.pose, result.pose)
    np.testing.assert_array_equal(back.tensions_commanded, result.tensions_commanded)
    assert back.metadata["plant"] == "massless"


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
