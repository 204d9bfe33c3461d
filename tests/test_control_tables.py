"""The figures docs/control.md and the README quote from `cdpr reproduce` (the session's
reproduction, the README's command as written): the accuracy table, the bandwidth scan, the
ablation of the compensated controller's terms and the wrong cable model. Each figure is
computed from the reproduction's ``results.json`` and formatted with the digits the text gives
it; the text must then contain it, so the tolerance is half a unit of the quoted last digit."""

import json
import re
from pathlib import Path

import pytest
from helpers import REPRODUCTION, as_printed, flat_text, rounded_down, table_cells

import cdpr

pytestmark = REPRODUCTION

ROOT = Path(__file__).parents[1]
CASES = ("paper-case1", "paper-case2")
COMPENSATING = ("compensated", "model-based")


@pytest.fixture(scope="module")
def data(reproduction):
    return json.loads((reproduction / "results.json").read_text())


def reproduced_mm(data, group: str, case: str, plant: str = "massive", **changes) -> float:
    """The max tracking error [mm] of the one run of ``group`` and ``case`` on ``plant`` whose
    overrides hold ``changes`` (keys with "." written as "__")."""
    return 1e3 * reproduced(data, group, case, plant, **changes)["max_tracking_error"]


def reproduced(data, group: str, case: str, plant: str = "massive", **changes) -> dict:
    """The summary of the one run of ``group`` and ``case`` on ``plant`` whose overrides hold
    ``changes`` (keys with "." written as "__")."""
    wanted = {k.replace("__", "."): v for k, v in changes.items()}
    (run,) = [
        r
        for r in data["runs"]
        if r["group"] == group
        and r["case"] == case
        and r["plant"] == plant
        and all(same(r["overrides"].get(k), v) for k, v in wanted.items())
    ]
    return run["summary"]


def same(stored, wanted) -> bool:
    """An override as stored in results.json (JSON, its floats to 12 digits) is ``wanted``."""
    if isinstance(wanted, float):
        return stored == pytest.approx(wanted, rel=1e-9)
    return stored == wanted


def span(values, digits: int) -> str:
    return f"{min(values):.{digits}f}–{max(values):.{digits}f}"


def test_both_compensating_controllers_beat_the_massless_pid_at_every_scanned_bandwidth(data):
    assert (
        "Both bring the massive plant below the PID's accuracy on massless cables at every "
        "scanned bandwidth (1–20 rad/s" in flat_text(ROOT / "docs" / "control.md")
    )
    bandwidths = data["settings"]["bandwidths"]
    assert min(bandwidths) == 1.0 and max(bandwidths) == 20.0 and len(bandwidths) == 10
    for case in CASES:
        for wn in bandwidths:
            massless_pid = reproduced_mm(
                data, "bandwidth", case, "massless", controller__natural_frequency=wn
            )
            for kind in COMPENSATING:
                ours = reproduced_mm(
                    data, "kind", case, controller__kind=kind, controller__natural_frequency=wn
                )
                assert ours < massless_pid, (case, wn, kind, ours, massless_pid)


ACCURACY_COLUMNS = [("paper-case1", 3.0), ("paper-case1", 10.0), ("paper-case2", 3.0),
                    ("paper-case2", 10.0)]  # fmt: skip
ACCURACY_ROWS = {  # the accuracy table's rows: their runs in the reproduction
    "`pid`": ("bandwidth", "massive", {}),
    "`pid`, massless cables": ("bandwidth", "massless", {}),
    "`compensated` (target)": ("kind", "massive", {"controller__kind": "compensated"}),
    "`model-based` (target)": ("kind", "massive", {"controller__kind": "model-based"}),
}
ACCURACY_CELL = re.compile(
    r"(?P<mm>[\d.]+) mm(?: \((?P<ticks>\d+) infeasible ticks\))?(?P<none>, no infeasible tick)?"
    r"(?: \(≤ (?P<target>[\d.]+)\))?"
)


def test_the_accuracy_table(data):
    """docs/control.md's accuracy table (the paper's law, the default massive plant, the
    revolution and 1 s hold, as `cdpr reproduce` runs them): each figure as printed, the
    infeasible ticks the PID's cell names, no infeasible tick for the compensating
    controllers and each under the target its cell prints (the targets themselves:
    tests/test_control.py); and the PID paragraph's figures in case 1 at ωn = 3."""
    assert data["settings"]["modes"] == 8 and data["settings"]["hold"] == 1.0
    cells = {}
    for line in (ROOT / "docs" / "control.md").read_text().splitlines():
        row = table_cells(line)
        if len(row) == 5 and row[0] in ACCURACY_ROWS:
            cells[row[0]] = row[1:]
    assert set(cells) == set(ACCURACY_ROWS), sorted(cells)
    for label, (group, plant, changes) in ACCURACY_ROWS.items():
        for (case, wn), cell in zip(ACCURACY_COLUMNS, cells[label], strict=True):
            summary = reproduced(
                data, group, case, plant, controller__natural_frequency=wn, **changes
            )
            found = ACCURACY_CELL.fullmatch(cell)
            assert found, (label, cell)
            mm = 1e3 * summary["max_tracking_error"]
            assert as_printed(mm, found["mm"]), (label, case, wn, mm, cell)
            if found["ticks"]:
                assert summary["infeasible_ticks"] == int(found["ticks"]), (label, case, wn)
            if label.endswith("(target)"):
                assert summary["infeasible_ticks"] == 0 and mm <= float(found["target"])
            else:
                assert not found["target"] and not found["none"], cell
    massless = reproduced_mm(
        data, "bandwidth", "paper-case1", "massless", controller__natural_frequency=3.0
    )
    massive = reproduced_mm(data, "bandwidth", "paper-case1", controller__natural_frequency=3.0)
    assert (
        f"in case 1 at ωn = 3 rad/s the error grows from {massless:.1f} mm (massless cables) to "
        f"{massive:.0f} mm" in flat_text(ROOT / "docs" / "control.md")
    )


def test_the_ablation_of_the_compensated_controllers_terms(data):
    text = flat_text(ROOT / "docs" / "control.md")

    def ablated(case, *terms):
        return reproduced_mm(data, "ablation", case, controller__terms=list(terms))

    singles = [ablated("paper-case1", t) for t in ("length-law", "end-force", "inertia")]
    midpoint = ablated("paper-case1", "midpoint")
    singles.append(midpoint)
    assert f"each term alone leaves at least {rounded_down(min(singles), 0)} mm in case 1" in text
    pid = {case: ablated(case) for case in CASES}  # no term: the PID
    assert (
        f"`midpoint` alone makes case 1 worse than the PID ({midpoint:.0f} against "
        f"{pid['paper-case1']:.0f} mm)" in text
    )
    assert midpoint > pid["paper-case1"]
    assert (
        f"`end-force` alone case 2 ({ablated('paper-case2', 'end-force'):.1f} against "
        f"{pid['paper-case2']:.1f} mm)" in text
    )
    assert ablated("paper-case2", "end-force") > pid["paper-case2"]
    three = ("length-law", "end-force", "inertia")
    assert (
        f"`length-law + end-force + inertia` gives {ablated('paper-case1', *three):.1f} mm "
        f"({ablated('paper-case2', *three):.1f} mm in case 2)" in text
    )
    every = (*three, "midpoint")
    assert (
        f"removes the hold error: {ablated('paper-case1', *every):.2f} mm "
        f"({ablated('paper-case2', *every):.3f} mm)" in text
    )


def test_the_wrong_cable_model_table(data):
    """Case 1, ωn = 5 rad/s, the controller's EA or ρA off by ±1 % and ±10 % (and the
    README's summary of ±1 %)."""
    text = flat_text(ROOT / "docs" / "control.md")
    assert data["settings"]["mismatch_frequency"] == 5.0

    def wrong(kind, quantity, errors):
        nominal = getattr(cdpr.load("paper-case1").cables, quantity)
        return [
            reproduced_mm(
                data,
                "mismatch",
                "paper-case1",
                controller__kind=kind,
                **{f"controller__model__{quantity}": nominal * (1 + e)},
            )
            for e in errors
        ]

    one, ten = (-0.01, 0.01), (-0.10, 0.10)
    mb = {(q, e): wrong("model-based", q, e) for q in ("EA", "rhoA") for e in (one, ten)}
    assert (
        f"with ±1 % the model-based controller misses by {span(mb['EA', one], 2)} mm (EA) and "
        f"{span(mb['rhoA', one], 2)} mm (ρA) (the target is 1.5 mm), with ±10 % by "
        f"{span(mb['EA', ten], 1)} mm and {span(mb['rhoA', ten], 1)} mm" in text
    )
    assert max(mb["rhoA", one]) < 1.5
    both = mb["EA", one] + mb["rhoA", one]  # the README's summary of the two
    readme = flat_text(ROOT / "README.md")
    assert f"misses by {min(both):.1f}–{max(both):.1f} mm at ωn = 5 rad/s" in readme
    own = reproduced_mm(  # the compensated controller's own, at ωn = 5 rad/s
        data, "kind", "paper-case1", controller__kind="compensated", controller__natural_frequency=5
    )
    comp = {e: wrong("compensated", "EA", e) + wrong("compensated", "rhoA", e) for e in (one, ten)}
    assert (
        f"the compensated controller, whose own error there is {own:.1f} mm, by "
        f"{span(comp[one], 1)} mm at ±1 % and {span(comp[ten], 1)} mm at ±10 %" in text
    )
    # "grows linearly with the model error; an error in ρA costs about twice one in EA":
    # tenfold the error, tenfold the miss (within 20 %); ρA over EA within 1.8–2.2
    for q in ("EA", "rhoA"):
        assert sum(mb[q, ten]) / sum(mb[q, one]) == pytest.approx(10, rel=0.2)
    for e in (one, ten):
        assert sum(mb["rhoA", e]) / sum(mb["EA", e]) == pytest.approx(2, abs=0.2)
    assert (
        "with EA or ρA 1 % off (`--set controller.model.EA=...`) the model-based controller "
        f"misses by {span(mb['EA', one] + mb['rhoA', one], 1)} mm at ωn = 5 rad/s"
        in flat_text(ROOT / "README.md")
    )
