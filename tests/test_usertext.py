"""Text from the user where it leaves cdpr (issue 23, finding 7): escape sequences and bidi
overrides never reach a terminal raw, text cells of a CSV never run as spreadsheet formulas,
and a ``$`` in a figure's text is a dollar sign (``cdpr.usertext``)."""

import csv
import importlib
import json
import tomllib
import unicodedata

import pytest
from helpers import invoke

import cdpr
from cdpr.sweep.summary import METRICS
from cdpr.usertext import escaped, shown, spreadsheet_cell

CLEAR = "\x1b[2J"
TITLE = "\x1b]0;owned\x07"
LINK = "\x1b]8;;https://example.invalid\x1b\\click\x1b]8;;\x1b\\"
RLO = "\u202e"


def raw_controls(text: str) -> set[str]:
    """The characters of ``text`` that ``shown`` would have escaped."""
    return {c for c in text if escaped(c)}


def test_shown_escapes_controls_and_bidi_and_keeps_ordinary_text():
    assert shown(CLEAR) == "\\x1b[2J"
    assert shown(TITLE) == "\\x1b]0;owned\\x07"
    assert shown("\x9b31m \x85 \x7f \x00 \r \x08") == "\\u009b31m \\u0085 \\x7f \\x00 \\x0d \\x08"
    assert shown(f"a{RLO}b\u2066c\u2069\u200e\u200f\u061c\ufeff\u2028") == (
        "a\\u202eb\\u2066c\\u2069\\u200e\\u200f\\u061c\\ufeff\\u2028"
    )
    assert shown("\U000e0001 tag") == "\\U000e0001 tag"
    assert shown("\udcff") == "\\udcff"  # a lone surrogate (undecodable argv) cannot be printed
    ordinary = "Rubio Gómez: α, θ, ωn, 漢字, ½, ² — \u00a0NBSP\n\ttab, 🤖"
    assert shown(ordinary) == ordinary
    assert shown(shown(LINK)) == shown(LINK)  # idempotent


def test_shown_leaves_nothing_a_terminal_acts_on_in_the_whole_plane():
    for code in range(0x10000):
        char = chr(code)
        category = unicodedata.category(char)
        out = shown(char)
        if category in ("Cc", "Cf", "Cs", "Zl", "Zp") and char not in "\n\t":
            assert out.startswith("\\") and out.isascii() and out.isprintable(), hex(code)
        else:
            assert out == char, hex(code)


def test_shown_toml_escapes_are_read_back_by_toml():
    text = 'description = "' + shown(f"a{RLO}b\x85c\u2028") + '"\n'
    assert tomllib.loads(text)["description"] == f"a{RLO}b\x85c\u2028"


@pytest.fixture
def hostile_key_file(tmp_path):
    path = tmp_path / "s.toml"
    key = json.dumps(f"mass{CLEAR}{TITLE}")  # a quoted TOML key with the escapes in it
    text = cdpr.load("paper-case2").to_toml().replace("[robot]\n", f"[robot]\n{key} = 1\n")
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize(
    "args, escaped_form",
    [
        (["show", "paper-case2", "--set", f"{CLEAR}=1"], "\\x1b[2J = 1"),
        (["show", "paper-case2", "--set", f"robot.{TITLE}=1"], "robot.\\x1b]0;owned\\x07"),
        (["show", "paper-case2", "--set", f"robot.mass{RLO}=1"], "robot.mass\\u202e"),
        (["sweep", "paper-case2", "--vary", f"{LINK}=1,2", "--dry-run"], "\\x1b]8;;https"),
        (["sweep", "paper-case2", "--vary", f"robot.{RLO}=1,2", "--dry-run"], "robot.\\u202e"),
        (["workspace", "paper-case2", "--region", f"{CLEAR}0:1,0:1"], "--region = '\\x1b[2J0"),
        (["workspace", "paper-case2", "--region", f"0:1,{RLO}0:1"], "\\u202e0:1"),
        (["workspace", "paper-case2", "--orientation", TITLE], "\\x1b]0;owned\\x07"),
        (["run", "paper-case2", "--plant", f"massless{CLEAR}"], "massless\\x1b[2J"),
        (["sweep", "paper-case2", "--vary", "robot.scale=1", "--metric", RLO], "\\u202e"),
        (["show", "paper-case2", f"extra{RLO}"], "extra\\u202e"),  # click's own usage error
        (["run", f"--{RLO}"], "--\\u202e"),
    ],
)
def test_escape_sequences_in_keys_and_values_are_shown_escaped(args, escaped_form):
    done = invoke(*args)
    assert done.exit_code == 2
    assert raw_controls(done.output) == set(), done.output
    assert escaped_form in done.output


def test_escape_sequences_in_a_scenario_files_key_are_shown_escaped(hostile_key_file):
    for command in ("validate", "show", "check"):
        done = invoke(command, hostile_key_file)
        assert done.exit_code == 2
        assert raw_controls(done.output) == set(), done.output
        assert "robot.mass\\x1b[2J\\x1b]0;owned\\x07" in done.output


def test_show_prints_a_bidi_override_in_a_description_escaped_and_still_toml(tmp_path):
    description = f"safe {RLO}txt.exe and \u2066isolate\u2069"
    scenario = cdpr.load("paper-case2").override({"description": description})
    path = tmp_path / "s.toml"
    path.write_text(scenario.to_toml())
    done = invoke("show", str(path))
    assert done.exit_code == 0
    assert raw_controls(done.output) == set()
    assert 'description = "safe \\u202etxt.exe and \\u2066isolate\\u2069"' in done.stdout
    assert tomllib.loads(done.stdout)["description"] == description  # cdpr show > s.toml works


def test_a_messages_style_survives_its_escapes():
    import io

    from cdpr.cli import Terminal, labelled

    console = Terminal(file=io.StringIO(), force_terminal=True, markup=False, width=200)
    labelled(console, "error:", "bold red", f"key {CLEAR} é")
    console.print(f"table {RLO}")
    written = console.file.getvalue()
    assert written.startswith("\x1b[1;31merror:\x1b[0m key \\x1b[2J é")  # rich's colour stays
    assert "table \\u202e" in written and RLO not in written and "\x1b[2J" not in written


FORMULAS = ["=1+1", "@SUM(A1)", "-2+3", "+x", "\tx", "\rx", '=HYPERLINK("http://x")']


def test_spreadsheet_cells_neutralise_formulas_and_keep_numbers():
    for text in FORMULAS:
        assert spreadsheet_cell(text) == "'" + text
    for value, cell in [(-1.5, "-1.5"), (-2, "-2"), (1e-300, "1e-300"), (float("nan"), "nan")]:
        assert spreadsheet_cell(value) == cell
    for text in ["-1.5", "+2", "-3e-5", "massless", "x=1", "'quoted", "", "[1, -2]", "é"]:
        assert spreadsheet_cell(text) == text  # a plain number or text that is no formula
    assert spreadsheet_cell("-٣") == "'-٣"  # only ASCII digits make a number


def test_a_sweeps_csv_holds_varied_text_as_text_and_numbers_as_numbers(tmp_path, monkeypatch):
    """Finding 7: varied text values were written as they are, and a spreadsheet ran them;
    a ``$`` in them reached mathtext after the rows were written, with no figure."""
    monkeypatch.chdir(tmp_path)
    texts = [*FORMULAS[:5], "$x^2$ and $", "$\\frac$", "-1.5"]
    spec = ",".join(json.dumps(t) for t in texts)  # TOML strings, so that "-1.5" is text
    done = invoke(
        "sweep",
        "paper-case2",
        "--vary",
        f"description={spec}",
        "--vary",
        "trajectory.start_angle=-1.5",
        "--plant",
        "massless",
        "--set",
        "simulation.duration=0.02",
        "--workers",
        "1",
        "--out",
        "sw",
    )
    assert done.exit_code == 0, done.output
    assert "Traceback" not in done.output
    assert (tmp_path / "sw" / "sweep-max_tracking_error.png").is_file()
    with open(tmp_path / "sw" / "summary.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    cells = [row["description"] for row in rows]
    assert cells == ["'" + t for t in FORMULAS[:5]] + ["$x^2$ and $", "$\\frac$", "-1.5"]
    for row in rows:
        assert row["trajectory.start_angle"] == "-1.5"  # a number stays a number
        assert [float(row[m]) for m in METRICS] and int(row["index"]) >= 0


def _drawn_literally(fig, expected: list[str]) -> None:
    """Every text of ``fig`` is drawn without mathtext, and ``expected`` are among them."""
    from matplotlib.text import Text

    texts = fig.findobj(Text)
    assert all(not t.get_parse_math() and not t.get_usetex() for t in texts)
    drawn = "\n".join(t.get_text() for t in texts)
    for text in expected:
        assert text in drawn, (text, drawn)


@pytest.fixture
def mathtext_forbidden(monkeypatch):
    """Saved figures, and mathtext's parser made to fail loudly if anything reaches it."""
    import matplotlib.mathtext

    from cdpr.plots import style

    def parse(*args, **kwargs):
        raise AssertionError(f"mathtext parsed {args[1:2]}")

    monkeypatch.setattr(matplotlib.mathtext.MathTextParser, "parse", parse)
    figures = []
    save = style.save

    def keep(fig, path, formats):
        figures.append(fig)
        return save(fig, path, formats)

    monkeypatch.setattr(style, "save", keep)
    for module in ("cdpr.plots.sweep", "cdpr.plots.results"):
        monkeypatch.setattr(importlib.import_module(module), "save", keep, raising=False)
    return figures


TEXTS = ["$x^2$ and $", "$\\frac$", "a $b$ c"]


def test_dollars_in_varied_text_are_drawn_as_dollars(tmp_path, mathtext_forbidden):
    from cdpr.plots.sweep import plot_sweep

    base = cdpr.load("paper-case2").override({"simulation.duration": 0.02})
    one = cdpr.sweep(base, {"description": TEXTS}, plant="massless", workers=1)
    two = cdpr.sweep(
        base,
        {"description": TEXTS, "controller.natural_frequency": [5.0, 10.0]},
        plant="massless",
        workers=1,
    )
    for result in (one, two):
        (png,) = plot_sweep(result, tmp_path, formats=("png",))
        assert png.stat().st_size > 0
        _drawn_literally(mathtext_forbidden[-1], TEXTS)


def test_dollars_in_a_comparisons_labels_are_drawn_as_dollars(tmp_path, mathtext_forbidden):
    from cdpr.plots import plot_comparison

    scenario = cdpr.load("paper-case2").override({"simulation.duration": 0.02})
    result = cdpr.simulate(scenario, "massless")
    files = plot_comparison({"$\\frac$": result, "a $b$": result}, tmp_path)
    assert files and all(p.stat().st_size > 0 for p in files)
    _drawn_literally(mathtext_forbidden[0], ["$\\frac$", "a $b$"])
