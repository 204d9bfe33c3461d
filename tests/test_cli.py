"""The ``cdpr`` command: every command shown in the README runs, errors exit with status 2.

The commands run in-process (``typer``'s CliRunner); one test runs the installed entry point
in a subprocess, as a user's shell does.
"""

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import REPRODUCTION, invoke
from pydantic import BaseModel
from typer.testing import CliRunner

import cdpr as package
from cdpr.cli import app

README = Path(__file__).parents[1] / "README.md"
SHORT_RUN = ["--duration", "0.05"]
BAD = sorted((Path(__file__).parent / "data" / "bad").glob("*.toml"))


def readme_commands() -> list[str]:
    """Lines starting with `cdpr ` inside ```sh blocks of the README (comments stripped)."""
    blocks = re.findall(r"```sh\n(.*?)```", README.read_text(), flags=re.S)
    lines = []
    for block in blocks:
        for line in block.splitlines():
            for part in line.split("&&"):
                part = part.split("#")[0].strip()
                if part.startswith("cdpr "):
                    lines.append(part)
    return lines


def cdpr(*args: str, cwd: Path, monkeypatch):
    """Run the command in-process in ``cwd``; the result has exit_code, stdout, stderr."""
    monkeypatch.chdir(cwd)
    return CliRunner().invoke(app, list(args))


def test_readme_shows_commands():
    assert any(c.startswith("cdpr run") for c in readme_commands())


@pytest.mark.parametrize(
    "command",
    [
        pytest.param(c, marks=REPRODUCTION) if c.startswith("cdpr reproduce") else c
        for c in readme_commands()
    ],
)
def test_readme_command_runs(command, tmp_path, monkeypatch, request):
    args = shlex.split(command)[1:]
    if args[0] == "reproduce":  # the session's fast reproduction ran exactly this command
        assert (request.getfixturevalue("fast_reproduction") / "report.html").is_file()
        return
    if args[0] == "run" and "--duration" not in args:
        args += SHORT_RUN
    if args[0] == "sweep":
        args += ["--set", "simulation.duration=0.3"]
    files = re.findall(r"(examples/\S+\.toml)", command)
    files += [f"examples/{m}.py" for m in re.findall(r"examples\.(\w+):", command)]  # --controller
    for name in files:
        target = tmp_path / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(Path(__file__).parents[1] / name, target)
    done = cdpr(*args, cwd=tmp_path, monkeypatch=monkeypatch)
    assert done.exit_code == 0, done.output + done.stderr
    assert done.exception is None or isinstance(done.exception, SystemExit)


def test_run_writes_result_and_figures(tmp_path, monkeypatch):
    done = cdpr(
        "run", "paper-case2", "--out", "o", *SHORT_RUN, cwd=tmp_path, monkeypatch=monkeypatch
    )
    assert done.exit_code == 0, done.stderr
    names = {p.name for p in (tmp_path / "o").iterdir()}
    assert {
        "massless.nc",
        "massless.csv",
        "massless.csv-metadata.json",
        "massless-path.png",
        "massless-error.png",
        "massless-tensions.png",
    } <= names
    assert "max tracking error" in done.stdout


def test_run_both_plants_writes_comparison_figures(tmp_path, monkeypatch):
    done = cdpr(
        "run",
        "--plant",
        "both",
        "--out",
        "o",
        "--exaggeration",
        "10",
        *SHORT_RUN,
        cwd=tmp_path,
        monkeypatch=monkeypatch,
    )
    assert done.exit_code == 0, done.stderr
    names = {p.name for p in (tmp_path / "o").iterdir()}
    assert {
        "massless.nc",
        "massive.nc",
        "comparison-path.png",
        "comparison-error.png",
        "comparison-tensions.png",
        "comparison-shapes.png",
    } <= names
    assert not any("exaggerated" in n for n in names)  # the factor goes into the shapes figure
    assert "massive" in done.stdout and "massless" in done.stdout


def test_diverging_run_exits_3_and_keeps_a_loadable_partial_result(tmp_path, monkeypatch):
    done = cdpr(
        "run",
        "paper-case2",
        "--plant",
        "massive",
        "--set",
        "massive.modes=16",
        "--set",
        "simulation.substeps=1",
        "--out",
        "o",
        cwd=tmp_path,
        monkeypatch=monkeypatch,
    )
    assert done.exit_code == 3
    assert "t = " in done.stderr and "cable" in done.stderr and "Traceback" not in done.stderr
    partial = package.Result.load(tmp_path / "o" / "massive.nc")
    assert partial.status == "failed" and len(partial.t) > 0


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["run", "--set", "cables.f_min=-1"], "cables.f_min = -1"),
        (["run", "--set", "robot.mass"], "expected key=value"),
        (["run", "--plant", "rigid"], "--plant = 'rigid'"),
        (["run", "nowhere.toml"], "no such file"),
        (["validate", "nowhere.toml"], "no such file"),
        (["show", "paper-case1", "--set", "trajectory.radius=9"], "leaves the frame"),
    ],
)
def test_bad_input_is_one_line_with_exit_status_2(args, fragment, tmp_path, monkeypatch):
    done = cdpr(*args, cwd=tmp_path, monkeypatch=monkeypatch)
    assert done.exit_code == 2
    assert fragment in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_validate_rejects_every_corpus_file(path, tmp_path, monkeypatch):
    done = cdpr("validate", str(path), cwd=tmp_path, monkeypatch=monkeypatch)
    assert done.exit_code == 2, done.stdout
    lines = done.stderr.strip().splitlines()  # one a problem: not-a-table.toml has two
    assert len(lines) == (2 if path.stem == "not-a-table" else 1)
    assert all(line.startswith("error: ") for line in lines)


def test_the_installed_command_runs_in_a_shell_with_its_exit_statuses(tmp_path):
    """The console script a user types (not the in-process app): ok, then bad input."""
    command = shutil.which("cdpr") or ""
    base = [command] if command else [sys.executable, "-m", "cdpr"]
    done = subprocess.run(
        [*base, "validate", "paper-case1"], cwd=tmp_path, capture_output=True, text=True
    )
    assert done.returncode == 0 and done.stdout.startswith("ok: paper-case1"), done.stderr
    bad = subprocess.run(
        [*base, "run", "--set", "cables.f_min=-1"], cwd=tmp_path, capture_output=True, text=True
    )
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert bad.stderr.strip().startswith("error: cables.f_min = -1")


@pytest.mark.parametrize("name", ["paper-case1", "examples/waypoints.toml"])
def test_show_prints_every_key_set_or_unset_and_reads_back(name):
    """Every field of every section appears, as a key or (unset) as a comment saying what it
    resolves to; the output is the scenario as TOML."""
    import tomllib

    done = invoke("show", str(Path(__file__).parents[1] / name) if "/" in name else name)
    assert done.exit_code == 0
    scenario = package.load(str(Path(__file__).parents[1] / name) if "/" in name else name)
    sections, current = {}, None
    for line in done.stdout.splitlines():
        if line.startswith("["):
            current = sections.setdefault(line.strip("[]"), set())
        elif current is not None and line:
            current.add(line.lstrip("# ").split(" ")[0].rstrip(":"))
    for section, fields in sections.items():
        model = scenario
        for part in section.split("."):
            model = getattr(model, part)
        expected = {
            f for f in type(model).model_fields if not isinstance(getattr(model, f), BaseModel)
        }
        unused = (
            {"start", "end", "points", "center", "radius"} if section == "trajectory" else set()
        )
        assert expected - unused <= fields, (section, expected - fields)
    assert "duration: unset; the trajectory with its hold" in done.stdout
    assert package.scenario.from_dict(tomllib.loads(done.stdout)) == scenario


def test_version_and_plain_help():
    done = invoke("--version")
    assert done.exit_code == 0 and done.stdout.strip() == f"cdpr {package.__version__}"
    for command in ("run", "sweep", "workspace", "check", "show", "reproduce", "validate"):
        text = invoke(command, "--help").stdout
        assert "<bool>" not in text and "<list" not in text, command


def test_without_a_terminal_progress_is_plain_lines_and_a_slow_set_up_is_announced(
    tmp_path, monkeypatch
):
    from cdpr import cli

    monkeypatch.setattr(cli.ProgressBar, "QUIET", 0.0)
    monkeypatch.setattr(cli.SetupNotice, "AFTER", 0.0)
    done = invoke("run", "paper-case2", "--duration", "33", "--out", str(tmp_path), "--no-figures")
    assert done.exit_code == 0
    lines = done.stderr.splitlines()  # 33 000 ticks: progress after each chunk of 8192
    assert any(x.startswith("paper-case2 · massless: 100 % after ") for x in lines), lines
    assert sum("massless: " in line and " % after " in line for line in lines) == 5
    assert any("setting up (numba compiles the kernels on a first run" in x for x in lines)
    assert "\x1b[" not in done.stderr  # no terminal control sequences
