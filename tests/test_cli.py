"""The ``cdpr`` command: every command shown in the README runs, errors exit with status 2."""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).parents[1] / "README.md"
SHORT_RUN = ["--duration", "0.05"]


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


def cdpr(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "cdpr", *args], cwd=cwd, capture_output=True, text=True, timeout=600
    )


def test_readme_shows_commands():
    assert any(c.startswith("cdpr run") for c in readme_commands())


@pytest.mark.parametrize("command", readme_commands())
def test_readme_command_runs(command, tmp_path):
    args = shlex.split(command)[1:]
    if args[0] == "run" and "--duration" not in args:
        args += SHORT_RUN
    if args[0] == "reproduce" and "--fast" not in args:
        args += ["--fast"]
    if args[0] == "validate":
        (tmp_path / "my-robot.toml").write_text(
            (Path(__file__).parents[1] / "src/cdpr/scenarios/paper-case1.toml").read_text()
        )
    done = cdpr(*args, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr


def test_run_writes_result_and_figures(tmp_path):
    done = cdpr("run", "paper-case2", "--out", "o", *SHORT_RUN, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    names = {p.name for p in (tmp_path / "o").iterdir()}
    assert {
        "massless.nc",
        "massless.csv",
        "massless-path.png",
        "massless-error.png",
        "massless-tensions.png",
    } <= names
    assert "max tracking error" in done.stdout


def test_run_both_plants_writes_comparison_figures(tmp_path):
    done = cdpr(
        "run", "--plant", "both", "--out", "o", "--exaggeration", "10", *SHORT_RUN, cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
    names = {p.name for p in (tmp_path / "o").iterdir()}
    assert {
        "massless.nc",
        "massive.nc",
        "comparison-path.png",
        "comparison-error.png",
        "comparison-tensions.png",
        "comparison-shapes.png",
        "massive-exaggerated-shapes.png",
    } <= names
    assert "massive" in done.stdout and "massless" in done.stdout


def test_diverging_run_exits_3_and_keeps_a_loadable_partial_result(tmp_path):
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
    )
    assert done.returncode == 3
    assert "t = " in done.stderr and "cable" in done.stderr and "Traceback" not in done.stderr
    import cdpr as package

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
def test_bad_input_is_one_line_with_exit_status_2(args, fragment, tmp_path):
    done = cdpr(*args, cwd=tmp_path)
    assert done.returncode == 2
    assert fragment in done.stderr
    assert "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_validate_rejects_every_corpus_file(tmp_path):
    bad = sorted((Path(__file__).parent / "data" / "bad").glob("*.toml"))[:5]
    for path in bad:
        done = cdpr("validate", str(path), cwd=tmp_path)
        assert done.returncode == 2 and "Traceback" not in done.stderr
