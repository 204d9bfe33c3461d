"""Dotted overrides (``section.key = value``, or a key unset to its default): from Python, from
``--set`` and ``--unset``, and old key names."""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from typing import Any

from ..sections import MISSING
from .errors import ScenarioError, close_key, section_type, unknown_key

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


def remove_keys(data: dict[str, Any], keys, model) -> dict[str, Any]:
    """``data`` (a scenario as nested dicts) with the dotted ``keys`` removed, so that they
    take their defaults; ``model``: the scenario's class. A key it does not know or requires
    is a ScenarioError (every such key at once, a close known key suggested)."""
    problems = []
    for key in keys:
        if not isinstance(key, str):
            problems.append(
                ScenarioError(f"unset {key!r}", MISSING, "keys are text, section.field")
            )
            continue
        key = MOVED.get(key, key)
        problem = _unset_problem(key, model)
        if problem is not None:
            problems.append(ScenarioError(key, MISSING, problem))
            continue
        *sections, name = key.split(".")
        node = data
        for part in sections:
            node = node.get(part) if isinstance(node, dict) else None
        if isinstance(node, dict):
            node.pop(name, None)
    if problems:
        raise ScenarioError.of(problems)
    return data


def _unset_problem(key: str, model) -> str | None:
    """Why the dotted ``key`` cannot be unset in ``model``, or None."""
    parts = key.split(".")
    if not all(parts):
        return "keys look like section.field, e.g. trajectory.points"
    section, field = model, None
    for depth, part in enumerate(parts):
        if section is None:
            return f"{'.'.join(parts[:depth])} is a value, not a section"
        fields = section.model_fields
        name, bracket, _ = part.partition("[")
        if bracket and name in fields:
            whole = ".".join([*parts[:depth], name])
            if fields[name].is_required():
                return f"an item of a list cannot be unset; --set {whole} (the whole list)"
            return f"an item of a list cannot be unset; unset the whole key {whole}, or --set it"
        if part not in fields:
            return unknown_key(part, fields)
        field = fields[part]
        section = section_type(field.annotation)
    if field.is_required():
        return "required: it cannot be unset (give it another value with --set)"
    return None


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
            known = [k for k, v in node.items() if isinstance(v, dict)]
            known += list(sections) if depth == 0 else []
            raise ScenarioError(key, value, f"unknown section {prefix!r}{close_key(part, known)}")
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
