"""Workspace maps: the exact massless feasibility against a linear program, the sagging
cables' statics against Irvine's elastic catenary, the natural frequencies against
Irvine–Caughey, the massless-cable limit and a free-vibration run; the map as a dataset."""

from pathlib import Path

import numpy as np
import pytest
from helpers import DOCS, assert_documented_row, below, flat_text, rounded_up, table_cells
from references import irvine_symmetric_roots, lp_margin, spectrum_peaks
from scipy.linalg import eigh

import cdpr
from cdpr.cable import catenary
from cdpr.robot import Robot
from cdpr.scenario import from_toml
from cdpr.workspace import tension_margin
from cdpr.workspace.frequencies import natural_modes, own_modes
from cdpr.workspace.grid import default_step, evaluate_poses
from cdpr.workspace.sag import sagging_margin

G = 9.81
SIX_CABLES = Path(__file__).parents[1] / "examples" / "gallery" / "six-cables.toml"

CROSS = """
name = "cross"
description = "Two horizontal and two vertical cables: Irvine's cable twice"
[robot]
anchors = [[0.0, 4.9], [20.0, 5.1], [10.1, 10.0], [9.9, 0.0]]
attachments = [[-0.25, -0.1], [0.25, 0.1], [0.1, 0.25], [-0.1, -0.25]]
mass = 20.0
inertia = 0.833
[cables]
EA = 150360.0
rhoA = 4.19e-2
f_min = 500.0
f_max = 4000.0
[trajectory]
path = "line"
start = [10.0, 5.0]
end = [10.5, 5.0]
v_max = 1.0
a_max = 1.0
j_max = 1.0
"""


def random_robot(rng, n):
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    anchors = np.column_stack([10 * np.cos(angles), 6 * np.sin(angles)])
    return Robot(anchors, rng.uniform(-0.5, 0.5, (n, 2)), 20.0, 1.0)


def margin_against_the_linear_program() -> list[str]:
    """1200 poses of 240 random robots with 3 to 8 cables, random wrenches: the exact margin
    against HiGHS pose by pose, as docs/workspace.md's table row (poses, feasible,
    disagreements, largest margin difference [N])."""
    rng = np.random.default_rng(1)
    disagreements, feasible, worst, poses = 0, 0, 0.0, 0
    for _ in range(240):
        robot = random_robot(rng, int(rng.integers(3, 9)))
        pose = np.column_stack(
            [rng.uniform(-4, 4, 5), rng.uniform(-3, 3, 5), rng.uniform(-0.3, 0.3, 5)]
        )
        W = np.array([robot.structure_matrix(p) for p in pose])
        w = np.column_stack(
            [rng.normal(0, 300, 5), 20 * G + rng.normal(0, 300, 5), rng.normal(0, 50, 5)]
        )
        counts = against_the_linear_program(W, w, 100.0, 3000.0, 1e-7)
        disagreements, feasible = disagreements + counts[0], feasible + counts[1]
        worst, poses = max(worst, counts[2]), poses + len(w)
    return [
        "against HiGHS (`scipy.optimize.linprog`), random robots, n = 3…8",
        str(poses),
        str(feasible),
        str(disagreements),
        f"{below(worst, MARGIN_ROUND_OFF)} N",
    ]


MARGIN_ROUND_OFF = 1e-8
"""The bound [N] the margin's difference from HiGHS's stays under (measured 1.4e-10 N here,
8.5e-10 N on another 2000 poses; HiGHS's own feasibility tolerance is 1e-7)."""


def test_the_massless_margin_is_the_linear_programs_on_random_robots():
    """Feasibility agrees everywhere with HiGHS and the margin to ``MARGIN_ROUND_OFF``; the
    tensions at the margin hold the wrench within the shrunk limits; docs/workspace.md's row
    is this one."""
    cells = margin_against_the_linear_program()
    assert int(cells[2]) > 100 and cells[3] == "0"  # both outcomes are well represented
    assert cells[4] == f"< {MARGIN_ROUND_OFF:.0e} N"
    assert_documented_row("workspace.md", cells)


def against_the_linear_program(W, w, f_min, f_max, slack):
    """The exact margin of wrenches w (k, d) at W (k, d, n) against HiGHS's, pose by pose:
    (disagreements on feasibility, feasible poses, largest margin difference [N]); the
    tensions at the margin hold each wrench (to 1e-8 f_max) within the shrunk limits (to
    ``slack`` [N])."""
    ours = tension_margin(W, w, f_min, f_max)
    disagreements, feasible, worst = 0, 0, 0.0
    for k in range(len(w)):
        reference = lp_margin(W[k], w[k], f_min, f_max)
        disagreements += (reference >= 0) != bool(ours.feasible[k])
        feasible += reference >= 0
        worst = max(worst, abs(reference - ours.margin[k]))
        T, s = ours.tensions[k], ours.margin[k]
        np.testing.assert_allclose(W[k] @ T, w[k], atol=1e-8 * f_max)
        assert T.min() >= f_min + s - slack and T.max() <= f_max - s + slack
    return disagreements, feasible, worst


def random_spatial_robot(rng, n):
    """n anchors near the corners of a 10 × 8 × 5 m box (the first n of its 8 corners, then
    anywhere in it), attachments anywhere on a 0.6 m platform."""
    corners = np.array([[x, y, z] for x in (-5, 5) for y in (-4, 4) for z in (0, 5)])
    extra = rng.uniform([-5, -4, 0], [5, 4, 5], (max(0, n - 8), 3))
    anchors = np.vstack([corners[rng.permutation(8)][: min(n, 8)], extra])
    anchors = anchors + rng.normal(0, 0.5, anchors.shape)
    return Robot(anchors, rng.uniform(-0.3, 0.3, (n, 3)), 20.0, np.diag([1.0, 1.2, 1.5]))


def test_the_6dof_margin_is_the_linear_programs_on_random_spatial_robots():
    """300 poses of 60 random spatial robots with 6 to 9 cables, random wrenches: feasibility
    agrees everywhere with HiGHS (54 of them feasible, as docs/model.md says) and the margin
    to 1e-9 N (measured 8.7e-11 N); the tensions at the margin hold the wrench within the
    shrunk limits."""
    rng = np.random.default_rng(11)
    disagreements, feasible, worst = 0, 0, 0.0
    for _ in range(60):
        robot = random_spatial_robot(rng, int(rng.integers(6, 10)))
        quaternions = rng.normal(size=(5, 4)) * [0.1, 0.1, 0.1, 1.0]
        quaternions /= np.linalg.norm(quaternions, axis=1)[:, None]
        positions = rng.uniform([-1, -1, 1.5], [1, 1, 3.5], (5, 3))
        W = robot.structure_matrices_along(np.column_stack([positions, quaternions]))
        w = rng.normal(0, [100, 100, 100, 20, 20, 20], (5, 6)) + [0, 0, 20 * G, 0, 0, 0]
        counts = against_the_linear_program(W, w, 10.0, 2000.0, 1e-6)
        disagreements, feasible = disagreements + counts[0], feasible + counts[1]
        worst = max(worst, counts[2])
    assert disagreements == 0 and feasible == 54  # both outcomes are well represented
    assert worst < 1e-9  # 11 times the measured 8.7e-11 N (HiGHS's own round-off)
    text = flat_text(DOCS / "model.md")
    assert f"HiGHS everywhere ({feasible} feasible) and its margin to {worst:.1e} N" in text


def test_the_facet_normals_are_the_svds_null_vectors_and_none_where_the_span_is_flat():
    """The hyperplane normals of 5 vectors in 6-D (from QR) against the SVD's last right
    singular vector, up to sign, on 2000 random sets: to 1e-13 (measured 1.3e-14); a set
    with a repeated vector, a vector in the span of two before it or a zero vector has none;
    a rank-4 set whose first two vectors nearly coincide may have one, orthogonal to it."""
    from cdpr.workspace.feasibility import _null_vectors

    rng = np.random.default_rng(5)
    spans = rng.normal(size=(2000, 5, 6)) * rng.uniform(0.01, 100.0, (2000, 1, 1))
    scale = np.linalg.norm(spans, axis=-1).max(axis=-1)
    ours = _null_vectors(spans, scale)
    reference = np.linalg.svd(spans)[2][:, -1, :]
    alike = np.sum(ours * reference, axis=-1)
    assert np.abs(np.abs(alike) - 1.0).max() < 1e-13  # a unit normal for every set
    assert np.abs(ours - np.sign(alike)[:, None] * reference).max() < 1e-13
    flat = spans[:3].copy()
    flat[0, 4] = flat[0, 1]  # a repeated vector
    flat[1, 3] = 0.3 * flat[1, 0] - 2.0 * flat[1, 2]  # one in the span of two before it
    flat[2, 2] = 0.0  # a zero vector
    assert not _null_vectors(flat, scale[:3]).any()
    # earlier vectors nearly dependent, the set exactly of rank 4: what QR still gives is
    # orthogonal to every vector of the set (so it bounds the margin as any direction does)
    odd = spans[3:4].copy()
    odd[0, 1] = odd[0, 0] + 4.5e-7 * spans[4, 0]
    odd[0, 3] = 0.5 * odd[0, 0] - odd[0, 2]
    normal = _null_vectors(odd, scale[3:4])[0]
    assert np.abs(odd[0] @ normal).max() < 1e-12 * scale[3]


def test_the_6dof_margin_at_a_singular_pose_holds_only_the_wrenches_it_can():
    """Attachment points on the platform's z axis, P on it: no cable has a moment about z,
    so W has rank 5 and the zonotope is flat. Wrenches without that moment: the margin is
    HiGHS's to 1e-9 N (measured 9e-13; 38 of 40 feasible); a moment about z: infeasible."""
    rng = np.random.default_rng(3)
    corners = np.array([[x, y, z] for x in (-5, 5) for y in (-4, 4) for z in (0, 5)], float)
    anchors = corners + rng.normal(0, 0.3, (8, 3))
    attachments = np.column_stack([np.zeros(8), np.zeros(8), rng.uniform(-0.3, 0.3, 8)])
    robot = Robot(anchors, attachments, 20.0, np.eye(3))
    W = robot.structure_matrix(np.array([0.0, 0.0, 2.5, 0.0, 0.0, 0.0, 1.0]))
    worst, feasible = 0.0, 0
    for _ in range(40):
        w = np.concatenate([rng.normal(0, 50, 3) + [0, 0, 20 * G], rng.normal(0, 10, 2), [0.0]])
        ours = tension_margin(W, w, 10.0, 2000.0)
        assert bool(ours.singular)
        reference = lp_margin(W, w, 10.0, 2000.0)
        worst, feasible = (
            max(worst, abs(reference - float(ours.margin))),
            feasible + (reference >= 0),
        )
    assert worst < 1e-9 and feasible > 30
    twisted = tension_margin(W, [0.0, 0.0, 20 * G, 0.0, 0.0, 5.0], 10.0, 2000.0)
    assert not bool(twisted.feasible)


def test_many_cables_in_6d_take_the_linear_program_and_agree_with_the_facets():
    """Beyond ``FACET_CABLES`` the 6-D margin is HiGHS's, wrench by wrench; on 13 cables it
    agrees with the facets' closed form to 1e-9 N (measured 1.1e-12)."""
    from cdpr.workspace.feasibility import FACET_CABLES, _margin

    rng = np.random.default_rng(3)
    n = FACET_CABLES + 1
    robot = random_spatial_robot(rng, n)
    poses = np.column_stack(
        [rng.uniform(-1, 1, (10, 3)) + [0, 0, 2.5], np.tile([0, 0, 0, 1.0], (10, 1))]
    )
    W = robot.structure_matrices_along(poses)
    w = rng.normal(0, [100, 100, 100, 20, 20, 20], (10, 6)) + [0, 0, 20 * G, 0, 0, 0]
    program = tension_margin(W, w, 10.0, 2000.0)
    shape = (10, n)
    facets = _margin(
        W, w, np.full(shape, 10.0), np.full(shape, 2000.0), np.ones(shape), np.ones(shape)
    )
    np.testing.assert_allclose(program.margin, facets.margin, atol=1e-9)
    assert 0 < program.feasible.sum() < 10


def test_tensions_at_the_margin_stay_in_their_limits_when_three_cables_share_a_facet():
    """The six-cable robot at (14, 1.8): the binding facet holds three generators (the robot's
    symmetry); its tensions come from bounded least squares and stay within the limits."""
    robot = cdpr.load(SIX_CABLES).make_robot()
    for y in np.arange(10.0, 20.0, 0.2):
        W = robot.structure_matrix(np.array([y, 1.8, 0.0]))
        ours = tension_margin(W, [0.0, 20 * G, 0.0], 500.0, 4000.0)
        assert abs(ours.margin - lp_margin(W, np.array([0, 20 * G, 0]), 500.0, 4000.0)) < 1e-7
        s, T = float(ours.margin), ours.tensions
        np.testing.assert_allclose(W @ T, [0.0, 20 * G, 0.0], atol=1e-8)
        assert T.min() >= 500 + s - 1e-7 and T.max() <= 4000 - s + 1e-7


def test_limits_that_shrink_at_different_rates_are_still_the_linear_programs():
    rng = np.random.default_rng(2)
    for _ in range(100):
        robot = random_robot(rng, int(rng.integers(3, 7)))
        n = robot.n_cables
        W = robot.structure_matrix(np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), 0.1]))
        w = np.array([rng.normal(0, 200), 200 + rng.normal(0, 200), rng.normal(0, 20)])
        lower, upper = rng.uniform(50, 500, n), rng.uniform(2000, 4000, n)
        beta = rng.uniform(0.9, 1.1, n)
        ours = tension_margin(W, w, lower, upper, 1.0, beta)
        assert abs(ours.margin - lp_margin(W, w, lower, upper, 1.0, beta)) < 1e-7


def pott_against_the_exact_margin() -> list[str]:
    """Pott's improved closed form against the exact margin on 20 000 random 4-cable robots
    (anchors on an ellipse, attachments in a 1 m square, an unturned pose) with random
    wrenches and [500, 4000] N limits, as docs/workspace.md's table row; asserts that ICF is
    sound (never feasible where the margin is negative) and that the margin's tensions hold
    each wrench ICF misses."""
    count, n = 20000, 4
    rng = np.random.default_rng(3)
    angles = np.sort(rng.uniform(0, 2 * np.pi, (count, n)), axis=1)
    anchors = np.stack([10 * np.cos(angles), 6 * np.sin(angles)], axis=-1)
    attachments = rng.uniform(-0.5, 0.5, (count, n, 2))
    position = np.column_stack([rng.uniform(-4, 4, count), rng.uniform(-3, 3, count)])
    w = np.column_stack(
        [rng.normal(0, 300, count), 196 + rng.normal(0, 300, count), rng.normal(0, 50, count)]
    )
    d = anchors - position[:, None, :] - attachments  # attachment to anchor, unturned EE
    u = d / np.linalg.norm(d, axis=-1, keepdims=True)
    moment = attachments[..., 0] * u[..., 1] - attachments[..., 1] * u[..., 0]
    W = np.concatenate([np.swapaxes(u, 1, 2), moment[:, None, :]], axis=1)
    exact = tension_margin(W, w, 500.0, 4000.0)
    missed = 0
    for k in range(count):
        icf = cdpr.improved_closed_form(W[k], w[k], 500.0, 4000.0)
        assert not (icf.feasible and exact.margin[k] < -1e-9)
        if exact.feasible[k] and not icf.feasible:
            missed += 1
            np.testing.assert_allclose(W[k] @ exact.tensions[k], w[k], atol=1e-6)
    found = int(exact.feasible.sum())
    return [
        "Pott's ICF, random 4-cable wrenches",
        str(count),
        str(found),
        f"ICF misses {missed} ({100 * missed / found:.2f} %)",
        "",
    ]


def test_the_exact_margin_finds_wrenches_that_pott_misses():
    """Pott's improved closed form is a heuristic: on 4-cable robots it misses feasible
    wrenches (docs/model.md: 0.14 %); the exact margin holds each of them, never the reverse;
    docs/workspace.md's row is this one."""
    cells = pott_against_the_exact_margin()
    assert not cells[3].startswith("ICF misses 0 ")
    assert_documented_row("workspace.md", cells)


def test_a_singular_pose_allows_only_wrenches_in_the_plane_of_w():
    """Three cables whose lines meet in a point (the robot of issue 13 on y = 5): W has rank 2;
    the EE's weight lies in its range and is feasible, a pure moment is not."""
    robot = Robot(
        np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 8.0]]),
        np.array([[-0.1, 0.0], [0.1, 0.0], [0.0, 0.1]]),
        20.0,
        0.833,
    )
    W = robot.structure_matrix(np.array([5.0, 3.0, 0.0]))
    weight = tension_margin(W, [0.0, 20 * G, 0.0], 10.0, 4000.0)
    moment = tension_margin(W, [0.0, 20 * G, 5.0], 10.0, 4000.0)
    assert weight.singular and weight.feasible
    assert moment.margin == -np.inf


@pytest.mark.parametrize("pose", [(20.0, 5.0), (8.0, 3.0), (34.0, 7.5), (20.0, 1.5)])
def test_the_sagging_statics_are_irvines_catenary(pose, monkeypatch):
    """At the best equilibrium the sagging-cable statics (16 modes) give every cable's EE-end
    and winch-end tension within 1e-6 of the elastic catenary of the same unstretched length
    (measured ≤ 2.5e-7), and balance the EE's weight to 1e-10 N (measured ≤ 1.5e-11 N; the
    optimum is unique at these poses) after two linearisations (of at most 8), as
    docs/workspace.md says."""
    from cdpr.workspace import sag as module

    scenario = cdpr.load("paper-case1")
    model = _statics_model(scenario, 16)
    pose = np.array([*pose, 0.0])
    margins = []  # every exact margin taken: the massless start, then one a linearisation
    monkeypatch.setattr(
        module, "tension_margin", lambda *a, **k: margins.append(1) or tension_margin(*a, **k)
    )
    sag = sagging_margin(model, pose, [0.0, 20 * G, 0.0], 500.0, 4000.0)
    assert sag.converged and sag.feasible and sag.residual < 1e-10
    assert len(margins) - 1 == 2 and module.ITERATIONS == 8  # docs/workspace.md
    chords = model.chords(pose)
    for i in range(4):
        exact = catenary(chords[i], sag.lengths[i], 150360.0, 4.19e-2, G)
        assert abs(sag.tensions[i] / exact.end_tension - 1) < 1e-6
        assert abs(sag.anchor_tensions[i] / np.linalg.norm(exact.anchor_force) - 1) < 1e-6


def test_the_prose_beside_the_frequency_tables_is_theirs_and_8_modes_suffice():
    """docs/workspace.md's sentences beside the Irvine–Caughey and massless-limit tables repeat
    their cells (the tables are computed afresh by tests/test_validation_tables.py); and on
    the heaviest cable (ρA = 1 kg/m, λ² = 171) 8 and 16 modes differ by at most 0.2 % in the
    cable's three lowest frequencies, the symmetric ones by 3e-4 (measured 2.0e-3, 1.5e-4 and
    3.0e-4), as the prose says."""

    lines = (DOCS / "workspace.md").read_text().splitlines()
    heaviest = table_cells(next(line for line in lines if line.startswith("| 1 | ")))
    _, _, lambda2, sag, first, _, third = heaviest
    text = flat_text(DOCS / "workspace.md")
    low, high = sorted(100 * abs(float(v)) for v in (first, third))
    assert f"at λ² = {lambda2} (sag {100 * float(sag):.0f} % of the span)" in text
    assert f"differ by {low:.1f}–{high:.1f} %" in text
    cross = from_toml(CROSS)  # the Irvine–Caughey table's robot, its first cable horizontal
    chord = cross.make_robot().chord_lengths(np.array([10.0, 5.0, 0.0]))[0]
    told = f"a horizontal {chord:.2f} m cable, {cross.massive.modes} modes"
    assert told in text, told
    limit = table_cells(next(line for line in lines if line.startswith("| paper-case1 | 0.0419 |")))
    translation, _, rotation = (100 * abs(float(v)) for v in limit[3].split(", "))
    assert f"by {translation:.1f} % (translation) and {rotation:.1f} % (rotation)" in text
    frequencies = []
    for modes in (8, 16):
        scenario = from_toml(CROSS).override(
            {
                "cables.rhoA": 1.0,
                "cables.f_min": 20.0,
                "cables.f_max": 400.0,
                "massive.modes": modes,
            }
        )
        plant = cdpr.make_plant(scenario, "massive")
        eq = plant.equilibrium(np.array([10.0, 5.0, 0.0]))
        frequencies.append(natural_modes(plant, eq).cable_frequencies[0][:3])
    change = np.abs(frequencies[0] / frequencies[1] - 1)
    assert f"8 and 16 modes differ by at most {rounded_up(100 * change.max(), 1)} %" in text
    assert max(change[0], change[2]) < 3e-4


def test_the_sagging_margin_tends_to_the_massless_one():
    """Cables 10⁴ times lighter: the margins agree to 0.01 N (the paper's cables differ by up
    to 18 N at these poses)."""
    scenario = cdpr.load("paper-case1").override({"cables.rhoA": 4.19e-6})
    model = _statics_model(scenario, 8)
    robot = scenario.make_robot()
    for pose in ([20.0, 5.0, 0.0], [5.0, 2.0, 0.0], [36.0, 8.5, 0.0]):
        pose = np.array(pose)
        massless = tension_margin(robot.structure_matrix(pose), [0, 20 * G, 0], 500.0, 4000.0)
        sag = sagging_margin(model, pose, [0.0, 20 * G, 0.0], 500.0, 4000.0)
        assert abs(sag.margin - float(massless.margin)) < 0.01


def _statics_model(scenario, modes):
    from cdpr.workspace.grid import statics_model

    return statics_model(scenario, scenario.make_robot(), modes)


@pytest.mark.parametrize(
    "rhoA, f_min, f_max, tolerance",
    [(4.19e-2, 500.0, 4000.0, 1e-5), (0.3, 20.0, 400.0, 0.005), (0.5, 20.0, 400.0, 0.005)],
)
def test_each_cables_modes_with_the_ee_held_are_irvine_and_caughey(rhoA, f_min, f_max, tolerance):
    """A horizontal cable of the cross robot: first symmetric in-plane mode (the sag shift,
    Irvine's λ² = 2e-4, 13 and 38, the last near the crossover 4π²), first antisymmetric and
    second symmetric, against Irvine–Caughey (measured 2e-7, 0.11 %, 0.32 %)."""
    scenario = from_toml(CROSS).override(
        {"cables.rhoA": rhoA, "cables.f_min": f_min, "cables.f_max": f_max}
    )
    plant = cdpr.make_plant(scenario, "massive")
    eq = plant.equilibrium(np.array([10.0, 5.0, 0.0]))
    modes = natural_modes(plant, eq)
    for cable in (0, 1):  # both horizontal cables
        horizontal = abs(eq.end_forces[cable][0])
        length = eq.unstretched_lengths[cable]
        span = abs(plant.model.chords(eq.pose)[cable][0])
        speed = np.sqrt(horizontal * span / (rhoA * length))
        lambda2 = (rhoA * G * length / horizontal) ** 2 * 150360.0 / horizontal
        b1, b3 = irvine_symmetric_roots(lambda2, 2)
        expected = np.sort(np.array([b1, 2 * np.pi, b3]) * speed / span / (2 * np.pi))
        np.testing.assert_allclose(modes.cable_frequencies[cable][:3], expected, rtol=tolerance)


def test_the_pre_flights_own_modes_are_the_natural_modes_own_spectra():
    """``own_modes`` (the pre-flight's, without the coupled spectrum) gives to the bit the EE's
    and the cables' spectra of ``natural_modes``, whose figures the tests above check."""
    scenario = cdpr.load("paper-case2")
    plant = cdpr.make_plant(scenario, "massive")
    eq = plant.equilibrium(scenario.make_trajectory()(1.0)[0])
    ee, cables = own_modes(plant, eq)
    modes = natural_modes(plant, eq)
    np.testing.assert_array_equal(ee, modes.ee_frequencies)
    np.testing.assert_array_equal(cables, modes.cable_frequencies)


def straight_cable_frequencies(robot, pose, lengths, EA):
    """EE frequencies [Hz] on straight, massless, elastic cables of unstretched lengths L:
    K = −∂(Σ T_i (u_i; r_i × u_i))/∂pose with T_i = EA (l_i/L_i − 1)."""

    def wrench(p):
        u, chord, r = robot.unit_vectors(p), robot.chord_lengths(p), robot.attachment_vectors(p)
        tension = EA * (chord / lengths - 1)
        moment = (tension * (r[:, 0] * u[:, 1] - r[:, 1] * u[:, 0])).sum()
        return np.concatenate([(tension[:, None] * u).sum(axis=0), [moment]])

    h = 1e-6
    K = -np.column_stack(
        [(wrench(pose + h * e) - wrench(pose - h * e)) / (2 * h) for e in np.eye(3)]
    )
    M = np.diag([robot.mass, robot.mass, robot.inertia])
    return np.sqrt(eigh((K + K.T) / 2, M, eigvals_only=True)) / (2 * np.pi)


@pytest.mark.parametrize("case", ["paper-case1", "paper-case2"])
def test_with_light_cables_the_ees_modes_are_those_of_straight_elastic_cables(case):
    """ρA → 0: the EE's own frequencies tend to the rigid EE on straight elastic cables
    (1e-6 at ρA = 1e-6 kg/m); the paper's cables lower them by 0.1–7 % (mass and sag)."""
    for rhoA, tolerance in ((1e-6, 2e-5), (4.19e-2, 0.08)):
        scenario = cdpr.load(case).override({"cables.rhoA": rhoA})
        plant = cdpr.make_plant(scenario, "massive")
        pose = scenario.make_trajectory()(0.0)[0]
        eq = plant.equilibrium(pose)
        ours = natural_modes(plant, eq).ee_frequencies
        reference = straight_cable_frequencies(
            scenario.make_robot(), pose, eq.unstretched_lengths, 150360.0
        )
        np.testing.assert_allclose(ours, reference, rtol=tolerance)
        if rhoA > 1e-3:
            assert np.all(ours < reference)  # cable mass and sag only lower them


def free_vibration_spectrum(case: str) -> list[list[str]]:
    """20 s of free vibration (lengths held, a 2 mm and 2 mrad offset): the strongest peak of
    each EE coordinate's spectrum and the nearest mode of the linearisation [Hz], as
    docs/workspace.md's table rows (case, coordinate, peak, mode, relative difference); asserts
    that the lowest mode is among the nearest, and the stiffness's asymmetry."""
    scenario = cdpr.load(case).override({"simulation.duration": 20.0})
    plant = cdpr.make_plant(scenario, "massive")
    plant.initial_state(scenario.make_trajectory()(0.0)[0])
    modes = natural_modes(plant, plant.start)
    assert modes.asymmetry < 1e-7  # docs/workspace.md (measured 1.2e-8 and 2.6e-9)
    predicted = modes.frequencies
    run = cdpr.simulate(
        scenario, "massive", open_loop="lengths", initial_offset=(0.002, 0.002, 0.002)
    )
    rows, found = [], []
    for k, name in enumerate(("y", "z", "θ")):
        peaks, amplitude = spectrum_peaks(run.pose[:, k], run.t[1] - run.t[0])
        strongest = peaks[np.argmax(amplitude)]
        nearest = predicted[np.argmin(np.abs(predicted - strongest))]
        found.append(nearest)
        difference = below(abs(strongest / nearest - 1), SPECTRUM_DIFFERENCE)
        rows.append([case, name, f"{strongest:.5f}", f"{nearest:.5f}", difference])
    assert predicted[0] in found
    return rows


SPECTRUM_DIFFERENCE = 1e-5
"""The bound on a spectrum peak's relative difference from its mode [-]: measured 1.2e-7 to
6.1e-6, figures below the 20 s window's resolution (a few 1e-6 of a frequency) whose digits
move with the last bits of the run."""
DOCUMENTED_DIGITS = 3e-6
"""The relative difference [-] up to which docs/workspace.md's peaks and modes (printed to 7
digits) are the computed ones: their last digit moves with the processor the compiled code
runs on (a mode moved by 1e-6 of itself between two processors)."""


@pytest.mark.parametrize("case", ["paper-case1", "paper-case2"])
def test_the_coupled_modes_are_the_free_vibration_spectrum(case):
    """The strongest peak of each EE coordinate is a mode of the linearisation, to
    ``SPECTRUM_DIFFERENCE``; docs/workspace.md's rows for the case are these."""
    for cells in free_vibration_spectrum(case):
        assert cells[4] == f"< {SPECTRUM_DIFFERENCE:.0e}"
        assert_documented_row("workspace.md", cells, DOCUMENTED_DIGITS)


def test_the_map_of_case_2_is_one_dataset_with_units():
    """A coarse map (0.5 m) of case 2 with f_max = 1500 N (so that 33 of its 76 poses are
    infeasible): one dataset, every variable with units, its massless feasibility and area
    those of a linear program at each pose, the same in a process of its own as on a local
    cluster."""
    scenario = cdpr.load("paper-case2").override({"cables.f_max": 1500.0})
    serial = cdpr.workspace(scenario, step=0.5, workers=1)
    ds = serial.dataset
    assert ds.margin_massless.dims == ("theta", "z", "y")
    assert all("units" in ds[v].attrs and "long_name" in ds[v].attrs for v in ds.variables)
    robot, weight = scenario.make_robot(), np.array([0.0, scenario.robot.mass * G, 0.0])
    feasible = np.array(
        [
            [
                lp_margin(robot.structure_matrix(np.array([y, z, 0.0])), weight, 500.0, 1500.0) > 0
                for y in ds.y.values
            ]
            for z in ds.z.values
        ]
    )
    np.testing.assert_array_equal(ds.feasible_massless.sel(theta=0.0).values, feasible)
    summary = serial.summary()
    assert 0 < feasible.sum() < feasible.size
    assert summary["area_massless"] == pytest.approx(0.25 * feasible.sum(), rel=1e-12)
    assert 0 < summary["area_massive"] and summary["lowest_frequency"] > 0
    assert summary["lowest_frequency"] <= summary["ee_frequency"] + 1e-12
    on_cluster = cdpr.workspace(scenario, step=0.5, workers=2)
    for name in ds.data_vars:
        np.testing.assert_array_equal(ds[name].values, on_cluster.dataset[name].values)


def test_a_map_survives_its_file(tmp_path):
    result = cdpr.workspace(cdpr.load("paper-case2"), step=1.0, workers=1)
    back = cdpr.load_workspace(result.to_netcdf(tmp_path / "map.nc"))
    for name in result.dataset.data_vars:
        assert back.dataset[name].dtype == result.dataset[name].dtype
        np.testing.assert_array_equal(back.dataset[name].values, result.dataset[name].values)
    assert back.summary() == result.summary()


def test_poses_outside_the_reach_of_a_cable_are_marked_not_evaluated():
    scenario = cdpr.load("paper-case1")
    out = evaluate_poses(scenario, np.array([[0.25, 0.25, 0.0], [20.0, 5.0, 0.0]]), 8, False)
    assert list(out["reachable"]) == [False, True]
    assert np.isnan(out["margin_massless"][0]) and out["margin_massless"][1] > 0


def test_the_default_step_puts_about_150_poses_across_the_frame():
    assert default_step(cdpr.load("paper-case1").make_robot()) == 0.25
    assert default_step(cdpr.load("paper-case2").make_robot()) == 0.05


def test_a_region_at_several_orientations_without_frequencies_from_the_command_line(tmp_path):
    """``cdpr workspace paper-case2 --step 0.5 --region 3:7,0.5:2 --orientation=-0.3:0.3:3
    --no-frequencies --workers 1``: the grid is the region's, 9 × 4 positions, at the three
    orientations; each pose's massless feasibility is a linear program's at its orientation;
    the area counts the positions feasible at every orientation, 0.25 m² each (measured: 11,
    36 and 11 feasible at −0.3, 0 and 0.3 rad, 5 at all three); no frequency is computed."""
    from helpers import invoke

    out = tmp_path / "map"
    done = invoke(
        "workspace", "paper-case2", "--step", "0.5", "--region", "3:7,0.5:2",
        "--orientation=-0.3:0.3:3", "--no-frequencies", "--workers", "1", "--out", str(out),
    )  # fmt: skip
    assert done.exit_code == 0, done.output
    mapped = cdpr.load_workspace(out / "workspace.nc")
    ds = mapped.dataset
    np.testing.assert_allclose(ds.y.values, 3.0 + 0.5 * np.arange(9), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ds.z.values, 0.5 + 0.5 * np.arange(4), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ds.theta.values, [-0.3, 0.0, 0.3], rtol=0, atol=1e-15)
    scenario = cdpr.load("paper-case2")
    robot, weight = scenario.make_robot(), np.array([0.0, scenario.robot.mass * G, 0.0])
    feasible = np.array(
        [
            [
                [
                    lp_margin(robot.structure_matrix(np.array([y, z, th])), weight, 500.0, 4000.0)
                    > 0
                    for y in ds.y.values
                ]  # fmt: skip
                for z in ds.z.values
            ]
            for th in ds.theta.values
        ]
    )
    np.testing.assert_array_equal(ds.feasible_massless.values.astype(bool), feasible)
    everywhere = feasible.all(axis=0).sum()  # the orientations matter: fewer than at θ = 0
    assert list(feasible.sum(axis=(1, 2))) == [11, 36, 11] and everywhere == 5
    assert mapped.summary()["area_massless"] == pytest.approx(0.25 * everywhere, rel=1e-12)
    assert np.isnan(ds.lowest_frequency.values).all() and np.isnan(ds.frequencies.values).all()


@pytest.mark.slow
def test_a_map_on_a_separate_scheduler_is_the_map_made_here(tmp_path):
    """``cdpr workspace paper-case2 --step 0.5 --set cables.f_max=1500 --scheduler ADDRESS``
    (a scheduler and a worker, each a process of its own): every variable of its dataset,
    the frequencies included, is the in-process map's, to 1e-12 relative (both load the
    kernels the session's warm-up cached)."""
    from helpers import dask_cluster, invoke

    scenario = cdpr.load("paper-case2").override({"cables.f_max": 1500.0})
    here = cdpr.workspace(scenario, step=0.5, workers=1).dataset
    with dask_cluster(tmp_path) as address:
        done = invoke(
            "workspace", "paper-case2", "--step", "0.5", "--set", "cables.f_max=1500",
            "--scheduler", address, "--out", str(tmp_path / "map"),
        )  # fmt: skip
    assert done.exit_code == 0, done.output
    there = cdpr.load_workspace(tmp_path / "map" / "workspace.nc").dataset
    assert set(there.data_vars) == set(here.data_vars)
    assert np.isfinite(here.lowest_frequency.values).any()
    for name in here.data_vars:
        np.testing.assert_allclose(there[name].values, here[name].values, rtol=1e-12, atol=0)


@pytest.fixture
def pools(monkeypatch) -> list:
    """The sizes of the local pools a map starts, its batches run on threads of this
    process instead."""
    from concurrent.futures import ThreadPoolExecutor

    import cdpr.workers

    started = []

    def threads(count):
        started.append(count)
        return ThreadPoolExecutor(count)

    monkeypatch.setattr(cdpr.workers, "process_pool", threads)
    return started


@pytest.mark.parametrize(
    ("step", "workers", "pool"), [(1.0, None, None), (0.5, 3, 2), (0.5, 8, 2), (0.5, None, None)]
)
def test_a_map_starts_no_more_local_workers_than_it_has_batches(pools, step, workers, pool):
    """Case 2's frame at 1 m is 18 poses inside it (2 × 9), one batch of 64: it runs in this
    process, however many cores; at 0.5 m, 76 poses (4 × 19) in two batches take a pool of
    two, however many workers are asked for (a worker more would cost only its start-up).
    Left to the default, those 76 poses (0.76 s of estimated work) run in this process too:
    below ``POOL_PAYS`` a pool costs more than it saves."""
    from cdpr.workspace import POOL_PAYS, POSE_SECONDS

    result = cdpr.workspace(cdpr.load("paper-case2"), step=step, frequencies=False, workers=workers)
    assert result.dataset.feasible_massless.size == (18 if step == 1.0 else 76)
    assert pools == ([] if pool is None else [pool])
    assert 76 * POSE_SECONDS[False] < POOL_PAYS


def test_a_map_whose_estimate_is_large_takes_a_pool_of_one_worker_a_core(pools, monkeypatch):
    """With the estimated work a pose raised so that case 2's 76 poses at 0.5 m exceed
    ``POOL_PAYS``, the default map takes a pool (two batches: two workers)."""
    import sys

    import cdpr.workers

    module = sys.modules["cdpr.workspace"]  # the package (cdpr.workspace is its function)
    monkeypatch.setattr(module, "POSE_SECONDS", {True: 1.0, False: 1.0})
    monkeypatch.setattr(cdpr.workers.os, "cpu_count", lambda: 2)
    cdpr.workspace(cdpr.load("paper-case2"), step=0.5, frequencies=False)
    assert pools == [2]
