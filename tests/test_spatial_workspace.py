"""Spatial workspace maps: the margin at the map's poses against a linear program, the
distance between two cables against dense sampling, interference where two cables cross,
the grid checked before it is built, and the map's file."""

import numpy as np
import pytest
from helpers import DOCS, assert_documented_row, flat_text
from references import lp_margin

import cdpr
from cdpr.sections import FieldProblem
from cdpr.workspace.spatial import (
    SpatialMap,
    closest_cables,
    segment_distances,
    spatial_grid,
    spatial_workspace,
)


@pytest.fixture(scope="module")
def cogiro_map():
    return spatial_workspace(
        cdpr.load("cogiro"), step=1.0, levels=[1.0, 3.0], rpy_deg=[[0, 0, 0], [0, 0, 10]]
    )


def test_segment_distances_are_the_closest_sampled_points():
    """Random pairs of segments: the distance is at most the closest of 400 × 400 sampled
    points of each (an upper bound) and within their spacing's reach of it."""
    rng = np.random.default_rng(5)
    a0, a1, b0, b1 = rng.uniform(-1, 1, (4, 200, 3))
    ours = segment_distances(a0, a1, b0, b1)
    s = np.linspace(0, 1, 400)[:, None]
    for k in range(200):
        pa = a0[k] + s * (a1[k] - a0[k])
        pb = b0[k] + s * (b1[k] - b0[k])
        sampled = np.linalg.norm(pa[:, None] - pb[None], axis=-1).min()
        reach = (np.linalg.norm(a1[k] - a0[k]) + np.linalg.norm(b1[k] - b0[k])) / 399
        assert ours[k] <= sampled + 1e-12 and sampled - ours[k] <= reach


def test_parallel_and_crossing_segments():
    z = np.zeros(3)
    x = np.array([1.0, 0.0, 0.0])
    # parallel, 0.5 apart, overlapping over half their length
    assert segment_distances(z, x, z + [0.5, 0.5, 0], x + [0.5, 0.5, 0]) == pytest.approx(0.5)
    # crossing at their midpoints
    assert segment_distances(z, x, np.array([0.5, -1, 0]), np.array([0.5, 1, 0])) < 1e-15


def test_the_maps_margin_is_the_linear_programs(cogiro_map):
    """At every pose of the map (two levels, two orientations), the margin of the weight at
    the centre of mass, moment included, agrees with HiGHS to 1e-6 N."""
    ds = cogiro_map.dataset
    robot = cdpr.load("cogiro").make_robot()
    from scipy.spatial.transform import Rotation

    weight = np.array([0.0, 0.0, robot.mass * 9.81])
    checked = 0
    for o, rpy in enumerate(ds.rpy_deg.values):
        q = Rotation.from_euler("xyz", rpy, degrees=True)
        moment = np.cross(q.apply(np.array(robot.com)), weight)
        for z in ds.z.values:
            for y in ds.y.values[::3]:
                for x in ds.x.values[::3]:
                    pose = np.concatenate([[x, y, z], q.as_quat()])
                    W = robot.structure_matrix(pose)
                    expected = lp_margin(W, np.concatenate([weight, moment]), 100.0, 5000.0)
                    got = float(ds.margin_massless.sel(orientation=o, z=z, y=y, x=x))
                    assert got == pytest.approx(expected, abs=1e-6)
                    checked += 1
    assert checked > 50


def test_two_cables_that_cross_are_at_distance_zero():
    """Eight cables from a box's corners to the platform's nearest corners come no closer
    than their attachments (0.4 m apart in z); two more cables in the plane y = 0 whose lines
    cross between anchor and EE (anchor at −x held at +x, and the reverse) meet: distance 0.
    Turned 90° about z, those two no longer cross."""
    box = [[sx * 5.0, sy * 4.0, sz * 3.0] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)]
    corners = [[sx * 0.3, sy * 0.2, sz * 0.2] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)]
    anchors = np.array(box + [[-5.0, 0.0, 0.0], [5.0, 0.0, 0.0]])
    attachments = np.array(corners + [[0.3, 0.0, 0.0], [-0.3, 0.0, 0.0]])
    at_rest = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])
    radial = cdpr.Robot(anchors[:8], attachments[:8], 20.0, np.eye(3))
    assert closest_cables(radial, at_rest)[0] == pytest.approx(0.4, abs=1e-12)
    crossing = cdpr.Robot(anchors, attachments, 20.0, np.eye(3))
    assert closest_cables(crossing, at_rest)[0] < 1e-12
    half = np.sqrt(0.5)
    turned = closest_cables(crossing, np.array([[0.0, 0.0, 0.0, 0.0, 0.0, half, half]]))
    assert turned[0] > 0.1


def test_the_grid_is_checked_before_it_is_built():
    robot = cdpr.load("cogiro").make_robot()
    with pytest.raises(FieldProblem, match="more than") as error:
        spatial_grid(robot, 0.001, None, [[0, 0, 0]])
    assert error.value.field == "step"
    with pytest.raises(FieldProblem, match="within the frame"):
        spatial_grid(robot, 1.0, [9.0], [[0, 0, 0]])
    with pytest.raises(FieldProblem, match="roll, pitch, yaw"):
        spatial_grid(robot, 1.0, [1.0], [[0, 0]])


def test_a_spatial_map_survives_its_file(tmp_path, cogiro_map):
    back = SpatialMap.load(cogiro_map.to_netcdf(tmp_path / "map.nc"))
    for name in ("margin_massless", "feasible_massless", "interference", "cable_distance"):
        np.testing.assert_array_equal(back.dataset[name].values, cogiro_map.dataset[name].values)
    assert back.summary()["area"] == cogiro_map.summary()["area"]
    assert cogiro_map.summary()["area"][0] > 50  # CoGiRo holds its platform over most of it


def test_with_light_cables_the_maps_sagging_margin_is_the_linear_programs():
    """Cables 10⁴ times lighter: at every pose of a map (two levels, two orientations) the
    sagging cables' margin is HiGHS's massless one to 0.01 N (measured 2.8 mN), and the
    usable region is the massless one."""
    from scipy.spatial.transform import Rotation

    scenario = cdpr.load("cogiro")
    light = scenario.override({"cables.rhoA": scenario.cables.rhoA * 1e-4})
    result = spatial_workspace(light, step=2.0, levels=[1.5, 4.0], rpy_deg=[[0, 0, 0], [5, 0, 10]])
    ds = result.dataset
    robot = scenario.make_robot()
    weight = np.array([0.0, 0.0, robot.mass * 9.81])
    checked = 0
    for o, rpy in enumerate(ds.rpy_deg.values):
        q = Rotation.from_euler("xyz", rpy, degrees=True)
        wrench = np.concatenate([weight, np.cross(q.apply(np.array(robot.com)), weight)])
        for z in ds.z.values:
            for y in ds.y.values:
                for x in ds.x.values:
                    W = robot.structure_matrix(np.concatenate([[x, y, z], q.as_quat()]))
                    expected = lp_margin(W, wrench, 100.0, 5000.0)
                    got = float(ds.margin_massive.sel(orientation=o, z=z, y=y, x=x))
                    assert got == pytest.approx(expected, abs=0.01)
                    checked += 1
    assert checked > 100 and bool(ds.massive_converged.all())
    np.testing.assert_array_equal(result.area(), result.area(massless=True))


def test_the_maps_sagging_margin_is_the_cables_statics_and_decides_the_usable_region(
    cogiro_map,
):
    """CoGiRo's own cables: at poses of the map the sagging margin and tensions are those of
    ``sagging_margin`` for the weight at the centre of mass (to 1e-9 N: the same solve), the
    statics converged wherever the massless cables are feasible, the EE-end tensions within
    the limits where feasible, and the usable region is where the sagging cables are
    feasible for every orientation."""
    from scipy.spatial.transform import Rotation

    from cdpr.workspace.grid import statics_model
    from cdpr.workspace.sag import sagging_margin
    from cdpr.workspace.spatial import STATICS_MODES

    ds = cogiro_map.dataset
    scenario = cdpr.load("cogiro")
    robot = scenario.make_robot()
    model = statics_model(scenario, robot, STATICS_MODES)
    weight = np.array([0.0, 0.0, robot.mass * 9.81])
    for o, rpy in enumerate(ds.rpy_deg.values):
        q = Rotation.from_euler("xyz", rpy, degrees=True)
        wrench = np.concatenate([weight, np.cross(q.apply(np.array(robot.com)), weight)])
        for x, y in ((0.0, 0.0), (-4.0, 3.0), (5.0, -2.0)):
            pose = np.concatenate([[x, y, 3.0], q.as_quat()])
            sag = sagging_margin(model, pose, wrench, 100.0, 5000.0)
            at = ds.sel(orientation=o, z=3.0, y=y, x=x)
            assert float(at.margin_massive) == pytest.approx(sag.margin, abs=1e-9)
            assert float(at.tension_winch_max) == pytest.approx(sag.anchor_tensions.max(), abs=1e-9)
    feasible = ds.feasible_massive.values
    # converged wherever the massless cables are feasible (at an infeasible pose the
    # tensions may reach the floor: the margin is then the last linearisation's estimate)
    assert bool(ds.massive_converged.where(ds.feasible_massless, True).all())
    assert (ds.tension_ee_min.values[feasible] >= 100.0).all()
    assert (ds.tension_winch_max.values[feasible] <= 5000.0).all()
    usable = (ds.feasible_massive & ~ds.interference).all("orientation")
    np.testing.assert_array_equal(cogiro_map.usable.values, usable.values)


def test_the_documented_map_of_cogiro_is_the_map_made_now():
    """docs/workspace.md's table of CoGiRo's map at its defaults (step 1 m, five levels):
    every level's usable area with sagging and with massless cables, as computed now."""
    result = spatial_workspace(cdpr.load("cogiro"), step=1.0)
    summary = result.summary()
    assert summary["poses"] == 585 and "(`cdpr workspace cogiro --step 1`, 585 poses" in (
        flat_text(DOCS / "workspace.md")
    )
    for z, sagging, massless in zip(
        summary["levels"], summary["area"], summary["area_massless"], strict=True
    ):
        assert_documented_row("workspace.md", [f"{z:g} m", f"{sagging:g} m²", f"{massless:g} m²"])


def test_a_spatial_map_of_the_layout_before_sagging_cables_is_refused_clearly(tmp_path):
    """A map written before the sagging cables' variables (format 1) is refused on loading
    with the format expected, not read into a map that lacks them."""
    import xarray as xr

    old = tmp_path / "old.nc"
    xr.Dataset({"margin_massless": ("x", np.zeros(2))}, attrs={"format": "cdpr-spatial-workspace-1"}
               ).to_netcdf(old, engine="h5netcdf")  # fmt: skip
    with pytest.raises(ValueError, match="cdpr-spatial-workspace-2 expected"):
        SpatialMap.load(old)


def test_a_spatial_maps_eight_modes_give_sixteens_margins():
    """The spatial maps' statics take 8 modes (``spatial.STATICS_MODES``): on a coarse map of
    CoGiRo (two levels, a turned orientation) every pose's sagging margin is the one at 16
    modes to 1e-4 N (measured 4.4e-6 N on the full map) and the same poses are feasible."""
    from cdpr.workspace import spatial

    maps = {}
    for modes in (spatial.STATICS_MODES, 16):
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(spatial, "STATICS_MODES", modes)
            maps[modes] = spatial_workspace(cdpr.load("cogiro"), step=2.0, levels=[1.2, 3.5],
                                            rpy_deg=[[0, 0, 0], [4, -3, 10]]).dataset  # fmt: skip
    eight, sixteen = maps[8], maps[16]
    assert spatial.STATICS_MODES == 8
    gap = np.abs(eight.margin_massive - sixteen.margin_massive).max()
    assert float(gap) < 1e-4
    np.testing.assert_array_equal(eight.feasible_massive.values, sixteen.feasible_massive.values)
