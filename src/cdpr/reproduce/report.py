"""The reproduction report: tables, figures and the findings; Markdown and HTML.

The document is a list of blocks rendered as ``report.md`` (figures linked) and as a
self-contained ``report.html`` (the same Markdown with figures embedded, through
markdown-it-py). ``results.json`` holds every number.
"""

from __future__ import annotations

import base64
import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ..atomic import atomic_write
from ..provenance import versions
from . import compensation
from .findings import PAPER_CASE1_MASSIVE, findings, mm, pid_rule_bandwidth
from .plan import CASES, PLANTS, Reproduction

CASE_NAME = {"paper-case1": "case 1", "paper-case2": "case 2"}


# -- document model -------------------------------------------------------------------------
Block = tuple


def _table_block(header: list[str], rows: list[list[Any]]) -> Block:
    return ("table", header, [[str(c) for c in row] for row in rows])


def _setup(rep: Reproduction) -> Block:
    rows = []
    for case in CASES:
        sc = rep.named(case, "massless").run.scenario()
        r, c, t, k = sc.robot, sc.cables, sc.trajectory, sc.controller
        frame = [max(a[0] for a in r.anchors), max(a[1] for a in r.anchors)]
        rows.append(
            [
                CASE_NAME[case],
                f"{frame[0]:g} × {frame[1]:g}",
                f"{r.mass:g} / {r.inertia:g}",
                f"{c.EA:g} / {c.rhoA:g}",
                f"[{c.f_min:g}, {c.f_max:g}]",
                f"{t.radius:g}",
                f"{t.v_max:g} / {t.a_max:g} / {t.j_max:g}",
                f"{sc.make_trajectory().law.duration:.4f} + {t.hold:g}",
                f"{k.natural_frequency:g}, ζ = {k.damping_ratio:g}, κ = {k.integral_factor:g}",
                str(sc.massive.modes),
            ]
        )
    return _table_block(
        [
            "case",
            "frame [m]",
            "M [kg] / J [kg·m²]",
            "EA [N] / ρA [kg/m]",
            "limits [N]",
            "radius [m]",
            "v / a / j",
            "motion + hold [s]",
            "ωn [rad/s]",
            "modes",
        ],
        rows,
    )


def _results(rep: Reproduction) -> Block:
    rows = []
    for case in CASES:
        for plant in PLANTS:
            s = rep.named(case, plant).summary
            rows.append(
                [
                    CASE_NAME[case],
                    plant,
                    f"{1e3 * s['max_tracking_error']:.2f}",
                    f"{1e3 * s['rms_tracking_error']:.2f}",
                    f"{s['tension_commanded_min']:.0f}–{s['tension_commanded_max']:.0f}",
                    f"{s['tension_end_min']:.0f}–{s['tension_end_max']:.0f}",
                    f"{s['tension_along_min']:.0f}",
                    f"{s['time_at_limits']:.3f}",
                    str(s["slack_events"]),
                    str(s["infeasible_ticks"]),
                ]
            )
    return _table_block(
        [
            "case",
            "plant",
            "max error [mm]",
            "RMS error [mm]",
            "commanded T [N]",
            "end T [N]",
            "min T along [N]",
            "time at limits [s]",
            "slack events",
            "infeasible ticks",
        ],
        rows,
    )


LABELS = {
    "controller.natural_frequency": "ωn [rad/s]",
    "cables.damping": "c [N·s/m²]",
    "massive.modes": "modes m",
}


def _scan(rep: Reproduction, group: str, values, key: str, plants=PLANTS, extra=None) -> Block:
    extra = extra or {}
    header = [LABELS.get(key, key)] + [f"{CASE_NAME[c]} {p}" for c in CASES for p in plants]
    rows = []
    for v in values:
        cells = [f"{v:g}"]
        for c in CASES:
            for p in plants:
                err = rep.summary(group, c, p, **({key: v} | extra))["max_tracking_error"]
                cells.append(f"{1e3 * err:.2f}")
        rows.append(cells)
    return _table_block(header, rows)


def _choices(rep: Reproduction) -> Block:
    rows = []
    variants = [
        ("default (paper law, tension-only, consistent end force)", None),
        ("exact length law L = l/(1 + T/EA)", ("massive.length_law", "exact")),
        ("bilateral cables (may push)", ("massive.tension_only", False)),
        ("paper's end force n(1)", ("massive.end_force", "paper")),
    ]
    for label, change in variants:
        cells = [label]
        for case in CASES:
            s = (
                rep.named(case, "massive").summary
                if change is None
                else rep.summary("choice", case, "massive", **{change[0]: change[1]})
            )
            cells += [f"{1e3 * s['max_tracking_error']:.2f}", str(s["slack_events"])]
        rows.append(cells)
    return _table_block(
        [
            "massive plant",
            "case 1 max error [mm]",
            "case 1 slack events",
            "case 2 max error [mm]",
            "case 2 slack events",
        ],
        rows,
    )


def _choices_text(rep: Reproduction) -> str:
    exact = rep.summary("choice", "paper-case1", "massive", **{"massive.length_law": "exact"})
    default = rep.named("paper-case1", "massive").summary
    below = exact["max_tracking_error"] < PAPER_CASE1_MASSIVE <= default["max_tracking_error"]
    cables = rep.named("paper-case1", "massive").run.scenario().cables
    excess = cables.f_max**2 / cables.EA
    return (
        "The paper's first-order length law L = l(1 − T/EA) makes a straight cable carry about "
        f"T + T²/EA (about {excess:.0f} N more at {cables.f_max:g} N); the exact law "
        "L = l/(1 + T/EA) does not. With "
        f"the exact law the case-1 massive error is {mm(exact['max_tracking_error'])} instead "
        f"of {mm(default['max_tracking_error'])}"
        + (
            ", below the paper's 20 cm: that figure depends on the first-order law as much as "
            "on the cable mass."
            if below
            else "."
        )
        + " Tension-only and bilateral cables agree when no cable goes slack. The paper's end "
        "force n(1) converges like 1/m towards the consistent value (docs/model.md)."
    )


def document(rep: Reproduction, figures: dict[str, Path]) -> list[Block]:
    s = rep.settings
    wn_pid = pid_rule_bandwidth(rep)
    found = findings(rep)
    blocks: list[Block] = [
        ("h1", "Reproduction: cable mass and the control of planar CDPRs"),
        (
            "p",
            "Rubio Gómez, Arena, Ottaviano & Gattulli, *Direct dynamics of 2D cable-driven "
            "parallel robots including cables mass effect and its influence in the control "
            "performance*. Every number below comes from a `cdpr.simulate` run "
            f"(settings: {s.label}; all values also in `results.json`).",
        ),
        ("h2", "Findings"),
        _table_block(
            ["the paper", "ours", "verdict"], [[f.paper, f.ours, f.verdict] for f in found]
        ),
        ("h2", "Setup"),
        _setup(rep),
        (
            "p",
            "Frame and end-effector geometry, anchor-to-corner assignment, circle centre and "
            "start point, and the 1 s hold are our assumptions where the paper is silent "
            "(see docs/model.md). Massive plant: Galerkin sine modes, consistent end force, "
            "paper length law L = l(1 − T/EA), tension-only, c = 0.",
        ),
        ("h2", "Gains: the rule"),
        (
            "p",
            "The paper tuned its PID 'by trial and error so that the position error committed "
            "with the massless cable model is less than 10 mm'. Our controller (Kp = ωn², "
            "Kd = 2ζωn, Ki = κωn³, ζ = 1, κ = 0.1) has acceleration feed-forward, as the "
            "paper's Fig. 1 computes the cable forces from the massless model. With "
            "feed-forward, every scanned bandwidth meets the 10 mm rule (table below), so the "
            "rule does not fix the gains. We name the reproduction setting "
            f"ωn = {s.natural_frequency:g} rad/s: the largest scanned bandwidth at which the "
            "paper's case-1 finding (more than 20 cm) appears, and we report the whole scan. "
            "Applied literally to a PID without feed-forward, the rule picks "
            f"ωn = {f'{wn_pid:g}' if wn_pid is not None else 'none on the scan'} rad/s (the lowest "
            "scanned bandwidth meeting 10 mm in both cases).",
        ),
        ("h3", "Maximum tracking error [mm] versus ωn, with feed-forward"),
        _scan(rep, "bandwidth", s.bandwidths, "controller.natural_frequency"),
        *_saturation_note(rep),
        ("h3", "Maximum tracking error [mm] versus ωn, PID without feed-forward"),
        _scan(
            rep,
            "pid",
            s.pid_bandwidths,
            "controller.natural_frequency",
            extra={"controller.feedforward": False},
        ),
        ("h2", f"Results at ωn = {s.natural_frequency:g} rad/s"),
        _results(rep),
        ("figure", figures["fig2-paths"], "Fig. 2 equivalent: desired and actual paths."),
        ("figure", figures["fig3-tracking-error"], "Fig. 3 equivalent: tracking error."),
        (
            "figure",
            figures["fig4-tensions"],
            "Fig. 4 equivalent: commanded (wide, pale) and actual end (thin, dashed) tensions; "
            "grey beyond the tension limits.",
        ),
        (
            "figure",
            figures["fig5-cable-shapes"],
            "Cable shapes of the massive plant: their sag exaggerated (the factor under each "
            "frame; true to scale it cannot be seen at the frame's scale) and each cable's sag "
            "below its chord, true to scale.",
        ),
        *(
            [("figure", figures["animation-paper-case1"], "Case 1 on massive cables, sag ×50.")]
            if "animation-paper-case1" in figures
            else []
        ),
        ("h2", "Sensitivity"),
        (
            "figure",
            figures["fig6-sensitivity"],
            "Maximum tracking error versus controller bandwidth, cable damping and modes: a "
            "row per case.",
        ),
        ("h3", f"Cable damping c [N·s/m²], massive plant, ωn = {s.natural_frequency:g}"),
        _scan(rep, "damping", s.dampings, "cables.damping", plants=("massive",)),
        ("h3", f"Modes m, massive plant, ωn = {s.natural_frequency:g}"),
        _scan(rep, "modes", s.mode_counts, "massive.modes", plants=("massive",)),
        ("h2", "Model choices and their effect"),
        _choices(rep),
        ("p", _choices_text(rep)),
        *compensation.section(rep, figures),
        ("h2", "Terms"),
        _terms(),
        ("h2", "How to rerun"),
        (
            "code",
            "cdpr reproduce                 # this report, default settings\n"
            "cdpr reproduce --fast          # fewer modes, shorter hold, coarse scans\n"
            "cdpr run paper-case1 --plant both --set controller.natural_frequency="
            f"{s.natural_frequency:g}",
        ),
        ("p", "Versions: " + ", ".join(f"{k} {v}" for k, v in versions().items()) + "."),
    ]
    blocks.insert(2, ("p", f"The model, its equations and its validation: {MODEL_DOCS}."))
    blocks.insert(3, contents(blocks))
    return blocks


def _saturation_note(rep: Reproduction) -> list[Block]:
    """Why the massive error is not monotonic in ωn where it is not: the runs at low
    bandwidth spend many ticks with clamped tensions (a nonlinear regime; with other tension
    limits the order of the errors changes, as a run with f_min = 1 N, f_max = 100 kN shows)."""
    s, notes = rep.settings, []
    for case in CASES:
        rows = [
            rep.summary("bandwidth", case, "massive", **{"controller.natural_frequency": w})
            for w in s.bandwidths
        ]
        errors = [r["max_tracking_error"] for r in rows]
        rises = (k for k in range(1, len(errors)) if errors[k] > errors[k - 1] * 1.05)
        k = next(rises, None)  # the first larger error at a larger bandwidth
        if k is not None:
            notes.append(
                f"case {case[-1]}: the massive error at ωn = "
                f"{s.bandwidths[k]:g} rad/s ({1e3 * errors[k]:.0f} mm) exceeds the one at "
                f"{s.bandwidths[k - 1]:g} rad/s ({1e3 * errors[k - 1]:.0f} mm); these runs "
                f"clamp their tensions at a limit for {rows[k]['infeasible_ticks']} and "
                f"{rows[k - 1]['infeasible_ticks']} ticks"
            )
    if not notes:
        return []
    return [
        (
            "p",
            "Not monotonic: "
            + "; ".join(notes)
            + ". Where the controller asks for tensions beyond the limits the loop is no "
            "longer linear and its error depends on when and how long the tensions stay "
            "clamped (an infeasible tick, see Terms), not on ωn alone: with wider limits "
            "(f_min = 1 N, f_max = 100 kN) the order of these errors changes again.",
        )
    ]


TERMS = {
    "MSC, MC": "the paper's massless-cable and massive-cable models; here the plants "
    "`massless` and `massive`.",
    "tracking error": "|p* − p|: the distance between the reference position p* and the "
    "end-effector's position p [mm]; the orientation error is reported apart.",
    "ωn": "the closed loop's natural frequency (its bandwidth): Kp = ωn², Kd = 2ζωn, "
    "Ki = κωn³ per axis [rad/s].",
    "infeasible tick": "a controller tick (1 ms) at which no cable tensions within "
    "[f_min, f_max] produce the wrench the controller asks for; the force distribution "
    "clamps them (policy `clamp`) and the EE does not get that wrench.",
    "slack event": "a cable going from taut to partly slack (some point along it carries no "
    "tension).",
    "feed-forward": "the reference acceleration's share of the commanded wrench (M p̈*), "
    "computed from the massless model as in the paper's Fig. 1.",
    "sag below the chord": "a point of a cable's distance below the straight line from its "
    "anchor to its attachment on the EE.",
}
"""Terms the report uses, defined once."""

MODEL_DOCS = "docs/model.md and docs/control.md in the cdpr source"
"""Where the equations behind every number are (the report may be read far from it)."""


def _terms() -> Block:
    return _table_block(["term", "meaning"], [[k, v] for k, v in TERMS.items()])


def _slug(title: str) -> str:
    """GitHub's anchor for a heading: lower case, spaces as '-', punctuation dropped."""
    import re

    return re.sub(r"[^\w\- ]", "", title.lower()).replace(" ", "-")


def contents(blocks: list[Block]) -> Block:
    """A table of contents of the document's sections (h2), linked to their anchors."""
    lines = [f"- [{b[1]}](#{_slug(b[1])})" for b in blocks if b[0] == "h2"]
    return ("p", "**Contents**\n\n" + "\n".join(lines))


# -- rendering --------------------------------------------------------------------------------
def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def to_markdown(blocks: list[Block], figure_link) -> str:
    """The document as Markdown; ``figure_link(path)`` gives each figure's link target."""
    out = []
    for block in blocks:
        kind = block[0]
        if kind in ("h1", "h2", "h3"):
            out.append("#" * int(kind[1]) + " " + block[1])
        elif kind == "p":
            out.append(block[1])
        elif kind == "code":
            out.append("```sh\n" + block[1] + "\n```")
        elif kind == "table":
            header, rows = block[1], block[2]
            lines = [
                "| " + " | ".join(_cell(h) for h in header) + " |",
                "|" + "---|" * len(header),
            ]
            lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
            out.append("\n".join(lines))
        elif kind == "figure":
            out.append(f"![{block[2]}]({figure_link(block[1])})\n\n*{block[2]}*")
    return "\n\n".join(out) + "\n"


STYLE = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
line-height:1.45;color:#222}table{border-collapse:collapse;margin:1em 0;font-size:.85em}
td,th{border:1px solid #ccc;padding:.3em .6em;vertical-align:top}th{background:#f3f3f3}
img{max-width:100%}pre{background:#f6f6f6;padding:.8em}"""


def to_html(blocks: list[Block]) -> str:
    """A self-contained HTML page (figures embedded), rendered from the Markdown by
    markdown-it-py (CommonMark with tables). The Markdown names each figure by a short
    placeholder that the figure's base64 data replaces in the HTML: parsing the data itself
    (megabytes of an animation) took markdown-it several seconds."""
    from markdown_it import MarkdownIt

    figures: dict[str, Path] = {}

    def embedded(path: Path) -> str:
        kind = "gif" if path.suffix == ".gif" else "png"
        placeholder = f"cdprfigure{len(figures)}x"  # base64's alphabet: kept as it is
        figures[placeholder] = path
        return f"data:image/{kind};base64,{placeholder}"

    md = MarkdownIt("commonmark").enable("table")
    tokens = md.parse(to_markdown(blocks, embedded))
    for opening, inline in zip(tokens, tokens[1:], strict=False):  # the contents' anchors
        if opening.type == "heading_open" and opening.tag == "h2":  # (GitHub adds them to .md)
            opening.attrSet("id", _slug(inline.content))
    body = md.renderer.render(tokens, md.options, {})
    for placeholder, path in figures.items():
        data = base64.b64encode(path.read_bytes()).decode()
        body = body.replace(f';base64,{placeholder}"', f';base64,{data}"')
    return (
        "<!doctype html><html><head><meta charset='utf-8'><title>cdpr reproduction</title>"
        f"<style>{STYLE}</style></head><body>\n{body}</body></html>\n"
    )


def results_json(rep: Reproduction) -> str:
    runs = []
    for outcome in rep.outcomes.values():
        r = outcome.run
        runs.append(
            {
                "group": r.group,
                "case": r.case,
                "plant": r.plant,
                "overrides": dict(r.base) | dict(r.changes),
                "summary": outcome.summary,
            }
        )
    return json.dumps(
        {
            "settings": asdict(rep.settings),
            "versions": versions(),
            "findings": [asdict(f) for f in findings(rep)],
            "runs": runs,
        },
        indent=1,
        default=str,
    )


def write_report(rep: Reproduction, out: Path, figures: list[Path]) -> list[Path]:
    """report.md, report.html and results.json in ``out``."""
    images = {p.stem: p for p in figures if p.suffix in (".png", ".gif")}
    blocks = document(rep, images)
    md = to_markdown(blocks, lambda path: path.relative_to(out).as_posix())
    page, data = to_html(blocks), results_json(rep)
    return [
        atomic_write(out / "report.md", lambda tmp: Path(tmp).write_text(md)),
        atomic_write(out / "report.html", lambda tmp: Path(tmp).write_text(page)),
        atomic_write(out / "results.json", lambda tmp: Path(tmp).write_text(data)),
    ]
