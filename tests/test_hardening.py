"""Faults found by an adversarial campaign (issue 16), each kept fixed by a test."""

import errno
import os
import stat
from pathlib import Path

import pytest
from helpers import flat_text, invoke

import cdpr

SHORT = ["--duration", "0.01", "--plant", "massless", "--no-check"]


@pytest.mark.parametrize("name", ["../../x", "..", "", "/tmp/abs", "a/b", "x" * 81, "nul\0x"])
def test_a_name_is_a_label_not_a_path(name, tmp_path, monkeypatch):
    """Finding 1: a name that is a path is refused (exit 2) before anything is written."""
    monkeypatch.chdir(tmp_path)
    done = invoke("run", "paper-case2", "--set", f"name={name}", *SHORT)
    assert done.exit_code == 2 and "name = " in done.output and "a label" in done.output
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(cdpr.ScenarioError, match="a label"):
        cdpr.load("paper-case2").override({"name": name})


@pytest.mark.parametrize(
    "args, shown",
    [
        (["run", "paper-case2", "--plant", "[/]"], "'[/]'"),
        (["run", "paper-case2", "--plant", "[red]x"], "'[red]x'"),
        (["validate", "no[/]such"], "'no[/]such'"),
        (["run", "paper-case2", "--set", "robot.mass=[/]"], "[/]"),
        (["show", "paper-case2", "--set", "[robot]=1"], "[robot]"),
    ],
)
def test_user_text_is_never_parsed_as_markup(args, shown):
    """Finding 2: '[/]' crashed rich; '[red]x' was shown as 'x'."""
    done = invoke(*args)
    assert done.exit_code == 2 and shown in done.output


def test_the_projects_own_brackets_survive():
    done = invoke("show", "paper-case2", "--set", "robot=1")
    assert done.exit_code == 2 and "(a [section] in TOML)" in done.output


@pytest.mark.parametrize(
    "content, fragment",
    [
        (b"\xff\xfe\x00binary", "not UTF-8 text"),
        ('name = "caf\xe9"\n'.encode("latin-1"), "not UTF-8 text"),
        (b"a = " + b"[" * 100_000, "nested too deeply"),
    ],
)
def test_unreadable_scenario_files_are_one_line_errors(content, fragment, tmp_path):
    """Finding 3: binary, Latin-1 and absurdly nested files gave tracebacks."""
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    done = invoke("validate", str(path))
    assert done.exit_code == 2 and fragment in done.output


def deny_as_root(monkeypatch, file: Path, folder: Path) -> None:
    """What the system tells any user but root about a file of mode 0 and a folder of mode
    0500: root reads and writes everything, so there (as in CI) the system's answer is
    simulated, at the calls that get it (opening the file, creating an entry in the folder)."""
    if os.geteuid() != 0:
        return
    real_open, real_mkdir = os.open, os.mkdir

    def opened(path, *args, **kwargs):
        if Path(path) == file:
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
        return real_open(path, *args, **kwargs)

    def made(path, *args, **kwargs):
        if Path(path).parent == folder:
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
        return real_mkdir(path, *args, **kwargs)

    monkeypatch.setattr(os, "open", opened)
    monkeypatch.setattr(os, "mkdir", made)


def test_an_unreadable_file_and_a_read_only_folder_are_refused(tmp_path, monkeypatch):
    path = tmp_path / "locked.toml"
    path.write_text(cdpr.load("paper-case2").to_toml())
    path.chmod(0)
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(stat.S_IRUSR | stat.S_IXUSR)
    deny_as_root(monkeypatch, path, folder)
    done = invoke("validate", str(path))
    assert done.exit_code == 2 and "Permission denied" in done.output, done.output
    done = invoke("run", "paper-case2", *SHORT, "--out", str(folder / "x"))
    assert done.exit_code == 2 and "--out" in done.output and "wall time" not in done.output
    assert not (folder / "x").exists()


def test_an_output_folder_that_cannot_be_is_refused_before_the_run(tmp_path):
    """Finding 3: --out at a file, or under one, failed only after the simulation."""
    file = tmp_path / "afile"
    file.write_text("")
    for out, fragment in ((file, "is not a folder"), (file / "sub", "lies under a file")):
        done = invoke("run", "paper-case2", *SHORT, "--out", str(out))
        assert done.exit_code == 2 and fragment in done.output
        assert "wall time" not in done.output  # nothing was simulated


def test_written_files_follow_the_umask(tmp_path):
    """Finding 9: every output file was 0600 (mkstemp's mode) whatever the umask."""
    from cdpr.atomic import _UMASK

    done = invoke("run", "paper-case2", *SHORT, "--out", str(tmp_path / "out"))
    assert done.exit_code == 0, done.output
    for path in (tmp_path / "out").iterdir():
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~_UMASK, path.name


def _crafted(tmp_path, change):
    """A real result file, then ``change(h5py.File)`` applied to a copy of it."""
    import shutil

    import h5py

    original = tmp_path / "original"
    if not (original / "massless.nc").exists():
        done = invoke("run", "paper-case2", *SHORT, "--no-figures", "--out", str(original))
        assert done.exit_code == 0, done.output
    path = tmp_path / "crafted.nc"
    shutil.copy(original / "massless.nc", path)
    with h5py.File(path, "r+") as file:
        change(file)
    return path


def _edit_metadata(edit):
    import json

    def change(file):
        metadata = json.loads(file.attrs["metadata"])
        edit(metadata)
        file.attrs["metadata"] = json.dumps(metadata)

    return change


@pytest.mark.parametrize(
    "change, fragment",
    [
        (lambda f: f.attrs.__setitem__("metadata", "[1, 2]"), "JSON list, not an object"),
        (lambda f: f.attrs.__setitem__("metadata", "{nope"), "not a cdpr result"),
        (lambda f: f.attrs.__delitem__("metadata"), "not a cdpr result"),
        (_edit_metadata(lambda m: m.pop("scenario")), "no stored scenario"),
        (_edit_metadata(lambda m: m.pop("plant")), "no stored scenario"),
        (_edit_metadata(lambda m: m.__setitem__("scenario", 3)), "no stored scenario"),
        (lambda f: f.__delitem__("pose"), "no variable named 'pose'"),
        (lambda f: f.attrs.__setitem__("format_version", [1, 2]), "format version"),
    ],
)
def test_crafted_result_files_are_one_line_errors(change, fragment, tmp_path):
    """Finding 5: `run --from` on crafted NetCDF files gave tracebacks."""
    path = _crafted(tmp_path, change)
    done = invoke("run", "--from", str(path), "--no-check", "--out", str(tmp_path / "o"))
    assert done.exit_code == 2 and fragment in done.output


def test_a_hand_edited_stored_scenario_is_reported(tmp_path):
    def edit(metadata):
        metadata["scenario"] = metadata["scenario"].replace("mass = ", "mass = 1", 1)

    path = _crafted(tmp_path, _edit_metadata(edit))
    done = invoke("run", "--from", str(path), "--no-check", "--no-figures", "--out", str(tmp_path))
    assert done.exit_code == 0 and "was edited since it ran" in done.output
    original = tmp_path / "original" / "massless.nc"
    done = invoke(
        "run", "--from", str(original), "--no-check", "--no-figures", "--out", str(tmp_path)
    )
    assert done.exit_code == 0 and "was edited" not in done.output


@pytest.mark.parametrize(
    "text",
    [
        b"# {bad\nt,y\n1,2\n",
        b"# [1]\nt,y\n1,2\n",
        b'# {"plant": "massless"}\nt,y,z\n',
        b'# {"plant": "massless"}\nt,y\nx,2\n',
        b'# {"plant": "massless"}\nt,y\n1,2\n3\n',
        b"\xff\xfe\x00",
        b"",
    ],
)
def test_crafted_csv_results_are_one_line_errors(text, tmp_path):
    path = tmp_path / "crafted.csv"
    path.write_bytes(text)
    _assert_refused(path, tmp_path)


@pytest.mark.parametrize(
    "sidecar",
    [
        None,
        b"",
        b"[1]",
        b"{bad",
        b'{"cdpr:format_version": 99}',
        b'{"cdpr:format_version": 1}',
        b'{"cdpr:format_version": 1, "cdpr:metadata": [1]}',
        b"\xff\xfe",
    ],
)
def test_csv_results_with_a_crafted_or_missing_sidecar_are_one_line_errors(sidecar, tmp_path):
    path = tmp_path / "crafted.csv"
    path.write_text("t,y\n1,2\n")
    if sidecar is not None:
        (tmp_path / "crafted.csv-metadata.json").write_bytes(sidecar)
    _assert_refused(path, tmp_path)


def _assert_refused(path, tmp_path):
    with pytest.raises(cdpr.ResultFileError, match="crafted.csv"):
        cdpr.Result.load(path)
    done = invoke("run", "--from", str(path), "--out", str(tmp_path / "o"))
    assert done.exit_code == 2


@pytest.mark.parametrize("address", ["garbage", "tls://x:1", "inproc://x", "ucx://x:1", "", " "])
def test_scheduler_addresses_other_than_tcp_are_refused(address):
    """Finding 7: such addresses gave tracebacks; '' silently started a local cluster."""
    done = invoke("sweep", "paper-case2", "--vary", "robot.scale=0.25", "--scheduler", address)
    assert done.exit_code == 2 and "tcp://host:port" in done.output


@pytest.mark.parametrize("command", ["sweep", "workspace"])
@pytest.mark.parametrize("seconds", ["0", "-1", "nan", "inf", "3601"])
def test_a_connect_timeout_out_of_range_is_one_line(command, seconds):
    grid = ["--vary", "robot.scale=0.25"] if command == "sweep" else ["--step", "1"]
    done = invoke(command, "paper-case2", *grid, "--scheduler", "tcp://127.0.0.1:1",
                  "--connect-timeout", seconds)  # fmt: skip
    assert done.exit_code == 2
    assert f"--connect-timeout = {float(seconds)}" in done.output and "at most 3600" in done.output


@pytest.mark.slow
def test_a_silent_or_garbling_scheduler_is_a_bounded_one_line_error(tmp_path):
    """Finding 7: a listener that accepts and never answers hung the sweep; one that sends
    garbage gave a traceback. Both now end with exit 2 after the connection timeout."""
    import socket
    import subprocess
    import sys
    import threading
    import time

    timeout = 2.0  # [s] --connect-timeout (the default, 10 s, would make this test 20 s)

    silent, garbling = socket.socket(), socket.socket()
    for sock in (silent, garbling):
        sock.bind(("127.0.0.1", 0))
        sock.listen(4)
    stop = threading.Event()

    def serve(sock, garbage):
        sock.settimeout(0.1)
        held = []
        while not stop.is_set():
            try:
                connection, _ = sock.accept()
            except OSError:
                continue
            held.append(connection)
            if garbage:
                connection.sendall(b"\x00garbage\xff" * 100)

    threads = [
        threading.Thread(target=serve, args=(s, g), daemon=True)
        for s, g in ((silent, False), (garbling, True))
    ]
    for thread in threads:
        thread.start()
    try:
        began = time.monotonic()
        grid = ["--vary", "robot.scale=0.25", "--plant", "massless"]

        def sweep(k: int, sock):  # a process of its own: a failed Client leaves global state
            address = f"tcp://127.0.0.1:{sock.getsockname()[1]}"
            return subprocess.Popen(
                [sys.executable, "-m", "cdpr", "sweep", "paper-case2", *grid, "--scheduler",
                 address, "--connect-timeout", str(timeout), "--out", str(tmp_path / f"s{k}")],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            )  # fmt: skip

        sweeps = [sweep(k, sock) for k, sock in enumerate((silent, garbling))]  # side by side:
        # each mostly waits out its timeout
        for process in sweeps:
            try:
                _, stderr = process.communicate(timeout=120)
            finally:
                process.kill()
            assert process.returncode == 2 and "cannot connect" in stderr
        # bounded, not hung: the timeout and a process's start (4-7 s measured, both at once)
        # within 15 times the timeout, which a busy machine cannot break (a hang runs to the
        # 120 s of communicate)
        assert time.monotonic() - began < 15 * timeout
        # in this process: the failed connection leaves nothing that breaks a later command
        # (it used to: Dask's client went on and raised a MemoryError in the next command)
        garbled = f"tcp://127.0.0.1:{garbling.getsockname()[1]}"
        grid = ["--vary", "robot.scale=0.25", "--plant", "massless", "--out", str(tmp_path)]
        done = invoke("sweep", "paper-case2", *grid, "--scheduler", garbled)
        assert done.exit_code == 2 and "cannot connect" in done.output
        time.sleep(3.0)  # the time a leftover client took to retry
        later = invoke("run", "paper-case2", "--duration", "0.02", "--no-check", "--no-figures",
                       "--out", str(tmp_path / "later"))  # fmt: skip
        assert later.exit_code == 0 and later.exception is None
    finally:
        stop.set()


@pytest.mark.parametrize(
    "key, value, fragment",
    [
        ("robot.mass", 5e-324, "greater than or equal to 0.001"),
        ("robot.inertia", 5e-324, "greater than or equal to 0.000001"),
        ("trajectory.radius", 5e-324, "greater than or equal to 0.001"),
        ("robot.attachments", [[0.0, 0.0]] * 4, "all at one point"),
    ],
)
def test_inputs_that_would_fail_later_are_refused_up_front(key, value, fragment):
    """Finding 10: a denormal mass, inertia or radius passed validation and failed at t = 0
    blaming the plant; attachments at one point ran to exit 0 with every tick infeasible."""
    with pytest.raises(cdpr.ScenarioError, match=fragment):
        cdpr.load("paper-case2").override({key: value})


def test_nan_exaggeration_and_repeated_sweep_values_are_refused():
    """Finding 10: --exaggeration nan drew an empty figure; --vary robot.scale=1,1.0 ran the
    same point twice."""
    done = invoke("run", "paper-case2", *SHORT, "--exaggeration", "nan")
    assert done.exit_code == 2 and "--exaggeration" in done.output
    done = invoke("sweep", "paper-case2", "--vary", "robot.scale=1,1.0", "--dry-run")
    assert done.exit_code == 2 and "values repeat" in done.output


@pytest.mark.slow
def test_ctrl_c_stops_a_sweep_quickly_with_its_points_kept(tmp_path):
    """Finding 11: Ctrl-C during a sweep printed worker tracebacks, took 4–10 s and never said
    'interrupted'. Now: exit 130 within a few seconds (the running points finish), one line,
    every finished point in the journal, and the rerun resumes."""
    import json
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "sweep"
    grid = ["--vary", "controller.natural_frequency=3:10:400", "--plant", "massive"]
    command = [sys.executable, "-m", "cdpr", "sweep", "paper-case1", *grid, "--out", str(out)]
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # as in a terminal
    )
    journal = out / "rows.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (
        not journal.exists() or journal.read_text().count("\n") < 3
    ):
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    began = time.monotonic()
    _, stderr = process.communicate(timeout=60)
    # quickly: the running points finish (1-3 s measured); the bound is a generous multiple
    # of that, which a busy machine cannot break (before the fix a sweep went on to its end)
    assert process.returncode == 130 and time.monotonic() - began < 30
    assert "interrupted:" in stderr and "Traceback" not in stderr
    rows = [json.loads(line) for line in journal.read_text().splitlines()]
    assert 3 <= len(rows) < 400 and all(r["status"] == "ok" for r in rows)


def test_a_slow_run_is_announced_before_it_runs_and_once(tmp_path):
    """Finding 12: "the run will be slow" was printed after the run it announced."""
    done = invoke(
        "run", "paper-case2", "--plant", "massive", "--duration", "0.02", "--no-check",
        "--no-figures", "--set", "simulation.min_step=0.01", "--out", str(tmp_path),
    )  # fmt: skip
    assert done.exit_code == 0, done.output
    warning = done.output.index("the run will be slow")
    assert warning < done.output.index("simulated)")  # before the summary table
    assert done.output.count("the run will be slow") == 1


def test_local_sweeps_and_maps_start_no_dask_cluster(tmp_path):
    """Finding 8: the embedded cluster served HTTP on 127.0.0.1:8787 without --dashboard and
    ran any local client's code. A local sweep (threads) and a map (worker processes over
    pipes) now never load Dask's distributed package, so nothing listens."""
    import subprocess
    import sys

    script = tmp_path / "local.py"
    script.write_text(
        "import sys\n"
        "import cdpr\n"
        "if __name__ == '__main__':\n"
        "    s = cdpr.load('paper-case2').override({'simulation.duration': 0.05})\n"
        "    cdpr.sweep(s, {'robot.scale': [0.25, 0.3]}, plant='massless', workers=2)\n"
        "    cdpr.workspace(s, step=0.5, frequencies=False, workers=2)\n"
        "    print('distributed' in sys.modules)\n"
    )
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-1] == "False"


def test_damaged_netcdf_results_print_no_traceback_when_collected(tmp_path, monkeypatch):
    """h5netcdf, given a damaged file, fails half-built and prints 'Exception ignored …
    Traceback' when the object is collected; results are checked with h5py first."""
    import gc
    import random
    import sys

    collected = []
    monkeypatch.setattr(sys, "unraisablehook", lambda info: collected.append(info.exc_value))
    scenario = cdpr.load("paper-case2").override({"simulation.duration": 0.02})
    data = cdpr.simulate(scenario, "massless").to_netcdf(tmp_path / "x.nc").read_bytes()
    rng = random.Random(1)
    for _ in range(100):
        damaged = bytearray(data)
        for _ in range(20):
            damaged[rng.randrange(len(damaged))] = rng.randrange(256)
        (tmp_path / "y.nc").write_bytes(bytes(damaged))
        with pytest.raises(cdpr.ResultFileError):
            cdpr.Result.load(tmp_path / "y.nc")
        gc.collect(1)  # the young generations hold it (a full collection here takes 0.3 s)
    assert collected == []


def test_a_dashboard_sweep_listens_on_loopback_only(tmp_path):
    """Finding II.1: besides its dashboard on 127.0.0.1:8787, the in-process worker's HTTP
    server listened on 0.0.0.0 and [::]. The sweep's process lists its own listening sockets
    every 20 ms while `cdpr sweep --dashboard` runs."""
    import json
    import subprocess
    import sys

    script = tmp_path / "listen.py"
    script.write_text(
        "import json, threading, psutil\n"
        "from typer.testing import CliRunner\n"
        "from cdpr.cli import app\n"
        "seen, done = set(), threading.Event()\n"
        "def watch():\n"
        "    while not done.is_set():\n"
        "        for c in psutil.Process().net_connections(kind='inet'):\n"
        "            if c.status == psutil.CONN_LISTEN:\n"
        "                seen.add(c.laddr.ip)\n"
        "        done.wait(0.02)\n"
        "t = threading.Thread(target=watch)\n"
        "t.start()\n"
        "r = CliRunner().invoke(app, ['sweep', 'paper-case2', '--vary', 'robot.scale=0.25,0.3',\n"
        "    '--plant', 'massless', '--set', 'simulation.duration=0.05', '--dashboard',\n"
        f"    '--out', {str(tmp_path / 'out')!r}])\n"
        "done.set()\n"
        "t.join()\n"
        "print(json.dumps([r.exit_code, sorted(seen)]))\n"
    )
    ran = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert ran.returncode == 0, ran.stderr
    code, listening = json.loads(ran.stdout.splitlines()[-1])
    assert code == 0, ran.stdout
    assert listening and set(listening) <= {"127.0.0.1", "::1"}, listening


def test_the_documented_connection_timeout_and_dashboard_are_the_codes():
    """README.md and docs/reliability.md state the default --connect-timeout and where the
    dashboard listens; the command's help and its constants say the same."""
    from cdpr.cli import CONNECT_SECONDS, MAX_CONNECT_SECONDS
    from cdpr.sweep.cluster import DASHBOARD

    root = Path(__file__).parents[1]
    readme = flat_text(root / "README.md")
    reliability = flat_text(root / "docs" / "reliability.md")
    seconds, most = f"{CONNECT_SECONDS:g}", f"{MAX_CONNECT_SECONDS:g}"
    assert (seconds, most, DASHBOARD) == ("10", "3600", "127.0.0.1:8787")
    assert f"how long it waits for the scheduler, {seconds} s by default" in readme
    assert f"dashboard listens on {DASHBOARD}" in readme
    assert f"(`--connect-timeout SECONDS`, default {seconds}, at most {most})" in reliability
    assert f"dashboard listens on {DASHBOARD} " in reliability
    shown = " ".join(invoke("sweep", "--help").output.split())
    assert f"dashboard on {DASHBOARD}" in shown and f"[default: {seconds}" in shown
