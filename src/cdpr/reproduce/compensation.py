"""The report's section on controllers that compensate cable mass: every controller kind over
the bandwidth scan, the ablation of the compensated controller's terms, and the error with a
wrong cable model (docs/control.md explains the controllers)."""

from __future__ import annotations

from pathlib import Path

from ..controllers.options import TERMS
from .plan import CASES, Reproduction, term_subsets

CASE_NAME = {"paper-case1": "case 1", "paper-case2": "case 2"}


def _mm(error: float) -> str:
    return f"{1e3 * error:.3f}"


def kind_error(rep: Reproduction, case: str, kind: str, wn: float, plant: str = "massive"):
    """Max tracking error [m] of a controller kind at ωn [rad/s] (the PID from the bandwidth
    scan)."""
    if kind == "pid":
        summary = rep.summary("bandwidth", case, plant, **{"controller.natural_frequency": wn})
    else:
        changes = {"controller.kind": kind, "controller.natural_frequency": wn}
        summary = rep.summary("kind", case, "massive", **changes)
    return summary["max_tracking_error"]


def kinds_table(rep: Reproduction) -> tuple:
    s = rep.settings
    header = ["ωn [rad/s]"]
    for case in CASES:
        header += [f"{CASE_NAME[case]} PID massless"] + [
            f"{CASE_NAME[case]} {k}" for k in ("pid", *s.kinds)
        ]
    rows = []
    for wn in s.bandwidths:
        cells = [f"{wn:g}"]
        for case in CASES:
            cells.append(_mm(kind_error(rep, case, "pid", wn, "massless")))
            cells += [_mm(kind_error(rep, case, k, wn)) for k in ("pid", *s.kinds)]
        rows.append(cells)
    return ("table", header, rows)


def terms_label(terms: tuple[str, ...]) -> str:
    return " + ".join(terms) if terms else "none (the PID)"


def ablation_table(rep: Reproduction) -> tuple:
    rows = []
    for terms in term_subsets():
        cells = [terms_label(terms)]
        for case in CASES:
            changes = {"controller.kind": "compensated", "controller.terms": terms}
            summary = rep.summary("ablation", case, "massive", **changes)
            cells += [_mm(summary["max_tracking_error"]), str(summary["infeasible_ticks"])]
        rows.append(cells)
    header = ["terms"]
    for case in CASES:
        header += [f"{CASE_NAME[case]} max error [mm]", f"{CASE_NAME[case]} infeasible ticks"]
    return ("table", header, rows)


def mismatch_error(rep: Reproduction, kind: str, quantity: str, error: float) -> float:
    from .plan import mismatch_run

    run = mismatch_run(kind, quantity, error, rep.settings, ())
    return rep.outcomes[run.key].summary["max_tracking_error"]


def mismatch_table(rep: Reproduction) -> tuple:
    s = rep.settings
    columns = [(k, q) for k in s.kinds for q in ("EA", "rhoA")]
    header = ["model error"] + [f"{k}, {'ρA' if q == 'rhoA' else q} [mm]" for k, q in columns]
    rows = []
    for error in s.mismatches:
        rows.append(
            [f"{100 * error:+g} %"] + [_mm(mismatch_error(rep, k, q, error)) for k, q in columns]
        )
    return ("table", header, rows)


def section(rep: Reproduction, figures: dict[str, Path]) -> list[tuple]:
    s = rep.settings
    named = s.natural_frequency
    c1 = {k: kind_error(rep, "paper-case1", k, named) for k in ("pid", *s.kinds)}
    massless = kind_error(rep, "paper-case1", "pid", named, "massless")
    text = (
        "The PID above is designed for massless cables. Two controllers compensate the "
        "cables' mass and elasticity with the same measurements (EE pose and velocity), the "
        "same command (one force per cable per tick, through the paper's length law) and the "
        "same limits (docs/control.md): `compensated` is algebraic (the length law, the static "
        "end force of a sagging cable, the cable mass moving with the EE, the command computed "
        "for the middle of the tick); `model-based` carries its own Galerkin model of the "
        "cables and inverts its end force exactly. At ωn = "
        f"{named:g} rad/s in case 1 the maximum error is {_mm(c1['pid'])} mm with the PID, "
        + ", ".join(f"{_mm(c1[k])} mm {k}" for k in s.kinds)
        + f" (the PID on massless cables: {_mm(massless)} mm)."
    )
    return [
        ("h2", "Compensating cable mass"),
        ("p", text),
        ("h3", "Maximum tracking error [mm] versus ωn, massive plant, every controller kind"),
        kinds_table(rep),
        (
            "figure",
            figures["fig7-controllers"],
            "Maximum tracking error versus bandwidth, "
            "every controller kind, massive cables (the PID also on massless cables).",
        ),
        ("h3", f"Ablation of the compensated controller's terms (ωn = {named:g} rad/s)"),
        (
            "p",
            "Each term alone, and every combination of the terms "
            + ", ".join(f"`{t}`" for t in TERMS)
            + "; some terms alone make the error larger.",
        ),
        ablation_table(rep),
        ("h3", f"A wrong cable model: case 1, ωn = {s.mismatch_frequency:g} rad/s"),
        (
            "p",
            "Maximum tracking error [mm] with the controller's EA or ρA wrong by the given "
            "fraction (the plant keeps the true values).",
        ),
        mismatch_table(rep),
    ]
