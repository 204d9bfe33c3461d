"""The ``cdpr`` command.

Exit status: 0 success, 1 a pre-flight check found the plan unsound (``cdpr check``), 2 bad
input (scenario, flag, file), 3 simulation failure (partial results are saved) or a file that
could not be written (a full disk: the files written before it stay valid), 130 interrupted
(Ctrl-C), 143 terminated (SIGTERM, handled as Ctrl-C is).
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
import warnings
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.console import Console
from rich.segment import Segment
from rich.table import Table
from rich.text import Span, Text
from typer.core import TyperGroup

from .atomic import FolderError, OutputError, writable_folder
from .plants import DEFAULT_COMPARISON, DEFAULT_PLANT, choices
from .scenario import Scenario, ScenarioError, builtin_names, load, parse_assignment
from .sections import FieldProblem
from .sweep.cluster import DASHBOARD
from .sweep.summary import METRICS as METRIC_NAMES
from .usertext import shown
from .workers import check_workers
from .workers import resolved as resolved_workers

EXIT_OK, EXIT_NOT_SOUND, EXIT_BAD_INPUT, EXIT_SIMULATION_FAILED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
EXIT_TERMINATED = 128 + signal.SIGTERM
"""143: a SIGTERM, handled as Ctrl-C is (what finished is kept), as shells report it."""


class Terminated(KeyboardInterrupt):
    """A SIGTERM during a command: a KeyboardInterrupt, so that everything that ends cleanly
    on Ctrl-C (a sweep keeps its finished points) ends so on it too."""


def _terminate(signum, frame) -> None:
    raise Terminated


def stopped(interrupt: BaseException | None, message: str) -> typer.Exit:
    """Print ``message`` as the one line of a command stopped by Ctrl-C (``interrupted:``) or
    a SIGTERM (``terminated:``, when ``interrupt`` is ``Terminated``); the Exit to raise
    (130 or 143)."""
    terminated = isinstance(interrupt, Terminated)
    labelled(err, "terminated:" if terminated else "interrupted:", "yellow", message)
    return typer.Exit(EXIT_TERMINATED if terminated else EXIT_INTERRUPTED)


_exceptions = sys.modules[typer.BadParameter.__module__]  # click's, or typer's own copy
UsageError = _exceptions.UsageError
NoArgsIsHelpError = getattr(_exceptions, "NoArgsIsHelpError", ())


class OneLineUsageError(UsageError):
    """A usage error (a bad option value, an unknown option, a missing argument) shown as
    the one line ``error: FIELD = VALUE: what is allowed`` with exit status 2."""

    def show(self, file=None) -> None:
        labelled(err, "error:", "bold red", self.message)


def usage_line(exc) -> str:
    """One line for click's usage error ``exc``: the option, the value given where known,
    and what is allowed."""
    param = getattr(exc, "param", None)
    missing = isinstance(exc, getattr(_exceptions, "MissingParameter", ()))
    if not isinstance(exc, typer.BadParameter) or param is None or missing:
        message = " ".join(exc.format_message().split())
        if exc.ctx is not None:
            message += f" (see {exc.ctx.command_path} --help)"
        return message
    names = [name for name in getattr(param, "opts", []) if name.startswith("--")]
    hint = max(names, key=len) if names else (param.metavar or str(param.name).upper())
    message = " ".join(str(exc.message).split()).rstrip(".")
    if message.startswith("Input should be "):  # pydantic's wording (typer ≥ 0.2x)
        message = "must be " + message.removeprefix("Input should be ")
    if hint in ALLOWED:
        message = ALLOWED[hint]()
    try:  # the value given, kept by pydantic's validation error
        value = exc.__cause__.errors()[0]["input"]
    except (AttributeError, IndexError, KeyError, TypeError):
        return f"{hint}: {message}"
    return f"{hint} = {value!r}: {message}"


def _step_allowed() -> str:
    from .workspace.grid import STEP_ALLOWED

    return STEP_ALLOWED


def _workers_allowed() -> str:
    try:
        check_workers(0)
    except FieldProblem as exc:
        return exc.allowed
    return "give a whole number"


ALLOWED = {
    "--step": _step_allowed,
    "--workers": _workers_allowed,
}
"""What cdpr's own checks allow, for a value that is not even a number."""


@contextmanager
def one_line_usage():
    """Click's usage errors raised inside as ``OneLineUsageError``; help stays help."""
    try:
        yield
    except (OneLineUsageError, NoArgsIsHelpError):
        raise
    except UsageError as exc:
        raise OneLineUsageError(usage_line(exc), exc.ctx) from None


class Commands(TyperGroup):
    """cdpr's commands: usage errors on one line (the user's text in them shown escaped, as
    all of ``labelled``), a SIGTERM handled as Ctrl-C is (the handler is installed while a
    command runs, in the main thread only), and the errors any command can meet as one line:
    a file cdpr will not open (exit 2), a file it could not write (exit 3)."""

    def make_context(self, *args, **kwargs):
        with one_line_usage():
            return super().make_context(*args, **kwargs)

    def format_commands(self, ctx, formatter) -> None:
        """The command list with each command's first sentence whole (click cuts it with
        "..." to fit one line; here it wraps)."""
        rows = []
        for name in self.list_commands(ctx):
            command = self.get_command(ctx, name)
            if command is not None and not command.hidden:
                rows.append((name, command.get_short_help_str(limit=len(command.help or ""))))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def invoke(self, ctx):
        from .owned import FileRefusedError

        try:
            with one_line_usage():
                return super().invoke(ctx)
        except FileRefusedError as exc:
            raise fail(str(exc)) from None
        except OutputError as exc:
            written = f"{exc}; the files written before it are complete"
            raise fail(written, EXIT_SIMULATION_FAILED) from None  # 3: the run failed
        except KeyboardInterrupt as exc:  # a command that keeps partial work says so itself
            by = "stopped by SIGTERM" if isinstance(exc, Terminated) else "stopped by Ctrl-C"
            raise stopped(exc, by) from None

    def main(self, *args, **kwargs):
        main_thread = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None
        try:
            return super().main(*args, **kwargs)
        finally:
            if main_thread:  # None: a handler not set from Python, taken as the default
                signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)


app = typer.Typer(
    cls=Commands,
    add_completion=False,
    no_args_is_help=True,
    help="Planar cable-driven parallel robots with massive, elastic cables.",
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # click's plain help: no type tags such as <bool> on flags
)


def _version(asked: bool) -> None:
    if asked:
        from . import __version__

        print(f"cdpr {__version__}")
        raise typer.Exit()


@app.callback()
def _options(
    ctx: typer.Context,
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """Planar cable-driven parallel robots with massive, elastic cables."""
    ctx.with_resource(printed_warnings())


@contextmanager
def printed_warnings() -> Iterator[None]:
    """Python warnings raised during a command are printed by ``err``: their text (which can
    quote the user's, as matplotlib's missing-glyph warning does) shown escaped, above a
    progress bar."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        text = warnings.formatwarning(message, category, filename, lineno, line)
        err.print(text, end="", highlight=False, soft_wrap=True)

    with warnings.catch_warnings():
        warnings.showwarning = show
        yield


class Terminal(Console):
    """A rich Console that is the one way cdpr's user text reaches a terminal: every string
    and Text it prints shows control, bidi and format characters escaped
    (``cdpr.usertext.shown``), before layout (so tables keep their widths), and every
    segment it writes is checked again (rich's own control sequences pass)."""

    def render_str(self, text: str, **kwargs) -> Text:
        return super().render_str(shown(text), **kwargs)

    def render(self, renderable, options=None):
        if isinstance(renderable, Text):
            renderable = shown_text(renderable)
        for segment in super().render(renderable, options):
            if segment.control or segment.text.isprintable():
                yield segment
            else:
                yield Segment(shown(segment.text), segment.style)


def shown_text(text: Text) -> Text:
    """A Text with its characters as ``shown`` writes them, its styles kept on them."""
    plain = text.plain
    if shown(plain) == plain:
        return text
    starts, length = [], 0
    for char in plain:
        starts.append(length)
        length += len(shown(char))
    starts.append(length)
    copy = text.copy()
    copy.plain = shown(plain)
    last = len(plain)
    copy.spans = [
        Span(starts[min(s.start, last)], starts[min(s.end, last)], s.style) for s in text.spans
    ]
    return copy


out = Terminal(markup=False)  # user text (names, keys, values, messages) is never markup
err = Terminal(stderr=True, markup=False)


def labelled(console: Console, label: str, style: str, message: str) -> None:
    """``label message`` with the label styled; nothing of the message is parsed, and its
    control characters are shown escaped (rich would drop some of them)."""
    console.print(
        Text.assemble((label, style), " ", shown(message)), highlight=False, soft_wrap=True
    )


class BadInput(Exception):
    """An input problem reported as one line with exit status 2."""


def fail(message: str, code: int = EXIT_BAD_INPUT) -> typer.Exit:
    """Print each line of ``message`` (each problem of a scenario, say) as an ``error:``
    line; the Exit to raise (status ``code``)."""
    for line in message.splitlines() or [message]:
        labelled(err, "error:", "bold red", line)
    return typer.Exit(code)


def output_folder(path: Path) -> Path:
    """Create the output folder ``path`` (and its parents) before any work, or fail with
    exit 2 naming why: it is a file, lies under one, or cannot be written."""
    try:
        return writable_folder(path)
    except FolderError as exc:
        raise fail(str(exc)) from None


def default_folder(*parts: str) -> Path:
    """``cdpr-out/PART/…``, the folder cdpr names itself when no ``--out`` is given: none of
    its parts a symbolic link (``cdpr-out`` itself may be one, to another disk, say)."""
    from .owned import check_entry

    path = Path("cdpr-out")
    for part in parts:
        path = check_entry(path / part, folder=True)
    return path


CONNECT_SECONDS = 10.0
"""How long ``--scheduler`` waits for the scheduler to answer by default [s]."""

MAX_CONNECT_SECONDS = 3600.0
"""The longest ``--connect-timeout`` [s]."""

SchedulerOption = Annotated[
    str | None,
    typer.Option(metavar="ADDRESS", help="Address of a running Dask scheduler, tcp://host:port."),
]
ConnectTimeoutOption = Annotated[
    float,
    typer.Option(
        metavar="SECONDS",
        help="How long to wait for the --scheduler to answer before giving up.",
    ),
]


def scheduler_address(text: str) -> str:
    """``--scheduler``: tcp://host:port (or host:port); anything else is a BadInput."""
    import re

    address = text.strip()
    if not re.fullmatch(
        r"(tcp://)?[A-Za-z0-9.\-]+:[0-9]{1,5}|(tcp://)?\[[0-9a-fA-F:]+\]:[0-9]{1,5}", address
    ):
        raise BadInput(
            f"--scheduler {text!r}: give a Dask scheduler's address as tcp://host:port (other "
            "protocols need security settings: connect a distributed.Client in Python instead)"
        )
    return address if address.startswith("tcp://") else f"tcp://{address}"


def checked_timeout(seconds: float) -> float:
    """``--connect-timeout``: a finite number of seconds > 0, else a BadInput."""
    if not (math.isfinite(seconds) and 0 < seconds <= MAX_CONNECT_SECONDS):
        raise BadInput(
            f"--connect-timeout = {seconds}: give a number of seconds > 0 and at most "
            f"{MAX_CONNECT_SECONDS:g}"
        )
    return seconds


def connect(text: str, seconds: float = CONNECT_SECONDS):
    """A Client of the scheduler at ``text``, or exit 2 within about ``seconds`` [s] (a
    ``--connect-timeout`` its command has checked: ``checked_timeout``): a refused, silent or
    garbling peer is one line, never a traceback or a hang."""
    import socket
    import threading

    try:
        address = scheduler_address(text)
    except BadInput as exc:
        raise fail(str(exc)) from None
    host, _, port = address.removeprefix("tcp://").rpartition(":")
    try:  # a plain TCP probe first: a refused or unknown peer never starts Dask's machinery
        socket.create_connection((host.strip("[]"), int(port)), seconds).close()
    except (OSError, OverflowError, ValueError) as exc:
        raise fail(f"--scheduler {text}: cannot connect ({type(exc).__name__}: {exc})") from None
    outcome: dict = {}

    def attempt() -> None:
        import asyncio

        from distributed import Client
        from distributed.comm import connect as handshake

        async def probe() -> None:  # Dask's handshake on a loop of our own, closed after it:
            comm = await handshake(address, timeout=seconds)  # a garbling peer fails
            comm.abort()  # here, leaving no client machinery behind

        try:
            asyncio.run(probe())
            outcome["client"] = Client(address, timeout=f"{seconds}s")
        except Exception as exc:  # noqa: BLE001 - whatever the peer did, one line
            outcome["error"] = exc

    thread = threading.Thread(target=attempt, daemon=True)  # a hung peer cannot hold the exit
    thread.start()
    waited = seconds + 2.0
    thread.join(waited)
    if "client" in outcome:
        return outcome["client"]
    why = outcome.get("error")
    reason = f"{type(why).__name__}: {why}" if why else f"no answer in {waited:g} s"
    raise fail(f"--scheduler {text}: cannot connect ({reason})")


def resolve(
    name: str,
    assignments: list[str],
    duration: float | None = None,
    unset: list[str] | None = None,
    controller: str | None = None,
) -> Scenario:
    """The scenario ``name`` (built-in or file) with ``--unset``, then ``--set``,
    ``--duration`` and ``--controller`` applied."""
    from .controllers.user import kind_of

    scenario = load(name)
    changes = dict(parse_assignment(a) for a in assignments)
    if duration is not None:
        changes["simulation.duration"] = duration
    if controller is not None:
        if "controller.kind" in changes:
            raise BadInput("--controller sets controller.kind: give it once, not also with --set")
        changes["controller.kind"] = kind_of(controller)
    return scenario.override(changes, unset or ()) if changes or unset else scenario


def controller_ready(scenario: Scenario) -> None:
    """A user's controller (``controller.kind = "python:MODULE:FACTORY"``) imported and made
    once before any work, so that a missing module or a failing factory is a one-line
    ScenarioError here; nothing for cdpr's own kinds."""
    from .controllers import user
    from .system import scenario_controller

    if user.is_user_kind(scenario.controller.kind):
        scenario_controller(scenario)


SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        "-s",
        metavar="KEY=VALUE",
        help="Override a scenario value: section.key=value (repeatable).",
    ),
]
UnsetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--unset",
        metavar="KEY",
        help="Remove a scenario key, section.key, so that it takes its default (repeatable; "
        "before --set): e.g. trajectory.points to switch a path to a circle.",
    ),
]
ControllerOption = Annotated[
    str | None,
    typer.Option(
        "--controller",
        metavar="MODULE:FACTORY",
        help="A controller of your own: FACTORY(scenario, robot, trajectory) in the Python "
        "module MODULE (the current folder first, then the Python path); or a built-in kind. "
        "Sets controller.kind (python:MODULE:FACTORY).",
    ),
]
ScenarioArgument = Annotated[
    str,
    typer.Argument(
        metavar="SCENARIO", help="Built-in scenario name or path to a TOML scenario file."
    ),
]


class SetupNotice:
    """Says so when a task's set-up (numba compiling the kernels on a first run) has taken
    longer than ``AFTER`` seconds; ``cancel()`` once the task is under way."""

    AFTER = 3.0

    def __init__(self, description: str) -> None:
        import threading

        self.description = description
        self.timer = threading.Timer(self.AFTER, self._say)
        self.timer.daemon = True
        self.timer.start()

    def _say(self) -> None:
        labelled(
            err,
            f"{self.description}:",
            "cyan",
            "setting up (numba compiles the kernels on a first run, up to a minute; "
            "later runs load them from its cache)…",
        )

    def cancel(self) -> None:
        self.timer.cancel()

    def __enter__(self) -> SetupNotice:
        return self

    def __exit__(self, *exc) -> None:
        self.cancel()


def live_display(console: Console) -> bool:
    """Whether ``console`` can show a live bar: a terminal that moves its cursor (not one
    with TERM=dumb, where rich draws nothing but still ends the bar with an empty line)."""
    return console.is_terminal and not console.is_dumb_terminal


class ProgressBar:
    """Progress of a long task: a rich bar on a terminal, plain lines ("name: 40 % after
    12 s") every 10 % elsewhere; nothing for a task done within a second. A slow set-up
    before the first tick is announced (``SetupNotice``)."""

    QUIET = 1.0
    """Tasks done within this time [s] show no progress."""

    def __init__(self, description: str) -> None:
        self.description = description
        self.began = time.perf_counter()
        self.progress = None
        self.task = None
        self.shown = -1
        self.notice = SetupNotice(description)

    def __call__(self, done: int, total: int) -> None:
        self.notice.cancel()
        elapsed = time.perf_counter() - self.began
        if not live_display(err):
            tenth = int(10 * done / max(total, 1))
            if elapsed >= self.QUIET and tenth > self.shown:
                self.shown = tenth
                err.print(f"{self.description}: {10 * tenth} % after {elapsed:.0f} s")
            return
        if self.progress is None:
            if elapsed < self.QUIET:
                return
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            self.progress = Progress(
                TextColumn("{task.description}", markup=False),
                BarColumn(),
                TextColumn("{task.percentage:>3.0f}%"),
                TimeRemainingColumn(),
                console=err,
                transient=True,
            )
            self.progress.start()
            self.task = self.progress.add_task(self.description, total=total)
        self.progress.update(self.task, completed=done)

    def close(self) -> None:
        self.notice.cancel()
        if self.progress is not None:
            self.progress.stop()


def _seconds(metadata: dict, key: str) -> str:
    value = metadata.get(key)
    return f"{value:.2f}" if isinstance(value, int | float) else "–"


def summary_table(results: dict, title: str, failures: dict | None = None) -> Table:
    table = Table(title=title, title_justify="left")
    table.add_column("quantity")
    for name in results:
        failed = failures and name in failures
        table.add_column(f"{name} (failed)" if failed else name, justify="right")
    rows = [
        ("max tracking error [mm]", lambda r: f"{1e3 * r.max_tracking_error:.3f}"),
        ("RMS tracking error [mm]", lambda r: f"{1e3 * r.rms_tracking_error:.3f}"),
        (
            "commanded tension [N]",
            lambda r: f"{r.tensions_commanded.min():.0f} … {r.tensions_commanded.max():.0f}",
        ),
        ("end tension [N]", lambda r: f"{r.tensions_end.min():.0f} … {r.tensions_end.max():.0f}"),
        ("infeasible ticks (tensions clamped)", lambda r: str(r.infeasible_ticks)),
        ("slack events", lambda r: str(r.slack_events)),
        (
            "plant steps per tick",
            lambda r: (
                f"{r.metadata['integration']['scheme']} × {r.metadata['integration']['substeps']}"
            ),
        ),
        ("set-up [s] (start state, compiling)", lambda r: _seconds(r.metadata, "setup_time")),
        ("wall time [s] (the ticks)", lambda r: _seconds(r.metadata, "wall_time")),
    ]
    for label, cell in rows:
        table.add_row(label, *(cell(r) for r in results.values()))
    return table


@app.command()
def run(
    scenario: Annotated[
        str | None,
        typer.Argument(help="Built-in scenario name or TOML file (default: paper-case1)."),
    ] = None,
    plant: Annotated[
        str | None,
        typer.Option(
            metavar="PLANT",
            help=f"A plant, a group or a list a,b ({', '.join(choices())}; "
            f"default {DEFAULT_PLANT}).",
        ),
    ] = None,
    set_: SetOption = None,
    unset: UnsetOption = None,
    controller: ControllerOption = None,
    out_dir: Annotated[
        Path | None, typer.Option("--out", metavar="DIR", help="Output directory.")
    ] = None,
    duration: Annotated[
        float | None,
        typer.Option(metavar="SECONDS", help="Simulated time [s] (sets simulation.duration)."),
    ] = None,
    figures: Annotated[bool, typer.Option(help="Write figures.")] = True,
    exaggeration: Annotated[
        float | None,
        typer.Option(
            metavar="FACTOR",
            help="Sag ×FACTOR in the frame row of the cable-shape figure (*-shapes.png) and "
            "in --animate's GIFs (default: a round factor that makes the sag visible).",
        ),
    ] = None,
    from_result: Annotated[
        Path | None,
        typer.Option(
            "--from",
            metavar="RESULT",
            help="Rerun the scenario and plant stored in a result file (a controller of your "
            "own: only the code that made it, from the current folder or named by --controller).",
        ),
    ] = None,
    check: Annotated[
        bool, typer.Option(help="Pre-flight check of the plan first (as cdpr check).")
    ] = True,
    animate: Annotated[
        bool,
        typer.Option(
            help="Also write an animation of each run (PLANT-animation.gif) from the recorded "
            "cable shapes: a planar robot's sag ×--exaggeration, a spatial one in three views."
        ),
    ] = False,
) -> None:
    """Simulate a scenario: write the result (NetCDF, CSV), figures, and print a summary."""
    from .controllers.user import kind_of
    from .plants import expand, pattern_problem
    from .results import Result, ResultFileError
    from .simulate import SimulationError, SimulationInterrupted, simulate
    from .warmup import compile_ahead

    try:
        if from_result is not None:
            if scenario is not None or set_ or unset or duration is not None or plant is not None:
                raise BadInput(
                    "--from reruns a stored run as it was: give no scenario, "
                    "--plant, --set, --unset or --duration with it"
                )
            named = None if controller is None else kind_of(controller)
            run_of = Result.load(from_result).stored_run
            resolved, plant, notes = run_of(str(from_result), named)
            for note in notes:
                labelled(err, "check:", "yellow", note)
        else:
            resolved = resolve(scenario or "paper-case1", set_ or [], duration, unset, controller)
            plant = plant or DEFAULT_PLANT
        controller_ready(resolved)
        try:
            plants = expand(plant)
        except ValueError as exc:
            raise BadInput(f"--{exc}") from None
        for name in plants:
            problem = pattern_problem(name, resolved.pattern.NAME)
            if problem is not None:
                raise BadInput(f"--{problem}")
        if exaggeration is not None and not (np.isfinite(exaggeration) and exaggeration > 0):
            raise BadInput(f"--exaggeration = {exaggeration}: must be a finite number > 0")
        too_big = resolved.memory_problem(len(plants))  # validation counted one plant
        if too_big is not None:
            raise BadInput(str(too_big))
        if check:
            check_fits(resolved, "; or give --no-check")
    except (ScenarioError, BadInput, ResultFileError) as exc:
        raise fail(str(exc)) from None

    target = output_folder(out_dir or default_folder(resolved.name))
    from .plausibility import check_plan, plan

    no_room = plan(resolved, target, len(plants)).disk_problem()
    if no_room is not None:
        raise fail(no_room)
    print_unlikely(resolved)
    if check:  # meanwhile a helper process compiles the run's kernels on the other core
        labelled(err, f"{resolved.name} · pre-flight check:", "cyan", check_plan(resolved))
        with compile_ahead(resolved, plants) as ahead:
            with SetupNotice(f"{resolved.name} · pre-flight check"):
                report = run_check(resolved)
            print_findings(report)
            with SetupNotice(f"{resolved.name} · the run's kernels"):
                ahead.wait()
    results, failures, shown = {}, {}, set()
    for name in plants:
        bar = ProgressBar(f"{resolved.name} · {name}")

        def show_now(message, category, *_, name=name) -> None:  # set-up warnings: before
            shown.add((name, str(message)))  # the run, not after it
            labelled(err, f"{name}:", "yellow", str(message))

        try:
            with warnings.catch_warnings():
                warnings.simplefilter("always", RuntimeWarning)
                warnings.showwarning = show_now
                results[name] = simulate(resolved, name, progress=bar)
        except SimulationError as exc:  # keep going: the other plants and the figures
            results[name] = exc.result
            failures[name] = exc
        except SimulationInterrupted as exc:  # Ctrl-C: keep what was computed, then stop
            bar.close()
            partial = exc.result
            partial.to_netcdf(target / f"{name}.nc")
            partial.to_csv(target / f"{name}.csv")
            reached = partial.t[-1] if len(partial.t) else 0.0
            by = " by SIGTERM" if isinstance(exc.interrupt, Terminated) else ""
            raise stopped(
                exc.interrupt,
                f"{name} stopped{by} after t = {reached:.4f} s; its partial result is saved "
                f"in {target / f'{name}.nc'} (and .csv)",
            ) from None
        finally:
            bar.close()
        results[name].to_netcdf(target / f"{name}.nc")
        results[name].to_csv(target / f"{name}.csv")

    drawn = {name: r for name, r in results.items() if len(r.t) > 1}
    if figures and drawn:
        from .plots import plot_comparison, plot_result

        if len(drawn) > 1:
            plot_comparison(drawn, target, exaggeration=exaggeration)
        else:
            (only,) = drawn.values()
            plot_result(only, target, exaggeration=exaggeration)
    if animate:
        write_animations(drawn, target, exaggeration)
    if drawn:
        title = f"{resolved.name} ({resolved.duration:.3f} s simulated)"
        out.print(summary_table(drawn, title, failures))
    for name, result in results.items():
        for event in result.events:
            if event["kind"] != "failure" and (name, event["message"]) not in shown:
                labelled(err, f"{name}:", "yellow", event["message"])
    parts = (
        ["results"]
        + ["figures"] * bool(figures and drawn)
        + ["animations"] * bool(animate and drawn)
    )
    written = " and ".join([", ".join(parts[:-1]), parts[-1]]) if len(parts) > 1 else parts[0]
    out.print(f"{written} in {target}/", highlight=False, soft_wrap=True)
    if failures:
        for name, exc in failures.items():
            partial = exc.result
            labelled(
                err,
                "error:",
                "bold red",
                f"{exc}\n  (partial result up to t = "
                f"{partial.t[-1] if len(partial.t) else 0:.4f} s saved in "
                f"{target / f'{name}.nc'})",
            )
        raise typer.Exit(EXIT_SIMULATION_FAILED)


def write_animations(results: dict, target: Path, exaggeration: float | None) -> None:
    """Each run's animation as PLANT-animation.gif in ``target``; a run too short to animate
    is said in one line."""
    from .plots.animation import animate

    for name, result in results.items():
        try:
            animate(result, target / f"{name}-animation.gif", exaggeration=exaggeration)
        except ValueError as exc:
            labelled(err, f"{name}:", "yellow", f"no animation: {exc}")


def check_fits(scenario, alternative: str = "") -> None:
    """A BadInput if the pre-flight check of ``scenario`` will not fit in free memory."""
    from .preflight import memory_problem

    problem = memory_problem(scenario)
    if problem is not None:
        raise BadInput(f"{problem}{alternative}")


def run_check(scenario):
    """The pre-flight check of ``scenario`` (``cdpr.preflight``)."""
    from .preflight import check

    return check(scenario)


def print_findings(report) -> None:
    for finding in report.findings:
        if finding.problem:
            labelled(err, "problem:", "bold red", finding.message)
        else:
            labelled(err, "check:", "yellow", finding.message)


@app.command()
def check(
    scenario: ScenarioArgument,
    set_: SetOption = None,
    unset: UnsetOption = None,
    controller: ControllerOption = None,
    duration: Annotated[
        float | None,
        typer.Option(metavar="SECONDS", help="Simulated time [s] (sets simulation.duration)."),
    ] = None,
) -> None:
    """Pre-flight check of a planned run, for the scenario's own controller: singular poses,
    tensions with massless cables, the commands the massive plant needs and those the
    controller gives, the PID's error from the cables' mass, natural frequencies against the
    bandwidth. Exit 0 when the plan is sound, 1 when it is not."""
    try:
        resolved = resolve(scenario, set_ or [], duration, unset, controller)
        controller_ready(resolved)
        check_fits(resolved)
    except (ScenarioError, BadInput) as exc:
        raise fail(str(exc)) from None
    from .plausibility import check_plan

    print_plausibility(resolved)
    labelled(err, f"{resolved.name} · pre-flight check:", "cyan", check_plan(resolved))
    with SetupNotice(f"{resolved.name} · pre-flight check"):
        report = run_check(resolved)
    table = Table(
        title=f"{resolved.name}: pre-flight check of the {resolved.controller.kind} controller",
        title_justify="left",
    )
    for column in ("quantity", "value", "where"):
        table.add_column(column, justify="right" if column == "value" else "left")
    for row in report.table:
        table.add_row(*row)
    out.print(table)
    print_findings(report)
    verdict = "sound" if report.sound else "not sound"
    out.print(f"{resolved.name}: the plan is {verdict}", highlight=False)
    raise typer.Exit(EXIT_OK if report.sound else EXIT_NOT_SOUND)


@app.command()
def reproduce(
    out_dir: Annotated[Path, typer.Option("--out", metavar="DIR", help="Output directory.")] = Path(
        "cdpr-out/reproduce"
    ),
    fast: Annotated[bool, typer.Option(help="Fewer modes, shorter hold, coarse scans.")] = False,
    workers: Annotated[
        int | None, typer.Option(metavar="N", help="Worker processes (default: all cores).")
    ] = None,
) -> None:
    """Reproduce the paper: both case studies, both plants, sensitivity, figures and a report."""
    from .reproduce import Settings, findings, plan
    from .reproduce import reproduce as run_all
    from .reproduce.figures import all_figures
    from .reproduce.report import write_report

    try:
        check_workers(workers, "--workers")
    except FieldProblem as exc:
        raise fail(str(exc)) from None
    settings = Settings.fast() if fast else Settings()
    output_folder(out_dir)
    began = time.perf_counter()
    bar = ProgressBar(f"reproduce ({len(plan(settings))} runs)")
    try:
        rep = run_all(settings, workers, progress=bar)
    finally:
        bar.close()
    files = all_figures(rep, out_dir)
    files += write_report(rep, out_dir, files)
    table = Table(title=f"reproduction ({settings.label} settings)", title_justify="left")
    for column in ("the paper", "verdict"):
        table.add_column(column)
    for f in findings(rep):
        table.add_row(f.paper, f.verdict)
    out.print(table)
    out.print(
        f"report: {out_dir / 'report.html'} ({time.perf_counter() - began:.0f} s)",
        highlight=False,
        soft_wrap=True,
    )


@app.command()
def sweep(
    scenario: ScenarioArgument,
    vary: Annotated[
        list[str],
        typer.Option(
            "--vary",
            "-v",
            metavar="KEY=SPEC",
            help="KEY=SPEC: a list 2,3,5 (or pid,python:MODULE:FACTORY) or start:stop:count "
            "or log:start:stop:count (repeatable; the grid is every combination).",
        ),
    ],
    plant: Annotated[
        str,
        typer.Option(
            metavar="PLANT", help=f"A plant, a group or a list a,b ({', '.join(choices())})."
        ),
    ] = DEFAULT_COMPARISON,
    set_: SetOption = None,
    unset: UnsetOption = None,
    controller: ControllerOption = None,
    out_dir: Annotated[
        Path | None,
        typer.Option("--out", metavar="DIR", help="Sweep directory (resumed if it exists)."),
    ] = None,
    scheduler: SchedulerOption = None,
    connect_timeout: ConnectTimeoutOption = CONNECT_SECONDS,
    workers: Annotated[
        int | None,
        typer.Option(metavar="N", help="Threads that run the points (default: cores)."),
    ] = None,
    dashboard: Annotated[
        bool,
        typer.Option(help=f"Run on an in-process Dask cluster with its dashboard on {DASHBOARD}."),
    ] = False,
    keep_series: Annotated[
        bool, typer.Option(help="Also store every point's full time series (series/*.nc).")
    ] = False,
    dry_run: Annotated[
        bool,
        typer.Option(help="Print the grid size, the estimated wall time and storage; run nothing."),
    ] = False,
    metric: Annotated[
        str,
        typer.Option(metavar="METRIC", help=f"Metric of the figure: {', '.join(METRIC_NAMES)}."),
    ] = "max_tracking_error",
) -> None:
    """Sweep a scenario over a grid of values (this machine's cores, or a Dask cluster);
    resume an interrupted sweep."""
    from .sweep import SweepError, make_spec, parse_vary, run_spec, threaded_cluster

    try:
        base = resolve(scenario, set_ or [], None, unset, controller)
        axes = [parse_vary(v) for v in vary]
        spec = make_spec(base, axes, plant)
        sweep_controllers_ready(spec)
        if metric not in METRIC_NAMES:
            raise BadInput(f"--metric = {metric!r}: choose one of {', '.join(METRIC_NAMES)}")
        if scheduler is not None:
            scheduler_address(scheduler)
            checked_timeout(connect_timeout)
        check_workers(workers, "--workers")
    except (ScenarioError, SweepError, BadInput, FieldProblem) as exc:
        raise fail(str(exc)) from None
    target = out_dir or default_folder("sweeps", f"{base.name}-{spec.fingerprint}")
    if dry_run:
        from .sweep.estimate import estimate

        threads = resolved_workers(workers)
        for line in estimate(spec, threads, keep_series).lines():
            out.print(line, highlight=False)
        out.print(f"would write: {target}", highlight=False, soft_wrap=True)
        return
    total = len(spec.points())
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    bar = Progress(
        TextColumn("sweep"),
        BarColumn(),
        TextColumn("{task.description}", markup=False),
        TimeElapsedColumn(),
        console=err,
        transient=True,
        disable=not live_display(err),
    )
    task = bar.add_task("", total=total)

    def progress(done: int, failed: int, total: int) -> None:
        bar.update(
            task,
            completed=done,
            description=f"{done - failed} done, {failed} failed, {total - done} left",
        )

    began = time.perf_counter()
    try:
        with bar, ExitStack() as stack:
            client = None  # run_spec runs on this process's threads
            if scheduler:
                client = stack.enter_context(connect(scheduler, connect_timeout))
            elif dashboard:
                from distributed import Client

                cluster = stack.enter_context(threaded_cluster(workers))
                client = stack.enter_context(Client(cluster))
                err.print(f"dashboard: {client.dashboard_link}")
            result = run_spec(spec, client, target, progress, workers, keep_series)
    except SweepError as exc:
        raise fail(str(exc)) from None
    except KeyboardInterrupt as exc:  # Ctrl-C, or a SIGTERM (Terminated)
        by = "stopped by SIGTERM; " if isinstance(exc, Terminated) else ""
        raise stopped(
            exc,
            f"{by}the finished points are recorded in {target}; rerun the same command to resume",
        ) from None
    files = result.plot(target, metric)
    failed = [r for r in result.rows if r["status"] != "ok"]
    out.print(
        f"{len(result.rows)} points ({result.computed} computed now, {len(failed)} failed)"
        f" in {time.perf_counter() - began:.1f} s; summary: {target / 'summary.zarr'} "
        f"(and summary.csv)",
        highlight=False,
        soft_wrap=True,
    )
    if files:
        out.print(f"figure: {files[0]}", highlight=False, soft_wrap=True)
    for row in failed[:5]:
        err.print(
            f"point {row['index']} ({row['plant']}) failed: {row['error']}",
            highlight=False,
            soft_wrap=True,
        )


def sweep_controllers_ready(spec) -> None:
    """The users' controllers a sweep's grid names (its scenario's, or the values of a
    ``--vary controller.kind``) imported before any point runs: a missing module is a
    one-line FieldProblem of ``controller.kind`` here (a factory that fails fails its
    points)."""
    from .controllers import user

    for kind in sorted(spec.controller_kinds(), key=str):
        if user.is_user_kind(kind):
            user.load(kind)


def parse_orientation(text: str) -> list[float]:
    """--orientation: one angle or a range start:stop:count [rad]."""
    where = f"--orientation = {text!r}"
    parts = text.split(":")
    try:
        if len(parts) == 1:
            values = [float(parts[0])]
        elif len(parts) == 3:
            count = int(parts[2])
            if not 1 <= count <= 181:
                raise BadInput(f"{where}: count must be between 1 and 181, got {count}")
            values = list(np.linspace(float(parts[0]), float(parts[1]), count))
        else:
            raise ValueError
    except ValueError:
        raise BadInput(f"{where}: give an angle [rad] or a range start:stop:count") from None
    if not all(np.isfinite(values)) or max(abs(v) for v in values) >= np.pi / 2:
        raise BadInput(f"{where}: angles must be finite and within (-π/2, π/2) rad")
    return values


def parse_region(text: str) -> tuple[tuple[float, float], tuple[float, float]]:
    """--region y0:y1,z0:z1 [m]."""
    try:
        (y0, y1), (z0, z1) = ([float(v) for v in part.split(":")] for part in text.split(","))
    except ValueError:
        raise BadInput(f"--region = {text!r}: give y0:y1,z0:z1 in metres") from None
    if not all(np.isfinite([y0, y1, z0, z1])) or not (y0 < y1 and z0 < z1):
        raise BadInput(f"--region = {text!r}: needs finite y0 < y1 and z0 < z1 [m]")
    return (y0, y1), (z0, z1)


@app.command()
def workspace(
    scenario: ScenarioArgument,
    step: Annotated[
        float | None,
        typer.Option(
            metavar="METRES",
            help="Grid step [m], a number > 0 (default: about 150 poses across the frame).",
        ),
    ] = None,
    orientation: Annotated[
        str,
        typer.Option(
            metavar="RAD",
            help="EE orientation [rad], or a range start:stop:count; a spatial robot's: roll, "
            "pitch, yaw [deg] as R,P,Y, several separated by ';'.",
        ),
    ] = "0",
    region: Annotated[
        str | None,
        typer.Option(
            metavar="Y0:Y1,Z0:Z1", help="Area to map, y0:y1,z0:z1 [m] (default: the frame)."
        ),
    ] = None,
    levels: Annotated[
        str | None,
        typer.Option(
            metavar="Z,Z,…",
            help="A spatial robot's map: the heights of its slices [m] (default: 5 inside the "
            "frame).",
        ),
    ] = None,
    frequencies: Annotated[
        bool, typer.Option(help="Natural frequencies of the massive plant at every pose.")
    ] = True,
    set_: SetOption = None,
    unset: UnsetOption = None,
    out_dir: Annotated[
        Path | None, typer.Option("--out", metavar="DIR", help="Output directory.")
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(metavar="N", help="Processes of the local cluster (default: cores)."),
    ] = None,
    scheduler: SchedulerOption = None,
    connect_timeout: ConnectTimeoutOption = CONNECT_SECONDS,
) -> None:
    """Map where the robot holds its EE (massless and sagging cables), the tension margin and
    the lowest natural frequencies; write workspace.nc and figures."""
    from concurrent.futures.process import BrokenProcessPool

    from .workspace import workspace as planar_map
    from .workspace.grid import plan_grid
    from .workspace.spatial import spatial_grid, spatial_workspace

    try:
        resolved = resolve(scenario, set_ or [], None, unset)
        spatial = resolved.robot.dimension == 3
        if spatial:
            if region is not None:
                raise BadInput("--region: a spatial map covers the frame; choose its --levels")
            angles, heights = parse_rpy(orientation), parse_levels(levels)
        else:
            if levels is not None:
                raise BadInput(
                    "--levels: the heights of a spatial robot's map; a planar one has none"
                )
            angles = parse_orientation(orientation)
            area = parse_region(region) if region is not None else None
        check_workers(workers, "--workers")
        if scheduler is not None:
            checked_timeout(connect_timeout)
        try:  # the grid's size, estimated and bounded before anything is allocated
            if spatial:
                spatial_grid(resolved.make_robot(), step, heights, angles)
            else:
                plan_grid(resolved.make_robot(), step, angles, area)
        except FieldProblem as exc:
            given = {"step": step, "region": region, "levels": levels}.get(exc.field)
            option = f"--{exc.field}" + (f" = {given!r}" if given is not None else "")
            raise BadInput(f"{option}: {exc.allowed}") from None
    except (ScenarioError, BadInput, FieldProblem) as exc:
        raise fail(str(exc)) from None
    target = output_folder(out_dir or default_folder(resolved.name, "workspace"))
    if spatial:
        labelled(err, "note:", "yellow", "no natural frequencies in a spatial map so far "
                 "(cdpr check gives them along the path)")  # fmt: skip
    bar = ProgressBar(f"{resolved.name} · workspace")
    try:
        with ExitStack() as stack:
            client = None
            if scheduler:
                client = stack.enter_context(connect(scheduler, connect_timeout))
            if spatial:
                result = spatial_workspace(
                    resolved, step, heights, angles, workers, client, progress=bar
                )
            else:
                result = planar_map(
                    resolved, step, angles, area, frequencies,
                    client=client, workers=workers, progress=bar,
                )  # fmt: skip
    except ValueError as exc:  # also a worker's ScenarioError, which survives pickling
        raise fail(str(exc)) from None
    except BrokenProcessPool:
        raise fail(
            "a worker process of the map ended abruptly (killed, or out of memory?); "
            "try fewer --workers or a coarser --step",
            EXIT_SIMULATION_FAILED,
        ) from None
    finally:
        bar.close()
    result.to_netcdf(target / "workspace.nc")
    if spatial:
        trajectory = resolved.make_trajectory()
        path = trajectory(np.linspace(0.0, trajectory.motion_duration, 400))[0][:, :3]
        files = result.plot(target, path=path)
        out.print(spatial_table(result, resolved.name))
    else:
        files = result.plot(target)
        out.print(workspace_table(result, resolved.name))
    out.print(f"map and figures in {target}/ ({len(files)} files)", highlight=False, soft_wrap=True)


def parse_levels(text: str | None) -> list[float] | None:
    """--levels Z,Z,… [m]."""
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise BadInput(f"--levels = {text!r}: give heights in metres, e.g. 1,2,3") from None
    return values


def parse_rpy(text: str) -> list[list[float]]:
    """--orientation of a spatial map: R,P,Y [deg], several separated by ';'."""
    try:
        rows = [[float(v) for v in part.split(",")] for part in text.split(";")]
        if text.strip() == "0":
            rows = [[0.0, 0.0, 0.0]]
        if any(len(row) != 3 for row in rows):
            raise ValueError
    except ValueError:
        raise BadInput(
            f"--orientation = {text!r}: a spatial map's is roll, pitch, yaw [deg] as R,P,Y "
            "(several separated by ';')"
        ) from None
    return rows


def spatial_table(result, name: str) -> Table:
    """The summary of a spatial map (``workspace.spatial.SpatialMap.summary``)."""
    summary = result.summary()
    table = Table(
        title=f"{name}: spatial workspace, {summary['poses']} poses, sagging cables "
        "(massless in brackets)",
        title_justify="left",
    )
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_column("where (x, y, z)")
    for z, area, massless in zip(
        summary["levels"], summary["area"], summary["area_massless"], strict=True
    ):
        table.add_row(f"usable area at z = {z:g} m [m²]", f"{area:.3g} ({massless:.3g})", "")
    for key, label in (
        ("margin_massive", "smallest tension margin where feasible [N]"),
        ("margin_massless", "the same, massless cables [N]"),
        ("cable_distance", "closest two cables [m]"),
    ):
        at = summary[f"{key}_at"]
        table.add_row(label, f"{summary[key]:.3g}", "({:g}, {:g}, {:g})".format(*at) if at else "")
    singular, interfering = summary["singular_poses"], summary["interfering_poses"]
    table.add_row("poses singular / interfering", f"{singular} / {interfering}", "")
    table.add_row("wall time [s]", f"{summary['wall_time']:.3g}", "")
    return table


def workspace_table(result, name: str) -> Table:
    summary = result.summary()
    table = Table(title=f"{name}: workspace, {summary['poses']} poses", title_justify="left")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_column("where (y, z, θ)")
    rows = [
        ("area feasible, massless cables [m²]", summary["area_massless"], None),
        ("area feasible, sagging cables [m²]", summary["area_massive"], None),
    ]
    for key, label in (
        ("lowest_frequency", "lowest natural frequency [Hz]"),
        ("ee_frequency", "lowest EE frequency, quasi-static cables [Hz]"),
        ("cable_frequency", "lowest cable frequency, EE held [Hz]"),
    ):
        if summary[f"{key}_at"] is not None:
            rows.append((label, summary[key], summary[f"{key}_at"]))
    rows.append(("wall time [s]", summary["wall_time"], None))
    for label, value, at in rows:
        where = "({:g}, {:g}, {:g})".format(*at) if at else ""
        table.add_row(label, f"{value:.3g}", where)
    return table


@app.command()
def scenarios() -> None:
    """List the built-in scenarios."""
    table = Table(title="built-in scenarios", title_justify="left")
    table.add_column("name")
    table.add_column("description")
    for name in builtin_names():
        table.add_row(name, load(name).description)
    out.print(table)


@app.command()
def validate(
    file: Annotated[
        str, typer.Argument(metavar="SCENARIO", help="Scenario file (or built-in name).")
    ],
    set_: SetOption = None,
    unset: UnsetOption = None,
) -> None:
    """Check a scenario file (with --set and --unset applied); print 'ok' or every problem
    found, one line each (exit status 2), and whether a waypoint path leaves its waypoints'
    hull. Imports no controller of your own."""
    try:
        scenario = resolve(file, set_ or [], None, unset)
    except ScenarioError as exc:
        raise fail(str(exc)) from None
    from .waypoints import hull_warning

    advice = hull_warning(scenario.make_trajectory().path)
    if advice:
        labelled(err, "check:", "yellow", advice)
    out.print(
        f"ok: {scenario.name} ({scenario.robot and len(scenario.robot.anchors)} cables, "
        f"{scenario.duration:.3f} s)",
        highlight=False,
    )
    print_plausibility(scenario)


@app.command("import")
def import_caspr(
    model: Annotated[
        list[Path],
        typer.Argument(
            metavar="CASPR_MODEL...",
            help="A CASPR model folder, or its bodies and cables XML files.",
        ),
    ],
    out_file: Annotated[
        Path | None,
        typer.Option("--out", metavar="FILE", help="Scenario file to write (default NAME.toml)."),
    ] = None,
    cable_set: Annotated[
        str | None, typer.Option(metavar="ID", help="The cable set (default: the file's).")
    ] = None,
    force: Annotated[bool, typer.Option(help="Overwrite an existing scenario file.")] = False,
) -> None:
    """Read a CASPR robot model (one rigid link, ideal cables) into a cdpr scenario file; say
    what it could not map, one line, exit status 2."""
    from .atomic import atomic_write
    from .caspr import CasprError, import_model
    from .scenario.files import shown_toml

    try:
        scenario, notes = import_model(model, cable_set)
    except (CasprError, ScenarioError) as exc:
        raise fail(str(exc)) from None
    target = out_file or Path(f"{scenario.name}.toml")
    if target.exists() and not force:
        raise fail(f"{target}: exists; give --force to overwrite it, or --out another file")
    if not target.parent.is_dir():
        raise fail(f"--out {target}: no folder {target.parent} to write it in")
    text = shown_toml(scenario)
    atomic_write(target, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    for note in notes:
        labelled(err, "note:", "yellow", note)
    labelled(err, "note:", "yellow", "CASPR's cables are ideal: cables.EA and cables.rhoA "
             "are placeholders; set your cables' own for the massive plant")  # fmt: skip
    out.print(
        f"wrote {target}: {scenario.name}, {len(scenario.robot.anchors)} cables "
        f"(cdpr run {target})",
        highlight=False,
        soft_wrap=True,
    )


def print_plausibility(scenario) -> None:
    """Print what the run of ``scenario`` will take (into its default folder) and its
    implausible scales (``cdpr.plausibility``); exit 2 if its files will not fit there."""
    from .plausibility import plan

    planned = plan(scenario, default_folder(scenario.name))
    for label, text in planned.lines():
        labelled(out, label, "cyan", text)
    print_unlikely(scenario)
    problem = planned.disk_problem()
    if problem is not None:
        raise fail(problem)


def print_unlikely(scenario) -> None:
    """A warning for each implausible scale of ``scenario`` (``plausibility.unlikely``)."""
    from .plausibility import unlikely

    for flag in unlikely(scenario):
        labelled(err, "warning:", "yellow", f"{flag.key}: {flag.message}")


@app.command()
def show(scenario: ScenarioArgument, set_: SetOption = None, unset: UnsetOption = None) -> None:
    """Print the resolved scenario (defaults filled in, overrides applied) as TOML, each
    key's unit as a comment: a template to copy (every key: docs/scenario.md)."""
    try:
        resolved = resolve(scenario, set_ or [], None, unset)
    except ScenarioError as exc:
        raise fail(str(exc)) from None
    from .scenario.files import shown_toml

    sys.stdout.write(shown(shown_toml(resolved)))  # still TOML: its escapes are TOML's


def main() -> None:
    try:
        app()
    except KeyboardInterrupt as exc:
        terminated = isinstance(exc, Terminated)
        err.print("terminated" if terminated else "interrupted")
        sys.exit(EXIT_TERMINATED if terminated else EXIT_INTERRUPTED)
