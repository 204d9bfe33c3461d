"""Sagging cables in space: each cable at rest hangs in the vertical plane through its chord
as Irvine's elastic catenary. The spatial sag margin's equilibria against that catenary,
solved here in each cable's own plane and turned into space independently of the code
(scipy's rotations, this file's own vertical planes), and the margin's massless-cable limit
(the exact 6-D margin)."""

import numpy as np
import pytest
from helpers import DOCS, e_notation, flat_text
from scipy.spatial.transform import Rotation
from spatial_helpers import pose_of

import cdpr
from cdpr.cable import catenary
from cdpr.workspace import tension_margin
from cdpr.workspace.grid import statics_model
from cdpr.workspace.sag import sagging_margin

POSES = (
    ([0.0, 0.0, 2.0], [0.0, 0.0, 0.0]),
    ([-4.0, 2.5, 3.5], [0.0, 0.0, 0.0]),
    ([4.5, -3.0, 1.0], [0.0, 0.0, 0.0]),
    ([1.5, 1.0, 2.5], [4.0, -3.0, 10.0]),
)
"""CoGiRo's EE (position [m], roll-pitch-yaw [deg]): level at the centre, off to a corner
high up and low near another; turned, off the centre."""


def weight_wrench(robot, pose, gravity) -> np.ndarray:
    """What the cables must supply: the EE's weight at its centre of mass [N, N·m]."""
    force = np.array([0.0, 0.0, robot.mass * gravity])
    com = Rotation.from_quat(pose[3:]).apply(np.array(robot.com))
    return np.concatenate([force, np.cross(com, force)])


def catenary_gap(scenario, robot, sag, pose):
    """The largest relative gap of the solved cables' EE-end and winch-end tensions from the
    elastic catenaries of their unstretched lengths in their vertical planes, and the wrench
    [N, N·m] those catenaries' own end forces, turned into space here, apply to the EE."""
    c, gravity = scenario.cables, scenario.simulation.gravity
    r = Rotation.from_quat(pose[3:]).apply(np.array(robot.attachments))
    chords = pose[:3] + r - robot.anchors
    supplied, worst = np.zeros(6), 0.0
    for i in range(robot.n_cables):
        h = np.hypot(chords[i, 0], chords[i, 1])
        exact = catenary((h, chords[i, 2]), sag.lengths[i], c.EA, c.rhoA, gravity)
        worst = max(
            worst,
            abs(sag.tensions[i] / exact.end_tension - 1),
            abs(sag.anchor_tensions[i] / np.linalg.norm(exact.anchor_force) - 1),
        )
        along = np.array([chords[i, 0] / h, chords[i, 1] / h, 0.0])
        force = exact.end_force[0] * along + exact.end_force[1] * np.array([0.0, 0.0, 1.0])
        supplied += np.concatenate([-force, np.cross(r[i], -force)])  # the EE feels −F
    return worst, supplied


@pytest.fixture(scope="module")
def against_irvine():
    """At each of ``POSES``, for 16 and 48 modes: the sag margin's equilibrium, its gap from
    the catenaries and the wrench they apply (``catenary_gap``), and the weight."""
    scenario = cdpr.load("cogiro")
    robot = scenario.make_robot()
    f_min, f_max = scenario.cables.f_min, scenario.cables.f_max
    out = []
    for position, rpy in POSES:
        pose = pose_of(position, rpy)
        wrench = weight_wrench(robot, pose, scenario.simulation.gravity)
        for modes in (16, 48):
            model = statics_model(scenario, robot, modes)
            sag = sagging_margin(model, pose, wrench, f_min, f_max)
            out.append((modes, sag, *catenary_gap(scenario, robot, sag, pose), wrench))
    return out


def test_each_cable_is_irvines_catenary_in_its_vertical_plane(against_irvine):
    """CoGiRo (8 steel cables of 0.064 kg/m over spans of ~15 m) holding its EE at four
    poses: with 48 modes every cable's EE-end and winch-end tension is within 1e-6
    (relative) of the elastic catenary of its unstretched length in the vertical plane
    through its chord (measured 5.1e-7), and those catenaries' own end forces, turned into
    space here, balance the EE's weight to 1e-6 of f_max (5 mN; measured 0.2 mN); the solved
    statics balance it to 1e-9 of f_max. The gap falls as the modes' third power: from 16 to
    48 modes by 20-35 times at each pose (27 measured). docs/model.md quotes these."""
    f_max = cdpr.load("cogiro").cables.f_max
    for _, sag, _, _, _ in against_irvine:
        assert sag.converged and sag.feasible and sag.residual < 1e-9 * f_max
    coarse = [row for row in against_irvine if row[0] == 16]
    fine = [row for row in against_irvine if row[0] == 48]
    gaps, balance = max(r[2] for r in fine), max(np.abs(r[3] - r[4]).max() for r in fine)
    falls = [c[2] / f[2] for c, f in zip(coarse, fine, strict=True)]
    slackest = [r[1].tensions.min() for r in fine]
    assert gaps < 1e-6 and balance < 1e-6 * f_max and all(20 < x < 35 for x in falls)
    text = flat_text(DOCS / "model.md")
    assert f"the slackest cable at each carries {min(slackest):.0f}–{max(slackest):.0f} N" in text
    phrase = "from the catenary of its unstretched length is within"
    assert f"{phrase} {e_notation(gaps, 1)}" in text
    assert f"weight to {1e3 * balance:.1f} mN" in text
    assert f"third power ({np.median(falls):.0f} times" in text
    assert f"at 16 modes it is up to {e_notation(max(r[2] for r in coarse), 1)}" in text


def test_with_light_cables_the_sagging_margin_is_the_massless_one():
    """Cables 10⁴ times lighter (8 modes): the sag margin is the exact 6-D massless margin
    to 0.01 N (measured 1.1 mN); CoGiRo's own cables give more margin at every pose, up to
    11 N (their sag turns the cables' EE ends toward the vertical)."""
    scenario = cdpr.load("cogiro")
    light = scenario.override({"cables.rhoA": scenario.cables.rhoA * 1e-4})
    robot = scenario.make_robot()
    f_min, f_max = scenario.cables.f_min, scenario.cables.f_max
    gravity = scenario.simulation.gravity
    more = []
    for case in (light, scenario):
        model = statics_model(case, robot, 8)
        differences = []
        for position, rpy in POSES:
            pose = pose_of(position, rpy)
            wrench = weight_wrench(robot, pose, gravity)
            massless = tension_margin(robot.structure_matrix(pose), wrench, f_min, f_max)
            sag = sagging_margin(model, pose, wrench, f_min, f_max)
            differences.append(sag.margin - float(massless.margin))
        more.append(np.array(differences))
    assert np.abs(more[0]).max() < 0.01 and more[1].min() > 1.0
    text = flat_text(DOCS / "model.md")
    assert f"massless margin to {1e3 * np.abs(more[0]).max():.1f} mN (8 modes)" in text
    assert f"more margin than massless ones at every pose, up to {more[1].max():.0f} N" in text
