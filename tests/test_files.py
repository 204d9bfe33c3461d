"""The files cdpr reads and writes (docs/reliability.md, "Files"): no link followed in a folder
cdpr writes, no FIFO waited on, no file read whole beyond a bound, and a failed write (a full
disk) a one-line error with exit 3 that leaves what was written before valid."""

import json
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import invoke

import cdpr

SWEEP = ("sweep", "paper-case2", "--vary", "robot.scale=0.25,0.3", "--plant", "massless",
         "--set", "simulation.duration=0.02")  # fmt: skip
GIB = 2**30


def sweep_into(folder: Path, *more: str):
    return invoke(*SWEEP, *more, "--out", str(folder))


def one_error_line(done) -> str:
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    return lines[0]


def test_a_sweep_refuses_links_planted_in_its_folder_and_touches_nothing_outside(tmp_path):
    """Finding II.2: `rows.jsonl` as a link got journal lines appended to its target; a
    dangling `sweep.lock` link created a file outside; `series` as a link had another
    folder's `.*.tmp*` files deleted and the series written there."""
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "notes.txt").write_text("mine\n")
    (outside / ".keep.tmp.nc").write_text("mine too\n")
    plants = {
        "rows.jsonl": outside / "notes.txt",
        "sweep.lock": outside / "created-by-a-link",
        "series": outside,
        "summary.zarr": outside,
        "sweep.json": outside / "notes.txt",
    }
    for name, target in plants.items():
        folder = tmp_path / f"sweep-{name}"
        folder.mkdir()
        (folder / name).symlink_to(target)
        done = sweep_into(folder, "--keep-series")
        assert done.exit_code == 2, (name, done.output)
        line = one_error_line(done)
        assert f"{folder / name}: is a symbolic link" in line, line
    assert sorted(p.name for p in outside.iterdir()) == [".keep.tmp.nc", "notes.txt"]
    assert (outside / "notes.txt").read_text() == "mine\n"


def test_a_folder_where_a_series_file_goes_is_a_one_line_error(tmp_path):
    """Found by the second campaign: a folder at `series/0000-massless.nc` ended a
    --keep-series sweep in an IsADirectoryError traceback when the series was renamed."""
    (tmp_path / "sw" / "series" / "0000-massless.nc").mkdir(parents=True)
    done = sweep_into(tmp_path / "sw", "--keep-series")
    assert done.exit_code == 2, done.output
    assert "0000-massless.nc: is a folder, where cdpr keeps a regular file" in one_error_line(done)


def test_a_default_run_folder_that_is_a_link_is_refused(tmp_path, monkeypatch):
    """`cdpr-out/NAME` is a folder cdpr names itself: a link planted there is refused before
    anything runs (an explicit --out, or `cdpr-out` itself, may be a link: the user's)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "cdpr-out").mkdir()
    (tmp_path / "cdpr-out" / "paper-case2").symlink_to(tmp_path / "elsewhere")
    done = invoke("run", "paper-case2", "--no-check", "--no-figures", "--duration", "0.02")
    assert done.exit_code == 2, done.output
    assert "paper-case2: is a symbolic link" in one_error_line(done)
    assert list((tmp_path / "elsewhere").iterdir()) == []


FIFO_SCRIPT = """
import json, os, sys
from pathlib import Path
from typer.testing import CliRunner
from cdpr.cli import app
root = Path(sys.argv[1])
codes = {}
for name in ("rows.jsonl", "sweep.json", "sweep.lock", "summary.zarr"):
    folder = root / name.replace(".", "-")
    folder.mkdir()
    os.mkfifo(folder / name)
    done = CliRunner().invoke(app, [*sys.argv[2:], "--out", str(folder)])
    codes[name] = [done.exit_code, done.stderr.strip()]
print(json.dumps(codes))
"""


def test_fifos_in_a_sweep_folder_are_refused_without_waiting(tmp_path):
    """Finding II.6: resuming a sweep whose journal, description, lock or summary is a FIFO
    waited forever for a writer. In a process of its own, bounded at 300 s (a generous
    multiple of the 10-20 s the four refusals and their imports take)."""
    done = subprocess.run(
        [sys.executable, "-c", FIFO_SCRIPT, str(tmp_path), *SWEEP],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    codes = json.loads(done.stdout.splitlines()[-1])
    for name, (code, stderr) in codes.items():
        assert code == 2, (name, stderr)
        assert stderr.startswith("error: ") and len(stderr.splitlines()) == 1, stderr
        assert "a FIFO" in stderr, stderr


def sparse(path: Path, size: int) -> Path:
    with open(path, "wb") as file:
        file.truncate(size)  # no blocks on disk: a 40 GiB file that takes no space
    return path


def test_huge_files_are_refused_before_they_are_read(tmp_path):
    """Finding II.6: a 40 GiB sparse scenario, CSV result or CSV sidecar ended in a
    MemoryError traceback: every file read whole is read within a stated bound."""
    scenario = sparse(tmp_path / "huge.toml", 40 * GIB)
    done = invoke("validate", str(scenario))
    assert done.exit_code == 2
    assert "40 GiB, more than a scenario file may have (4.0 MiB)" in one_error_line(done)

    result = cdpr.simulate(cdpr.load("paper-case2").override({"simulation.duration": 0.02}))
    csv = result.to_csv(tmp_path / "run.csv")
    sidecar = csv.with_name("run.csv-metadata.json")
    sidecar.unlink()
    sparse(sidecar, 40 * GIB)
    done = invoke("run", "--from", str(csv))
    assert done.exit_code == 2
    assert "more than a result's metadata may have (64 MiB)" in one_error_line(done)
    sparse(csv, 40 * GIB)
    done = invoke("run", "--from", str(csv))
    assert done.exit_code == 2
    assert "40 GiB, more than a CSV result read whole may have" in one_error_line(done)


def test_a_fifo_given_as_a_scenario_or_result_is_refused_without_waiting(tmp_path):
    """A FIFO named by the user (a scenario, a result for --from) is refused at once."""
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    done = subprocess.run(
        [sys.executable, "-m", "cdpr", "validate", str(fifo)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2 and "is a FIFO, not a regular file" in done.stderr, done.stderr
    nc = tmp_path / "pipe.nc"
    os.mkfifo(nc)
    with pytest.raises(cdpr.ResultFileError, match="is a FIFO, not a regular file"):
        cdpr.Result.load(nc)


def limited(bytes_: int):
    """A child process whose files may not grow past ``bytes_`` (RLIMIT_FSIZE): a write
    beyond it fails with EFBIG, as one on a full disk fails with ENOSPC."""

    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # fail the write, do not kill
        resource.setrlimit(resource.RLIMIT_FSIZE, (bytes_, bytes_))

    return limit


@pytest.mark.parametrize(
    "command",
    [
        ("run", "paper-case2", "--plant", "both", "--no-check", "--duration", "1"),
        ("run", "paper-case2", "--plant", "both", "--no-check", "--duration", "1",
         "--no-figures"),
        ("sweep", "paper-case2", "--vary", "robot.scale=0.25,0.3", "--plant", "both",
         "--set", "simulation.duration=1", "--keep-series"),
    ],
    ids=["run", "run-no-figures", "sweep-keep-series"],
)  # fmt: skip
def test_a_write_that_fails_is_one_line_with_exit_3_and_keeps_what_was_written(tmp_path, command):
    """Finding II.3: on a full disk, `cdpr run` ended in an OSError traceback, with
    --no-figures in h5py's error and a segmentation fault; a --keep-series sweep too. Files
    may here not grow past 300 kB (a 1 s result is about 1.7 MB as NetCDF): the write that
    fails is named, the process exits 3, and every file it leaves loads."""
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "cdpr", *command, "--out", str(out)],
        capture_output=True, text=True, timeout=600, preexec_fn=limited(300_000),
    )  # fmt: skip
    assert done.returncode == 3, (done.returncode, done.stderr[-3000:])
    error = [line for line in done.stderr.splitlines() if line.startswith("error: ")]
    assert len(error) == 1 and "cannot be written (File too large)" in error[0], done.stderr
    assert "Traceback" not in done.stderr
    assert not list(out.rglob(".*.tmp*")), "a temporary file was left"
    for nc in out.rglob("*.nc"):
        assert len(cdpr.Result.load(nc).t) > 1
    rows = out / "rows.jsonl"
    if rows.exists():
        assert all(json.loads(line)["status"] == "ok" for line in rows.read_text().splitlines())


def tmpfs(folder: Path, size: str) -> bool:
    folder.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
        capture_output=True,
    )
    return done.returncode == 0


@pytest.mark.parametrize(
    "command",
    [
        ("run", "paper-case2", "--no-check", "--duration", "0.15"),
        ("workspace", "paper-case2", "--step", "1"),  # 366 KB of files
    ],
    ids=["run", "workspace"],
)  # fmt: skip
def test_a_full_disk_is_one_line_with_exit_3(tmp_path, command):
    """The same on a real full disk: a 256 KiB file system (tmpfs; mounting it needs root,
    which CI has, so this runs there; skipped where mounting is not allowed). The run's
    result files fit their estimate (208 KiB; results that would not are refused before the
    run, ``test_plausibility``); its figures fill the disk."""
    disk = tmp_path / "disk"
    if not tmpfs(disk, "256k"):
        pytest.skip("cannot mount a tmpfs here (not root)")
    try:
        done = subprocess.run(
            [sys.executable, "-m", "cdpr", *command, "--out", str(disk / "out")],
            capture_output=True, text=True, timeout=600,
        )  # fmt: skip
        assert done.returncode == 3, (done.returncode, done.stderr[-3000:])
        assert "cannot be written (No space left on device)" in done.stderr, done.stderr
        assert "Traceback" not in done.stderr
        assert not list((disk / "out").rglob(".*.tmp*"))
    finally:
        subprocess.run(["umount", str(disk)], check=False)
