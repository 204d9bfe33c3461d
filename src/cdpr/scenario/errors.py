"""ScenarioError, and pydantic's validation errors rewritten as one line per problem, each
naming the field (a misspelt key with the known key it is closest to)."""

from __future__ import annotations

import difflib
import typing
from collections.abc import Iterable
from typing import Any

from pydantic import BaseModel, ValidationError

from ..picklable import PicklableError
from ..sections import MISSING, FieldProblem, field_of, unit_of


class ScenarioError(PicklableError, ValueError):
    """A scenario that cannot be used: names the field, the value and what is allowed (the
    first problem found); ``others``: the problems found beside it, each a ScenarioError and a
    line of the message (``problems``: all of them)."""

    def __init__(self, field: str, value: Any, allowed: str) -> None:
        self.field, self.value, self.allowed = field, value, allowed
        self.others: tuple[ScenarioError, ...] = ()
        if value is MISSING:
            super().__init__(f"{field}: {allowed}")
            return
        shown = repr(value) if not isinstance(value, dict) else "{…}"
        if len(shown) > 60:
            shown = shown[:57] + "..."
        super().__init__(f"{field} = {shown}: {allowed}")

    @property
    def problems(self) -> tuple[ScenarioError, ...]:
        return (self, *self.others)

    @classmethod
    def of(cls, problems: Iterable[ScenarioError]) -> ScenarioError:
        """One error for ``problems`` (at least one): the first, with the others beside it,
        and one line of the message for each."""
        first, *others = problems
        if not others:
            return first
        error = cls(first.field, first.value, first.allowed)
        error.others = tuple(others)
        error.args = ("\n".join(str(p) for p in error.problems),)
        return error


def close_key(key: str, known: Iterable[str]) -> str:
    """The "; did you mean `KEY`?" of the known key closest to a misspelt ``key``, or ""."""
    close = difflib.get_close_matches(str(key), list(known), n=1, cutoff=0.6)
    return f"; did you mean `{close[0]}`?" if close else ""


def unknown_key(key: str, known: Iterable[str]) -> str:
    """What is allowed instead of the unknown ``key`` of a section whose keys are ``known``."""
    return "unknown key" + (
        close_key(key, known) or "; compare with `cdpr show paper-case1` or docs/scenario.md"
    )


_UNION_TAGS = ("int", "float", "str", "bool", "list[float]", "list[list[float]]")


def _format_location(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not str(part).startswith(("function-", "literal[", "constrained-", "as-")) and (
            part not in _UNION_TAGS
        ):
            out += ("." if out else "") + str(part)
    return out or "scenario"


BOUNDS = ("greater_than", "greater_than_equal", "less_than", "less_than_equal")
"""pydantic's error types of a number out of its bounds (their messages get the key's unit)."""


def scenario_error(exc: ValidationError, model: type[BaseModel] | None = None) -> ScenarioError:
    """A ScenarioError for every failing field, in pydantic's order (the alternatives of a
    union joined by 'or'); ``model``: the model validated, whose keys a misspelt one is
    compared with and whose fields give a missing key's meaning and a bound's unit
    (``sections.key``)."""
    errors = exc.errors(include_url=False)
    fields: dict[str, list[dict]] = {}
    for err in errors:
        fields.setdefault(_format_location(err["loc"]), []).append(err)
    return ScenarioError.of(
        problem
        for location, group in fields.items()
        for problem in _problems(location, group, model)
    )


def field_problems(problem: FieldProblem, section: str = "scenario") -> list[ScenarioError]:
    """The ScenarioErrors of a validator's FieldProblem (and those found beside it) in the
    section at ``section``."""
    return [
        ScenarioError(
            p.field if section == "scenario" else f"{section}.{p.field}", p.value, p.allowed
        )
        for p in (problem, *problem.others)
    ]


def _problems(location: str, errors: list[dict], model) -> list[ScenarioError]:
    """The ScenarioErrors of the pydantic errors at one location."""
    problem = (errors[0].get("ctx") or {}).get("error")
    if isinstance(problem, FieldProblem):
        return field_problems(problem, location)
    value = MISSING if errors[0]["type"] == "missing" else errors[0].get("input")
    messages: list[str] = []
    for err in errors:
        if err["type"] == "extra_forbidden":
            loc = err["loc"]
            message = unknown_key(loc[-1], _known_keys(model, loc[:-1]))
        elif err["type"] == "missing":
            message = "required field is missing" + _meaning(model, location)
        elif err["type"] in ("model_type", "dict_type"):
            message = "must be a table (a [section] in TOML)"
        else:
            message = err["msg"].removeprefix("Value error, ")  # our validators' own text
            if err["type"] in BOUNDS:
                message += _unit(model, location)
        if messages:
            message = message.removeprefix("Input should be ")
        if message not in messages:
            messages.append(message)
    return [ScenarioError(location, value, " or ".join(messages))]


def _known_keys(model, loc: tuple[Any, ...]) -> list[str]:
    """The keys of the section at ``loc`` in ``model`` (none where it is not a section)."""
    for part in loc:
        fields = getattr(model, "model_fields", None)
        if fields is None or part not in fields:
            return []
        model = section_type(fields[part].annotation)
    return list(getattr(model, "model_fields", []))


def section_type(annotation) -> type[BaseModel] | None:
    """The section class in a field's annotation (``X`` of ``X | None``), else None."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    found = (section_type(a) for a in typing.get_args(annotation))
    return next((section for section in found if section is not None), None)


def _meaning(model: type | None, location: str) -> str:
    """ ": the EE's mass [kg]" for a key whose field says so, else ""."""
    field = field_of(model, location) if model is not None else None
    if field is None or not field.description:
        return ""
    return f": {field.description}{_unit(model, location)}"


def _unit(model: type | None, location: str) -> str:
    """ " [kg]" for a key with a unit, else ""."""
    unit = unit_of(field_of(model, location)) if model is not None else ""
    return f" [{unit}]" if unit not in ("", "-") else ""
