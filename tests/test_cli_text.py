"""What the ``cdpr`` command prints besides results: the command list whole, option help that
says what is refused, paths on one line, no stray empty line from a progress bar."""

import inspect

import pytest
from helpers import invoke
from typer.testing import CliRunner

from cdpr import cli
from cdpr.cli import Terminal, app


def first_sentence(command) -> str:
    """A command's description up to its first full stop, on one line."""
    text = " ".join(inspect.cleandoc(command.help).split())
    return text[: text.index(". ") + 1] if ". " in text else text


@pytest.mark.parametrize("columns", ["60", "100"])
def test_the_command_list_shows_each_description_whole(columns):
    """click cut the descriptions to one line with '...'."""
    import typer.main

    done = CliRunner().invoke(app, ["--help"], env={"COLUMNS": columns})
    assert done.exit_code == 0
    listed = " ".join(done.output.split("Commands:")[1].split())
    assert "..." not in listed
    group = typer.main.get_command(app)
    for name, command in group.commands.items():
        assert f"{name} {first_sentence(command)}" in listed, name


def test_the_step_help_says_what_is_refused():
    """The help said x>=0 while 0 is refused: it says > 0, and 0 is refused saying so."""
    helped = invoke("workspace", "--help")
    text = " ".join(helped.output.split())
    assert "Grid step [m], a number > 0" in text and "x>=0" not in text
    refused = invoke("workspace", "paper-case2", "--step", "0")
    assert refused.exit_code == 2 and "finite number > 0" in refused.output


def test_sweep_prints_paths_whole_and_starts_with_its_first_line(tmp_path, monkeypatch):
    """On a terminal with TERM=dumb rich drew no bar but ended it with an empty line; on 80
    columns the summary's path wrapped."""
    dumb = Terminal(stderr=True, markup=False, force_terminal=True, _environ={"TERM": "dumb"})
    monkeypatch.setattr(cli, "err", dumb)
    target = tmp_path / ("a-folder-with-a-long-name-" * 3) / "sweep"
    done = CliRunner().invoke(
        app,
        [
            "sweep",
            "paper-case2",
            "--vary",
            "controller.natural_frequency=5,10",
            "--plant",
            "massless",
            "--set",
            "simulation.duration=0.05",
            "--out",
            str(target),
        ],
        env={"COLUMNS": "80"},
    )
    assert done.exit_code == 0, done.output
    lines = done.stdout.splitlines()
    assert lines[0].startswith("2 points (2 computed now, 0 failed)")
    assert f"summary: {target / 'summary.zarr'} (and summary.csv)" in lines[0]
    assert lines[1] == f"figure: {target / 'sweep-max_tracking_error.png'}"
    assert not done.stderr.strip(), done.stderr  # nothing but an empty line was there
    assert done.stderr == ""
