"""The README's Python and TOML blocks run as shown (its shell commands: ``test_cli``)."""

import re
from pathlib import Path

import numpy as np
import pytest

import cdpr

README = Path(__file__).parents[1] / "README.md"


def blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README.read_text(), flags=re.S)


def test_the_readme_has_python_and_toml_blocks():
    assert blocks("python") and blocks("toml")


def sweep_block(names: dict, printed: str) -> None:
    """A grid of scale × plant (two scales, one plant) of errors in metres, as printed."""
    errors = names["result"].to_xarray().max_tracking_error.values
    assert errors.shape == (2, 1) and np.all((errors > 0) & (errors < 0.1))
    assert printed.strip() == str(errors)


def simulate_block(names: dict, printed: str) -> None:
    """The error printed in metres; the file read back as written; a table row per tick;
    the three figures; the massive run's tensions and slack printed; a free vibration with
    no controller (its commands are the start's lengths, held); the built system's parts."""
    result, massive, free, system = (names[k] for k in ("result", "massive", "free", "system"))
    lines = printed.splitlines()
    assert float(lines[0]) == result.max_tracking_error < 0.01
    back = cdpr.Result.load("case1.nc")
    np.testing.assert_array_equal(back.pose, result.pose)
    assert len(names["table"]) == len(result.t)
    kinds = {p.stem.split("-", 1)[1] for p in Path("figures").glob("*.png")}
    assert kinds == {"path", "error", "tensions"}
    assert lines[1] == f"{massive.tensions_end.min()} {massive.slack_events}"
    assert free.pose[0, 0] - free.reference[0, 0] == pytest.approx(0.05, abs=1e-12)
    assert lines[2] == f"{system.recording.ticks} massive pid" and len(massive.t) > 1


CHECKS = {"cdpr.sweep(": sweep_block, "cdpr.build(": simulate_block}
"""What each README block's comments say it does, by a call only that block makes."""


@pytest.mark.parametrize("code", blocks("python"))
def test_a_python_block_runs_and_does_what_its_comments_say(code, tmp_path, monkeypatch, capsys):
    (check,) = [check for call, check in CHECKS.items() if call in code]  # each block has one
    monkeypatch.chdir(tmp_path)
    names: dict = {}
    exec(compile(code, "README.md", "exec"), names)
    check(names, capsys.readouterr().out)


@pytest.mark.parametrize("text", blocks("toml"))
def test_a_toml_block_is_a_valid_scenario(text):
    scenario = cdpr.scenario.from_toml(text, "README.md")
    assert scenario.name


def test_the_toml_blocks_optional_sections_show_the_defaults():
    """The README's scenario block sets every key of its optional [controller],
    [controller.model] and [massive] sections, and the simulation's shape keys, to its default
    (the natural frequency to the 10 rad/s an unset one means): a copy changes nothing by
    keeping them."""
    import tomllib

    from cdpr.controllers.options import DEFAULT_NATURAL_FREQUENCY

    (text,) = [block for block in blocks("toml") if "[controller.model]" in block]
    written = tomllib.loads(text)
    keys = [
        f"{section}.{key}"
        for section in ("controller", "massive")
        for key, value in written[section].items()
        if not isinstance(value, dict)
    ]
    keys += [f"controller.model.{key}" for key in written["controller"]["model"]]
    keys += ["simulation.shape_points", "simulation.shape_every"]
    scenario = cdpr.scenario.from_toml(text)
    defaults = scenario.override({}, unset=keys).to_dict()
    shown = scenario.to_dict()

    def value(tree, key):
        for part in key.split("."):
            tree = tree.get(part) if isinstance(tree, dict) else None
        return tree

    for key in keys:
        expected = value(defaults, key)
        if key == "controller.natural_frequency":
            assert expected in (None, {}) and value(shown, key) == DEFAULT_NATURAL_FREQUENCY
            continue
        assert value(shown, key) == expected, key
