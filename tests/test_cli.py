"""The ``cdpr`` command: every command shown in the README runs, errors exit with status 2.

The commands run in-process (``typer``'s CliRunner); one test runs the installed entry point
in a subprocess, as a user's shell does.
"""

import csv
import json
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import REPRODUCTION, flat_text, invoke, rounded_down, rounded_up
from pydantic import BaseModel
from typer.testing import CliRunner

import cdpr as package
from cdpr.cli import app

README = Path(__file__).parents[1] / "README.md"
SHORT_RUN = ["--duration", "0.05"]
BAD = sorted((Path(__file__).parent / "data" / "bad").glob("*.toml"))


def readme_commands() -> list[str]:
    """Lines starting with `cdpr ` inside ```sh blocks of the README (comments stripped)."""
    blocks = re.findall(r"```sh\n(.*?)```", README.read_text(), flags=re.S)
    lines = []
    for block in blocks:
        for line in block.splitlines():
            for part in line.split("&&"):
                part = part.split("#")[0].strip()
                if part.startswith("cdpr "):
                    lines.append(part)
    return lines


def cdpr(*args: str, cwd: Path, monkeypatch):
    """Run the command in-process in ``cwd``; the result has exit_code, stdout, stderr."""
    monkeypatch.chdir(cwd)
    return CliRunner().invoke(app, list(args))


def test_readme_shows_commands():
    assert any(c.startswith("cdpr run") for c in readme_commands())


@pytest.mark.parametrize(
    "command",
    [
        pytest.param(c, marks=REPRODUCTION) if c.startswith("cdpr reproduce") else c
        for c in readme_commands()
    ],
)
def test_readme_command_runs(command, tmp_path, monkeypatch, request):
    args = shlex.split(command)[1:]
    if args[0] == "reproduce":  # the session's reproduction ran exactly this command
        assert (request.getfixturevalue("reproduction") / "report.html").is_file()
        return
    if args[0] == "run" and "--duration" not in args:
        args += SHORT_RUN
    files = re.findall(r"(examples/\S+\.toml)", command)
    files += [
        str(f.relative_to(Path(__file__).parents[1]))
        for folder in re.findall(r"(examples/caspr/\S+)", command)
        for f in (Path(__file__).parents[1] / folder).glob("*.xml")
    ]
    files += [f"examples/{m}.py" for m in re.findall(r"examples\.(\w+):", command)]  # --controller
    for name in files:
        target = tmp_path / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(Path(__file__).parents[1] / name, target)
    if "--controller" in args:  # a user's classes in a process of their own (numba's
        # first-class functions refuse a class redefined in a process: other tests load it)
        done = subprocess.run(
            [sys.executable, "-m", "cdpr", *args], cwd=tmp_path, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stdout + done.stderr
    else:
        done = cdpr(*args, cwd=tmp_path, monkeypatch=monkeypatch)
        assert done.exit_code == 0, done.output + done.stderr
        assert done.exception is None or isinstance(done.exception, SystemExit)
    keeps_its_promise(args, tmp_path, done.stdout)


def option(args: list[str], name: str, default=None):
    """The value of ``--name VALUE`` in args (the last one), or ``default``."""
    values = [args[i + 1] for i, a in enumerate(args[:-1]) if a == name]
    return values[-1] if values else default


def assert_changes_applied(args: list[str], scenario) -> None:
    """Each ``--set section.key=value`` of ``args`` holds in ``scenario``."""
    for i, a in enumerate(args[:-1]):
        if a == "--set":
            key, value = args[i + 1].split("=", 1)
            section, field = key.split(".")
            got = getattr(getattr(scenario, section), field)
            if isinstance(got, int | float):
                assert got == type(got)(value), key
            elif isinstance(got, list):
                assert got == json.loads(value), key
            else:
                assert got == value, key


def keeps_its_promise(args: list[str], folder: Path, stdout: str) -> None:
    """What the README says a command does, found in what it printed and wrote: a run's result
    files for each plant (their stored scenario with the command's --set applied), figures
    and, with --animate, animations;
    the scenarios listed; a shown scenario that loads as the one named; a validated file
    named; a check's findings; a workspace map; a sweep's table with a row per point and
    plant."""
    command = args[0]
    if command == "run":
        source = next((a for a in args[1:2] if not a.startswith("-")), "paper-case1")
        scenario = package.load(folder / source if source.endswith(".toml") else source)
        out = folder / option(args, "--out", f"cdpr-out/{scenario.name}")
        plant = option(args, "--plant", "massless")
        plants = ["massless", "massive"] if plant == "both" else [plant]
        for name in plants:
            result = package.Result.load(out / f"{name}.nc")
            assert result.metadata["plant"] == name
            assert plant == "both" or (out / f"{name}-path.png").is_file()
            assert ("--animate" in args) == (out / f"{name}-animation.gif").is_file()
            assert_changes_applied(args, result._stored_scenario())
            controller = option(args, "--controller")
            if controller is not None:
                assert result.metadata["controller_kind"] == f"python:{controller}"
        if plant == "both":  # the same controller on both plants, compared
            assert (out / "comparison-error.png").is_file() and (out / "comparison-path.png")
    elif command == "scenarios":
        assert "paper-case1" in stdout and "paper-case2" in stdout
    elif command == "show":
        from cdpr.scenario import from_toml

        shown = from_toml(stdout, "shown")
        assert_changes_applied(args, shown)
        unset = [args[i + 1] for i, a in enumerate(args[:-1]) if a == "--unset"]
        for key in unset:
            section, field = key.split(".")
            default = type(getattr(shown, section)).model_fields[field].default
            assert getattr(getattr(shown, section), field) == default, key
        if not unset and "--set" not in args:
            assert shown == package.load(folder / args[1] if ".toml" in args[1] else args[1])
    elif command == "validate":
        assert stdout.startswith("ok: ") and package.load(folder / args[1]).name in stdout
    elif command == "check":  # "is the planned motion sound?": the paper's case 1 is
        assert stdout.strip().endswith(f"{args[1]}: the plan is sound")
    elif command == "workspace":
        maps = list((folder / "cdpr-out" / args[1] / "workspace").glob("*.nc"))
        assert len(maps) == 1 and "m²" in stdout
    elif command == "import":  # "a CASPR model as a scenario file"
        written = package.load(folder / "CoGiRo.toml")
        assert written.robot.dimension == 3 and "wrote CoGiRo.toml" in stdout
    elif command == "sweep":
        (table,) = (folder / "cdpr-out" / "sweeps").glob("*/summary.csv")
        points = 9 * (3 if "controller.kind=pid,compensated,model-based" in args else 1)
        plant = option(args, "--plant", "massless")
        rows = list(csv.DictReader(table.open()))
        assert len(rows) == points * (2 if plant == "both" else 1)
        assert {row["status"] for row in rows} == {"ok"}
        sweep_figures_hold(rows)
    else:
        raise AssertionError(f"the README shows `cdpr {command}`: say here what it promises")


KINDS = ("pid", "compensated", "model-based")


def sweep_figures_hold(rows: list[dict]) -> None:
    """The figures the README and docs/control.md quote from the README's two sweeps over the
    robot's size (case 1, ωn = 10 rad/s), computed from the sweep's table and formatted with
    the digits the text gives them: the text must contain them."""
    error = {  # [mm] by (plant, kind, scale)
        (r["plant"], r.get("controller.kind", "pid"), float(r["robot.scale"])): 1e3
        * float(r["max_tracking_error"])
        for r in rows
    }
    scales = sorted({scale for _, _, scale in error})
    assert scales[0] == 0.125 and scales[-1] == 2.0 and scales[6] == 1.0
    if ("massless", "pid", 1.0) in error:
        size_figures_hold(error, scales)
    else:
        ticks = {
            (r["controller.kind"], float(r["robot.scale"])): int(r["infeasible_ticks"])
            for r in rows
        }
        controllers_by_size_figures_hold(error, ticks, scales)


def size_figures_hold(error: dict, scales: list[float]) -> None:
    """The PID on both plants over the robot's size (the README)."""
    massless = [error["massless", "pid", s] for s in scales]
    assert (
        f"the massive-cable error rises from {error['massive', 'pid', 0.125]:.1f} mm (scale "
        f"1/8) to {error['massive', 'pid', 1.0]:.0f} mm at the paper's size and "
        f"{error['massive', 'pid', 2.0] / 1e3:.2f} m at twice that size, while the massless "
        f"error stays within {rounded_down(min(massless), 1)}–{rounded_up(max(massless), 1)} mm"
        in flat_text(README)
    )


def controllers_by_size_figures_hold(error: dict, ticks: dict, scales: list[float]) -> None:
    """The three controllers on massive cables over the robot's size (the README and
    docs/control.md), against the PID on massless cables (simulated here)."""
    readme, control = flat_text(README), flat_text(README.parent / "docs" / "control.md")
    massless = {
        s: 1e3
        * package.simulate(
            package.load("paper-case1").override({"robot.scale": s}), "massless"
        ).max_tracking_error
        for s in scales[:8]
    }
    assert "Up to the paper's size the compensating controllers stay below the massless PID's" in (
        readme
    )
    assert "and the compensated one below the massless PID's error up to scale 1;" in control
    for s in scales[:7]:  # to scale 1
        assert error["massive", "compensated", s] < massless[s], s
        assert error["massive", "model-based", s] < massless[s], s
    assert error["massive", "compensated", scales[7]] > massless[scales[7]]  # not at 1.41
    assert "the model-based controller stays below 0.04 mm up to scale 1.41" in control
    assert all(error["massive", "model-based", s] < 0.04 for s in scales[:8])
    at_2 = [error["massive", k, 2.0] for k in KINDS]
    assert "every controller fails, because the demanded tensions leave [500, 4000] N" in readme
    assert all(error["massive", k, scales[7]] < 50 < 100 < error["massive", k, 2.0] for k in KINDS)
    assert all(ticks[k, 2.0] > 0 for k in KINDS)
    assert all(ticks[k, 2.0] == pytest.approx(550, rel=0.05) for k in KINDS[1:])
    assert (
        "the demanded forces leave [500, 4000] N for ~550 ticks and every controller misses by "
        f"{round(min(at_2), -1):.0f}–{round(max(at_2), -1):.0f} mm" in control
    )
    for s in (s for s in scales if s < 0.35):
        assert error["massive", "compensated", s] < error["massive", "model-based", s], s
    assert (
        "Below scale 0.35 the compensated controller is the more accurate one "
        f"({error['massive', 'compensated', 0.125]:.4f} mm against "
        f"{error['massive', 'model-based', 0.125]:.3f} mm at scale 1/8)" in control
    )


def test_run_writes_result_and_figures(tmp_path, monkeypatch):
    done = cdpr(
        "run", "paper-case2", "--out", "o", *SHORT_RUN, cwd=tmp_path, monkeypatch=monkeypatch
    )
    assert done.exit_code == 0, done.stderr
    names = {p.name for p in (tmp_path / "o").iterdir()}
    assert {
        "massless.nc",
        "massless.csv",
        "massless.csv-metadata.json",
        "massless-path.png",
        "massless-error.png",
        "massless-tensions.png",
    } <= names
    assert "max tracking error" in done.stdout


def test_run_both_plants_writes_comparison_figures(tmp_path, monkeypatch):
    done = cdpr(
        "run",
        "--plant",
        "both",
        "--out",
        "o",
        "--exaggeration",
        "10",
        *SHORT_RUN,
        cwd=tmp_path,
        monkeypatch=monkeypatch,
    )
    assert done.exit_code == 0, done.stderr
    names = {p.name for p in (tmp_path / "o").iterdir()}
    assert {
        "massless.nc",
        "massive.nc",
        "comparison-path.png",
        "comparison-error.png",
        "comparison-tensions.png",
        "comparison-shapes.png",
    } <= names
    assert not any("exaggerated" in n for n in names)  # the factor goes into the shapes figure
    assert "massive" in done.stdout and "massless" in done.stdout


def test_diverging_run_exits_3_and_keeps_a_loadable_partial_result(tmp_path, monkeypatch):
    done = cdpr(
        "run",
        "paper-case2",
        "--plant",
        "massive",
        "--set",
        "massive.modes=16",
        "--set",
        "simulation.substeps=1",
        "--out",
        "o",
        cwd=tmp_path,
        monkeypatch=monkeypatch,
    )
    assert done.exit_code == 3
    assert "t = " in done.stderr and "cable" in done.stderr and "Traceback" not in done.stderr
    partial = package.Result.load(tmp_path / "o" / "massive.nc")
    assert partial.status == "failed" and len(partial.t) > 0


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["run", "--set", "cables.f_min=-1"], "cables.f_min = -1"),
        (["run", "--set", "robot.mass"], "expected key=value"),
        (["run", "--plant", "rigid"], "--plant = 'rigid'"),
        (["run", "nowhere.toml"], "no such file"),
        (["validate", "nowhere.toml"], "no such file"),
        (["show", "paper-case1", "--set", "trajectory.radius=9"], "leaves the frame"),
    ],
)
def test_bad_input_is_one_line_with_exit_status_2(args, fragment, tmp_path, monkeypatch):
    done = cdpr(*args, cwd=tmp_path, monkeypatch=monkeypatch)
    assert done.exit_code == 2
    assert fragment in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_validate_rejects_every_corpus_file(path, tmp_path, monkeypatch):
    done = cdpr("validate", str(path), cwd=tmp_path, monkeypatch=monkeypatch)
    assert done.exit_code == 2, done.stdout
    lines = done.stderr.strip().splitlines()  # one a problem: not-a-table.toml has two
    assert len(lines) == (2 if path.stem == "not-a-table" else 1)
    assert all(line.startswith("error: ") for line in lines)


def test_the_installed_command_runs_in_a_shell_with_its_exit_statuses(tmp_path):
    """The console script a user types (not the in-process app): ok, then bad input."""
    command = shutil.which("cdpr") or ""
    base = [command] if command else [sys.executable, "-m", "cdpr"]
    done = subprocess.run(
        [*base, "validate", "paper-case1"], cwd=tmp_path, capture_output=True, text=True
    )
    assert done.returncode == 0 and done.stdout.startswith("ok: paper-case1"), done.stderr
    bad = subprocess.run(
        [*base, "run", "--set", "cables.f_min=-1"], cwd=tmp_path, capture_output=True, text=True
    )
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert bad.stderr.strip().startswith("error: cables.f_min = -1")


@pytest.mark.parametrize("name", ["paper-case1", "examples/waypoints.toml"])
def test_show_prints_every_key_set_or_unset_and_reads_back(name):
    """Every field of every section appears, as a key or (unset) as a comment saying what it
    resolves to; the output is the scenario as TOML."""
    import tomllib

    done = invoke("show", str(Path(__file__).parents[1] / name) if "/" in name else name)
    assert done.exit_code == 0
    scenario = package.load(str(Path(__file__).parents[1] / name) if "/" in name else name)
    sections, current = {}, None
    for line in done.stdout.splitlines():
        if line.startswith("["):
            current = sections.setdefault(line.strip("[]"), set())
        elif current is not None and line:
            current.add(line.lstrip("# ").split(" ")[0].rstrip(":"))
    for section, fields in sections.items():
        model = scenario
        for part in section.split("."):
            model = getattr(model, part)
        expected = {
            f for f in type(model).model_fields if not isinstance(getattr(model, f), BaseModel)
        }
        path_keys = {"start", "end", "points", "center", "radius", "interpolation", "corner_radius"}
        unused = path_keys if section == "trajectory" else set()
        if scenario.robot.dimension == 2:  # the spatial robots' keys
            unused |= {"robot": {"com"}, "trajectory": {"normal", "end_orientation", "angles"}}.get(
                section, set()
            )
        assert expected - unused <= fields, (section, expected - fields)
    assert "duration: unset; the trajectory with its hold" in done.stdout
    assert package.scenario.from_dict(tomllib.loads(done.stdout)) == scenario


def shown_section(text: str, header: str) -> list[str]:
    """The lines of ``cdpr show``'s table ``header`` (without it), up to the next table."""
    lines = text.splitlines()
    start = lines.index(header) + 1
    end = next((k for k in range(start, len(lines)) if lines[k].startswith("[")), len(lines))
    return [line for line in lines[start:end] if line]


def test_show_writes_arrays_on_one_line_with_units_as_comments():
    """A template to copy: a pair list on one line, each number's unit after it (units as
    in the schema's docstrings before: anchors [m], mass [kg], inertia [kg·m²], EA [N], …)."""
    text = invoke("show", "paper-case1").stdout
    assert shown_section(text, "[robot]") == [
        "anchors = [[0.0, 0.0], [40.0, 0.0], [40.0, 10.0], [0.0, 10.0]]  # [m]",
        "attachments = [[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]]  # [m]",
        "mass = 20.0      # [kg]",
        "inertia = 0.833  # [kg·m²]",
        "scale = 1.0      # [-]",
        "suspended = false",
    ]
    units = {
        "EA": "N",
        "rhoA": "kg/m",
        "damping": "N·s/m²",
        "center": "m",
        "start_angle": "rad",
        "v_max": "m/s",
        "a_max": "m/s²",
        "j_max": "m/s³",
        "hold": "s",
        "sample_time": "s",
        "integral_limit": "m·s, rad·s",
        "gravity": "m/s²",
        "min_step": "s",
    }
    found = dict(re.findall(r"^(\w+) = .*  # \[(.*)\]$", text, flags=re.M))
    assert {k: found.get(k) for k in units} == units
    assert 'path = "circle"       # "circle" | "line" | "waypoints"' in text
    assert 'terms = ["length-law", "end-force", "inertia", "midpoint"]' in text


def test_show_writes_a_long_array_a_row_per_line():
    """The figure eight's 8 waypoints do not fit on one line of 100 characters: one per line,
    as the file gives them."""
    path = Path(__file__).parents[1] / "examples" / "waypoints.toml"
    text = invoke("show", str(path)).stdout
    lines = shown_section(text, "[trajectory]")
    start = next(i for i, line in enumerate(lines) if re.fullmatch(r"points = \[ +# \[m\]", line))
    points = package.load(str(path)).trajectory.points
    assert lines[start + 1 : start + 2 + len(points)] == [
        *(f"    [{y!r}, {z!r}]," for y, z in points),
        "]",
    ]


EXAMPLES = Path(__file__).parents[1] / "examples"


def line_path(scenario):
    """``scenario`` on a line from 1 m left of its circle's centre to 1 m right of it."""
    data = scenario.to_dict()
    (y, z), trajectory = data["trajectory"]["center"], data["trajectory"]
    for key in ("center", "radius", "start_angle", "direction", "revolutions"):
        del trajectory[key]
    trajectory |= {"path": "line", "start": [y - 1.0, z], "end": [y + 1.0, z + 0.25]}
    return package.scenario.from_dict(data)


SHOWN = {
    **{name: lambda name=name: package.load(name) for name in package.scenario.builtin_names()},
    **{
        path.name: lambda path=path: package.load(path)
        for path in [EXAMPLES / "waypoints.toml", *sorted((EXAMPLES / "gallery").glob("*.toml"))]
    },
    "explicit gains": lambda: package.load("paper-case1").override(
        {"controller.kp": [1e3, 2.5e-3, 7.0], "controller.kd": [1.0, 2.0, 3.0]}
        | {"controller.ki": [0.0, 0.0, 1e-12]}
    ),
    "text and options": lambda: package.load("paper-case2").override(
        {"description": 'quotes " and \\ and π', "massive.quadrature_points": 40}
        | {"controller.model.length_law": "exact", "simulation.duration": 0.1}
    ),
    "line": lambda: line_path(package.load("paper-case2")),
}


@pytest.mark.parametrize("case", SHOWN)
def test_show_output_validates_to_the_same_scenario(case, tmp_path):
    """``cdpr show f.toml > g.toml; cdpr validate g.toml``: g is the scenario of f (f written
    by the plain TOML writer, tomli_w)."""
    scenario = SHOWN[case]()
    source, shown = tmp_path / "source.toml", tmp_path / "shown.toml"
    source.write_text(scenario.to_toml(), encoding="utf-8")
    done = invoke("show", str(source))
    assert done.exit_code == 0, done.output
    shown.write_text(done.stdout, encoding="utf-8")
    assert invoke("validate", str(shown)).exit_code == 0
    assert package.load(shown) == scenario


def test_version_and_plain_help():
    done = invoke("--version")
    assert done.exit_code == 0 and done.stdout.strip() == f"cdpr {package.__version__}"
    for command in ("run", "sweep", "workspace", "check", "show", "reproduce", "validate"):
        text = invoke(command, "--help").stdout
        assert "<bool>" not in text and "<list" not in text, command


def test_without_a_terminal_progress_is_plain_lines_and_a_slow_set_up_is_announced(
    tmp_path, monkeypatch
):
    from cdpr import cli

    monkeypatch.setattr(cli.ProgressBar, "QUIET", 0.0)
    monkeypatch.setattr(cli.SetupNotice, "AFTER", 0.0)
    done = invoke("run", "paper-case2", "--duration", "33", "--out", str(tmp_path), "--no-figures")
    assert done.exit_code == 0
    lines = done.stderr.splitlines()  # 33 000 ticks: progress after each chunk of 8192
    assert any(x.startswith("paper-case2 · massless: 100 % after ") for x in lines), lines
    assert sum("massless: " in line and " % after " in line for line in lines) == 5
    assert any("setting up (numba compiles the kernels on a first run" in x for x in lines)
    assert "\x1b[" not in done.stderr  # no terminal control sequences
