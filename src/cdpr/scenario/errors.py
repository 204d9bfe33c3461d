"""ScenarioError, and pydantic's validation errors rewritten as one line naming the field."""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from ..picklable import PicklableError
from ..sections import MISSING, FieldProblem, field_of


class ScenarioError(PicklableError, ValueError):
    """A scenario that cannot be used: names the field, the value and what is allowed."""

    def __init__(self, field: str, value: Any, allowed: str) -> None:
        self.field, self.value, self.allowed = field, value, allowed
        if value is MISSING:
            super().__init__(f"{field}: {allowed}")
            return
        shown = repr(value) if not isinstance(value, dict) else "{…}"
        if len(shown) > 60:
            shown = shown[:57] + "..."
        super().__init__(f"{field} = {shown}: {allowed}")


_UNION_TAGS = ("int", "float", "str", "bool", "list[float]", "list[list[float]]")


def _format_location(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not str(part).startswith(("function-", "literal[", "constrained-")) and (
            part not in _UNION_TAGS
        ):
            out += ("." if out else "") + str(part)
    return out or "scenario"


BOUNDS = ("greater_than", "greater_than_equal", "less_than", "less_than_equal")
"""pydantic's error types of a number out of its bounds (their messages get the key's unit)."""


def scenario_error(exc: ValidationError, model: type | None = None) -> ScenarioError:
    """One ScenarioError for the first failing field (alternatives of a union joined by 'or');
    ``model``: the scenario's class, whose fields give a missing key's meaning and a bound's
    unit (``sections.key``)."""
    errors = exc.errors(include_url=False)
    location = _format_location(errors[0]["loc"])
    problem = (errors[0].get("ctx") or {}).get("error")
    if isinstance(problem, FieldProblem):
        field = problem.field if location == "scenario" else f"{location}.{problem.field}"
        return ScenarioError(field, problem.value, problem.allowed)
    value = MISSING if errors[0]["type"] == "missing" else errors[0].get("input")
    messages: list[str] = []
    for err in errors:
        if _format_location(err["loc"]) != location:
            continue
        if err["type"] == "extra_forbidden":
            message = "unknown key; compare with `cdpr show paper-case1` or docs/scenario.md"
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
    return ScenarioError(location, value, " or ".join(messages))


def _meaning(model: type | None, location: str) -> str:
    """ ": the EE's mass [kg]" for a key whose field says so, else ""."""
    field = field_of(model, location) if model is not None else None
    if field is None or not field.description:
        return ""
    return f": {field.description}{_unit(model, location)}"


def _unit(model: type | None, location: str) -> str:
    """ " [kg]" for a key with a unit, else ""."""
    field = field_of(model, location) if model is not None else None
    unit = ((field.json_schema_extra or {}).get("unit") if field is not None else "") or ""
    return f" [{unit}]" if unit not in ("", "-") else ""
