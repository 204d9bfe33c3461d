"""A user's own controller named by where its factory lives: ``controller.kind =
"python:MODULE:FACTORY"`` (``--controller MODULE:FACTORY`` on the command line).

MODULE is a dotted module name, looked for in the current folder first, then on ``sys.path``
(as ``python -m`` looks); FACTORY a function in it, called as the registered kinds' factories
are (``controllers.register``): ``factory(scenario, robot, trajectory) -> Controller``, a
``cdpr.CompiledController`` or an object with ``command``. A scenario naming one is validated
without running any of its code (``check_kind``); the module is imported when a controller is
made (``make``), once per process and again when its file changes (a module of that name that
other code imported is used as it is if it came from the same file, and refused if from
another). A run stores the sha256 of the module's file with its result (``source``), so that
``cdpr run --from`` reruns exactly the code that made it, or refuses (``rerun_problem``). What
cannot be had is a ``FieldProblem`` of ``controller.kind``, which the layers that build a
System from a scenario turn into a ScenarioError.
"""

from __future__ import annotations

import hashlib
import importlib
import os
import re
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..sections import FieldProblem

PREFIX = "python:"
_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
KIND = re.compile(rf"python:({_NAME}(?:\.{_NAME})*):({_NAME})")
FORM = (
    "python:MODULE:FACTORY (MODULE a dotted module name, FACTORY a function in it), "
    'e.g. "python:my_controller:make"'
)
SOURCE_BYTES = 16 * 2**20
"""The largest module file read to take its digest [B]."""


def is_user_kind(kind: str) -> bool:
    """Whether ``kind`` names a user's factory (``python:...``) rather than a registered kind."""
    return isinstance(kind, str) and kind.startswith(PREFIX)


def check_kind(kind: str) -> str | None:
    """What is wrong with the form of a ``python:`` kind, or None; imports nothing."""
    return None if KIND.fullmatch(kind) else f"give {FORM}"


def kind_of(text: str) -> str:
    """``--controller``'s value as a ``controller.kind``: MODULE:FACTORY (or python:MODULE:
    FACTORY) names a user's factory; anything else a registered kind."""
    if is_user_kind(text) or ":" not in text:
        return text
    return PREFIX + text


@dataclass(frozen=True)
class Loaded:
    """A user's factory as imported: the module's file and the sha256 of its bytes then."""

    factory: Any
    module: str
    file: Path
    sha256: str

    def source(self) -> dict[str, str]:
        """What a result stores of the code that made it."""
        return {"module": self.module, "file": str(self.file), "sha256": self.sha256}


_LOADED: dict[str, Loaded] = {}
_IMPORTED: dict[str, tuple[Any, str]] = {}
"""The modules this loader imported (or reloaded) by name: the module and the sha256 of its
file's bytes, which were the code it ran."""
_LOCK = threading.Lock()  # a sweep's threads make controllers side by side


def _problem(kind: str, why: str) -> FieldProblem:
    return FieldProblem("controller.kind", kind, why)


def locate(kind: str) -> tuple[str, str, Path, Path]:
    """(module, factory, the module's file, the search folder it was found in) of ``kind``,
    found as the import system finds it, without running any code (parent packages are not
    imported); a FieldProblem says why not."""
    from importlib.machinery import PathFinder

    match = KIND.fullmatch(kind)
    if match is None:
        raise _problem(kind, f"give {FORM}")
    module, factory = match.groups()
    search = list(dict.fromkeys([os.getcwd(), *(p or os.getcwd() for p in sys.path)]))
    parts, path, spec, root = module.split("."), search, None, None
    for depth in range(len(parts)):
        name = ".".join(parts[: depth + 1])
        spec = PathFinder.find_spec(name, path)
        if spec is None:
            where = "in the current folder or on the Python path"
            if depth:
                where = f"in package {'.'.join(parts[:depth])}"
            raise _problem(kind, f"no module {name} {where}")
        if depth == 0:
            root = _root(spec)
        if depth < len(parts) - 1:
            path = list(spec.submodule_search_locations or [])
            if not path:
                raise _problem(kind, f"{name} is a module, not a package of modules")
    origin = spec.origin if spec.has_location else None
    if origin is None or not origin.endswith(".py"):
        raise _problem(kind, f"module {module} has no Python source file (.py) to import")
    return module, factory, Path(origin).resolve(), root


def _root(spec) -> Path:
    """The folder of the path in which the top-level module or package of ``spec`` was found
    (a namespace package's first portion's)."""
    if spec.submodule_search_locations:  # a package: its folder, in that folder
        return Path(list(spec.submodule_search_locations)[0]).resolve().parent
    return Path(spec.origin).resolve().parent


def digest(file: Path) -> str:
    """The sha256 of the module file's bytes (hex)."""
    from ..owned import read_whole

    return hashlib.sha256(read_whole(file, SOURCE_BYTES, "a controller's module")).hexdigest()


def load(kind: str) -> Loaded:
    """The factory of the ``python:`` kind ``kind``, imported (again, when its file has
    changed since this loader imported it); a FieldProblem names the kind and why it cannot
    be had."""
    module_name, factory_name, file, root = locate(kind)
    with _LOCK:
        sha = digest(file)
        loaded = _LOADED.get(kind)
        if loaded is not None and loaded.file == file and loaded.sha256 == sha:
            return loaded
        module = _imported(kind, module_name, file, root, sha)
        factory = getattr(module, factory_name, None)
        if factory is None:
            raise _problem(kind, f"module {module_name} ({file}) has no {factory_name}")
        if not callable(factory):
            raise _problem(
                kind, f"{module_name}.{factory_name} is a {type(factory).__name__}, not a function"
            )
        _LOADED[kind] = loaded = Loaded(factory, module_name, file, sha)
        return loaded


def _imported(kind: str, name: str, file: Path, root: Path, sha: str):
    """The module ``name`` running the code ``file`` holds (``sha``: its bytes' sha256):
    imported (``root`` first on the path while it imports), or reloaded if this loader
    imported it from other bytes. A module of that name that other code imported
    is used as it is if it came from ``file``, and refused if from another file: reloading it
    would run ``file`` in its place for the whole process."""
    present = sys.modules.get(name)
    ours = _IMPORTED.get(name)
    if present is not None and (ours is None or ours[0] is not present):
        if _file(present) != file:
            held = _file(present) or "built into Python"
            raise _problem(kind, f"module {name} is imported already from {held}; rename yours")
        return present
    if present is not None and ours[1] == sha and _file(present) == file:
        return present
    sys.path.insert(0, str(root))
    try:
        module = importlib.import_module(name) if present is None else importlib.reload(present)
    except Exception as exc:  # noqa: BLE001 - the user's code may raise anything: one line
        raise _problem(kind, f"importing {name} raised {_first_line(exc)}") from exc
    finally:
        sys.path.remove(str(root))  # the first occurrence: the one put there above
    if _file(module) != file:
        raise _problem(kind, f"module {name} imported from {_file(module)}, not from {file}")
    if digest(file) != sha:
        raise _problem(kind, f"{file} changed while it was imported; run again")
    _IMPORTED[name] = (module, sha)
    return module


def _first_line(exc: BaseException) -> str:
    """The exception's class and the first line of its message."""
    lines = str(exc).strip().splitlines()
    return type(exc).__name__ + (f": {lines[0]}" if lines else "")


def _file(module) -> Path | None:
    origin = getattr(module, "__file__", None)
    return Path(origin).resolve() if origin else None


def make(scenario, robot, trajectory):
    """The controller the scenario's ``python:`` kind's factory makes for this robot and
    trajectory; a FieldProblem when the factory raises or returns no controller."""
    kind = scenario.controller.kind
    loaded = load(kind)
    name = kind.removeprefix(PREFIX).replace(":", ".")
    try:
        controller = loaded.factory(scenario, robot, trajectory)
    except Exception as exc:  # noqa: BLE001 - the user's code may raise anything: one line
        raise _problem(
            kind, f"{name}(scenario, robot, trajectory) raised {_first_line(exc)}"
        ) from exc
    if not callable(getattr(controller, "command", None)):
        raise _problem(
            kind,
            f"{name} returned a {type(controller).__name__}; give a controller: a "
            "cdpr.CompiledController, or an object with command(t, pose, velocity, reference)",
        )
    return controller


def source(kind: str) -> dict[str, str] | None:
    """What a result stores of the code of the ``python:`` kind ``kind`` as loaded in this
    process; None for a registered kind."""
    loaded = _LOADED.get(kind) if is_user_kind(kind) else None
    return None if loaded is None else loaded.source()


def rerun_problem(kind: str, stored: Any, named: bool, where: str) -> str | None:
    """Why ``cdpr run --from`` may not import the code of ``kind`` to rerun the result
    ``where`` (one line), or None. Importing code named by a file is running it: the module
    must be found in the current folder itself (not through the Python path, which reaches
    every installed package), unless the user named the controller (``named``:
    ``--controller``), and its file must have the sha256 the result stored (the code that
    made it)."""
    if not isinstance(stored, dict) or not isinstance(stored.get("sha256"), str):
        return f"{where}: holds no record of the code of its controller {kind}"
    try:
        module, _, file, root = locate(kind)
    except ValueError as exc:
        return f"{where}: cannot rerun its controller: {exc}"
    if not named and root != Path.cwd().resolve():
        return (
            f"{where}: its controller {kind} would import {file}, not from the current "
            f"folder; give --controller {kind.removeprefix(PREFIX)} to run that code"
        )
    if digest(file) != stored["sha256"]:
        return (
            f"{where}: the module {module} ({file}) has changed since the run (its sha256 "
            "differs); --from reruns only the code that made a result"
        )
    return None
