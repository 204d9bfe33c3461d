"""The science of the reproduction: the paper's findings, what we measured, and verdicts.

Thresholds come from the paper (its 10 mm and 20 cm) and limits from the runs themselves.
"""

from __future__ import annotations

from dataclasses import dataclass

from .plan import CASES, PLANTS, SPEC_ERROR, Reproduction

PAPER_CASE1_MASSIVE = 0.20
"""The paper's case-1 finding with massive cables: more than 20 cm of tracking error [m]."""

GENERAL_GROWTH = 1.0
"""The growth of the error from massless to massive cables [-] (b/a − 1) at which the
paper's implicit finding holds for another controller designed for massless cables: its
error at least doubles, as the paper's controller's grows from below 1 cm to above 20 cm."""


def generality_verdict(growth: float) -> str:
    """The implicit finding's verdict from another massless-designed controller's growth of
    the error on massive cables [-]: "agrees" if it at least doubles, "differs" if it does not
    grow, "partly" between (it depends on the controller)."""
    if growth >= GENERAL_GROWTH:
        return "agrees"
    return "partly" if growth > 0 else "differs"


@dataclass(frozen=True)
class Finding:
    """A statement of the paper, what we measured, and the verdict."""

    paper: str
    ours: str
    verdict: str  # "agrees", "partly", "differs"


def mm(x: float) -> str:
    return f"{1e3 * x:.1f} mm"


def ratio(rep: Reproduction, case: str) -> float:
    """Massive over massless maximum tracking error at the named setting [-]."""
    return (
        rep.named(case, "massive").summary["max_tracking_error"]
        / rep.named(case, "massless").summary["max_tracking_error"]
    )


def pid_rule_bandwidth(rep: Reproduction) -> float | None:
    """Lowest scanned bandwidth without feed-forward meeting the 10 mm spec in both cases."""
    for wn in rep.settings.pid_bandwidths:
        if all(
            rep.summary(
                "pid",
                case,
                "massless",
                **{"controller.natural_frequency": wn, "controller.feedforward": False},
            )["max_tracking_error"]
            < SPEC_ERROR
            for case in CASES
        ):
            return wn
    return None


def findings(rep: Reproduction) -> list[Finding]:
    s = rep.settings
    out = []
    e = {(c, p): rep.named(c, p).summary for c in CASES for p in PLANTS}
    msc = [e[c, "massless"]["max_tracking_error"] for c in CASES]
    out.append(
        Finding(
            "With massless cables the maximum tracking error stays below 10 mm "
            "(gains tuned for it).",
            f"massless: {mm(msc[0])} (case 1), {mm(msc[1])} (case 2) at ωn = "
            f"{s.natural_frequency:g} rad/s with feed-forward.",
            "agrees" if max(msc) < SPEC_ERROR else "differs",
        )
    )
    mc1 = e["paper-case1", "massive"]["max_tracking_error"]
    out.append(
        Finding(
            "Case 1 with massive cables and the same controller: the maximum error grows from less "
            "than 1 cm to more than 20 cm.",
            f"massive: {mm(mc1)}, {ratio(rep, 'paper-case1'):.0f}× the massless error.",
            "agrees"
            if mc1 > PAPER_CASE1_MASSIVE and msc[0] < SPEC_ERROR
            else ("partly" if ratio(rep, "paper-case1") >= 10 else "differs"),
        )
    )
    c1 = e["paper-case1", "massive"]
    f_min = rep.named("paper-case1", "massive").result.limits[0]
    at_min = c1["tension_commanded_min"] <= f_min + 1e-6
    out.append(
        Finding(
            "Case 1: the cable forces change considerably, oscillate and reach the lower limit.",
            f"commanded tensions {c1['tension_commanded_min']:.0f}–"
            f"{c1['tension_commanded_max']:.0f} N"
            f" (massless {e['paper-case1', 'massless']['tension_commanded_min']:.0f}–"
            f"{e['paper-case1', 'massless']['tension_commanded_max']:.0f} N); at a limit for "
            f"{c1['time_at_limits']:.2f} s; actual end tensions "
            f"{c1['tension_end_min']:.0f}–{c1['tension_end_max']:.0f} N.",
            "agrees" if at_min and c1["time_at_limits"] > 0 else "differs",
        )
    )
    r1, r2 = ratio(rep, "paper-case1"), ratio(rep, "paper-case2")
    out.append(
        Finding(
            "Case 2 (the robot scaled by 1/4) is much closer to the massless behaviour.",
            f"massive/massless error ratio {r2:.1f} in case 2 against {r1:.1f} in case 1; massive "
            f"error {mm(e['paper-case2', 'massive']['max_tracking_error'])}.",
            "agrees" if r2 < 0.5 * r1 else "differs",
        )
    )
    wn = pid_rule_bandwidth(rep)
    if wn is not None:
        a = rep.summary(
            "pid",
            "paper-case1",
            "massless",
            **{"controller.natural_frequency": wn, "controller.feedforward": False},
        )
        b = rep.summary(
            "pid",
            "paper-case1",
            "massive",
            **{"controller.natural_frequency": wn, "controller.feedforward": False},
        )
        change = b["max_tracking_error"] / a["max_tracking_error"] - 1
        out.append(
            Finding(
                "(Implicit) The deterioration is a property of massive cables under a controller "
                "designed for massless ones.",
                "it depends on the controller: a PID without feed-forward tuned by the "
                f"paper's rule "
                f"(ωn = {wn:g} rad/s) gives {mm(a['max_tracking_error'])} massless and "
                f"{mm(b['max_tracking_error'])} massive in case 1 ({100 * change:+.0f} %).",
                generality_verdict(change),
            )
        )
    return out
