"""Compute the validation figures quoted in docs/workspace.md and print them as Markdown.

Run: python docs/workspace_validation.py   (about two minutes on one core)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1] / "tests"))
sys.path.insert(0, str(Path(__file__).parent))

from helpers import below, table  # noqa: E402
from references import irvine_symmetric_roots  # noqa: E402
from test_preflight import estimate_and_run  # noqa: E402
from test_workspace import (  # noqa: E402
    CROSS,
    free_vibration_spectrum,
    margin_against_the_linear_program,
    pott_against_the_exact_margin,
    straight_cable_frequencies,
)

import cdpr  # noqa: E402
from cdpr.cable import catenary  # noqa: E402
from cdpr.scenario import from_toml  # noqa: E402
from cdpr.workspace.frequencies import natural_modes  # noqa: E402
from cdpr.workspace.grid import statics_model  # noqa: E402
from cdpr.workspace.sag import sagging_margin  # noqa: E402

G = 9.81


def massless() -> str:
    """The exact margin against HiGHS and Pott's ICF against the exact margin (each row its
    test's: ``tests/test_workspace.py``)."""
    return table(
        ["check", "poses", "feasible", "disagreements", "largest margin difference"],
        [margin_against_the_linear_program(), pott_against_the_exact_margin()],
    )


def sagging() -> str:
    scenario = cdpr.load("paper-case1")
    rows = []
    for modes in (8, 16, 32):
        model = statics_model(scenario, scenario.make_robot(), modes)
        ee = winch = residual = 0.0
        for pose in ([20.0, 5.0], [8.0, 3.0], [34.0, 7.5], [20.0, 1.5], [3.0, 8.0]):
            pose = np.array([*pose, 0.0])
            sag = sagging_margin(model, pose, [0.0, 20 * G, 0.0], 500.0, 4000.0)
            chords = model.chords(pose)
            for i in range(4):
                exact = catenary(chords[i], sag.lengths[i], 150360.0, 4.19e-2, G)
                ee = max(ee, abs(sag.tensions[i] / exact.end_tension - 1))
                winch = max(
                    winch, abs(sag.anchor_tensions[i] / np.linalg.norm(exact.anchor_force) - 1)
                )
            residual = max(residual, sag.residual)
        rows.append([str(modes), f"{ee:.1e}", f"{winch:.1e}", f"{below(residual, 1e-10)} N"])
    return table(["modes", "EE-end tension", "winch-end tension", "wrench residual"], rows)


def irvine() -> str:
    rows = []
    for rhoA, f_min, f_max in (
        (4.19e-2, 500.0, 4000.0),
        (0.3, 20.0, 400.0),
        (0.5, 20.0, 400.0),
        (1.0, 20.0, 400.0),
    ):
        scenario = from_toml(CROSS).override(
            {"cables.rhoA": rhoA, "cables.f_min": f_min, "cables.f_max": f_max}
        )
        plant = cdpr.make_plant(scenario, "massive")
        eq = plant.equilibrium(np.array([10.0, 5.0, 0.0]))
        modes = natural_modes(plant, eq)
        horizontal = abs(eq.end_forces[0][0])
        length = eq.unstretched_lengths[0]
        span = abs(plant.model.chords(eq.pose)[0][0])
        speed = np.sqrt(horizontal * span / (rhoA * length))
        lambda2 = (rhoA * G * length / horizontal) ** 2 * 150360.0 / horizontal
        b1, b3 = irvine_symmetric_roots(lambda2, 2)
        expected = np.sort(np.array([b1, 2 * np.pi, b3]) * speed / span / (2 * np.pi))
        error = np.abs(modes.cable_frequencies[0][:3] / expected - 1)
        rows.append(
            [
                f"{rhoA:g}",
                f"{horizontal:.0f}",
                f"{lambda2:.3g}",
                f"{rhoA * G * span / (8 * horizontal):.3f}",
            ]
            + [below(e, 1e-6) for e in error]  # below 1e-6: the statics' own convergence
        )
    return table(["ρA [kg/m]", "H [N]", "λ²", "sag/span", "1st mode", "2nd", "3rd"], rows)


def massless_limit() -> str:
    """The EE's modes on quasi-static cables against straight elastic ones."""
    rows = []
    for case in ("paper-case1", "paper-case2"):
        for rhoA in (1e-6, 4.19e-2):
            scenario = cdpr.load(case).override({"cables.rhoA": rhoA})
            plant = cdpr.make_plant(scenario, "massive")
            pose = scenario.make_trajectory()(0.0)[0]
            eq = plant.equilibrium(pose)
            ours = natural_modes(plant, eq).ee_frequencies
            reference = straight_cable_frequencies(
                scenario.make_robot(), pose, eq.unstretched_lengths, 150360.0
            )
            rows.append(
                [
                    case,
                    f"{rhoA:g}",
                    ", ".join(f"{f:.4g}" for f in ours),
                    ", ".join(
                        below(abs(a / b - 1), 1e-5) if rhoA < 1e-3 else f"{a / b - 1:+.1e}"
                        for a, b in zip(ours, reference, strict=True)
                    ),
                ]
            )
    return table(["case", "ρA [kg/m]", "EE frequencies [Hz]", "vs straight elastic cables"], rows)


def spectrum() -> str:
    """The EE's free vibration (20 s, lengths held) against the linearisation (each case's
    rows its test's: ``tests/test_workspace.py``)."""
    rows = [row for case in ("paper-case1", "paper-case2") for row in free_vibration_spectrum(case)]
    return table(
        ["case", "EE coordinate", "spectrum peak [Hz]", "linearisation [Hz]", "difference"], rows
    )


def estimates() -> str:
    rows = []
    for robot, wn in ESTIMATES:
        estimate, _, run = estimate_and_run(robot, wn)
        measured = run.max_tracking_error
        rows.append(
            [
                robot,
                f"{wn:g}",
                f"{1e3 * estimate:.3g}",
                f"{1e3 * measured:.3g}",
                f"{estimate / measured:.2f}",
            ]
        )
    return table(
        ["robot", "ωn [rad/s]", "estimate [mm]", "PID on massive cables [mm]", "ratio"], rows
    )


ESTIMATES = [
    ("paper-case1", 10.0),
    ("paper-case1", 3.0),
    ("paper-case2", 10.0),
    ("paper-case2", 3.0),
    ("six-cables", 10.0),
    ("eight-cables", 10.0),
    ("three-cables-suspended", 4.0),
    ("three-cables (tutorial)", 3.0),
    ("six-cables (tutorial)", 10.0),
]
"""The robots (``test_preflight.ROBOTS``) and bandwidths [rad/s] of the estimate's table."""


if __name__ == "__main__":
    for title, make in (
        ("Massless feasibility", massless),
        ("Sagging statics against Irvine's elastic catenary (case 1, five poses)", sagging),
        ("Each cable with the EE held against Irvine–Caughey", irvine),
        ("EE modes: the massless limit", massless_limit),
        ("EE modes: free vibration", spectrum),
        ("The pre-flight PID error estimate", estimates),
    ):
        print(f"### {title}\n\n{make()}\n", flush=True)
