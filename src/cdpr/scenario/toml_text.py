"""TOML written for people (``cdpr show``): every array on one line (a long one a row per
line), and a comment after a key where one is given."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import tomli_w

WIDTH = 100
"""Longest line an array is written on [characters]; a longer one gets a row per line."""
COMMENT_COLUMN = 40
"""Comments line up after the keys of a table up to this column [characters]."""


def value_text(value: Any) -> str:
    """``value`` (a bool, number, text or list of them) as a TOML value on one line."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)  # the shortest text that reads back to the same float
    if isinstance(value, str):
        return tomli_w.dumps({"v": value}).removeprefix("v = ").rstrip("\n")
    if isinstance(value, list | tuple):
        return "[" + ", ".join(value_text(item) for item in value) + "]"
    raise TypeError(f"no TOML value for {type(value).__name__}")


def document(
    data: dict[str, Any],
    comment: Callable[[str], str],
    after_header: Callable[[str], list[str]] = lambda header: [],
) -> str:
    """``data`` (nested dicts: tables) as TOML; ``comment(dotted key)`` is written after the
    key ("" for none), ``after_header(header)`` gives lines written under a table's header."""
    lines: list[str] = []
    _table(data, "", comment, after_header, lines)
    return "\n".join(lines).lstrip("\n") + "\n"


def _table(data, prefix, comment, after_header, lines) -> None:
    rows = []
    for key, value in data.items():
        if isinstance(value, dict):
            continue
        name = f"{prefix}{key}"
        left, note = f"{_key(key)} = {value_text(value)}", comment(name)
        if len(left) > WIDTH and isinstance(value, list | tuple) and value:
            rows.append((f"{_key(key)} = [", note))
            rows.extend((f"    {value_text(item)},", "") for item in value)
            rows.append(("]", ""))
        else:
            rows.append((left, note))
    column = max(
        (len(left) for left, note in rows if note and len(left) <= COMMENT_COLUMN), default=0
    )
    lines.extend(f"{left.ljust(column)}  # {note}" if note else left for left, note in rows)
    for key, value in data.items():
        if isinstance(value, dict):
            header = f"[{prefix}{_key(key)}]"
            lines.extend(["", header, *after_header(header)])
            _table(value, f"{prefix}{key}.", comment, after_header, lines)


def _key(key: str) -> str:
    """A bare TOML key, or a quoted one where it must be."""
    bare = key and all(c.isascii() and (c.isalnum() or c in "-_") for c in key)
    return key if bare else value_text(key)
