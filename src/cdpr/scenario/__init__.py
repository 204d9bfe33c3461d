"""Scenario files (TOML) validated into immutable objects in SI units.

``schema`` holds the sections, ``errors`` the one-line error messages, ``overrides`` the dotted
``section.key`` changes, ``files`` TOML and the built-in scenarios (``cdpr/scenarios/*.toml``).
"""

from .errors import ScenarioError
from .files import builtin_names, from_dict, from_toml, load, to_toml
from .overrides import parse_assignment
from .schema import MAX_CABLES, MAX_TICKS, Scenario

__all__ = [
    "MAX_CABLES",
    "MAX_TICKS",
    "Scenario",
    "ScenarioError",
    "builtin_names",
    "from_dict",
    "from_toml",
    "load",
    "parse_assignment",
    "to_toml",
]
