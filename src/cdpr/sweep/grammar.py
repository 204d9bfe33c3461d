"""What a sweep runs: the ``--vary KEY=SPEC`` grammar, the grid of points, the validated spec."""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..plants import DEFAULT_COMPARISON, choices, expand, pattern_problem
from ..scenario import Scenario, ScenarioError, parse_assignment


class SweepError(ValueError):
    """A sweep that cannot start: a bad --vary key or spec, or a foreign output directory."""


@dataclass(frozen=True)
class Axis:
    """One varied key and its values; ``log`` marks a logarithmic range (for figures)."""

    key: str
    values: tuple[Any, ...]
    log: bool = False


def parse_spec(key: str, spec: str) -> Axis:
    """KEY=SPEC values: a range ``a:b:n`` (n values) or ``log:a:b:n``, else a list ``2,3,5``
    (a TOML value each, e.g. ``pid,python:my_controller:make`` or ``[1, 2],[3, 4]``). A text
    that begins with ``log:`` or with a number and a colon is a range; any other text is a
    list, so that a value holding colons (``python:MODULE:FACTORY``) is one item."""
    text = spec.strip()
    where = f"--vary {key}={spec}"
    if not text:
        raise SweepError(f"{where}: give values, e.g. 2,3,5 or 0.5:2:4 or log:0.125:2:9")
    if text.startswith("log:") or (_number(text.partition(":")[0]) and ":" in text):
        return _parse_range(key, where, text)
    values = []
    for item in _split_list(text):
        values.append(parse_assignment(f"{key}={item}")[1])
    if len(set(map(_same, values))) != len(values):
        raise SweepError(f"{where}: values repeat")
    return Axis(key, tuple(values))


def _number(text: str) -> bool:
    """Whether ``text`` reads as a number (a range's first field)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def _parse_range(key: str, where: str, text: str) -> Axis:
    """The values of a range ``[log:]START:STOP:COUNT``: COUNT numbers from START to STOP."""
    log = text.startswith("log:")
    fields = text.removeprefix("log:").split(":")
    if len(fields) != 3:
        raise SweepError(f"{where}: a range is start:stop:count or log:start:stop:count")
    try:
        start, stop = float(fields[0]), float(fields[1])
        count = int(fields[2])
    except ValueError:
        raise SweepError(f"{where}: start and stop must be numbers, count an integer") from None
    if count < 1 or count > 10_000:
        raise SweepError(f"{where}: count must be between 1 and 10000, got {count}")
    if not (np.isfinite(start) and np.isfinite(stop)):
        raise SweepError(f"{where}: start and stop must be finite")
    if log and (start <= 0 or stop <= 0):
        raise SweepError(f"{where}: a log range needs start > 0 and stop > 0")
    values = np.geomspace(start, stop, count) if log else np.linspace(start, stop, count)
    return Axis(key, tuple(float(f"{v:.12g}") for v in values), log)  # 0.25, not 0.25000…6


def _same(value) -> str:
    """A value's identity for the repeat check: numbers by value (1 and 1.0 are one)."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return repr(float(value))
    return repr(value)


def _split_list(text: str) -> list[str]:
    """Split at commas outside brackets, so that 2,3 and [1, 2],[3, 4] both work."""
    items, depth, current = [], 0, ""
    for char in text:
        depth += char == "["
        depth -= char == "]"
        if char == "," and depth == 0:
            items.append(current)
            current = ""
        else:
            current += char
    items.append(current)
    if any(not i.strip() for i in items):
        raise SweepError(f"--vary ...={text}: empty value in the list")
    return [i.strip() for i in items]


def parse_vary(text: str) -> Axis:
    """Parse one ``--vary KEY=SPEC``."""
    key, sep, spec = text.partition("=")
    if not sep or not key.strip():
        raise SweepError(f"--vary {text}: expected KEY=SPEC, e.g. robot.scale=log:0.125:2:9")
    return parse_spec(key.strip(), spec)


@dataclass(frozen=True)
class Point:
    """One grid point run against one plant."""

    index: int
    changes: tuple[tuple[str, Any], ...]
    plant: str

    @property
    def name(self) -> str:
        return f"{self.index:04d}-{self.plant}"


KEEP_VALIDATED = 10_000
"""The validated scenarios of grids up to this many combinations are kept for the run (about
10 kB each), so that a point is validated once; larger grids validate each point again as it
runs [-]."""


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs: the base scenario, the axes of the grid, the plants; after
    ``validate``, the scenario of each combination (``validated``)."""

    scenario: Scenario
    axes: tuple[Axis, ...]
    plants: tuple[str, ...]
    _validated: dict[int, Scenario] = field(default_factory=dict, compare=False, repr=False)
    _code: dict[str, str] = field(default_factory=dict, compare=False, repr=False)

    def combinations(self) -> list[dict[str, Any]]:
        keys = [a.key for a in self.axes]
        return [
            dict(zip(keys, values, strict=True))
            for values in itertools.product(*(a.values for a in self.axes))
        ]

    def points(self) -> list[Point]:
        return [
            Point(i, tuple(c.items()), plant)
            for i, c in enumerate(self.combinations())
            for plant in self.plants
        ]

    def controller_kinds(self) -> set[str]:
        """The controller kinds the points run: a ``controller.kind`` axis's, else the
        scenario's."""
        for axis in self.axes:
            if axis.key == "controller.kind":
                return set(axis.values)
        return {self.scenario.controller.kind}

    def describe(self) -> dict[str, Any]:
        """What the sweep is (its fingerprint's text): with the sha256 of the module of each
        user's controller it runs, so that a directory is not resumed with other code."""
        described = {
            "scenario": self.scenario.to_toml(),
            "axes": [{"key": a.key, "values": list(a.values), "log": a.log} for a in self.axes],
            "plants": list(self.plants),
        }
        code = self.controller_code()
        return described | ({"controller_code": code} if code else {})

    def controller_code(self) -> dict[str, str]:
        """The sha256 of the module of each user's controller the points run, by kind: read
        once, until the run ends (``forget_run``), not for every batch or file written."""
        from ..controllers import user

        if not self._code:
            self._code.update(
                (kind, user.digest(user.locate(kind)[2]))
                for kind in sorted(self.controller_kinds(), key=str)
                if user.is_user_kind(kind)
            )
        return dict(self._code)

    @property
    def fingerprint(self) -> str:
        text = json.dumps(self.describe(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:12]

    def validate(self) -> None:
        """Every grid point must be a valid scenario; the first bad one is the error. Keeps
        the scenarios of a grid of at most ``KEEP_VALIDATED`` combinations."""
        combinations = self.combinations()
        keep = len(combinations) <= KEEP_VALIDATED
        for index, combination in enumerate(combinations):
            try:
                scenario = self.scenario.override(combination)
            except ScenarioError as exc:
                shown = ", ".join(f"{k}={v!r}" for k, v in combination.items())
                raise SweepError(f"grid point {shown}: {exc}") from None
            if keep:
                self._validated[index] = scenario

    def validated(self, point: Point) -> Scenario | None:
        """The scenario of ``point`` as ``validate`` made it, or None if it was not kept."""
        return self._validated.get(point.index)

    def forget_run(self) -> None:
        """Drop what a run kept: the validated scenarios and the sha256 of the users' modules
        (a later run takes them again)."""
        self._validated.clear()
        self._code.clear()


def _for_pattern(plants: tuple[str, ...], shown: str, scenario) -> tuple[str, ...]:
    """The plants that simulate the scenario's motion pattern: a group's others are left out
    (``both`` on a spatial robot is its massless plant); a plant named on its own that does
    not is a SweepError saying so."""
    pattern = scenario.pattern.NAME
    named = {p.strip() for p in shown.split(",")}
    kept = []
    for name in plants:
        problem = pattern_problem(name, pattern)
        if problem is None:
            kept.append(name)
        elif name in named:
            raise SweepError(f"--{problem}")
    if not kept:
        raise SweepError(f"--plant = {shown!r}: no plant of it simulates a {pattern} robot")
    return tuple(kept)


def make_spec(
    scenario: Scenario,
    vary: dict[str, Sequence[Any]] | Sequence[Axis],
    plant: str | Sequence[str] = DEFAULT_COMPARISON,
) -> SweepSpec:
    """A validated SweepSpec from {key: values} (or Axis objects) and a plant choice."""
    if isinstance(vary, dict):
        axes = tuple(Axis(k, tuple(v)) for k, v in vary.items())
    else:
        axes = tuple(vary)
    if not axes:
        raise SweepError("a sweep needs at least one --vary KEY=SPEC")
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise SweepError(f"--vary: each key once, got {', '.join(keys)}")
    for a in axes:
        if not a.values:
            raise SweepError(f"--vary {a.key}: no values")
    shown = plant if isinstance(plant, str) else ",".join(plant)
    try:
        plants = expand(shown)
    except ValueError:
        raise SweepError(
            f"--plant = {shown!r}: choose one of {', '.join(choices())} (or a list: a,b)"
        ) from None
    plants = _for_pattern(plants, shown, scenario)
    spec = SweepSpec(scenario, axes, plants)
    spec.validate()
    return spec
