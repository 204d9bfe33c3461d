"""The key reference (docs/scenario.md): generated from the schema, complete, and current."""

import json
import subprocess
import sys
from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, Field, create_model

from cdpr.scenario import Scenario
from cdpr.scenario.reference import Key, keys, markdown
from cdpr.sections import Section, key

ROOT = Path(__file__).parents[1]
REFERENCE = ROOT / "docs" / "scenario.md"


def schema_fields(model: type[BaseModel], prefix: str = ""):
    """(dotted name, section class, field name) of every key, walked here on pydantic's own
    model_fields (not the generator's walk)."""
    for name, field in model.model_fields.items():
        inner = field.annotation
        if isinstance(inner, type) and issubclass(inner, BaseModel):
            yield from schema_fields(inner, f"{prefix}{name}.")
        else:
            yield f"{prefix}{name}", model, name


def test_the_reference_file_is_what_the_tool_prints_from_the_schema():
    """Regenerated and compared: edit a field's description, unit or bounds and this fails
    until ``python tools/scenario_reference.py > docs/scenario.md`` is run."""
    done = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "scenario_reference.py")],
        capture_output=True,
        text=True,
        check=True,
    )
    assert done.stdout == markdown()
    assert REFERENCE.read_text(encoding="utf-8") == done.stdout


def test_every_key_of_the_schema_has_a_row_a_description_and_a_unit():
    """Every field of every section (the plants' options included) is a row of the file; it
    has a description, and a unit whenever it holds a number ("" only for text, choices and
    flags)."""
    text = REFERENCE.read_text(encoding="utf-8")
    found = list(schema_fields(Scenario))
    tables = {dotted.rpartition(".")[0] for dotted, _, _ in found}
    assert tables == {"", "robot", "cables", "trajectory", "controller", "controller.model"} | {
        "simulation",
        "massive",
    }
    for dotted, section, name in found:
        field = section.model_fields[name]
        assert f"| `{dotted}` |" in text, dotted
        assert field.description, f"{dotted}: no description (sections.key)"
        assert "unit" in (field.json_schema_extra or {}), f"{dotted}: no unit (sections.key)"
        numeric = '"number"' in json.dumps(section.model_json_schema()["properties"][name])
        numeric |= '"integer"' in json.dumps(section.model_json_schema()["properties"][name])
        assert bool(field.json_schema_extra["unit"]) == numeric, dotted


def rows(text: str) -> dict[str, list[str]]:
    out = {}
    for line in text.splitlines():
        if line.startswith("| `"):
            cells = [c.strip() for c in line.strip("|").split(" | ")]
            out[cells[0].strip("`")] = cells[1:]
    return out


def test_rows_say_what_the_schema_allows():
    """Rows checked against the schema's code read by hand: bounds (sections.Positive is
    > 0, massive.strain_limit 0 < s ≤ 0.5, simulation.substeps "auto" or 1 to 10 000), choices,
    defaults, required keys, and a list's length (waypoints: 2 to 1000 points)."""
    table = rows(REFERENCE.read_text(encoding="utf-8"))
    assert table["cables.EA"][:3] == ["N", "`required`", "number > 0"]
    assert table["cables.damping"][:3] == ["N·s/m²", "`0.0`", "number ≥ 0"]
    assert table["massive.strain_limit"][:3] == ["-", "`0.05`", "number in (0, 0.5]"]
    assert table["simulation.substeps"][1:3] == ['`"auto"`', '"auto" or integer in [1, 10000]']
    assert table["simulation.gravity"][:3] == ["m/s²", "`9.81`", "number in [0, 1000]"]
    assert table["controller.sample_time"][:3] == ["s", "`0.001`", "number in [1e-6, 1]"]
    assert table["controller.natural_frequency"][:2] == ["rad/s", "`unset`"]
    assert table["trajectory.path"][1:3] == ['`"circle"`', '"circle", "line" or "waypoints"']
    assert table["trajectory.points"][2] == (
        "[[number, number] or [number, number, number], …] (2 to 1000 items)"
    )
    assert table["controller.kp"][2] == "[number ≥ 0, …] (3 to 6 items)"
    assert table["robot.suspended"][:3] == ["", "`false`", "true or false"]
    assert table["description"][2] == "text of at most 10000 characters"


def test_a_new_field_is_picked_up_from_its_description_and_type():
    """The generator reads the schema: a field added to a section appears with its unit,
    default and bounds, with no table to update by hand."""
    section = create_model(
        "Extra",
        __base__=Section,
        spacing=(Annotated[float, Field(gt=0, lt=2), key("a new key", "m")], 0.5),
        mode=(Annotated[int, Field(ge=3), key("another", "-")], ...),
    )
    assert keys(section, "extra.") == [
        Key("extra.spacing", "m", "0.5", "number in (0, 2)", "a new key"),
        Key("extra.mode", "-", "required", "integer ≥ 3", "another"),
    ]


def test_the_readme_and_the_tutorial_link_the_reference():
    for doc in ("README.md", "docs/tutorial.md"):
        assert "scenario.md" in (ROOT / doc).read_text(encoding="utf-8"), doc
