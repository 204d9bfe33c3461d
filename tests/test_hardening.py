"""Faults found by an adversarial campaign (issue 16), each kept fixed by a test."""

import os
import stat

import pytest
from typer.testing import CliRunner

import cdpr
from cdpr.cli import app

runner = CliRunner()
SHORT = ["--duration", "0.01", "--plant", "massless", "--no-check"]


def invoke(*args, cwd=None):
    return runner.invoke(app, list(args), catch_exceptions=False)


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


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads and writes everything")
def test_an_unreadable_file_and_a_read_only_folder_are_refused(tmp_path):
    path = tmp_path / "locked.toml"
    path.write_text(cdpr.load("paper-case2").to_toml())
    path.chmod(0)
    assert invoke("validate", str(path)).exit_code == 2
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(stat.S_IRUSR | stat.S_IXUSR)
    done = invoke("run", "paper-case2", *SHORT, "--out", str(folder / "x"))
    assert done.exit_code == 2 and "--out" in done.output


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
