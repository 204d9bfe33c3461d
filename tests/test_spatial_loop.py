"""Spatial robots in the closed loop, massless cables: the built-in CoGiRo and IPAnema 3 track
their references, the compiled loop is the Python loop, a mirror-symmetric robot keeps its
motion in its symmetry plane, the published inertia is read in the right convention, and
what is not spatial yet says so in one line."""

import re
from pathlib import Path

import numpy as np
import pytest
from helpers import e_notation, flat_text
from scipy.spatial.transform import Rotation

import cdpr
from cdpr.results import Result
from cdpr.scenario import ScenarioError, from_toml

SHORT = {"simulation.duration": 1.5}
README = Path(__file__).parents[1] / "README.md"
MODEL = Path(__file__).parents[1] / "docs" / "model.md"


@pytest.fixture(scope="module")
def runs():
    """Each built-in spatial robot's run, whole, on the compiled loop."""
    return {name: cdpr.simulate(cdpr.load(name), "massless") for name in ("cogiro", "ipanema3")}


@pytest.mark.parametrize(
    ("name", "position", "angle"),
    [("cogiro", 0.05e-3, 1e-3), ("ipanema3", 0.15e-3, 0.03)],
)
def test_the_built_in_spatial_robots_track_their_references(runs, name, position, angle):
    """The PID at its default bandwidth with feed-forward, on the massless plant: largest
    position error within ``position`` [m] (measured 0.033 and 0.094 mm), orientation within
    ``angle`` [deg] (IPAnema 3 turns 15° in yaw along its circle), no tick infeasible; the EE
    ends at the reference's end; docs/model.md's table holds these runs' errors and tensions
    to their printed digits."""
    r = runs[name]
    assert r.status == "ok" and r.infeasible_ticks == 0
    assert 0 < r.max_tracking_error < position
    error = f"{1e3 * r.max_tracking_error:.2f} mm"
    radius = cdpr.load(name).trajectory.radius
    quoted = {"cogiro": f"{radius:g} m circle to {error}", "ipanema3": f"turning circle to {error}"}
    assert quoted[name] in flat_text(README)  # as the README says
    assert np.degrees(r.orientation_error.max()) < angle
    assert r.tracking_error[-1] < 0.5 * position
    # docs/model.md's table row, to its printed digits
    tensions = r.tensions_commanded
    digits = {"cogiro": 4, "ipanema3": 3}[name]
    row = (
        f"| {1e3 * r.max_tracking_error:.3f} mm | "
        f"{np.degrees(r.orientation_error.max()):.{digits}f}° | "
        f"{tensions.min():.0f}–{tensions.max():.0f} N in"
    )
    assert row in flat_text(MODEL), row


@pytest.mark.parametrize("name", ["cogiro", "ipanema3"])
def test_the_compiled_loop_is_the_python_loop_in_space(name):
    s = cdpr.load(name).override(SHORT)
    python = cdpr.simulate(s, "massless", engine="python")
    fast = cdpr.simulate(s, "massless", engine="compiled")
    assert fast.metadata["engine"] == "compiled" and python.metadata["engine"] == "python"
    for field in ("pose", "velocity", "reference", "tensions_commanded", "shapes"):
        np.testing.assert_allclose(
            getattr(fast, field), getattr(python, field), rtol=0, atol=1e-10, err_msg=field
        )
    assert fast.pose.shape == (1501, 7) and fast.velocity.shape == (1501, 6)
    assert fast.shapes.shape[1:] == (8, 21, 3)


MIRRORED = """
name = "mirrored"
[robot]
anchors = [
    [-5.0, -4.0, 6.0], [5.0, -4.0, 6.0], [-5.0, 4.0, 6.0], [5.0, 4.0, 6.0],
    [-5.0, -4.0, 0.0], [5.0, -4.0, 0.0], [-5.0, 4.0, 0.0], [5.0, 4.0, 0.0],
]
attachments = [  # crossed in x and z (as IPAnema 3's): upper anchors to lower points
    [0.3, -0.2, -0.2], [-0.3, -0.2, -0.2], [0.3, 0.2, -0.2], [-0.3, 0.2, -0.2],
    [0.3, -0.2, 0.2], [-0.3, -0.2, 0.2], [0.3, 0.2, 0.2], [-0.3, 0.2, 0.2],
]
mass = 25.0
inertia = [[1.1, 0.0, 0.0], [0.0, 1.3, 0.2], [0.0, 0.2, 1.6]]
com = [0.0, 0.02, -0.05]
[cables]
EA = 1e6
rhoA = 0.05
f_min = 20.0
f_max = 3000.0
[trajectory]
path = "circle"
center = [0.0, 0.5, 3.0]
normal = [1.0, 0.0, 0.0]
radius = 0.8
orientation = [0.0, 0.0, 0.0]
end_orientation = [10.0, 0.0, 0.0]
v_max = 1.0
a_max = 2.0
j_max = 10.0
hold = 0.5
"""


def test_a_mirror_symmetric_robot_moving_in_its_symmetry_plane_stays_in_it():
    """Anchors, attachments, centre of mass and inertia symmetric under x → −x, the path a
    circle in the plane x = 0 and the orientation turning about x only: by symmetry x, the
    rotation about y and z (and their rates) stay zero to round-off, below docs/model.md's
    1e-15 m, 1e-14 rad and 1e-13 m/s and rad/s (round-off's digits move with the compiled
    code's order of operations: measured 0 here, 3e-17 m, 1.9e-16 rad and 2.1e-15 m/s and
    rad/s on an earlier build; the Python loop 1.4e-17 m, 8.5e-17 rad, 1.3e-15 rad/s); the
    motion itself is not small (circle 0.8 m, roll 10°)."""
    r = cdpr.simulate(from_toml(MIRRORED, "mirrored"), "massless")
    assert r.status == "ok" and r.infeasible_ticks == 0
    rotvec = Rotation.from_quat(r.pose[:, 3:7]).as_rotvec()
    position, angle, rate = 1e-15, 1e-14, 1e-13  # some 50 times what was ever measured
    assert np.abs(r.pose[:, 0]).max() < position
    assert np.abs(rotvec[:, 1:]).max() < angle
    assert np.abs(r.velocity[:, [0, 4, 5]]).max() < rate
    assert (
        f"their rates at zero to round-off: below {e_notation(position)} m, "
        f"{e_notation(angle)} rad and {e_notation(rate)} m/s and rad/s"
    ) in flat_text(MODEL)
    assert np.ptp(r.pose[:, 1]) > 1.5 and np.degrees(rotvec[:, 0].max()) > 9.9
    assert r.max_tracking_error < 1e-3


def test_cogiros_inertia_about_its_origin_is_the_published_one():
    """The description of CoGiRo gives the inertia about the centre of mass and about the
    platform's origin; their off-diagonal entries are products of inertia (CAD's), whose
    negatives are the tensor's. The built-in tensor, moved to the origin by the parallel-axis
    theorem, is the published matrix about the origin (negated off the diagonal) to 0.012
    kg·m²: the published centre of mass has 3 decimals, and its rounding (5e-4 m) times the
    mass and the 0.264 m offset is 0.012 kg·m² (measured 0.010)."""
    robot = cdpr.load("cogiro").make_robot()
    c = robot.com
    about_origin = robot.inertia + robot.mass * (c @ c * np.eye(3) - np.outer(c, c))
    published = np.array(
        [[42.955, -0.414, 2.205], [-0.414, 42.427, -1.849], [2.205, -1.849, 25.557]]
    )
    tensor = published * (2 * np.eye(3) - 1)  # products of inertia → tensor entries
    np.testing.assert_allclose(about_origin, tensor, atol=0.012)


def test_a_spatial_result_survives_its_files(tmp_path, runs):
    r = runs["ipanema3"]
    for path in (r.to_netcdf(tmp_path / "r.nc"), r.to_csv(tmp_path / "r.csv")):
        back = Result.load(path)
        np.testing.assert_array_equal(back.pose, r.pose)
        np.testing.assert_array_equal(back.velocity, r.velocity)
        np.testing.assert_array_equal(back.reference, r.reference)
        np.testing.assert_allclose(back.orientation_error, r.orientation_error, atol=1e-15)
    dataset = r.to_xarray()
    assert list(dataset["axis"].values) == ["x", "y", "z", "qx", "qy", "qz", "qw"]
    assert list(dataset["rate_axis"].values) == ["x", "y", "z", "wx", "wy", "wz"]


@pytest.mark.parametrize(
    ("changes", "key", "says"),
    [
        ({"controller.kind": "compensated"}, "controller.kind", "planar only so far"),
        ({"massive.integrator": "etdrk4"}, "massive.integrator", "ETDRK4 is planar only so far"),
        ({"trajectory.center": [0.0, 2.0]}, "trajectory.center", "robot's points are [x, y, z]"),
        ({"trajectory.orientation": 0.3}, "trajectory.orientation", "three numbers"),
        ({"controller.kp": [100.0, 100.0, 100.0]}, "controller.kp", "6 for this robot"),
        ({"robot.inertia": 2.0}, "robot.inertia", "[I_xx, I_yy, I_zz] or the 3 × 3 tensor"),
        ({"robot.inertia": [1.0, 1.0, 3.0]}, "robot.inertia", "at most the sum of the other"),
    ],
)
def test_what_a_spatial_robot_cannot_take_is_a_one_line_error(changes, key, says):
    if "controller.kp" in changes:
        changes = changes | {"controller.kd": [1.0] * 3, "controller.ki": [0.0] * 3}
    with pytest.raises(ScenarioError, match=re.escape(says)) as error:
        cdpr.load("cogiro").override(changes)
    assert key in str(error.value) and "\n" not in str(error.value)


def test_planar_scenarios_refuse_spatial_keys():
    for changes, says in (
        ({"trajectory.normal": [0.0, 0.0, 1.0]}, "spatial only"),
        ({"trajectory.orientation": [0.0, 0.0, 1.0]}, "one angle"),
        ({"robot.com": [0.0, 0.0, 0.1]}, "spatial only"),
    ):
        with pytest.raises(ScenarioError, match=says):
            cdpr.load("paper-case1").override(changes)


def test_the_closed_loop_is_scipys_rigid_body_under_the_commanded_tensions():
    """CoGiRo's closed loop over 0.25 s: from the recorded start, each tick's commanded
    tensions held over the tick in SciPy's DOP853 (rtol 1e-12) of the readable Newton–Euler
    (``rhs_reference``) give the recorded state of the next tick within 1e-14 (m, -, m/s,
    rad/s; measured 3.6e-16), and carried on from its own state over every tick, the
    recorded path within 1e-12 (measured 4.2e-14, 6e-14 on an earlier build): the compiled
    loop's plant is an independent integrator's rigid body. The bounds are docs/model.md's
    (round-off: its digits move with the order of operations)."""
    from scipy.integrate import solve_ivp

    from cdpr.plants.massless import rhs_reference

    s = cdpr.load("cogiro").override({"simulation.duration": 0.25})
    r = cdpr.simulate(s, "massless")
    robot = s.make_robot()
    recorded = np.column_stack([r.pose, r.velocity])
    state = recorded[0].copy()
    worst_step = worst_path = 0.0
    for k in range(len(r.t) - 1):

        def tick(y, k=k):  # noqa: E306 - the tick's held tensions
            return solve_ivp(
                lambda t, x: rhs_reference(x, r.tensions_commanded[k], robot, 9.81),
                (0.0, 1e-3), y, method="DOP853", rtol=1e-12, atol=1e-14,
            ).y[:, -1]  # fmt: skip

        step = tick(recorded[k])
        worst_step = max(worst_step, np.abs(step - recorded[k + 1]).max())
        state = tick(state)
        state[3:7] /= np.linalg.norm(state[3:7])
        worst_path = max(worst_path, np.abs(state - recorded[k + 1]).max())
    step_bound, path_bound = 1e-14, 1e-12  # round-off: measured 3.6e-16 and 6e-14
    assert worst_step < step_bound and worst_path < path_bound
    tick, path = e_notation(step_bound), e_notation(path_bound)
    quoted = f"below {tick} a tick and {path} over 0.25 s of CoGiRo's circle"
    assert quoted in flat_text(MODEL)
    assert np.ptp(r.pose[:, :3], axis=0).max() > 0.02  # it moved 2.6 cm


def test_a_spatial_sweep_compares_the_plants_that_simulate_it():
    """The default comparison group on a spatial robot is both plants, as on a planar one."""
    from cdpr.sweep.grammar import make_spec

    vary = {"controller.natural_frequency": [5.0, 10.0]}
    for case in ("cogiro", "paper-case1"):
        assert make_spec(cdpr.load(case), vary).plants == ("massless", "massive")
    assert make_spec(cdpr.load("cogiro"), vary, "massive").plants == ("massive",)
