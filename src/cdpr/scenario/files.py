"""Scenarios as files: TOML in and out, the built-in scenarios, validation of nested dicts."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from ..orientation import DEFAULT_ANGLES
from ..owned import FileRefusedError, read_whole
from ..sections import MISSING
from .errors import ScenarioError
from .schema import Scenario

SCENARIO_BYTES = 4 * 2**20
"""The largest scenario file read [B]: the schema's bounds (1000 waypoints, 64 cables) fit
in a few hundred kilobytes."""


def to_toml(scenario: Scenario) -> str:
    """The scenario as TOML text (every key, defaults included; None values left out)."""
    return scenario.to_toml()


SHOWN_HEADER = "# every key's unit, default, allowed values and meaning: docs/scenario.md"
"""The first line of ``cdpr show``."""


def shown_toml(scenario: Scenario) -> str:
    """The scenario as TOML for people (``cdpr show``): every key, an array on one line (a
    long one a row per line), its unit (or its choices) as a comment, and every key left unset
    as a comment under its section, with what it resolves to. It reads back as ``scenario``."""
    from .reference import by_name
    from .toml_text import document

    keys, unset = by_name(), _unset_keys(scenario)

    def comment(name: str) -> str:
        key = keys.get(name)
        if key is None:
            return ""
        if key.unit:
            return f"[{key.unit}]"
        return " | ".join(key.choices)

    def unset_lines(header: str) -> list[str]:
        return [f"# {key}: unset; {meaning}" for key, meaning in unset.get(header, [])]

    return SHOWN_HEADER + "\n" + document(scenario.to_dict(), comment, unset_lines)


def _unset_keys(scenario: Scenario) -> dict[str, list[tuple[str, str]]]:
    """{section header: [(key, what its absence means)]} for the optional keys left unset."""
    c, unset = scenario.controller, {}
    gains = c.gains(scenario.dof)
    if c.kp is None:
        entries = [
            (name, f"from natural_frequency: {[round(v, 6) for v in getattr(gains, name)]}")
            for name in ("kp", "kd", "ki")
        ]
        if c.natural_frequency is None:
            entries.insert(0, ("natural_frequency", f"{c.bandwidth():g} rad/s"))
        unset["[controller]"] = entries
    else:
        unset["[controller]"] = [("natural_frequency", "the explicit gains kp, kd, ki are used")]
    model = [
        (key, f"the cables' own, {getattr(scenario.cables, key):g}")
        for key in ("EA", "rhoA")
        if getattr(c.model, key) is None
    ]
    if c.model.length_law is None:
        model.append(("length_law", f"the massive plant's, {scenario.controller_length_law()!r}"))
    if model:
        unset["[controller.model]"] = model
    trajectory = scenario.trajectory
    if trajectory.path == "waypoints":
        joined = []
        if trajectory.interpolation is None:
            joined.append(("interpolation", f"{trajectory.joined_by!r}"))
        if trajectory.joined_by == "polyline" and trajectory.corner_radius is None:
            joined.append(
                (
                    "corner_radius",
                    "as round as the segments allow (half of each corner's shorter segment)",
                )
            )
        if joined:
            unset["[trajectory]"] = joined
    if scenario.robot.dimension == 3:  # the spatial keys a planar robot does without
        if scenario.robot.com is None:
            unset["[robot]"] = [("com", "at the EE frame's origin")]
        spatial = [
            (name, meaning)
            for name, meaning in (
                ("normal", "[0, 0, 1], a horizontal circle"),
                ("end_orientation", "the orientation is held"),
                ("angles", f"{DEFAULT_ANGLES!r}"),
            )
            if getattr(trajectory, name) is None
            and (name != "normal" or trajectory.path == "circle")
        ]
        unset["[trajectory]"] = unset.get("[trajectory]", []) + spatial
    if scenario.simulation.duration is None:
        unset["[simulation]"] = [
            ("duration", f"the trajectory with its hold, {scenario.duration:.6g} s")
        ]
    massive = getattr(scenario, "massive", None)
    if massive is not None and massive.quadrature_points is None:
        unset["[massive]"] = [("quadrature_points", f"2·modes + 4 = {massive.quadrature}")]
    return unset


def from_dict(data: dict[str, Any]) -> Scenario:
    """Validate a nested dict (as read from TOML) into a Scenario; raises ScenarioError."""
    return Scenario.from_data(data)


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
    if not path.exists():
        raise ScenarioError(
            "scenario", name, f"no such file and not a built-in ({', '.join(builtin_names())})"
        )
    try:
        text = read_whole(path, SCENARIO_BYTES, "a scenario file").decode("utf-8")
    except FileRefusedError as exc:
        raise ScenarioError("scenario", name, str(exc).removeprefix(f"{path}: ")) from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            "scenario", name, f"not UTF-8 text (byte {exc.start}); a scenario is a TOML file"
        ) from None
    except OSError as exc:
        raise ScenarioError("scenario", name, f"cannot be read ({exc.strerror})") from None
    return from_toml(text, str(path))
