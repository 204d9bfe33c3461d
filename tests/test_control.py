"""Controllers that compensate cable mass: their claims on the massive plant (max EE error over
the run, default plant, tension limits 500/4000 N), with model mismatch, on another robot, and
their end-force models against the plant's own statics and dynamics."""

import functools
from pathlib import Path

import numpy as np
import pytest
from helpers import as_printed, assert_same_run, e_notation, flat_text, table_cells
from massive_helpers import model_for, random_state

import cdpr
from cdpr.controllers.compensated import static_parts
from cdpr.geometry.planar import perp
from cdpr.plants.massive_model import CableInput
from cdpr.plants.massive_reference import accelerations, end_force_parts

SIX_CABLES = Path(__file__).parents[1] / "examples" / "gallery" / "six-cables.toml"
KINDS = ("pid", "compensated", "model-based")


def run(case, kind, wn, plant="massive", **changes):
    scenario = cdpr.load(case).override(
        {"controller.kind": kind, "controller.natural_frequency": wn} | changes
    )
    return cdpr.simulate(scenario, plant)


# the targets, and what was measured when the test was written (margin = target/measured)
TARGETS = [
    ("compensated", "paper-case1", 3.0, 3e-3, 2.57e-3),
    ("compensated", "paper-case1", 10.0, 1e-3, 0.83e-3),
    ("compensated", "paper-case2", 3.0, 0.5e-3, 0.027e-3),
    ("compensated", "paper-case2", 10.0, 0.1e-3, 0.0074e-3),
    ("model-based", "paper-case1", 3.0, 0.05e-3, 0.018e-3),
    ("model-based", "paper-case1", 10.0, 0.05e-3, 0.022e-3),
    ("model-based", "paper-case2", 3.0, 0.05e-3, 0.017e-3),
    ("model-based", "paper-case2", 10.0, 0.05e-3, 0.014e-3),
]


@pytest.mark.parametrize("law", ["paper", "exact"])
@pytest.mark.parametrize("kind, case, wn, target, measured", TARGETS)
def test_compensating_controllers_meet_their_targets_on_the_massive_plant(
    kind, case, wn, target, measured, law
):
    """Under either length law of the plant (``massive.length_law``): each controller inverts
    the law the plant applies (measured with the exact law: 2.707, 0.869, 0.028, 0.0076 mm
    compensated; 0.018, 0.022, 0.017, 0.014 mm model-based)."""
    result = run(case, kind, wn, **{"massive.length_law": law})
    assert result.metadata["engine"] == "compiled"
    assert result.max_tracking_error <= target
    assert result.infeasible_ticks == 0
    # the PID, designed for massless cables, misses by far (the problem being solved)
    assert pid_error(case, wn, law) > 20 * measured
    # and both are what docs/control.md's length-law table prints
    assert_documented(result.max_tracking_error, documented_errors()[law, kind, case, wn])
    assert_documented(pid_error(case, wn, law), documented_errors()[law, "pid", case, wn])
    # the accuracy table prints this target (its figures: tests/test_control_tables.py)
    assert documented_targets()[kind, case, wn] == f"{1e3 * target:g}"


CONTROL_MD = Path(__file__).parents[1] / "docs" / "control.md"
COLUMNS = [("paper-case1", 3.0), ("paper-case1", 10.0), ("paper-case2", 3.0), ("paper-case2", 10.0)]


@functools.cache
def documented_errors() -> dict:
    """docs/control.md's length-law table: {(law, kind, case, ωn): the figure as printed
    [mm]}, for the rows of a plain controller kind (not the "told" ones)."""
    figures = {}
    for line in CONTROL_MD.read_text().splitlines():
        cells = table_cells(line)
        if len(cells) == 6 and cells[0] in ("paper", "exact") and cells[1].count("`") == 2:
            if cells[1].startswith("`") and cells[1].endswith("`"):
                for column, cell in zip(COLUMNS, cells[2:], strict=True):
                    figures[(cells[0], cells[1].strip("`"), *column)] = cell.removesuffix(" mm")
    assert len(figures) == 2 * 3 * 4, sorted(figures)  # both laws, three kinds, four columns
    return figures


@functools.cache
def documented_targets() -> dict:
    """The targets docs/control.md's accuracy table prints, "(≤ 3)": {(kind, case, ωn): the
    target as printed [mm]}."""
    targets = {}
    for line in CONTROL_MD.read_text().splitlines():
        cells = table_cells(line)
        if len(cells) == 5 and cells[0].endswith(" (target)"):
            kind = cells[0].removesuffix(" (target)").strip("`")
            for column, cell in zip(COLUMNS, cells[1:], strict=True):
                targets[(kind, *column)] = cell.rpartition("(≤ ")[2].removesuffix(")")
    assert len(targets) == 2 * 4, sorted(targets)
    return targets


@functools.cache
def documented_told() -> dict:
    """docs/control.md's "told" rows of the length-law table: {(plant's law, kind, law told,
    case, ωn): the figure as printed [mm]}."""
    figures = {}
    for line in CONTROL_MD.read_text().splitlines():
        cells = table_cells(line)
        if len(cells) == 6 and cells[0] in ("paper", "exact") and ", told " in cells[1]:
            kind, told = cells[1].split(", told ")
            for column, cell in zip(COLUMNS, cells[2:], strict=True):
                figures[(cells[0], kind.strip("`"), told, *column)] = cell.removesuffix(" mm")
    assert len(figures) == 2 * 2 * 4, sorted(figures)  # both laws, two kinds, four columns
    return figures


def assert_documented(value: float, figure: str) -> None:
    """``value`` [m] is the documented ``figure`` [mm] to half a unit of its last digit."""
    assert as_printed(1e3 * value, figure), f"{1e3 * value:.6g} mm, documented {figure}"


@functools.cache
def pid_error(case: str, wn: float, law: str) -> float:
    """The PID's maximum error on the massive plant [m] (once per worker for all kinds)."""
    return run(case, "pid", wn, **{"massive.length_law": law}).max_tracking_error


@pytest.mark.parametrize("kind", ["compensated", "model-based"])
@pytest.mark.parametrize("plant_law, controller_law", [("exact", "paper"), ("paper", "exact")])
def test_a_controller_that_inverts_the_other_length_law_misses(kind, plant_law, controller_law):
    """Why the controllers follow the plant's law: stated wrongly
    (``controller.model.length_law``), the command is off by about T²/EA per cable and case 1
    at ωn = 3 misses by 73.5 / 72.7 mm (an exact plant) and 159 / 347 mm (a paper plant), where
    the right law gives 2.6–2.7 mm and 0.018 mm: docs/control.md's "told" rows, each figure as
    printed (model-based on an exact plant, case 1 at ωn = 3, measured 72.650034 mm: 3e-5 mm
    above the edge of its rounding, far more than the engines' round-off). On an exact plant
    the told controllers are worse than the PID in case 2 (37.8 against 21.1 mm at ωn = 3,
    5.2 against 2.75 mm at ωn = 10). The independent lumped-mass plant's 73.5 and 75.0 mm that
    the document quotes were measured outside the project and are not rechecked here."""
    for case, wn in COLUMNS:
        wrong = run(
            case,
            kind,
            wn,
            **{"massive.length_law": plant_law, "controller.model.length_law": controller_law},
        )
        figure = documented_told()[plant_law, kind, controller_law, case, wn]
        assert_documented(wrong.max_tracking_error, figure)
        if plant_law == "exact" and case == "paper-case2":
            assert wrong.max_tracking_error > pid_error(case, wn, plant_law)


def test_inverting_the_other_length_law_misses_by_about_T2_over_EA():
    """docs/control.md's "about T²/EA per cable" at 2000 N, worked through the laws
    (``cdpr.cable.commanded_length``) for a straight cable of any chord: the controller wants
    the length that carries T, L = l/(1 + T/EA), and commands what gives it under the law it
    is told; the plant sets the length of that command under its own. And the paper's law's
    extra "≈ 100 N at 4000 N" (T²/EA = 106 N, to the hundred)."""
    from cdpr.cable import commanded_length

    EA, chord, T = cdpr.load("paper-case1").cables.EA, 20.0, 2000.0
    wanted = commanded_length(T, chord, EA, "exact")
    command = {"paper": EA * (1 - wanted / chord), "exact": EA * (chord / wanted - 1)}  # told
    carried = {
        plant_law: EA * (chord / commanded_length(command[told], chord, EA, plant_law) - 1)
        for plant_law, told in (("exact", "paper"), ("paper", "exact"))
    }
    less, more = T - carried["exact"], carried["paper"] - T
    assert less == pytest.approx(T**2 / (EA + T), rel=1e-9)
    assert more == pytest.approx(T**2 / (EA - T), rel=1e-9)
    assert (
        f"misses by about T²/EA per cable ({T**2 / EA:.1f} N at 2000 N: the cable carries "
        f"T²/(EA + T) = {less:.1f} N less on an exact-law plant, T²/(EA − T) = {more:.1f} N more "
        "on a paper-law one)" in flat_text(CONTROL_MD)
    )
    extra = 4000.0**2 / EA
    assert f"(≈ {round(extra, -2):.0f} N more at 4000 N)" in flat_text(CONTROL_MD)


@pytest.mark.parametrize("quantity", ["EA", "rhoA"])
@pytest.mark.parametrize("error", [-0.01, 0.01])
def test_the_model_based_controller_tolerates_one_percent_model_error(quantity, error):
    """±1 % in the controller's EA or ρA: at most 1.5 mm in case 1 at ωn = 5 (measured
    0.42–0.89 mm)."""
    value = getattr(cdpr.load("paper-case1").cables, quantity) * (1 + error)
    result = run("paper-case1", "model-based", 5.0, **{f"controller.model.{quantity}": value})
    assert result.max_tracking_error <= 1.5e-3


@pytest.mark.parametrize("kind", ["compensated", "model-based"])
@pytest.mark.parametrize(
    "case, law", [("paper-case1", "paper"), ("paper-case2", "paper"), ("paper-case1", "exact")]
)
def test_the_compiled_steps_equal_their_readable_faces(kind, case, law):
    s = cdpr.load(case).override(
        {
            "controller.kind": kind,
            "controller.natural_frequency": 3.0,
            "simulation.duration": 0.6,
            "massive.length_law": law,
        }
    )
    fast, slow = cdpr.simulate(s, "massive"), cdpr.simulate(s, "massive", engine="python")
    assert (fast.metadata["engine"], slow.metadata["engine"]) == ("compiled", "python")
    assert fast.metadata["controller"] == kind
    # round-off, measured over the six runs at most 6.6e-13 (a velocity), tensions 4.2e-10 N,
    # poses 7.3e-14 m: bounds 15, 24 and 14 times that, as docs/control.md states them
    assert_same_run(fast, slow, SAME_ARRAYS, pose_tol=SAME_POSES)
    assert worst_tension_difference(fast, slow) <= SAME_TENSIONS
    poses, arrays, tensions = (e_notation(b) for b in (SAME_POSES, SAME_ARRAYS, SAME_TENSIONS))
    assert (
        f"poses to {poses} m, every recorded array to {arrays} in SI units and the tensions to "
        f"{tensions} N" in flat_text(CONTROL_MD)
    )


SAME_POSES, SAME_ARRAYS, SAME_TENSIONS = 1e-12, 1e-11, 1e-8
"""The compiled and readable steps' runs agree: poses [m], every array [SI], tensions [N]."""


def worst_tension_difference(a, b) -> float:
    """The largest difference between two runs' recorded tensions [N]."""
    names = ("tensions_commanded", "tensions_end", "tensions_min", "tensions_max")
    return max(np.abs(getattr(a, n) - getattr(b, n)).max(initial=0.0) for n in names)


def test_the_compensated_controller_without_terms_is_the_pid():
    s = cdpr.load("paper-case1").override({"controller.natural_frequency": 3.0})
    none = cdpr.simulate(
        s.override({"controller.kind": "compensated", "controller.terms": []}), "massive"
    )
    pid = cdpr.simulate(s, "massive")
    # round-off: the two controllers form the same demand in another order of operations;
    # measured at most 4.8e-11 (a velocity), tensions 3.2e-8 N, poses 1.03e-12 m: bounds about
    # 10 times that (the poses' as docs/control.md states it)
    poses = 1e-11
    assert_same_run(none, pid, 5e-10, pose_tol=poses)
    assert worst_tension_difference(none, pid) <= 3e-7
    stated = f"(the same run: poses to {e_notation(poses)} m, a bound about 10"
    assert stated in flat_text(CONTROL_MD)


def test_on_massless_cables_the_midpoint_term_alone_removes_the_hold_error():
    """The PID holds its force over the tick; evaluated for the middle of the tick the same
    demand tracks 0.023 mm instead of 3.9 mm on the massless plant (case 1, ωn = 3): the
    figure as docs/control.md prints it (measured 0.02286 mm)."""
    pid = run("paper-case1", "pid", 3.0, plant="massless")
    mid = run(
        "paper-case1", "compensated", 3.0, plant="massless", **{"controller.terms": ["midpoint"]}
    )
    assert mid.max_tracking_error < 0.1 * pid.max_tracking_error
    mm = 1e3 * mid.max_tracking_error
    assert f"the compensated controller tracks massless cables to {mm:.3f} mm" in flat_text(
        CONTROL_MD
    )


def toward_massless(case, k):
    """The controller's model of the cables k times stiffer and k times lighter."""
    cables = cdpr.load(case).cables
    return {"controller.model.EA": cables.EA * k, "controller.model.rhoA": cables.rhoA / k}


@functools.cache
def documented_limit_table() -> dict:
    """docs/control.md's table of the model taken toward the massless limit: {(case, kind):
    (the PID's figure or "", {k: figure})} as printed [mm]."""
    rows = {}
    for line in CONTROL_MD.read_text().splitlines():
        cells = [cell.removesuffix(" mm") for cell in table_cells(line)]
        if len(cells) == 5 and cells[0].startswith("case ") and cells[0].endswith("`"):
            case, kind = cells[0].split(", ")
            key = (f"paper-case{case[-1]}", kind.strip("`"))
            rows[key] = (cells[1], dict(zip((10, 100, 1000), cells[2:], strict=True)))
    assert len(rows) == 4, rows
    return rows


@pytest.mark.parametrize("kind", ["compensated", "model-based"])
@pytest.mark.parametrize("case", ["paper-case1", "paper-case2"])
def test_toward_the_massless_limit_the_model_error_falls_like_1_over_k(kind, case):
    """On the massless plant the cables' true model over-compensates (weight, sag and the
    length law's T²/EA that this plant does not have); the model k times stiffer and lighter
    misses k times less, and at k = 1000 both controllers beat the PID: docs/control.md's
    table, each figure to one unit of its last digit."""
    pid_figure, figures = documented_limit_table()[case, kind]
    pid = run(case, "pid", 3.0, plant="massless").max_tracking_error
    assert bool(pid_figure) == (kind == "compensated")  # the PID's cell: on compensated rows
    if pid_figure:
        assert_documented(pid, pid_figure)
    errors = {}
    for k, figure in figures.items():
        result = run(case, kind, 3.0, plant="massless", **toward_massless(case, k))
        assert result.infeasible_ticks == 0
        errors[k] = result.max_tracking_error
        assert_documented(errors[k], figure)
    # like 1/k, then less as it nears what the mid-tick demand leaves
    assert 8 < errors[10] / errors[100] < 12.5 and 7 < errors[100] / errors[1000] < 12.5
    assert errors[1000] < 0.05 * pid
    if (case, kind) == ("paper-case2", "model-based"):
        slowed = f"{errors[100] / errors[1000]:.1f} times from k = 100 to 1000"
        assert slowed in flat_text(CONTROL_MD), slowed


def test_on_the_massless_plant_the_true_model_over_compensates():
    true = [
        1e3 * run("paper-case1", kind, 3.0, plant="massless").max_tracking_error
        for kind in ("compensated", "model-based")
    ]
    assert (
        "the compensated and model-based controllers miss by "
        f"{true[0]:.0f} and {true[1]:.0f} mm in case 1 at ωn = 3" in flat_text(CONTROL_MD)
    )


@pytest.mark.parametrize(
    "kind, wn, target",
    [
        ("compensated", 3.0, 1.5e-3),
        ("model-based", 3.0, 0.05e-3),
        ("compensated", 10.0, 0.3e-3),
        ("model-based", 10.0, 0.05e-3),
    ],
)
@pytest.mark.parametrize("law", ["paper", "exact"])
def test_on_another_robot(kind, wn, target, law):
    """Six cables, 30 × 15 m, a 2.5 m circle (examples/gallery/six-cables.toml), under either
    length law: the PID misses by 205 mm (ωn = 3) and 24 mm (ωn = 10); measured 0.85 / 0.029 /
    0.19 / 0.018 mm with the paper's law."""
    s = cdpr.load(SIX_CABLES).override(
        {"controller.kind": kind, "controller.natural_frequency": wn, "massive.length_law": law}
    )
    result = cdpr.simulate(s, "massive")
    assert result.max_tracking_error <= target and result.infeasible_ticks == 0


def test_the_six_cable_robots_figures():
    """docs/control.md's sentence on the six-cable robot (the paper's length law)."""

    def mm(kind, wn):
        s = cdpr.load(SIX_CABLES).override(
            {"controller.kind": kind, "controller.natural_frequency": wn}
        )
        return 1e3 * cdpr.simulate(s, "massive").max_tracking_error

    pid, comp, mb = ([mm(kind, wn) for wn in (3.0, 10.0)] for kind in KINDS)
    assert (
        f"the PID misses by {pid[0]:.0f} mm (ωn = 3) and {pid[1]:.0f} mm (ωn = 10); `compensated` "
        f"{comp[0]:.2f} and {comp[1]:.2f} mm, `model-based` {mb[0]:.3f} and {mb[1]:.3f} mm, no "
        "infeasible tick" in flat_text(CONTROL_MD)
    )


def test_the_static_end_force_model_is_the_plants_equilibrium():
    """The compensated controller's end force (static consistent end force with the
    linearised sag) at the start equilibrium's lengths and tensions against the plant's own
    exact statics, relative to the largest end force: docs/control.md's figures as printed
    (measured 2.854e-7 in case 1, 1.791e-8 in case 2: the linearisation, not round-off)."""
    gaps = []
    for case in ("paper-case1", "paper-case2"):
        s = cdpr.load(case)
        plant = cdpr.make_plant(s, "massive")
        pose = s.make_trajectory()(0.0)[0]
        eq = plant.equilibrium(pose)
        model = plant.model
        q0 = model.chords(pose)
        L = eq.unstretched_lengths
        tau = model.cable.EA * (np.linalg.norm(q0, axis=1) / L - 1)
        P, Q, R = static_parts(
            model.cable.EA, model.cable.rhoA, model.gravity, model.basis, q0, L, tau, True
        )
        force = P / L[:, None] + Q + R * L[:, None]
        exact = -eq.end_forces  # the force on the cable end
        gaps.append(np.abs(force - exact).max() / np.abs(exact).max())
    assert (
        f"this model is within {e_notation(gaps[0], 1)} (case 1) and {e_notation(gaps[1], 1)} "
        "(case 2) of the plant's "
        "exact statics" in flat_text(CONTROL_MD)
    )


def test_the_consistent_end_force_is_affine_in_one_over_length():
    """G(L) = P/L + Q + R L (the model-based controller's inversion) reproduces the plant's
    right-hand side exactly for taut cables, with damping and moving cables."""
    model = model_for(modes=6, damping=0.3, tension_only=False)
    rng = np.random.default_rng(1)
    for _ in range(5):
        y = random_state(model, rng, spread=1e-3)
        L = np.linalg.norm(model.chords(y[:3]), axis=1) * rng.uniform(0.998, 0.9995, model.n)
        ydot, F = accelerations(model, y, L, CableInput.LENGTH)
        r = model.robot.attachment_vectors(y[:3])
        q0dd = ydot[3:5] + ydot[5] * perp(r) - y[5] ** 2 * r
        G = F - (model.cable.rhoA * L * model.basis.end_mass_fraction)[:, None] * q0dd
        P, Q, R = end_force_parts(model, y)
        predicted = P / L[:, None] + Q + R * L[:, None]
        assert np.abs(predicted - G).max() <= 1e-12 * np.abs(G).max()


def test_the_compiled_end_force_models_equal_the_readable_ones():
    from cdpr.kernels import inversion

    model = model_for(modes=5, damping=0.2)
    rng = np.random.default_rng(4)
    y = random_state(model, rng, spread=1e-4)
    sc = inversion.make_scratch(model.n)
    inversion.geometry(y[:3], model.robot.anchors, model.robot.attachments, sc)
    inversion.end_force_parts(y, model.params, sc)
    for got, expected in zip((sc.P, sc.Q, sc.R), end_force_parts(model, y), strict=True):
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-9)
    L = np.linalg.norm(sc.q0, axis=1) * 0.999
    tau = rng.uniform(800, 3000, model.n)
    b = model.basis
    kpi_cos = np.ascontiguousarray(b.k_pi[:, None] * b.cos_table)
    c = model.cable
    inversion.static_parts(
        c.EA, c.rhoA, model.gravity, b.k_pi, b.end_sign, kpi_cos, b.weights, L, tau, True, sc
    )
    expected = static_parts(c.EA, c.rhoA, model.gravity, b, sc.q0, L, tau, True)
    for got, want in zip((sc.P, sc.Q, sc.R), expected, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)


def test_the_readmes_headline_figures():
    """Case 1, ωn = 3 rad/s, massive cables: the README's opening and its table of kinds."""
    pid, comp, mb = (1e3 * run("paper-case1", kind, 3.0).max_tracking_error for kind in KINDS)
    path = Path(__file__).parents[1] / "README.md"
    assert (
        f"where the paper's PID misses by {pid:.0f} mm on heavy cables, they track to "
        f"{comp:.1f} mm and {mb:.3f} mm" in flat_text(path)
    )
    rows = {line.split(" | ")[0]: line for line in path.read_text().splitlines()}
    for kind, figure in zip(KINDS, (f"{pid:.0f}", f"{comp:.1f}", f"{mb:.3f}"), strict=True):
        assert f"| {figure} mm |" in rows[f"| `{kind}`"], kind  # the table of kinds
