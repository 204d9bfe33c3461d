"""A campaign of generated hostile input against every surface of the command line.

Surfaces: scenario text (mutated TOML files through ``validate`` and ``run``), ``--set``,
``--vary``, result files (``run --from`` on mutated NetCDF and CSV results), sweep directories
(a finished sweep's files mutated, then resumed), ``--scheduler`` addresses, user text
(escape sequences, bidi characters, spreadsheet formulas and ``$`` in keys and values of
every surface), planted files (links, FIFOs, folders and huge sparse files where a sweep, a
run or a reader expects its files), and the map's arguments (``workspace --step --region
--orientation --workers``, ``--workers`` elsewhere). Every input must end in exit 0, 2, 3 or
130 with no traceback, write, change or delete nothing outside its own output folder, print
no raw control or bidi character, and write no summary.csv cell that a spreadsheet would run
as a formula. ``python tests/campaign.py --per-surface 400`` runs a campaign and prints its
counts; ``tests/test_campaign.py`` runs a small one in the suite.
"""

from __future__ import annotations

import argparse
import csv
import gc
import json
import os
import random
import shutil
import sys
import tempfile
import time
import traceback
import unicodedata
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from typer.testing import CliRunner

import cdpr
from cdpr.cli import app

ALLOWED_EXITS = {0, 2, 3, 130}
SHORT = ["--duration", "0.02", "--no-figures"]

HOSTILE_VALUES = [
    "nan",
    "inf",
    "-inf",
    "1e309",
    "-1e309",
    "0",
    "-0.0",
    "1e-320",
    "5e-324",
    "-1",
    "1e300",
    "99999999999999999999999",
    "true",
    "false",
    '""',
    '"x"',
    "[]",
    "[[]]",
    "[1, 2]",
    "[[0, 0], [1, 1]]",
    "{}",
    "{a = 1}",
    "[/]",
    "[red]x",
    "\u202e",
    "'\\u0000'",
    "0x10",
    "1_000",
    "2026-12-17",
    "12:00:00",
    '"' + "a" * 300 + '"',
    "[" * 50,
    "1e",
    "--",
]
HOSTILE_TEXT = [
    "",
    " ",
    "..",
    "../x",
    "/abs",
    "a/b",
    "[/]",
    "[bold]",
    "\x00",
    "\xff",
    "é",
    "\u202e",
    "x" * 200,
    "=",
    "==",
    "a=b=c",
    "robot",
    "robot.",
    ".mass",
    "robot..mass",
    "[robot]",
    "massive.modes",
    "1:2",
    "log:1:2:3",
    "1,,2",
    "nan",
    "1e400",
    ":::",
    "0:0:0",
]
KEYS = [
    "name",
    "description",
    "robot.mass",
    "robot.inertia",
    "robot.scale",
    "robot.anchors",
    "robot.attachments",
    "robot.suspended",
    "cables.EA",
    "cables.rhoA",
    "cables.damping",
    "cables.f_min",
    "cables.f_max",
    "trajectory.path",
    "trajectory.center",
    "trajectory.radius",
    "trajectory.revolutions",
    "trajectory.v_max",
    "trajectory.a_max",
    "trajectory.j_max",
    "trajectory.hold",
    "trajectory.points",
    "trajectory.start",
    "controller.kind",
    "controller.sample_time",
    "controller.natural_frequency",
    "controller.damping_ratio",
    "controller.terms",
    "controller.model.modes",
    "simulation.duration",
    "simulation.substeps",
    "simulation.record_every",
    "simulation.shape_points",
    "simulation.shape_every",
    "simulation.gravity",
    "massive.modes",
    "massive.quadrature_points",
    "massive.integrator",
    "massive.strain_limit",
    "massive.length_law",
    "nosuch.key",
    "robot.nosuch",
    "robot.mass.x",
]


@dataclass
class Case:
    """One generated input: its surface, the command line, and what to prepare first."""

    surface: str
    args: list[str]
    prepare: Callable[[Path], None] = lambda folder: None
    description: str = ""


@dataclass
class Outcomes:
    """Counts of outcomes per surface, and the cases that broke an invariant."""

    counts: Counter = field(default_factory=Counter)
    violations: list[str] = field(default_factory=list)

    def total(self) -> int:
        return sum(v for (_, kind), v in self.counts.items() if kind != "seconds")


# -- generators ---------------------------------------------------------------------------------
def _number(rng: random.Random) -> str:
    return rng.choice(
        HOSTILE_VALUES + [repr(rng.uniform(-1e3, 1e3)), repr(10 ** rng.uniform(-12, 12))]
    )


def one_line_toml(data: dict, prefix: str = "") -> list[str]:
    """A scenario as TOML with one key per line (JSON values are TOML values here); nested
    tables under dotted headers ([controller.model])."""
    lines = [f"{k} = {json.dumps(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for name, table in data.items():
        if isinstance(table, dict):
            lines.append(f"[{prefix}{name}]")
            lines += one_line_toml(table, f"{prefix}{name}.")
    return lines


def _plausible(rng: random.Random, value: str) -> str:
    """A number near ``value`` (a valid-looking change), else the value itself."""
    try:
        return repr(float(value) * rng.choice([0.1, 0.5, 0.9, 1.1, 2.0, 10.0]))
    except ValueError:
        return value


def scenario_text(rng: random.Random) -> Case:
    """A built-in scenario's TOML with one to three textual mutations."""
    lines = one_line_toml(cdpr.load(rng.choice(cdpr.builtin_names())).to_dict())
    for _ in range(rng.randint(1, 3)):
        k = rng.randrange(len(lines))
        kind = rng.randrange(11)
        if kind in (9, 10) and " = " in lines[k]:
            key, value = lines[k].split(" = ", 1)
            lines[k] = f"{key} = {_plausible(rng, value)}"
        elif kind == 0:
            del lines[k]
        elif kind == 1:
            lines.insert(k, lines[k])
        elif kind == 2 and "=" in lines[k]:
            key = lines[k].split("=")[0]
            lines[k] = f"{key}= {_number(rng)}"
        elif kind == 3:
            lines.insert(k, rng.choice(["[robot]", "[[robot]]", "[zzz]", "x = 1", "[massive.x]"]))
        elif kind == 4:
            pos = rng.randrange(len(lines[k]) + 1)
            lines[k] = (
                lines[k][:pos]
                + rng.choice(["\x00", '"', "[", "]", "=", "\\", "é"])
                + lines[k][pos:]
            )
        elif kind == 5:
            lines = lines[: rng.randrange(len(lines))]
        elif kind == 6:
            lines.insert(0, "a = " + "[" * rng.choice([10, 1000, 100_000]))
        elif kind == 7 and "=" in lines[k]:
            lines[k] = lines[k].split("=")[0] + '= "' + rng.choice(HOSTILE_TEXT) + '"'
        else:
            lines.insert(k, f"{rng.choice(KEYS).split('.')[-1]} = {_number(rng)}")
    text = "\n".join(lines) + "\n"
    binary = rng.random() < 0.05

    def prepare(folder: Path) -> None:
        data = text.encode("utf-8", "surrogatepass")
        (folder / "s.toml").write_bytes(b"\xff\xfe" + data if binary else data)

    plant = rng.choice(["massless", "massive", "both"])
    command = rng.choice([["validate", "s.toml"]] * 2 + [["run", "s.toml", "--plant", plant]])
    extra = [*SHORT, "--out", "out", *(["--no-check"] if rng.random() < 0.7 else [])]
    return Case("scenario text", command + (extra if command[0] == "run" else []), prepare)


def _default(defaults: dict, key: str):
    section, _, name = key.partition(".")
    table = defaults.get(section)
    return table.get(name) if isinstance(table, dict) else None


def set_option(rng: random.Random) -> Case:
    """``run`` with one to three hostile ``--set`` assignments."""
    args = ["run", rng.choice(cdpr.builtin_names()), "--plant", rng.choice(["massless", "massive"])]
    defaults = cdpr.load(args[1]).to_dict()
    for _ in range(rng.randint(1, 3)):
        numeric = [k for k in KEYS if isinstance(_default(defaults, k), float)]
        key = rng.choice(numeric if rng.random() < 0.4 else KEYS + HOSTILE_TEXT[:8])
        value = rng.choice([_number(rng), rng.choice(HOSTILE_TEXT)])
        section, _, name = key.partition(".")
        default = defaults.get(section, {}).get(name) if name else None
        if isinstance(default, int | float) and rng.random() < 0.8:
            value = _plausible(rng, repr(default))
            if isinstance(default, int) and not isinstance(default, bool):
                value = str(max(1, round(float(value))))
        args += ["--set", rng.choice([f"{key}={value}"] * 6 + [key, f"{key}=={value}"])]
    return Case("--set", args + [*SHORT, "--out", "out", "--no-check"])


def vary_option(rng: random.Random) -> Case:
    """``sweep`` with hostile ``--vary`` specifications (a dry run, or a real sweep when small)."""
    specs = [
        "1,2",
        "0.5:1.5:2",
        "log:0.5:2:2",
        "1",
        "1,1.0",
        "nan",
        "1:2:0",
        "1:2:-3",
        "1:2:1e9",
        "log:-1:1:3",
        "log:0:1:2",
        "",
        ",",
        "a,b",
        "1:2",
        "1:2:3:4",
        "inf,1",
        "1e400",
        "1:2:100000",
        "[/],1",
        "massless,massive",
    ]
    sound = ["1,2", "0.5:1.5:2", "log:0.5:2:2", "1", "0.9,1.1"]
    plausible = ["robot.scale", "controller.natural_frequency", "cables.rhoA", "robot.mass"]
    args = ["sweep", "paper-case2"]
    for _ in range(rng.randint(1, 2)):
        key = rng.choice(KEYS + ["", "="] if rng.random() < 0.4 else plausible)
        spec = rng.choice(specs if rng.random() < 0.5 else sound)
        args += ["--vary", f"{key}={spec}" if rng.random() < 0.95 else key]
    real = rng.random() < 0.15
    plant = rng.choice(["massless", "massive", "both"] * 3 + ["nosuch", ""])
    args += ["--plant", plant, "--set", "simulation.duration=0.02", "--out", "out"]
    return Case("--vary", args + ([] if real else ["--dry-run"]))


_RESULTS: dict[str, bytes] = {}


def _stored_results() -> dict[str, bytes]:
    """The bytes of one NetCDF and one CSV result (with its sidecar) of a short run."""
    if not _RESULTS:
        with tempfile.TemporaryDirectory() as tmp:
            scenario = cdpr.load("paper-case2").override({"simulation.duration": 0.02})
            result = cdpr.simulate(scenario, "massless")
            for name in ("r.nc", "r.csv"):
                path = Path(tmp) / name
                getattr(result, "to_netcdf" if name.endswith(".nc") else "to_csv")(path)
                _RESULTS[name] = path.read_bytes()
            _RESULTS["r.csv-metadata.json"] = (Path(tmp) / "r.csv-metadata.json").read_bytes()
    return _RESULTS


def _flip(rng: random.Random, data: bytes) -> bytes:
    data = bytearray(data)
    kind = rng.randrange(4)
    if kind == 0 and data:
        return bytes(data[: rng.randrange(len(data))])
    if kind == 1:
        for _ in range(rng.randint(1, 20)):
            if data:
                data[rng.randrange(len(data))] = rng.randrange(256)
        return bytes(data)
    if kind == 2:
        return bytes(data) + bytes(rng.randrange(256) for _ in range(rng.randint(1, 64)))
    return b""


def _metadata_edit(rng: random.Random, sidecar: bytes) -> bytes:
    described = json.loads(sidecar)
    meta = described["cdpr:metadata"]
    kind = rng.randrange(8)
    hostile = rng.choice([None, 1, [1], "x", {"a": 1}, "[/]", "a = 1\n[robot\n", 1e308])
    if kind == 6:
        meta["scenario"] = meta["scenario"].replace("mass = 20.0", "mass = 25.0")
    elif kind == 7:
        meta["plant"] = rng.choice(["massive", "massless"])
    elif kind == 0:
        meta.pop(rng.choice(list(meta)), None)
    elif kind == 1:
        meta[rng.choice(["scenario", "plant", "scenario_sha256", "events"])] = hostile
    elif kind == 2:
        described["cdpr:metadata"] = hostile
    elif kind == 3:
        described["cdpr:format_version"] = hostile
    elif kind == 4:
        meta["scenario"] = meta["scenario"].replace("mass = 20.0", f"mass = {_number(rng)}")
    else:
        meta["scenario"] = "a = " + "[" * rng.choice([100, 10_000]) + meta["scenario"]
    return json.dumps(described).encode()


def _netcdf_edit(rng: random.Random, data: bytes, folder: Path) -> None:
    """Rewrite a NetCDF result with an attribute or a variable changed (through h5py)."""
    import h5py

    path = folder / "r.nc"
    path.write_bytes(data)
    with h5py.File(path, "r+") as file:
        kind = rng.randrange(4)
        if kind == 0:
            file.attrs["metadata"] = rng.choice(["[1]", "{bad", "{}", '{"scenario": 3}', ""])
        elif kind == 1:
            file.attrs["format_version"] = rng.choice([2, -1, 0])
        elif kind == 2:
            name = rng.choice(["pose", "tensions_end", "feasible", "shapes", "velocity"])
            if name in file:
                del file[name]
        else:
            meta = json.loads(file.attrs["metadata"])
            meta["scenario"] = meta["scenario"].replace("EA = ", f"EA = {_number(rng)} #")
            file.attrs["metadata"] = json.dumps(meta)


def result_file(rng: random.Random) -> Case:
    """``run --from`` on a mutated NetCDF or CSV result."""
    stored = _stored_results()
    kind = rng.randrange(6)
    name = "r.nc" if kind in (0, 1, 5) else "r.csv"

    def prepare(folder: Path) -> None:
        if kind == 5:
            (folder / name).write_bytes(stored["r.nc"])
        elif kind == 0:
            (folder / name).write_bytes(_flip(rng, stored["r.nc"]))
        elif kind == 1:
            _netcdf_edit(rng, stored["r.nc"], folder)
        else:
            (folder / name).write_bytes(
                _flip(rng, stored["r.csv"]) if kind == 2 else stored["r.csv"]
            )
            sidecar = stored["r.csv-metadata.json"]
            if kind == 3:
                sidecar = _flip(rng, sidecar)
            elif kind == 4:
                sidecar = _metadata_edit(rng, sidecar)
            (folder / "r.csv-metadata.json").write_bytes(sidecar)

    extra = ["--plant", rng.choice(["massless", "massive", "nosuch"])] if rng.random() < 0.2 else []
    return Case(
        "result files",
        ["run", "--from", name, "--out", "out", "--no-figures", "--no-check", *extra],
        prepare,
    )


_SWEEP: dict[str, bytes] = {}
SWEEP_ARGS = [
    "sweep",
    "paper-case2",
    "--vary",
    "robot.scale=1,1.1",
    "--plant",
    "massless",
    "--set",
    "simulation.duration=0.02",
    "--workers",
    "1",
    "--out",
    "sw",
]


def _finished_sweep() -> dict[str, bytes]:
    """Relative path → bytes of every file of a small finished sweep."""
    if not _SWEEP:
        with tempfile.TemporaryDirectory() as tmp:
            cwd = os.getcwd()
            os.chdir(tmp)
            try:
                done = CliRunner().invoke(app, SWEEP_ARGS)
                assert done.exit_code == 0, done.output
            finally:
                os.chdir(cwd)
            root = Path(tmp) / "sw"
            for path in root.rglob("*"):
                if path.is_file():
                    _SWEEP[str(path.relative_to(root))] = path.read_bytes()
    return _SWEEP


def sweep_directory(rng: random.Random) -> Case:
    """A finished sweep's directory with files mutated, removed or added, then resumed."""
    files = _finished_sweep()

    def prepare(folder: Path) -> None:
        root = folder / "sw"
        for rel, data in files.items():
            (root / rel).parent.mkdir(parents=True, exist_ok=True)
            (root / rel).write_bytes(data)
        for _ in range(rng.randint(1, 3)):
            rel = rng.choice(sorted(files))
            target = root / rel
            kind = rng.randrange(6)
            if kind == 0 and target.exists():
                target.write_bytes(_flip(rng, target.read_bytes()))
            elif kind == 1:
                target.unlink(missing_ok=True)
            elif kind == 2:
                (root / f".{rng.randrange(999)}.tmp.nc").write_bytes(b"half")
            elif kind == 3:
                (root / "rows.jsonl").write_text(
                    rng.choice(
                        ["[1]\n", '{"point": "x"}\n', "{bad\n", '{"point": 0, "plant": 3}\n', ""]
                    )
                )
            elif kind == 4:
                (root / "sweep.json").write_text(rng.choice(["[1]", "{bad", "{}", '"x"', ""]))
            elif target.exists():
                shutil.rmtree(target.parent) if target.parent != root else target.unlink()

    return Case("sweep directories", list(SWEEP_ARGS), prepare)


PLANTED_ENTRIES = ["sweep.json", "sweep.lock", "rows.jsonl", "summary.csv", "summary.zarr",
                   "series", "series/0000-massless.nc"]  # fmt: skip
PLANTS = ["link to a file", "link to a folder", "dangling link", "FIFO", "folder", "huge file"]
HUGE = 40 * 2**30  # a sparse file: no blocks on disk


def _plant(path: Path, kind: str, outside: Path) -> None:
    """Put a ``kind`` (one of ``PLANTS``) at ``path``, links pointing into ``outside``."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    if kind == "link to a file":
        path.symlink_to(outside / "notes.txt")
    elif kind == "link to a folder":
        path.symlink_to(outside)
    elif kind == "dangling link":
        path.symlink_to(outside / "not-yet")
    elif kind == "FIFO":
        os.mkfifo(path)
    elif kind == "folder":
        path.mkdir()
    else:
        with open(path, "wb") as file:
            file.truncate(HUGE)


def planted_files(rng: random.Random) -> Case:
    """Links, FIFOs, folders and huge sparse files planted where cdpr keeps or reads its
    files: in a finished sweep's directory before a resume (with or without --keep-series),
    in the default run folder, or given as a scenario or a result for --from. A folder
    ``outside`` beside them, with files of its own, must stay exactly as it was."""
    where = rng.choice(["sweep", "sweep", "run folder", "scenario", "result"])
    kind = rng.choice(PLANTS)
    entry = rng.choice(PLANTED_ENTRIES)
    files = _finished_sweep() if where == "sweep" else {}
    stored = _stored_results() if where == "result" else {}
    result = rng.choice(sorted(stored)) if stored else ""
    keep = rng.random() < 0.5

    def prepare(folder: Path) -> None:
        outside = folder / "outside"
        outside.mkdir()
        (outside / "notes.txt").write_text("mine\n")
        (outside / ".keep.tmp.nc").write_text("mine too\n")
        if where == "sweep":
            root = folder / "sw"
            for rel, data in files.items():
                (root / rel).parent.mkdir(parents=True, exist_ok=True)
                (root / rel).write_bytes(data)
            _plant(root / entry, kind, outside)
        elif where == "run folder":
            _plant(folder / "cdpr-out" / "paper-case2", kind, outside)
        elif where == "scenario":
            _plant(folder / "s.toml", kind, outside)
        else:
            for rel, data in stored.items():
                (folder / rel).write_bytes(data)
            _plant(folder / result, kind, outside)

    if where == "sweep":
        args = list(SWEEP_ARGS) + (["--keep-series"] if keep else [])
    elif where == "run folder":
        args = ["run", "paper-case2", "--no-check", *SHORT]
    elif where == "scenario":
        args = [rng.choice(["validate", "show", "check"]), "s.toml"]
    else:
        args = ["run", "--from", result, "--out", "out", "--no-figures", "--no-check"]
    return Case("planted files", args, prepare, f"({kind} as {where} {entry or result})")


def scheduler_address(rng: random.Random) -> Case:
    """``sweep --scheduler`` with a malformed address (each well-formed one to a closed port
    waits for the connection timeout, so they are rare)."""
    parts = ["tcp://", "tls://", "inproc://", "ucx://", "ws://", "", "http://", "tcp:/"]
    hosts = ["127.0.0.1", "localhost", "[::1]", "::1", "999.1.1.1", "", "a b", "[/]", "h\x00"]
    ports = [":1", ":", ":99999", ":-1", ":0x10", "", ":8786:1", ":1/x"]
    if rng.random() < 0.01:
        address = "127.0.0.1:1"
    else:
        address = rng.choice(parts) + rng.choice(hosts) + rng.choice(ports)
        if address.startswith("tcp://127.0.0.1") and address.endswith((":1", ":")):
            address += "x"
        if rng.random() < 0.2:
            address = rng.choice(HOSTILE_TEXT)
    args = [
        "sweep",
        "paper-case2",
        "--vary",
        "robot.scale=1,2",
        "--plant",
        "massless",
        "--set",
        "simulation.duration=0.02",
        "--scheduler",
        address,
        "--out",
        "out",
    ]
    return Case("scheduler addresses", args, description=repr(address))


ESCAPES = [
    "\x1b[2J",  # clear the screen
    "\x1b[1A\x1b[2K",  # move up, erase the line (rewrites what was printed)
    "\x1b]0;owned\x07",  # window title
    "\x1b]8;;https://example.invalid\x1b\\click\x1b]8;;\x1b\\",  # an OSC 8 hyperlink
    "\x1bc",  # reset the terminal
    "\x1b[31m",
    "\x9b2J",  # C1 CSI
    "\x9d0;owned\x9c",  # C1 OSC
    "\x07",
    "\x08\x08",
    "\r",
    "\x7f",
    "\x00",
    "\x85",
    "\u202e",  # right-to-left override
    "\u202d",
    "\u2066",  # isolates
    "\u2069",
    "\u200e",
    "\u200f",
    "\u061c",
    "\u200b",
    "\ufeff",
    "\u2028",
    "\U000e0041",  # a tag character
]
FORMULAS = ["=1+1", "@SUM(A1)", "-2+3", "+x", "\tx", "\rx", '=HYPERLINK("http://x","y")']
DOLLARS = ["$x^2$ and $", "$\\frac$", "a $b$ c", "$", "\\$", "$$"]


def _with_escape(rng: random.Random, text: str) -> str:
    """``text`` with one or two escape sequences (or bidi characters) put into it."""
    for _ in range(rng.randint(1, 2)):
        pos = rng.randrange(len(text) + 1)
        text = text[:pos] + rng.choice(ESCAPES) + text[pos:]
    return text


def _hostile_text(rng: random.Random) -> str:
    """Text for a description, a name or a varied value: escapes, formulas, dollars."""
    kind = rng.randrange(3)
    if kind == 0:
        return _with_escape(rng, rng.choice(["a description", "x", "", *DOLLARS, *FORMULAS]))
    return rng.choice(FORMULAS if kind == 1 else DOLLARS)


def user_text(rng: random.Random) -> Case:
    """Escape sequences, bidi characters, spreadsheet formulas and ``$`` in keys and values of
    every surface: scenario keys and text values, ``--set``, ``--vary``, ``--region``,
    ``--orientation``, other options and extra arguments; a real sweep over hostile text
    values writes its summary.csv and figure."""
    kind = rng.randrange(8)
    prepare = Case.prepare
    key = _with_escape(rng, rng.choice(KEYS[:20] + ["robot", "x"]))
    if kind in (0, 1):  # a scenario file with a hostile key, or a hostile text value
        data = cdpr.load("paper-case2").to_dict()
        if kind == 0:
            section = rng.choice([None, "robot", "controller", "simulation"])
            (data[section] if section else data)[key.split(".")[-1]] = 1
        else:
            data[rng.choice(["description"] * 3 + ["name"])] = _hostile_text(rng)
        text = "\n".join(_quoted_keys(data)) + "\n"

        def prepare(folder: Path) -> None:
            (folder / "s.toml").write_text(text, encoding="utf-8")

        commands = ["validate", "show"] + (["check"] if kind == 0 else [])  # check: refused
        args = [rng.choice(commands), "s.toml"]
    elif kind == 2:  # --set with a hostile key or text value
        if rng.random() < 0.5:
            assignment = f"{key}=" + rng.choice(["1", "2.5", '"x"'])
        else:
            assignment = f"description={json.dumps(_hostile_text(rng))}"
            assignment = rng.choice([assignment, f"description={_hostile_text(rng)}"])
        args = ["show", "paper-case2", "--set", assignment]
    elif kind == 3:  # --vary with a hostile key or spec (a dry run)
        spec = rng.choice(["1,2", "0.5:1:2", _with_escape(rng, "1,2"), _with_escape(rng, "1:2:2")])
        args = ["sweep", "paper-case2", "--vary", f"{key}={spec}", "--dry-run", "--out", "out"]
    elif kind == 4:  # a real sweep over hostile text values: summary.csv and the figure
        texts = list(dict.fromkeys(_hostile_text(rng) for _ in range(rng.randint(2, 3))))
        texts = [t for t in texts if not set("[],") & set(t)] or ["=1+1", "$x^2$ and $"]
        args = [
            *["sweep", "paper-case2", "--vary", "description=" + ",".join(map(json.dumps, texts))],
            *["--plant", "massless", "--set", "simulation.duration=0.02", "--workers", "1"],
            *["--out", "out"],
        ]
    elif kind == 5:  # --region and --orientation (a valid one maps a small area quickly)
        option, value = rng.choice([("--region", "4:5,0.5:1.5"), ("--orientation", "0.1")])
        args = ["workspace", "paper-case2", option, _with_escape(rng, value)]
        args += ["--step", "0.5", "--no-frequencies", "--workers", "1", "--out", "out"]
    elif kind == 6:  # other options that name what they refuse
        option, value = rng.choice(
            [("--plant", "massless"), ("--metric", "wall_time"), ("--scheduler", "127.0.0.1:1")]
        )
        command = "run" if option == "--plant" else "sweep"
        args = [command, "paper-case2", option, _with_escape(rng, value), "--out", "out"]
        args += ["--vary", "robot.scale=1", "--dry-run"] if command == "sweep" else []
        args += SHORT if command == "run" else []
    else:  # click's own usage errors: an unknown option, a command, an extra argument
        word = _with_escape(rng, rng.choice(["x", "--x", "run", "-"]))
        args = rng.choice([["show", "paper-case2", word], [word], ["run", word]])
    return Case("user text", args, prepare, description=repr(args))


def _quoted_keys(data: dict, prefix: str = "") -> list[str]:
    """``one_line_toml`` with every key quoted (a key may hold any character)."""
    lines = [
        f"{json.dumps(k)} = {json.dumps(v)}" for k, v in data.items() if not isinstance(v, dict)
    ]
    for name, table in data.items():
        if isinstance(table, dict):
            lines.append(f"[{prefix}{json.dumps(name)}]")
            lines += _quoted_keys(table, f"{prefix}{json.dumps(name)}.")
    return lines


STEPS = ["0", "-1", "-0.0", "nan", "inf", "-inf", "1e309", "5e-324", "1e-9", "1e-3", "1e300"]
STEPS += ["3", "abc", "", "0x10", "1_0", "1e", "--", "0.5", "0.25", "1"]
REGIONS = ["", " ", ",", "1:2", "1:2,3", "a:b,c:d", "2:1,1:2", "1:1,1:2", "4:6,2:1", "[/],1:2"]
REGIONS += ["100:200,100:200", "-5:20,-5:5", "-inf:1,0:1", "nan:1,0:1", "1e309:1,0:1"]
REGIONS += ["4:6,1:2,3:4", "4.1:4.2,1:1.1", "9.9:10.5,1:2", "0:10,0:2.5", "4:6,1:2", "6:8,0.5:2"]
WORKERS = ["0", "-1", "99999999999999999999", "100000", "1e3", "abc", "", "1.5", "1", "2"]
ORIENTATIONS = ["x", "nan", "inf", "2", "-1.6", "0:0.1:0", "0:0.1:1000", "0:1:2:3", "0", "0:0.1:3"]


def map_arguments(rng: random.Random) -> Case:
    """``workspace`` with hostile ``--step``, ``--region``, ``--orientation`` and ``--workers``
    values (the others those of a small map that runs in a second), or ``sweep --dry-run``
    and ``reproduce`` with a ``--workers`` that is refused."""
    if rng.random() < 0.15:
        command = rng.choice(
            [["sweep", "paper-case2", "--vary", "robot.scale=1,2", "--dry-run"], ["reproduce"]]
        )
        bad = [w for w in WORKERS if w not in ("1", "2")]  # reproduce would run for minutes
        return Case("map arguments", [*command, "--workers", rng.choice(bad), "--out", "out"])
    chosen = {"--step": "0.5", "--region": "4:6,1:2", "--orientation": "0", "--workers": "1"}
    values = {"--step": STEPS, "--region": REGIONS, "--orientation": ORIENTATIONS}
    values["--workers"] = WORKERS
    for option in rng.sample(sorted(chosen), rng.randint(1, 2)):
        chosen[option] = rng.choice(values[option] + [rng.choice(HOSTILE_TEXT)])
    args = ["workspace", "paper-case2", "--no-frequencies", "--out", "out"]
    for option, value in chosen.items():
        if option != "--step" and rng.random() < 0.1:
            continue  # left out: the default (the frame, θ = 0, every core)
        args += [f"{option}={value}"] if rng.random() < 0.5 else [option, value]
    return Case("map arguments", args)


SURFACES = {
    "scenario text": scenario_text,
    "--set": set_option,
    "--vary": vary_option,
    "result files": result_file,
    "sweep directories": sweep_directory,
    "scheduler addresses": scheduler_address,
    "user text": user_text,
    "planted files": planted_files,
    "map arguments": map_arguments,
}


# -- running --------------------------------------------------------------------------------
def cases(per_surface: int, seed: int, surfaces: Sequence[str] = ()) -> Iterator[Case]:
    """``per_surface`` generated cases of every surface (or of those named), interleaved."""
    chosen = {name: SURFACES[name] for name in surfaces or SURFACES}
    rngs = {name: random.Random(f"{seed}-{name}") for name in chosen}
    for _ in range(per_surface):
        for name, make in chosen.items():
            yield make(rngs[name])


def _regular_files(root: Path) -> dict[str, bytes]:
    """Relative path → bytes of the small regular files outside the output folders (no link
    followed, no FIFO opened, sparse giants skipped)."""
    found = {}
    for path in root.rglob("*"):
        rel = str(path.relative_to(root))
        if rel.startswith(("work/out", "work/sw", "work/cdpr-out")) or path.is_symlink():
            continue
        if not path.is_file():
            continue
        if path.stat().st_size < 2**24:
            found[rel] = path.read_bytes()
    return found


def _read_regular(path: Path) -> bytes | None:
    if path.is_symlink() or not path.is_file():
        return None
    return path.read_bytes()


def _listing(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def run_case(case: Case, sandbox: Path, outcomes: Outcomes) -> None:
    """Run one case in ``sandbox/work`` and check the invariants."""
    work = sandbox / "work"
    work.mkdir()
    case.prepare(work)
    inputs = _listing(sandbox)
    kept = _regular_files(sandbox)
    tables = [work / folder / "summary.csv" for folder in ("out", "sw")]
    tables_before = {path: path.read_bytes() for path in tables if path.is_file()}
    cwd = os.getcwd()
    os.chdir(work)
    began = time.perf_counter()
    unraisable: list[str] = []
    previous = sys.unraisablehook
    sys.unraisablehook = lambda info: unraisable.append(repr(info.exc_value))
    try:
        done = CliRunner().invoke(app, case.args)
        gc.collect(1)  # an object that fails as it is collected prints a traceback
    finally:
        sys.unraisablehook = previous
        os.chdir(cwd)
    outcomes.counts[(case.surface, "seconds")] += time.perf_counter() - began
    what = f"{case.surface}: cdpr {' '.join(map(repr, case.args))} {case.description}"
    exception = done.exception
    if exception is not None and not isinstance(exception, SystemExit):
        trace = "".join(traceback.format_exception(*done.exc_info)[-6:])
        outcomes.violations.append(
            f"{what}\n  raised {type(exception).__name__}: {exception}\n{trace}"
        )
    elif done.exit_code not in ALLOWED_EXITS:
        outcomes.violations.append(f"{what}\n  exit {done.exit_code}: {done.output[-300:]}")
    elif "Traceback" in done.output or unraisable:
        printed = unraisable or [done.output[-300:]]
        outcomes.violations.append(f"{what}\n  printed a traceback: {printed}")
    outside = {
        p
        for p in _listing(sandbox) - inputs
        if not p.startswith(("work/out", "work/sw", "work/cdpr-out/paper-case2"))
    }
    if outside:
        outcomes.violations.append(f"{what}\n  wrote outside its output: {sorted(outside)[:5]}")
    changed = [p for p, data in kept.items() if _read_regular(sandbox / p) != data]
    if changed:
        outcomes.violations.append(f"{what}\n  changed or removed: {sorted(changed)[:5]}")
    raw = sorted({hex(ord(c)) for c in done.output if _acts_on_a_terminal(c)})
    if raw:
        outcomes.violations.append(f"{what}\n  printed raw control or bidi characters: {raw}")
    for path in tables:
        if path.is_file() and tables_before.get(path) != path.read_bytes():
            formulas = _formula_cells(path)
            if formulas:
                outcomes.violations.append(f"{what}\n  {path.name} has formulas: {formulas[:3]}")
    outcomes.counts[(case.surface, f"exit {done.exit_code}")] += 1


def _acts_on_a_terminal(char: str) -> bool:
    """A control (C0, DEL, C1), format (bidi, zero-width), separator or surrogate character:
    none may reach the output raw (newline and tab are layout)."""
    return char not in "\n\t" and unicodedata.category(char) in ("Cc", "Cf", "Cs", "Zl", "Zp")


def _formula_cells(path: Path) -> list[str]:
    """The cells of a CSV file that a spreadsheet would run as formulas: starting with one of
    = + - @ tab CR, and not a number."""
    with open(path, newline="", encoding="utf-8", errors="replace") as file:
        cells = [cell for row in csv.reader(file) for cell in row]
    found = []
    for cell in cells:
        if cell[:1] in ("=", "+", "-", "@", "\t", "\r"):
            try:
                float(cell)
            except ValueError:
                found.append(cell)
    return found


def campaign(
    per_surface: int, seed: int = 0, progress: bool = False, surfaces: Sequence[str] = ()
) -> Outcomes:
    """Run ``per_surface`` cases of every surface (or of those named); the outcomes and any
    violations."""
    outcomes = Outcomes()
    with tempfile.TemporaryDirectory() as tmp:
        for k, case in enumerate(cases(per_surface, seed, surfaces)):
            sandbox = Path(tmp) / f"case{k}"
            sandbox.mkdir()
            run_case(case, sandbox, outcomes)
            shutil.rmtree(sandbox, ignore_errors=True)
            if progress and k % 50 == 0:
                print(f"{k} cases, {len(outcomes.violations)} violations", flush=True)
    return outcomes


def report(outcomes: Outcomes) -> str:
    """A table of the counts: surface, cases, exits 0/2/3/130, seconds."""
    lines = [
        "| surface | cases | exit 0 | exit 2 | exit 3 | exit 130 | seconds |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name in SURFACES:
        c = {kind: v for (s, kind), v in outcomes.counts.items() if s == name}
        exits = [int(c.get(f"exit {code}", 0)) for code in (0, 2, 3, 130)]
        lines.append(
            f"| {name} | {sum(exits)} | "
            + " | ".join(map(str, exits))
            + f" | {c.get('seconds', 0):.0f} |"
        )
    lines.append(f"\n{outcomes.total()} cases, {len(outcomes.violations)} violations")
    return "\n".join(lines + outcomes.violations)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-surface", type=int, default=400)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--surface", action="append", choices=list(SURFACES), default=[])
    args = parser.parse_args()
    print(report(campaign(args.per_surface, args.seed, True, args.surface)))


if __name__ == "__main__":
    main()
