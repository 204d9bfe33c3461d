"""The limits, defaults and thresholds the docs state are the code's: each sentence below is
built from the constant it quotes and must stand in its document (the behaviour behind each
constant is tested where the constant is used)."""

import math

import pytest
from annotated_types import Le
from helpers import DOCS, e_notation, flat_text, in_words, spaced

from cdpr.controllers.options import ControllerModel
from cdpr.diagnosis import GROWTH, SUDDEN
from cdpr.kernels.distribution import SINGULAR
from cdpr.kernels.etd import SERIES
from cdpr.memory import (
    CHECK_CABLE_BYTES,
    CHECK_TICK_BYTES,
    FIXED_BYTES,
    TEMPORARY_BYTES,
)
from cdpr.plants.equilibrium import NEWTON_TOLERANCE
from cdpr.plants.massive import (
    DAMPING_STEP,
    DEFAULT_OMEGA_STEP,
    ETD_ACCURACY,
    ETD_COST,
    MAX_SUBSTEPS,
)
from cdpr.plants.massive_options import MAX_QUADRATURE, MassiveOptions
from cdpr.plausibility import (
    CABLE_WEIGHT_RATIO,
    CSV_FLOAT_BYTES,
    NETCDF_HEADER_BYTES,
    SAG_SHARE,
    SIZE_RATIO,
    UNITS,
)
from cdpr.preflight import ERROR_ADVICE, RESONANCE
from cdpr.results import CSV_EXPANSION, SIDECAR_BYTES
from cdpr.scenario.files import SCENARIO_BYTES
from cdpr.scenario.schema import MAX_CABLES, MAX_TICKS, MAX_WAYPOINTS, SimulationSection
from cdpr.sweep.store import MARKER_BYTES, ROW_BYTES
from cdpr.waypoints import HULL_TOLERANCE, WaypointPath
from cdpr.workspace import BATCH, POOL_PAYS, POSE_SECONDS
from cdpr.workspace.grid import MODES_KEPT, POINTS_ACROSS, SHORTEST_CHORD
from cdpr.workspace.sag import BALANCE, MARGIN_SETTLED
from cdpr.workspace.spatial import CLEARANCE
from cdpr.workspace.spatial import POSE_SECONDS as SPATIAL_POSE_SECONDS


def default(section, name: str):
    return section.model_fields[name].default


def most(section, name: str) -> float:
    """The upper bound of a scenario key (its Field's ``le``, also inside a union)."""
    field = section.model_fields[name]
    marks = list(field.metadata)
    for inner in getattr(field.annotation, "__args__", ()):  # Annotated[int, Field] | None
        for mark in getattr(inner, "__metadata__", ()):
            marks += [mark, *getattr(mark, "metadata", ())]
    (bound,) = {m.le for m in marks if isinstance(m, Le)}
    return bound


def mib(n: int) -> str:
    """A size in whole MiB as the docs print it: 64 MiB."""
    return f"{n // 2**20} MiB"


SENTENCES = [
    # docs/workspace.md
    ("workspace.md", "iteration stops when the margin changes by less than "
     f"{e_notation(MARGIN_SETTLED)} f_max"),
    ("workspace.md", f"the final statics balance the EE's weight to {e_notation(BALANCE)} f_max"),
    ("workspace.md", f"5 × 10^k m with at least {POINTS_ACROSS} poses"),
    ("workspace.md", f"a cable is shorter than {100 * SHORTEST_CHORD:g} % of the frame's span"),
    ("workspace.md", f"Batches of {BATCH} poses run on worker processes"),
    ("workspace.md", f"estimated work is below {POOL_PAYS:g} s ({1e3 * POSE_SECONDS[True]:g} ms "
     f"a planar pose with frequencies, {1e3 * POSE_SECONDS[False]:g} ms without, "
     f"{1e3 * SPATIAL_POSE_SECONDS:g} ms a spatial one"),
    ("workspace.md", f"the stored lowest {in_words(MODES_KEPT)} coupled"),
    ("workspace.md", f"8 bytes a number and a {NETCDF_HEADER_BYTES // 1024} KiB header; "
     f"{CSV_FLOAT_BYTES} characters a number of the CSV"),
    ("workspace.md", f"beyond {100 * SAG_SHARE:g} % of its length (the longest cable"),
    ("workspace.md", f"weighing more than {CABLE_WEIGHT_RATIO:g} times the EE"),
    ("workspace.md", f"span more than {SIZE_RATIO:g} times (or less than 1/{SIZE_RATIO:g} of)"),
    ("workspace.md", f"over 10 m, beyond {UNITS[0][0]:g}), centimetres beyond {UNITS[1][0]:g}"),
    ("workspace.md", f"above {1e3 * ERROR_ADVICE:g} mm it is advice"),
    ("workspace.md", f"advice beyond {e_notation(HULL_TOLERANCE)} of the waypoints' extent"),
    ("workspace.md", f"a mode below {RESONANCE:g} ωn is advice"),
    ("workspace.md", f"(from a {'tenth' if GROWTH == 10 else GROWTH} of its final value)"),
    ("workspace.md", f"the error grew over more than {1e3 * SUDDEN:g} ms"),
    # docs/model.md
    ("model.md", f"counts as singular when det ≤ {e_notation(SINGULAR)} (tr/3)³"),
    ("model.md", f"counts as singular when det ≤ {e_notation(SINGULAR)} (tr/6)⁶"),
    ("model.md", f"below {e_notation(WaypointPath.TABLE_ERROR)} of the parameter range, at most "
     f"{WaypointPath.TABLE_MAX_INTERVALS})"),
    ("model.md", f"more than {e_notation(HULL_TOLERANCE)} of its points' extent outside"),
    ("model.md", "Gauss–Legendre with Q points (default 2m + 4)"),
    ("model.md", f"stops at a modal residual of {e_notation(NEWTON_TOLERANCE)} m/s²"),
    ("model.md", f"the plant uses |ω_max h| ≤ {DEFAULT_OMEGA_STEP:g} and (c/ρA) h ≤ "
     f"{DAMPING_STEP:g}"),
    ("model.md", f"(Taylor series for |ωh| < {SERIES:g})"),
    ("model.md", f"ETD uses |ω_res h| ≤ {ETD_ACCURACY:g} for accuracy"),
    ("model.md", f"costs 1.5–2 RK4 steps; {ETD_COST:g} is used"),
    ("model.md", f"`massive.strain_limit` (default {default(MassiveOptions, 'strain_limit'):g})"),
    # docs/control.md, the tutorial and the README
    ("tutorial.md", f"where two cables come within {100 * CLEARANCE:g} cm of each other"),
    ("control.md", f"`modes`, default {default(ControllerModel, 'modes')} against the plant's "
     f"{default(MassiveOptions, 'modes')})"),
    ("../README.md", f"`massive.modes`, default {default(MassiveOptions, 'modes')})"),
    # docs/reliability.md
    ("reliability.md", f"a scenario file {mib(SCENARIO_BYTES)}, a result's metadata "
     f"{mib(SIDECAR_BYTES)}, a CSV result what fits in free memory at {CSV_EXPANSION}× its "
     f"size, a sweep's description {mib(MARKER_BYTES)}, its journal 2 × "
     f"{ROW_BYTES // 2**10} KiB per point and plant"),
    ("reliability.md", f"{CHECK_TICK_BYTES} B a tick plus {CHECK_CABLE_BYTES} B a tick and "
     f"cable, {mib(TEMPORARY_BYTES)} for the tension margin's blocks and the fixed "
     f"{mib(FIXED_BYTES)}"),
    ("reliability.md", f"(`modes` ≤ {most(MassiveOptions, 'modes')}, `quadrature_points` ≤ "
     f"{MAX_QUADRATURE}, `shape_points` ≤ {most(SimulationSection, 'shape_points')}, cables ≤ "
     f"{MAX_CABLES}, waypoints ≤ {MAX_WAYPOINTS}, ticks ≤ 10^{round(math.log10(MAX_TICKS))}, "
     f"`substeps` ≤ {spaced(MAX_SUBSTEPS)})".replace("10^7", "10⁷")),
]  # fmt: skip


@pytest.mark.parametrize(("document", "sentence"), SENTENCES, ids=lambda v: v[:40])
def test_the_document_quotes_the_codes_constant(document, sentence):
    assert sentence in flat_text(DOCS / document), sentence


def test_the_gauss_points_default_is_2m_plus_4():
    """docs/model.md's "(default 2m + 4)" is the rule the options apply."""
    for modes in (1, 8, 30):
        assert MassiveOptions(modes=modes).quadrature == 2 * modes + 4


def test_the_bounds_the_reliability_notes_quote_are_the_schemas():
    """Two of its bounds are written in the schema's fields and again as the plant's
    constants: they are the same."""
    assert most(SimulationSection, "substeps") == MAX_SUBSTEPS
    assert MAX_TICKS == 10**7
    assert most(MassiveOptions, "quadrature_points") == MAX_QUADRATURE


def test_figures_one_document_repeats_from_a_checked_table_are_the_tables():
    """docs/model.md repeats docs/control.md's PID rows (case 1, both length laws; the table
    is checked against live runs by tests/test_control.py) and its own energy table's row of
    8 RK4 substeps (checked by tests/test_validation_tables.py); and T²/EA at 4000 N."""
    from helpers import table_cells

    control = (DOCS / "control.md").read_text().splitlines()
    model_text = (DOCS / "model.md").read_text()

    def row(lines, start):
        return table_cells(next(line for line in lines if line.startswith(start)))

    paper, exact = (row(control, f"| {law} | `pid` |") for law in ("paper", "exact"))
    told = (
        f"Case 1, massive: {paper[2].removesuffix(' mm')} → {exact[2]} at ωn = 3, "
        f"{paper[3].removesuffix(' mm')} → {exact[3]} at ωn = 10"
    )
    assert told in model_text, told
    eight = [float(v) for v in row(model_text.splitlines(), "| consistent | 8 per tick |")[2:]]
    assert max(eight) < 2e-9 and "8 RK4 substeps take it below 2e-9" in flat_text(DOCS / "model.md")
    assert f"≈ T²/EA ≈ {round(4000.0**2 / 150360.0, -2):.0f} N at 4000 N" in model_text
