"""The validation tables of docs/model.md and docs/workspace.md are what their scripts
(docs/validation.py, docs/workspace_validation.py) print today: each table is computed afresh
and must stand in the document character for character, so every figure holds to its last
printed digit (round-off-level residuals are printed as the bound they stay under), and no
row is in the document that the script does not print. Left to
other tests: the closed-loop convergence tables (tests/test_massive_dynamics.py) and the
pre-flight estimates (tests/test_preflight.py), and the rows of the massless feasibility and
free-vibration tables (tests/test_workspace.py computes each row and requires it in
docs/workspace.md)."""

import sys
from pathlib import Path

import pytest

DOCS = Path(__file__).parents[1] / "docs"
sys.path.insert(0, str(DOCS))

import validation  # noqa: E402  (docs/validation.py)
import workspace_validation  # noqa: E402  (docs/workspace_validation.py)

TABLES = [
    ("model.md", validation.statics),
    ("model.md", validation.equilibria),
    ("model.md", validation.frequencies),
    ("model.md", validation.energy),
    ("model.md", validation.limits_and_steps),
    ("model.md", validation.integrators),
    ("model.md", validation.energy_by_scheme),
    ("model.md", validation.waypoints),
    ("workspace.md", workspace_validation.sagging),
    ("workspace.md", workspace_validation.irvine),
    ("workspace.md", workspace_validation.massless_limit),
]


def tables_of(text: str) -> list[str]:
    """Every Markdown table of a document, whole: each maximal run of lines starting "|"."""
    tables, lines = [], []
    for line in [*text.splitlines(), ""]:
        if line.startswith("|"):
            lines.append(line)
        elif lines:
            tables.append("\n".join(lines))
            lines = []
    return tables


@pytest.mark.parametrize(("document", "make"), TABLES, ids=[f.__name__ for _, f in TABLES])
def test_the_documents_table_is_what_its_script_prints(document, make):
    printed = make()
    assert printed in tables_of((DOCS / document).read_text()), (
        f"docs/{document} does not hold this table as its script prints it now "
        f"(rerun `python docs/{Path(make.__code__.co_filename).name}`):\n{printed}"
    )
