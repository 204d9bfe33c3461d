"""A campaign of generated hostile input against every surface of the command line.

Surfaces: scenario text (mutated TOML files through ``validate`` and ``run``), ``--set``,
``--vary``, result files (``run --from`` on mutated NetCDF and CSV results), sweep directories
(a finished sweep's files mutated, then resumed), ``--scheduler`` addresses and the map's
arguments (``workspace --step --region --orientation --workers``, ``--workers`` elsewhere).
Every input must end in exit 0, 2, 3 or 130 with no traceback, and write nothing outside its
own output folder. ``python tests/campaign.py --per-surface 400`` runs a campaign and prints
its counts; ``tests/test_campaign.py`` runs a small one in the suite.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import random
import shutil
import sys
import tempfile
import time
import traceback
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


def _listing(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def run_case(case: Case, sandbox: Path, outcomes: Outcomes) -> None:
    """Run one case in ``sandbox/work`` and check the invariants."""
    work = sandbox / "work"
    work.mkdir()
    case.prepare(work)
    inputs = _listing(sandbox)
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
        if not (p.startswith("work/out") or p.startswith("work/sw"))
    }
    if outside:
        outcomes.violations.append(f"{what}\n  wrote outside its output: {sorted(outside)[:5]}")
    outcomes.counts[(case.surface, f"exit {done.exit_code}")] += 1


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
