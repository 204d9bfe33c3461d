"""A CASPR robot model read into a cdpr scenario: the files are written here in CASPR's
format (its bodies and cables XML, as CASPR's model of CoGiRo states the robot) from
CoGiRo's published values, and what cdpr cannot map is a one-line error."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

import cdpr
from cdpr.caspr import CasprError, import_model
from cdpr.cli import app

COGIRO = cdpr.load("cogiro")

BODIES = """<?xml version="1.0" encoding="utf-8"?>
<bodies_system>
    <links display_range="-8 8 -6 6 0 6" view_angle="-37 32">
      <link_rigid num="1" name="CoGiRo">
        <joint type="{joint}" q_initial="{q}"/>
        <physical>
          <mass>91.058</mass>
          <com_location>-0.034 -0.013 0.264</com_location>
          <end_location>0.0 0.0 0.0</end_location>
          <inertia ref="com">
            <Ixx>36.598</Ixx><Iyy>35.982</Iyy><Izz>25.439</Izz>
            <Ixy>-0.453</Ixy><Ixz>3.012</Ixz><Iyz>-1.539</Iyz>
          </inertia>
        </physical>
        <parent><num>0</num><location>0.0 0.0 0.0</location></parent>
      </link_rigid>
    </links>
</bodies_system>
"""

CABLE = """    <cable_ideal name="cable {k}" attachment_reference="{reference}">
      <properties><force_min>{low}</force_min><force_max>5000</force_max></properties>
      <attachments>
        <attachment><link>0</link><location>{anchor}</location></attachment>
        <attachment><link>1</link><location>{held}</location></attachment>
      </attachments>
    </cable_ideal>
"""


def write_model(folder: Path, joint="SPATIAL_EULER_XYZ", q="0 0 2.0 0 0 0", reference="joint",
                lows=None) -> Path:  # fmt: skip
    """CoGiRo's model in CASPR's two files in ``folder`` (``reference``: how the link's
    points are measured; "com": from the centre of mass)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "CoGiRo_bodies.xml").write_text(BODIES.format(joint=joint, q=q))
    com = np.array(COGIRO.robot.com)
    cables = []
    robot = COGIRO.robot
    for k, (anchor, held) in enumerate(zip(robot.anchors, robot.attachments, strict=True)):
        held = np.array(held) - (com if reference == "com" else 0.0)
        cables.append(
            CABLE.format(
                k=k + 1,
                reference=reference,
                low=(lows or [100.0] * 8)[k],
                anchor=" ".join(map(repr, anchor)),
                held=" ".join(map(repr, held.tolist())),
            )  # fmt: skip
        )
    text = '<cables default_cable_set="original">\n  <cable_set id="original">\n'
    (folder / "CoGiRo_cables.xml").write_text(
        text + "".join(cables) + "  </cable_set>\n</cables>\n"
    )
    return folder


@pytest.mark.parametrize("reference", ["joint", "com"])
def test_caspr_cogiro_is_the_built_in_robot_its_products_of_inertia_as_caspr_writes_them(
    tmp_path, reference
):
    """Points, mass, centre of mass and limits are the built-in CoGiRo's; the inertia is
    CASPR's matrix as written (CASPR's products enter its tensor unchanged, while the
    built-in robot takes them as the description's products of inertia, negated)."""
    scenario, notes = import_model([write_model(tmp_path / "m", reference=reference)])
    robot, built_in = scenario.make_robot(), COGIRO.make_robot()
    np.testing.assert_allclose(robot.anchors, built_in.anchors, rtol=0, atol=0)
    np.testing.assert_allclose(robot.attachments, built_in.attachments, rtol=0, atol=1e-15)
    assert robot.mass == built_in.mass and np.array_equal(robot.com, built_in.com)
    off = 1 - np.eye(3)
    np.testing.assert_array_equal(robot.inertia * np.eye(3), built_in.inertia * np.eye(3))
    np.testing.assert_array_equal(robot.inertia * off, -built_in.inertia * off)
    assert (scenario.cables.f_min, scenario.cables.f_max) == (100.0, 5000.0)
    assert scenario.robot.suspended and len(notes) == 1 and "suspended" in notes[0]
    start = scenario.make_trajectory()(0.0)[0]
    assert start[2] == 2.0 and np.allclose(start[3:], [0, 0, 0, 1])


def test_the_initial_orientation_is_caspr_s_intrinsic_xyz(tmp_path):
    q = "0.5 -0.2 2.0 0.1 -0.2 0.3"
    scenario, _ = import_model([write_model(tmp_path / "m", q=q)])
    start = scenario.make_trajectory()(0.0)[0]
    expected = Rotation.from_matrix(
        Rotation.from_rotvec([0.1, 0, 0]).as_matrix()
        @ Rotation.from_rotvec([0, -0.2, 0]).as_matrix()
        @ Rotation.from_rotvec([0, 0, 0.3]).as_matrix()
    )
    assert (Rotation.from_quat(start[3:]) * expected.inv()).magnitude() < 1e-9
    assert scenario.trajectory.start[1:] == [-0.2, 2.0]


def test_different_limits_take_the_narrowest_and_say_so(tmp_path):
    lows = [100.0] * 7 + [150.0]
    scenario, notes = import_model([write_model(tmp_path / "m", lows=lows)])
    assert scenario.cables.f_min == 150.0
    assert len(notes) == 2 and "narrowest, [150, 5000] N" in notes[1]


@pytest.mark.parametrize(
    ("change", "says"),
    [
        (dict(joint="PLANAR_XY"), "joint type 'PLANAR_XY'"),
        (dict(q="0 0 2"), "6 numbers separated by spaces"),
    ],
)
def test_what_cannot_be_mapped_is_named(tmp_path, change, says):
    with pytest.raises(CasprError, match=says):
        import_model([write_model(tmp_path / "m", **change)])


def test_a_serial_chain_and_sprung_cables_are_refused(tmp_path):
    folder = write_model(tmp_path / "m")
    bodies = folder / "CoGiRo_bodies.xml"
    text = bodies.read_text()
    link = text[text.index("<link_rigid") : text.index("</link_rigid>") + len("</link_rigid>")]
    bodies.write_text(text.replace(link, link + link.replace('num="1"', 'num="2"')))
    with pytest.raises(CasprError, match="2 links .*one rigid end-effector"):
        import_model([folder])
    folder = write_model(tmp_path / "n")
    cables = folder / "CoGiRo_cables.xml"
    cables.write_text(cables.read_text().replace("cable_ideal", "cable_linear_spring", 2))
    with pytest.raises(CasprError, match="cdpr maps ideal cables"):
        import_model([folder])


def test_cdpr_import_writes_a_scenario_that_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    done = runner.invoke(app, ["import", str(write_model(tmp_path / "m"))])
    assert done.exit_code == 0, done.output
    assert "placeholders" in done.stderr and "wrote CoGiRo.toml" in done.stdout
    scenario = cdpr.load(str(tmp_path / "CoGiRo.toml"))
    result = cdpr.simulate(scenario.override({"simulation.duration": 0.5}), "massless")
    assert result.status == "ok" and result.max_tracking_error < 1e-3
    again = runner.invoke(app, ["import", str(tmp_path / "m")])
    assert again.exit_code == 2 and "exists; give --force" in again.stderr
    broken = runner.invoke(app, ["import", str(tmp_path / "nowhere")])
    assert broken.exit_code == 2 and len(broken.stderr.strip().splitlines()) == 1
