"""Checks of what a user hands cdpr's plug-in registries (``plants.register``,
``controllers.register``): one-line ``PluginArgumentError`` naming the field, its value and
what is allowed; the motion patterns a plug-in serves (``patterns``, ``serves``).
``CompiledController`` checks its own arguments (``controllers.base``)."""

from __future__ import annotations

import re

from .kernels.protocol import PluginArgumentError

LABEL = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,79}")
"""A plant's or controller kind's name: it is a command-line choice (``--plant a,b``) and
names output files (``NAME.nc``), so it is a label with no path in it, like a scenario's."""


def shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else f"a {type(value).__name__}"


def label(who: str, field: str, value) -> str:
    if not isinstance(value, str) or not LABEL.fullmatch(value):
        raise PluginArgumentError(
            f"{who}: {field} = {shown(value)}: give a label of 1 to 80 letters, digits, '.', "
            "'_', '+' or '-', starting with a letter or digit"
        )
    return value


def function(who: str, field: str, value, signature: str):
    if not callable(value):
        raise PluginArgumentError(f"{who}: {field} = {shown(value)}: give a function {signature}")
    return value


def text_or_none(who: str, field: str, value) -> str | None:
    if value is not None and not isinstance(value, str):
        raise PluginArgumentError(f"{who}: {field} = {shown(value)}: give text or None")
    return value


def patterns(who: str, value) -> tuple[str, ...] | None:
    """The motion patterns a plug-in declares (``cdpr.geometry.PATTERNS``): None for every
    one, else a non-empty tuple of their names."""
    from .geometry import PATTERNS

    if value is not None and (
        not isinstance(value, tuple)
        or not value
        or not all(isinstance(p, str) and p in PATTERNS for p in value)
    ):
        raise PluginArgumentError(
            f"{who}: patterns = {shown(value)}: give a tuple of motion patterns "
            f"({', '.join(map(repr, PATTERNS))}) or None for every one"
        )
    return value


def serves(declared: tuple[str, ...] | None, pattern: str) -> bool:
    """Whether a plug-in that declared ``declared`` (``patterns``) serves ``pattern``."""
    return declared is None or pattern in declared
