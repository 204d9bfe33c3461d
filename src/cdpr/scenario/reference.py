"""The key reference: every scenario key with its unit, default, allowed values and meaning,
read from the schema's fields (``sections.key``; bounds and choices from their types).

``markdown()`` is docs/scenario.md (``python tools/scenario_reference.py > docs/scenario.md``);
``unit(key)`` gives ``cdpr show`` its comments.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache
from typing import Any

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from ..sections import LARGEST, unit_of
from .schema import Scenario
from .toml_text import value_text

TOP_LEVEL = "The scenario's label and description, before the first table."


@dataclass(frozen=True)
class Key:
    """One key of a scenario file: its dotted name, unit ("" for text, choices and flags),
    default (TOML text, "required", or "unset"), the values allowed, its meaning, and its
    choices (TOML text) when it is one of a few words."""

    name: str
    unit: str
    default: str
    allowed: str
    description: str
    choices: tuple[str, ...] = ()


def sections(model: type[BaseModel] = Scenario, prefix: str = "") -> list[tuple[str, type]]:
    """(dotted name, section class) of ``model`` and of every section inside it, in order;
    the scenario itself is named ""."""
    found = [(prefix, model)]
    for name, field in model.model_fields.items():
        if _is_section(field.annotation):
            found += sections(field.annotation, f"{prefix}{name}.")
    return [(name.rstrip("."), section) for name, section in found]


def keys(section: type[BaseModel], prefix: str = "") -> list[Key]:
    """The keys of one section (not those of the sections inside it); ``prefix``: its dotted
    name followed by a dot ("" for the scenario's top level)."""
    schema = section.model_json_schema()["properties"]
    return [
        Key(
            prefix + name,
            unit_of(field),
            _default(field.default),
            allowed(schema[name]),
            field.description or "",
            _choices(schema[name]),
        )
        for name, field in section.model_fields.items()
        if not _is_section(field.annotation)
    ]


@cache
def by_name() -> dict[str, Key]:
    """Every key of a scenario, by its dotted name."""
    return {
        k.name: k for name, section in sections() for k in keys(section, f"{name}." if name else "")
    }


def allowed(schema: dict[str, Any]) -> str:
    """The values a key's JSON schema allows, in words (the bound ±LARGEST that every number
    has is left out)."""
    for union in ("anyOf", "oneOf"):
        if union in schema:
            return " or ".join(allowed(s) for s in schema[union] if s.get("type") != "null")
    if "const" in schema:
        return value_text(schema["const"])
    if "enum" in schema:
        return _one_of([value_text(v) for v in schema["enum"]])
    kind = schema.get("type")
    if kind == "boolean":
        return "true or false"
    if kind == "string":
        longest = schema.get("maxLength")
        return "text" + (f" of at most {longest} characters" if longest else "")
    if kind in ("number", "integer"):
        return _interval(schema, kind)
    if kind == "array":
        return _array(schema)
    raise ValueError(f"no words for the schema {schema}")


def _interval(schema: dict[str, Any], kind: str) -> str:
    low = schema.get("minimum", schema.get("exclusiveMinimum"))
    high = schema.get("maximum", schema.get("exclusiveMaximum"))
    low = None if low is not None and low <= -LARGEST else low
    high = None if high is not None and high >= LARGEST else high
    if low is None and high is None:
        return f"any {kind}"
    if high is None:
        return f"{kind} {'≥' if 'minimum' in schema else '>'} {_number(low)}"
    if low is None:
        return f"{kind} {'≤' if 'maximum' in schema else '<'} {_number(high)}"
    left = "[" if "minimum" in schema else "("
    right = "]" if "maximum" in schema else ")"
    return f"{kind} in {left}{_number(low)}, {_number(high)}{right}"


def _number(x: float) -> str:
    """``x`` as 1e-6, 0.001, 1000 or 10000000: short, and never 1e+06."""
    if float(x).is_integer():
        return str(int(x))
    return re.sub(r"e([+-])0*(\d)", lambda m: f"e{m[1].lstrip('+')}{m[2]}", f"{x:g}")


def _array(schema: dict[str, Any]) -> str:
    item = allowed(schema["items"]).removeprefix("any ")
    if "enum" in schema["items"]:
        return f"a list of {item}"
    fewest, most = schema.get("minItems"), schema.get("maxItems")
    if fewest is not None and fewest == most and fewest <= 3:
        return "[" + ", ".join([item] * fewest) + "]"
    if fewest is not None and most is not None and fewest < most <= 3:  # [y, z] or [x, y, z]
        return " or ".join("[" + ", ".join([item] * k) + "]" for k in range(fewest, most + 1))
    count = (
        f" ({fewest} to {most} items)"
        if fewest is not None and most is not None
        else f" (at least {fewest} items)"
        if fewest is not None
        else ""
    )
    return f"[{item}, …]{count}"


def _choices(schema: dict[str, Any]) -> tuple[str, ...]:
    options = [s for s in schema.get("anyOf", [schema]) if s.get("type") != "null"]
    if len(options) == 1 and "enum" in options[0]:
        return tuple(value_text(v) for v in options[0]["enum"])
    return ()


def _one_of(options: list[str]) -> str:
    return options[0] if len(options) == 1 else ", ".join(options[:-1]) + " or " + options[-1]


def _default(default: Any) -> str:
    if default is PydanticUndefined:
        return "required"
    if default is None:
        return "unset"
    return value_text(default)


def _is_section(annotation: Any) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, BaseModel)


def markdown() -> str:
    """docs/scenario.md: a table of keys per section."""
    largest = f"{LARGEST:.0e}".replace("e+", "e")
    out = [
        "# Scenario keys",
        "",
        "<!-- Generated from the schema by tools/scenario_reference.py; edit the schema's "
        "fields, not this file. -->",
        "",
        "A scenario file is TOML: a few keys at the top, then one table per section. Every "
        "value is in SI units (the unit column); a number's magnitude is at most "
        f"{largest} besides the bounds shown. A key left out takes its default; "
        '"required" keys must be given, and an "unset" key means what its description says. '
        "`cdpr show NAME` prints a whole scenario with every key, and `cdpr validate FILE` "
        "checks one: an error names the key, the value and what is allowed.",
    ]
    for name, section in sections():
        title = f"`[{name}]`" if name else "Top level"
        doc = (section.__doc__ or "").split("\n\n")[0] if name else TOP_LEVEL
        out += ["", f"## {title}", "", " ".join(doc.split()), ""]
        out += ["| key | unit | default | allowed | description |", "|---|---|---|---|---|"]
        for k in keys(section, f"{name}." if name else ""):
            cells = [f"`{k.name}`", k.unit, f"`{k.default}`", k.allowed, k.description]
            out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(out) + "\n"
