"""Dotted overrides (``section.key = value``): from Python, from ``--set``, and old key names."""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from typing import Any

from .errors import ScenarioError

MOVED = {
    "massive.shape_points": "simulation.shape_points",
    "massive.shape_every": "simulation.shape_every",
}
"""Keys that moved to another section (old name: new name); both names are read."""


def migrate(data: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``data`` with keys found under an old name (``MOVED``) moved to their section;
    a key given under both names is an error."""
    data = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    for old, new in MOVED.items():
        section, key = old.split(".")
        table = data.get(section)
        if not isinstance(table, dict) or key not in table:
            continue
        target_section, target_key = new.split(".")
        target = data.setdefault(target_section, {})
        if not isinstance(target, dict):
            continue  # the schema reports the section that is not a table
        if target_key in target:
            raise ScenarioError(old, table[key], f"moved to {new}; give it once, there")
        target[target_key] = table.pop(key)
    return data


def apply(data: dict[str, Any], changes: dict[str, Any], sections) -> dict[str, Any]:
    """``data`` (a scenario as nested dicts) with dotted keys replaced; ``sections``: the
    names of the scenario's sections (a change may open one that ``data`` leaves out)."""
    if not isinstance(changes, Mapping):
        raise ScenarioError("changes", changes, "give a dict of section.field keys and values")
    for key, value in changes.items():
        if not isinstance(key, str):
            raise ScenarioError(
                f"key {key!r}", value, "keys are text, section.field, e.g. controller.sample_time"
            )
        _set_dotted(data, MOVED.get(key, key), value, sections)
    return data


def _set_dotted(data: dict[str, Any], key: str, value: Any, sections) -> None:
    parts = key.split(".")
    if not all(parts):
        raise ScenarioError(
            key, value, "keys look like section.field, e.g. controller.natural_frequency"
        )
    node = data
    for depth, part in enumerate(parts[:-1]):
        child = node.get(part)
        if child is None and part in sections and depth == 0:
            child = node.setdefault(part, {})
        if not isinstance(child, dict):
            prefix = ".".join(parts[: depth + 1])
            raise ScenarioError(key, value, f"unknown section {prefix!r}")
        node = child
    if parts[-1] in ("natural_frequency",):
        for name in ("kp", "kd", "ki"):
            node.pop(name, None)
    if parts[-1] in ("kp", "kd", "ki"):
        node.pop("natural_frequency", None)
    node[parts[-1]] = value


def parse_assignment(text: str) -> tuple[str, Any]:
    """Parse ``key=value`` from the command line; the value is read as TOML, else a string."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError(
            "--set", text, "expected key=value, e.g. controller.natural_frequency=5"
        )
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value
