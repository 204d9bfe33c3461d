"""The README's Python and TOML blocks run as shown (its shell commands: ``test_cli``)."""

import re
from pathlib import Path

import pytest

import cdpr

README = Path(__file__).parents[1] / "README.md"


def blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README.read_text(), flags=re.S)


def test_the_readme_has_python_and_toml_blocks():
    assert blocks("python") and blocks("toml")


@pytest.mark.parametrize("code", blocks("python"))
def test_a_python_block_runs(code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})


@pytest.mark.parametrize("text", blocks("toml"))
def test_a_toml_block_is_a_valid_scenario(text):
    scenario = cdpr.scenario.from_toml(text, "README.md")
    assert scenario.name
