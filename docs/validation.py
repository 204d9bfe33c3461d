"""Compute the validation figures quoted in docs/model.md and print them as Markdown tables.

Run: python docs/validation.py   (about two minutes on one core)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1] / "tests"))

from helpers import below, table  # noqa: E402
from massive_helpers import model_for  # noqa: E402
from references import irvine_symmetric_roots  # noqa: E402
from test_massive_dynamics import free_vibration_energy  # noqa: E402

import cdpr  # noqa: E402
from cdpr.cable import catenary, unstretched_length  # noqa: E402
from cdpr.plants.equilibrium import cable_for_tension, solve_cable, static_equilibrium  # noqa: E402

MODES = [2, 4, 8, 16, 32]
EA, RHOA, G = 150360.0, 4.19e-2, 9.81


def statics() -> str:
    rows = []
    span = np.array([20.0, 0.0])
    cat = unstretched_length(span, 500.0, EA, RHOA, G)
    exact_mid = cat.positions(cat.unstretched_length / 2)
    for consistent in (True, False):
        cells = []
        for m in MODES:
            model = model_for(modes=m, consistent=consistent)
            q, st = solve_cable(model, span, cat.unstretched_length, np.zeros((m, 2)))
            mid = model.basis.shape(span, q, [0.5])[0]
            t_err = abs(np.linalg.norm(st.end_force) - 500.0) / 500.0
            s_err = abs(mid[1] - exact_mid[1]) / abs(exact_mid[1])
            cells.append(f"{t_err:.1e} / {s_err:.1e}")
        rows.append(["consistent" if consistent else "paper", *cells])
    return table(["end force", *[f"m = {m}" for m in MODES]], rows)


def equilibria() -> str:
    rows = []
    for case in ("paper-case1", "paper-case2"):
        s = cdpr.load(case)
        for consistent in (True, False):
            model = model_for(s.make_robot(), modes=8, consistent=consistent)
            pose = s.make_trajectory()(0.0)[0]
            eq = static_equilibrium(model, pose, 500.0, 4000.0)
            chords = model.chords(pose)
            worst = max(
                np.linalg.norm(
                    -eq.end_forces[i]
                    - np.array(
                        catenary(chords[i], eq.unstretched_lengths[i], EA, RHOA, G).end_force
                    )
                )
                / eq.tensions[i]
                for i in range(4)
            )
            rows.append(
                [
                    case,
                    "consistent" if consistent else "paper",
                    below(eq.residual, 1e-10),
                    f"{worst:.1e}",
                    ", ".join(f"{t:.1f}" for t in eq.tensions),
                ]
            )
    return table(
        ["case", "end force", "residual [m/s²]", "end force vs catenary", "end tensions [N]"], rows
    )


def frequencies() -> str:
    span, m = np.array([20.0, 0.0]), 16
    model = model_for(modes=m)
    length, _, st = cable_for_tension(model, span, 500.0)
    omega2, vectors = np.linalg.eig(-2 * st.jacobian)
    omega = np.sqrt(omega2.real)
    shapes = vectors.real.reshape(m, 2, -1)
    axial = (shapes[:, 0] ** 2).sum(axis=0) / (shapes**2).sum(axis=(0, 1)) > 0.5
    h = st.end_force[0]
    c = np.sqrt(h * span[0] / (RHOA * length))
    lam2 = (RHOA * G * length / h) ** 2 * EA / h
    b1, b3 = irvine_symmetric_roots(lam2, 2)
    expected = {
        "axial": np.arange(1, 4) * np.pi * np.sqrt(EA / RHOA) / length,
        "transverse (in plane)": np.array([b1, 2 * np.pi, b3]) * c / span[0],
    }
    measured = {
        "axial": np.sort(omega[axial])[:3],
        "transverse (in plane)": np.sort(omega[~axial])[:3],
    }
    rows = []
    for kind in expected:
        for k in range(3):
            e, got = expected[kind][k], measured[kind][k]
            rows.append([kind, str(k + 1), f"{e:.4f}", f"{got:.4f}", f"{got / e - 1:+.1e}"])
    return table(["family", "mode", "reference [rad/s]", "model [rad/s]", "rel. error"], rows)


def energy() -> str:
    schemes = []  # what "auto" chooses for this free vibration
    for m in (2, 4, 8, 16):
        s = cdpr.load("paper-case1").override({"simulation.duration": 1.0, "massive.modes": m})
        plant = cdpr.make_plant(s, "massive")
        plant.initial_state(np.array([22.5, 5.0, 0.0]))
        schemes.append(f"{plant.integration.scheme} × {plant.integration.substeps}")
    rows = [
        [
            "consistent",
            f"auto ({', '.join(schemes)})",
            *[f"{free_vibration_energy('consistent', m):.1e}" for m in (2, 4, 8, 16)],
        ],
        [
            "consistent",
            "8 per tick",
            *[f"{free_vibration_energy('consistent', m, 8):.1e}" for m in (2, 4, 8, 16)],
        ],
        ["paper", "auto", *[f"{free_vibration_energy('paper', m):.1e}" for m in (2, 4, 8, 16)]],
    ]
    return table(["end force", "substeps", "m = 2", "m = 4", "m = 8", "m = 16"], rows)


def convergence(case: str) -> str:
    s = cdpr.load(case)
    rows = []
    for end_force in ("consistent", "paper"):
        cells = []
        for m in MODES:
            r = cdpr.simulate(
                s.override({"massive.modes": m, "massive.end_force": end_force}), "massive"
            )
            cells.append(f"{1e3 * r.max_tracking_error:.3f}")
        rows.append([end_force, *cells])
    return table(["end force", *[f"m = {m}" for m in MODES]], rows)


def limits_and_steps() -> str:
    s = cdpr.load("paper-case1")
    massless = cdpr.simulate(s, "massless")
    rows = []
    for law in ("exact", "paper"):
        light = cdpr.simulate(
            s.override({"cables.rhoA": RHOA / 1000, "massive.modes": 2, "massive.length_law": law}),
            "massive",
        )
        diff = np.abs(light.pose[:, :2] - massless.pose[:, :2]).max()
        rows.append(
            [f"ρA/1000, m = 2, {law} length law: EE path vs massless", f"{1e3 * diff:.3f} mm"]
        )
    for case in ("paper-case1", "paper-case2"):
        c = cdpr.load(case)
        auto = cdpr.simulate(c, "massive")
        sub = auto.metadata["integration"]["substeps"]
        rk4 = auto.metadata["integration"]["notes"]["rk4_substeps"]
        fine = cdpr.simulate(
            c.override({"massive.integrator": "rk4", "simulation.substeps": 8 * rk4}), "massive"
        )
        rows.append(
            [
                f"{case}: automatic step ({auto.metadata['integration']['scheme']}, {sub} per "
                f"tick) vs RK4 with {8 * rk4} substeps",
                f"path {np.abs(auto.pose[:, :2] - fine.pose[:, :2]).max():.1e} m, "
                f"end tensions {np.abs(auto.tensions_end - fine.tensions_end).max():.1e} N",
            ]
        )
    return table(["check", "measured"], rows)


def integrators() -> str:
    rows = []
    for case, modes, integrator in (
        ("paper-case2", 8, "auto"),
        ("paper-case2", 16, "auto"),
        ("paper-case1", 16, "auto"),
    ):
        s = cdpr.load(case).override({"massive.modes": modes, "massive.integrator": integrator})
        auto = cdpr.simulate(s, "massive")
        info = auto.metadata["integration"]
        fine = cdpr.simulate(s.override({"simulation.substeps": 64}), "massive")
        rows.append(
            [
                f"{case}, m = {modes}",
                f"{info['scheme']} × {info['substeps']} "
                f"(RK4 would need {info['notes']['rk4_substeps']})",
                f"{np.abs(auto.pose[:, :2] - fine.pose[:, :2]).max():.1e} m",
                f"{1e3 * np.abs(auto.tensions_end - fine.tensions_end).max():.2f} mN",
                f"{abs(auto.max_tracking_error / fine.max_tracking_error - 1):.1e}",
            ]
        )
    return table(
        [
            "closed loop",
            "automatic scheme × steps per tick",
            "path",
            "end tensions",
            "max error (relative)",
        ],
        rows,
    )


def energy_by_scheme() -> str:
    rows = []
    for scheme, steps in (("etdrk4", 1), ("etdrk4", 4), ("rk4", "auto")):
        s = cdpr.load("paper-case2").override(
            {"simulation.duration": 1.0, "massive.integrator": scheme, "simulation.substeps": steps}
        )
        plant = cdpr.make_plant(s, "massive")
        y = plant.initial_state(s.make_trajectory()(0.0)[0])
        y[0] += 0.0125
        lengths = plant.initial_lengths
        e0 = sum(plant.energy(y, lengths).values())
        drift = 0.0
        for _ in range(1000):
            y = plant.advance_lengths(y, lengths)
            drift = max(drift, abs(sum(plant.energy(y, lengths).values()) - e0) / abs(e0))
        rows.append([scheme, str(plant.integration.substeps), f"{drift:.1e}"])
    return table(["scheme", "steps per tick", "largest relative energy drift"], rows)


def waypoints() -> str:
    """Closed splines through n points of a 2.5 m circle: errors of length, radius, curvature,
    and of u(s) against the exact arc length."""
    from cdpr.trajectory import WaypointPath

    rows = []
    radius, centre = 2.5, np.array([20.0, 5.0])
    for n in (16, 32, 64, 128):
        angles = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        points = centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])
        path = WaypointPath(tuple(map(tuple, points)), closed=True, interpolation="spline")
        s = np.linspace(0.0, path.length, 4000)
        position, _, curvature = path.evaluate(s, np.ones_like(s), np.zeros_like(s))
        inverse = np.abs(path.arc_length(path.parameter(s)) - s).max() / path.length
        rows.append(
            [
                str(n),
                f"{abs(path.length / (2 * np.pi * radius) - 1):.1e}",
                f"{np.abs(np.linalg.norm(position - centre, axis=1) - radius).max():.1e}",
                f"{np.abs(radius * np.linalg.norm(curvature, axis=1) - 1).max():.1e}",
                below(inverse, 1e-15),
            ]
        )
    return table(
        ["points", "length (rel.)", "radius [m]", "curvature (rel.)", "S(u(s)) − s (rel.)"], rows
    )


if __name__ == "__main__":
    for title, block in [
        ("Statics, 20 m cable at 500 N (end-tension / mid-span sag error vs catenary)", statics),
        ("Robot start equilibria, m = 8", equilibria),
        ("Small oscillations, 20 m cable at 500 N, ends fixed", frequencies),
        ("Energy drift, free vibration 1 s after a 5 cm release, c = 0", energy),
        (
            "Closed loop, case 1, max tracking error [mm] versus m",
            lambda: convergence("paper-case1"),
        ),
        (
            "Closed loop, case 2, max tracking error [mm] versus m",
            lambda: convergence("paper-case2"),
        ),
        ("Limits and steps", limits_and_steps),
        ("Integrators: automatic choice against 64 RK4 substeps", integrators),
        ("Energy by scheme: case 2, free vibration 1 s after a 12.5 mm release", energy_by_scheme),
        ("Waypoint splines through points of a circle", waypoints),
    ]:
        print(f"### {title}\n\n{block()}\n", flush=True)
