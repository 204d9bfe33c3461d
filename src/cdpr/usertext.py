"""Text from the user where it leaves cdpr for another program: a terminal, a spreadsheet, a
figure. Names, keys, values, descriptions and file names are text that cdpr passes on; none
of it may act on what reads it.

- Terminal: ``shown`` writes control characters (C0, DEL, C1: ESC, CSI, OSC, ...), format
  characters (the bidi overrides and isolates U+202A–U+202E, U+2066–U+2069, the marks
  U+200E/U+200F, zero-width characters), line and paragraph separators and lone surrogates
  as escapes (``\\x1b``, ``\\u202e``); newlines, tabs and every printable character (é, α,
  漢) are left as they are. The CLI's consoles pass everything they print through it
  (``cdpr.cli.Terminal``).
- Spreadsheets: ``spreadsheet_cell`` is a value as a CSV cell; text that a spreadsheet would
  run as a formula (starting with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return) gets
  a leading ``'`` (OWASP's advice), numbers stay numbers.
- Figures: ``LITERAL_TEXT`` are the matplotlib settings under which text is drawn as written
  (no mathtext for ``$``, no LaTeX); cdpr's figure style holds them (``cdpr.plots.style``).
"""

from __future__ import annotations

import re
import unicodedata
from typing import Any

ESCAPED_CATEGORIES = frozenset({"Cc", "Cf", "Cs", "Zl", "Zp"})
"""Unicode categories shown escaped: control, format (bidi, zero-width), surrogate, line and
paragraph separator."""
KEPT = frozenset("\n\t")
"""Control characters a terminal shows as layout, left as they are."""


def escaped(char: str) -> bool:
    """Whether ``shown`` writes ``char`` (one character) as an escape."""
    return char not in KEPT and unicodedata.category(char) in ESCAPED_CATEGORIES


def _escape(char: str) -> str:
    code = ord(char)
    if code < 0x80:
        return f"\\x{code:02x}"
    return f"\\u{code:04x}" if code <= 0xFFFF else f"\\U{code:08x}"


def shown(text: str) -> str:
    """``text`` as it may reach a terminal: control, format (bidi) and separator characters
    as escapes (``\\x1b``, ``\\u202e``, the C1 controls as ``\\u0085``: escapes that TOML
    reads too), everything else unchanged. Idempotent: what it returns has nothing left to
    escape."""
    if text.isprintable():  # the common case, at C speed
        return text
    return "".join(_escape(c) if escaped(c) else c for c in text)


_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?", re.ASCII)
FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
"""First characters that make a spreadsheet read a cell as a formula (OWASP, CSV injection)."""


def spreadsheet_cell(value: Any) -> str:
    """``value`` as the text of a CSV cell: a float in full precision (``repr``), other
    numbers as ``str``, text as it is unless a spreadsheet would run it as a formula (it
    starts with one of ``FORMULA_STARTS``), then with a ``'`` before it, which the
    spreadsheet shows as text. Text that is a plain number (``-1.5``) is left as it is: a
    spreadsheet reads it as that number, never as a formula."""
    if isinstance(value, float):
        return repr(value)
    text = str(value)
    if text.startswith(FORMULA_STARTS) and not _NUMBER.fullmatch(text):
        return "'" + text
    return text


LITERAL_TEXT = {"text.parse_math": False, "text.usetex": False}
"""matplotlib settings under which every text is drawn as written: a ``$`` is a dollar sign,
never the start of mathtext (whose parser fails on text such as ``$\\frac$``), and no text
goes to LaTeX. cdpr's own labels use Unicode (ωn, θ, ²), not mathtext."""
