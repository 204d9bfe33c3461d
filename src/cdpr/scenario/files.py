"""Scenarios as files: TOML in and out, the built-in scenarios, validation of nested dicts."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import ValidationError

from ..sections import MISSING, FieldProblem
from .errors import ScenarioError, scenario_error
from .overrides import migrate
from .schema import Scenario


def to_toml(scenario: Scenario) -> str:
    """The scenario as TOML text (every key, defaults included; None values left out)."""
    return tomli_w.dumps(scenario.to_dict())


def from_dict(data: dict[str, Any]) -> Scenario:
    """Validate a nested dict (as read from TOML) into a Scenario; raises ScenarioError."""
    if not isinstance(data, dict):
        raise ScenarioError("scenario", data, "must be a table of sections")
    data = migrate(data)
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise scenario_error(exc) from None
    except FieldProblem as exc:  # raised by a domain constructor outside pydantic's wrapping
        raise ScenarioError(exc.field, exc.value, exc.allowed) from None


def from_toml(text: str, source: str = "scenario") -> Scenario:
    """Parse TOML text and validate it; syntax errors name the source and line."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, MISSING, f"malformed TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(source, MISSING, "malformed TOML: nested too deeply") from None
    try:
        return from_dict(data)
    except RecursionError:
        raise ScenarioError(source, MISSING, "nested too deeply to be a scenario") from None


def builtin_names() -> list[str]:
    """Names of the scenarios shipped with the package."""
    folder = resources.files("cdpr") / "scenarios"
    return sorted(
        p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml")
    )


def load(name_or_path: str | Path) -> Scenario:
    """A built-in scenario by name, or a scenario file by path."""
    name = str(name_or_path)
    if name in builtin_names():
        text = (resources.files("cdpr") / "scenarios" / f"{name}.toml").read_text()
        return from_toml(text, name)
    path = Path(name)
    if not path.is_file():
        raise ScenarioError(
            "scenario", name, f"no such file and not a built-in ({', '.join(builtin_names())})"
        )
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            "scenario", name, f"not UTF-8 text (byte {exc.start}); a scenario is a TOML file"
        ) from None
    except OSError as exc:
        raise ScenarioError("scenario", name, f"cannot be read ({exc.strerror})") from None
    return from_toml(text, str(path))
