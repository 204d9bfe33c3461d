"""The massive plant's readable face in space: 3-D Galerkin cables on a 6-DOF end-effector.

Checked against references independent of the spatial code: the planar plant's compiled
kernel (a robot in a vertical plane of space moves as the planar robot), the symmetry of
space about the vertical (a turned robot's derivative is the turned derivative), a cable's
free vibration (out of its plane the taut string's nπ/l √(H l/(ρA L)), in it Irvine and
Caughey's roots, along it kπ √(EA/ρA)/L), Irvine's elastic catenary for the cables at rest,
and the conservation of energy without damping.
"""

import numpy as np
import pytest
from massive_helpers import planar_kernel, random_state, spatial_kernel
from references import irvine_symmetric_roots
from scipy.spatial.transform import Rotation
from spatial_helpers import pose_of

import cdpr
from cdpr import integrate
from cdpr.cable import CableProperties, catenary
from cdpr.plants.equilibrium import cable_for_tension, static_equilibrium
from cdpr.plants.galerkin import GalerkinBasis
from cdpr.plants.massive_model import CableInput, MassiveModel
from cdpr.plants.massive_reference import (
    accelerations,
    cable_forces,
    energy,
    etd_step,
    modal_accelerations,
    rhs_reference,
)
from cdpr.robot import Robot

COGIRO = cdpr.load("cogiro")
G = 9.81


def model_of(robot, cables, modes=8, damping=0.0, tension_only=True, consistent=True):
    cable = CableProperties(cables.EA, cables.rhoA, damping)
    return MassiveModel(robot, cable, GalerkinBasis.build(modes), G, tension_only, consistent)


def embedded(robot: Robot) -> Robot:
    """The planar robot in the plane x = 0 of space, turning about x (its other moments
    chosen freely: nothing turns about y or z)."""
    J = robot.inertia
    pad = np.zeros((robot.n_cables, 1))
    return Robot(
        np.hstack([pad, robot.anchors]),
        np.hstack([pad, robot.attachments]),
        robot.mass,
        np.diag([J, 0.7 * J, 0.6 * J]),
        robot.suspended,
    )


@pytest.mark.parametrize("consistent", [True, False])
def test_a_robot_in_a_vertical_plane_of_space_moves_as_the_planar_plant(consistent):
    """The six-cable planar robot put in the plane x = 0: at random states (the cables bent
    in their plane), the spatial derivative is the planar kernel's with zero out of the
    plane, to 1e-12 of its scale."""
    planar_robot = cdpr.load("examples/gallery/six-cables.toml").make_robot()
    cables = cdpr.load("examples/gallery/six-cables.toml").cables
    flat = model_of(planar_robot, cables, consistent=consistent, damping=0.0)
    space = model_of(embedded(planar_robot), cables, consistent=consistent, damping=0.0)
    rng = np.random.default_rng(7)
    for _ in range(5):
        y = random_state(flat, rng)
        pose, rate, q, qdot = flat.split(y)
        lengths = 0.999 * np.linalg.norm(flat.chords(pose), axis=1)
        expected, expected_forces, _, _ = planar_kernel(flat, y, lengths, CableInput.LENGTH)
        _, acc, _, qddot = flat.split(expected)

        turn = Rotation.from_rotvec([pose[2], 0.0, 0.0]).as_quat()
        y3 = space.join(
            np.concatenate([[0.0], pose[:2], turn]),
            np.array([0.0, rate[0], rate[1], rate[2], 0.0, 0.0]),
            np.concatenate([np.zeros((*q.shape[:2], 1)), q], axis=2),
            np.concatenate([np.zeros((*q.shape[:2], 1)), qdot], axis=2),
        )
        got, got_forces = accelerations(space, y3, lengths, CableInput.LENGTH)
        _, acc3, _, qddot3 = space.split(got)
        scale = np.abs(expected).max()
        np.testing.assert_allclose(
            acc3, [0, acc[0], acc[1], acc[2], 0, 0], rtol=0, atol=1e-12 * scale
        )
        np.testing.assert_allclose(qddot3[..., 1:], qddot, rtol=0, atol=1e-12 * scale)
        assert np.abs(qddot3[..., 0]).max() <= 1e-12 * scale
        np.testing.assert_allclose(got_forces[:, 1:], expected_forces, rtol=1e-12, atol=1e-9)


def random_spatial_state(model, rng, pose):
    q = rng.normal(size=(model.n, model.m, 3)) * 0.01
    qdot = rng.normal(size=(model.n, model.m, 3)) * 0.1
    return model.join(pose, rng.normal(size=6) * 0.3, q, qdot)


def test_a_robot_turned_about_the_vertical_has_the_turned_derivative():
    """Space is the same in every horizontal direction: CoGiRo turned by 37° about z (its
    frame, EE and state alike) has at random states the turned derivative, to 1e-12."""
    robot = COGIRO.make_robot()
    turn = Rotation.from_euler("z", 37.0, degrees=True)
    R = turn.as_matrix()
    inertia = np.array(robot.inertia)
    turned = Robot(robot.anchors @ R.T, robot.attachments, robot.mass, inertia, True, robot.com)
    model, model_turned = model_of(robot, COGIRO.cables), model_of(turned, COGIRO.cables)
    rng = np.random.default_rng(3)
    for _ in range(3):
        pose = pose_of(rng.uniform(-2, 2, 3) + [0, 0, 2.5], rng.uniform(-8, 8, 3))
        y = random_spatial_state(model, rng, pose)
        pose, rate, q, qdot = model.split(y)
        lengths = 0.999 * np.linalg.norm(model.chords(pose), axis=1)
        moved = np.concatenate([R @ pose[:3], (turn * Rotation.from_quat(pose[3:])).as_quat()])
        y_turned = model_turned.join(
            moved, np.concatenate([R @ rate[:3], R @ rate[3:]]), q @ R.T, qdot @ R.T
        )
        got = model_turned.split(rhs_reference(model_turned, y_turned, lengths, CableInput.LENGTH))
        want = model.split(rhs_reference(model, y, lengths, CableInput.LENGTH))
        scale = max(np.abs(w).max() for w in want[1:])
        acc, acc_turned = want[1], got[1]
        np.testing.assert_allclose(acc_turned[:3], R @ acc[:3], rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(acc_turned[3:], R @ acc[3:], rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(got[3], want[3] @ R.T, rtol=0, atol=1e-12 * scale)


def level_cable():
    """CoGiRo's first cable with the EE raised so that its chord is level (its azimuth
    whatever the frame gives: not along an axis), and the model (16 modes)."""
    robot = COGIRO.make_robot()
    anchor, attachment = robot.anchors[0], robot.attachments[0]
    pose = pose_of([1.0, -0.5, anchor[2] - attachment[2]], [0.0, 0.0, 0.0])
    return robot, model_of(robot, COGIRO.cables, modes=16), pose


def test_a_cable_swings_out_of_its_plane_as_a_taut_string_and_in_it_as_irvines():
    """A level cable at 500 N, its ends held, 16 modes: the lowest modes out of its vertical
    plane are the taut string's nπ/l √(H l/(ρA L)); in the plane Irvine and Caughey's (the
    symmetric ones shifted by sag, λ²); along it kπ √(EA/ρA)/L. All to 2e-5 (measured:
    axial 7.3e-6, out of the plane 6.2e-7, in it 8.9e-6); the swinging shapes are normal
    to the plane."""
    robot, model, pose = level_cable()
    m, tension = model.m, 500.0
    chord = model.chords(pose)[0]
    span = np.linalg.norm(chord)
    assert abs(chord[2]) < 1e-12 * span and min(abs(chord[0]), abs(chord[1])) > 1.0
    length, q_plane, st = cable_for_tension(model, np.array([span, 0.0]), tension)
    e_h, e_z = chord / span, np.array([0.0, 0.0, 1.0])
    normal = np.cross(e_h, e_z)
    q = np.zeros((model.n, m, 3))
    q[0] = np.outer(q_plane[:, 0], e_h) + np.outer(q_plane[:, 1], e_z)
    lengths = np.linalg.norm(model.chords(pose), axis=1)
    lengths[0] = length

    def modal(flat):  # q̈ = 2 A of cable 0, its ends held
        q_now = q.copy()
        q_now[0] = flat.reshape(m, 3)
        y = model.join(pose, np.zeros(6), q_now, np.zeros_like(q_now))
        forces = cable_forces(model, y, lengths, CableInput.LENGTH)
        return (
            2 * modal_accelerations(model, forces, np.zeros((model.n, 3)), np.zeros_like(q_now))[0]
        )

    x0 = q[0].ravel()
    assert np.abs(modal(x0)).max() < 1e-9  # at rest
    jac = np.empty((3 * m, 3 * m))
    for j in range(3 * m):
        step = 1e-7 * max(abs(x0[j]), 1e-3)
        up, down = x0.copy(), x0.copy()
        up[j] += step
        down[j] -= step
        jac[:, j] = (modal(up) - modal(down)).ravel() / (2 * step)
    omega2, vectors = np.linalg.eig(-jac)
    omega = np.sqrt(omega2.real)
    shapes = vectors.real.reshape(m, 3, -1)
    energy_in = lambda axis: np.einsum("kcj,c->kj", shapes, axis) ** 2  # noqa: E731
    total = (shapes**2).sum(axis=(0, 1))
    axial = energy_in(e_h).sum(axis=0) / total > 0.5
    swinging = energy_in(normal).sum(axis=0) / total > 0.5
    in_plane = ~axial & ~swinging

    h = st.end_force[0]
    c = np.sqrt(h * span / (COGIRO.cables.rhoA * length))
    k = np.arange(1, 4)
    lambda2 = (COGIRO.cables.rhoA * G * length / h) ** 2 * COGIRO.cables.EA / h
    b1, b3 = irvine_symmetric_roots(lambda2, 2)
    expected = {
        "axial": k * np.pi * np.sqrt(COGIRO.cables.EA / COGIRO.cables.rhoA) / length,
        "out of plane": k * np.pi * c / span,
        "in plane": np.array([b1, 2 * np.pi, b3]) * c / span,
    }
    measured = {
        "axial": np.sort(omega[axial])[:3],
        "out of plane": np.sort(omega[swinging])[:3],
        "in plane": np.sort(omega[in_plane])[:3],
    }
    for name in expected:
        gap = np.abs(measured[name] / expected[name] - 1).max()
        assert gap < 2e-5, (name, measured[name], expected[name])
    # the swinging shapes lie along the plane's normal alone: modes 1 and 3 (mode 2 has the
    # frequency of the antisymmetric mode 2 in the plane, 2π c/l, and may mix with it)
    lowest = np.argsort(np.where(swinging, omega, np.inf))[[0, 2]]
    along_normal = energy_in(normal)[:, lowest].sum(axis=0) / total[lowest]
    assert np.all(along_normal > 1 - 1e-9)


@pytest.mark.parametrize(
    "position, rpy", [([0.5, -0.3, 2.0], [0, 0, 0]), ([1.5, 1.0, 2.5], [4, -3, 10])]
)
def test_the_spatial_equilibrium_hangs_every_cable_as_irvines_catenary(position, rpy):
    """CoGiRo at rest (8 modes): the state's accelerations vanish (1e-9 m/s²), every cable
    lies in the vertical plane through its chord, and its EE-end tension is the elastic
    catenary's of its unstretched length in that plane (Irvine, ``cdpr.cable.catenary``:
    an independent closed form) to 3e-5 at 8 modes (measured 1.7e-5; 2.2e-6 at 16)."""
    robot = COGIRO.make_robot()
    model = model_of(robot, COGIRO.cables)
    pose = pose_of(position, rpy)
    eq = static_equilibrium(model, pose, COGIRO.cables.f_min, COGIRO.cables.f_max)
    assert eq.residual < 1e-9
    chords = model.chords(pose)
    for i in range(model.n):
        normal = np.cross(chords[i], [0.0, 0.0, 1.0])
        normal /= np.linalg.norm(normal)
        assert np.abs((eq.shapes[i] - robot.anchors[i]) @ normal).max() < 1e-12
        h = np.hypot(chords[i, 0], chords[i, 1])
        exact = catenary((h, chords[i, 2]), eq.unstretched_lengths[i], COGIRO.cables.EA,
                         COGIRO.cables.rhoA, G)  # fmt: skip
        assert abs(eq.tensions[i] / exact.end_tension - 1) < 3e-5
    # and the cables carry the EE's weight: Σ of their pulls and moments about P
    r = Rotation.from_quat(pose[3:]).apply(np.array(robot.attachments))
    pulls = eq.end_forces
    weight = np.array([0.0, 0.0, robot.mass * G])
    com = Rotation.from_quat(pose[3:]).apply(np.array(robot.com))
    np.testing.assert_allclose(pulls.sum(axis=0), weight, rtol=0, atol=1e-8)
    np.testing.assert_allclose(
        np.cross(r, pulls).sum(axis=0), np.cross(com, weight), rtol=0, atol=1e-8
    )


def rk4(f, y, h, steps=1):
    return integrate.rk4(lambda _, state: f(state), y, 0.0, h, steps)


def test_energy_is_conserved_in_space_without_damping():
    """CoGiRo with cables ten times heavier (4 modes, bilateral, no damping), lengths held,
    released from its equilibrium with the EE pushed (0.36 m/s, 2.1 rad/s about a tilted
    axis): 0.02 s of fine RK4 (h = 40 µs) keeps kinetic + elastic + gravitational energy to
    1e-12 of the kinetic energy given (measured 9e-14). Leaving out the end masses'
    centripetal terms breaks it by 4.5e-5, the body's velocity terms by 1.1e-3."""
    robot = COGIRO.make_robot()
    heavy = COGIRO.cables.model_copy(update={"rhoA": 10 * COGIRO.cables.rhoA})
    model = model_of(robot, heavy, modes=4, tension_only=False)
    pose = pose_of([0.5, -0.3, 2.0], [2.0, -1.0, 5.0])
    eq = static_equilibrium(model, pose, heavy.f_min, heavy.f_max)
    y = eq.state.copy()
    model.split(y)[1][:] = [0.3, 0.0, -0.2, 1.0, 1.5, -1.0]
    lengths = eq.unstretched_lengths

    def total(state):
        return sum(energy(model, state, lengths).values())

    start = total(y)
    given = energy(model, y, lengths)["kinetic"]
    f = lambda state: rhs_reference(model, state, lengths, CableInput.LENGTH)  # noqa: E731
    drift = 0.0
    for _ in range(500):
        y = rk4(f, y, 4e-5)
        drift = max(drift, abs(total(y) - start))
    assert drift < 1e-12 * given, drift / given


def test_the_etd_step_in_space_converges_to_fine_rk4():
    """One ETDRK4 step of 1 ms (the modal oscillators exact) against 100 RK4 steps, CoGiRo
    with 8 modes leaving its equilibrium with the EE pushed: they agree to 1e-3 of the
    state's change over the step (measured 4.7e-4), halving the step cuts the gap at least
    10× (measured 12×: fourth order), and the quaternion leaves the step of unit length
    (from one 1 % too long)."""
    robot = COGIRO.make_robot()
    model = model_of(robot, COGIRO.cables, modes=8)
    pose = pose_of([0.5, -0.3, 2.0], [2.0, -1.0, 5.0])
    eq = static_equilibrium(model, pose, COGIRO.cables.f_min, COGIRO.cables.f_max)
    y = eq.state.copy()
    model.split(y)[1][:] = [0.1, 0.0, -0.05, 0.1, 0.2, -0.1]
    lengths = eq.unstretched_lengths
    f = lambda state: rhs_reference(model, state, lengths, CableInput.LENGTH)  # noqa: E731
    gaps = []
    for h in (1e-3, 5e-4):
        fine = rk4(f, y, h / 100, 100)
        gaps.append(np.abs(etd_step(model, y, lengths, CableInput.LENGTH, h) - fine).max())
        if h == 1e-3:
            assert gaps[0] < 1e-3 * np.abs(fine - y).max()
    assert gaps[0] > 10 * gaps[1], gaps
    long = y.copy()
    long[3:7] *= 1.01
    stepped = etd_step(model, long, lengths, CableInput.LENGTH, 1e-3)
    assert abs(np.linalg.norm(stepped[3:7]) - 1) < 1e-15


def test_a_slack_cables_modes_move_through_the_etd_step_as_through_fine_rk4():
    """CoGiRo's first cable 1 % too long (its transverse frequency zero) with its modes
    moving (0.05 m/s): over an ETDRK4 step of 0.1 ms its modes move as over 100 RK4 steps,
    to 1e-3 of their motion (measured 1e-4; before Im f/ω took its limit at ω = 0 they stood
    still across the chord, 22 % short)."""
    robot = COGIRO.make_robot()
    model = model_of(robot, COGIRO.cables, modes=4)
    pose = pose_of([0.5, -0.3, 2.0], [2.0, -1.0, 5.0])
    eq = static_equilibrium(model, pose, COGIRO.cables.f_min, COGIRO.cables.f_max)
    y = eq.state.copy()
    lengths = eq.unstretched_lengths.copy()
    lengths[0] *= 1.01
    model.split(y)[3][0] = 0.05
    f = lambda state: rhs_reference(model, state, lengths, CableInput.LENGTH)  # noqa: E731
    fine = rk4(f, y, 1e-6, 100)
    stepped = etd_step(model, y, lengths, CableInput.LENGTH, 1e-4)
    start = model.split(y)[2][0]
    motion = np.abs(model.split(fine)[2][0] - start).max()
    gap = np.abs(model.split(stepped)[2][0] - model.split(fine)[2][0]).max()
    assert gap < 1e-3 * motion, gap / motion


@pytest.mark.parametrize("case", ["cogiro", "ipanema3"])
def test_the_compiled_spatial_right_hand_side_is_the_readable_one(case):
    """The compiled right-hand side of the massive plant in space against its readable face
    at random bent, moving states (turned EE, a centre of mass off P on IPAnema 3's full
    tensor), both end-force formulations, with damping, under each input law: the derivative
    to 1e-12 of its scale, the end forces and tensions to 1e-12 of theirs."""
    scenario = cdpr.load(case)
    robot = scenario.make_robot()
    if case == "ipanema3":  # a centre of mass off P and a full tensor
        turn = Rotation.from_euler("xyz", [20.0, -30.0, 40.0], degrees=True).as_matrix()
        inertia = turn @ np.array(robot.inertia) @ turn.T
        robot = Robot(robot.anchors, robot.attachments, robot.mass, inertia, robot.suspended,
                      np.array([0.02, -0.03, 0.05]))  # fmt: skip
    rng = np.random.default_rng(11)
    home = scenario.make_trajectory()(0.0)[0]
    for consistent in (True, False):
        model = model_of(robot, scenario.cables, damping=2.0, consistent=consistent)
        for kind in CableInput:
            pose = pose_of(home[:3] + rng.uniform(-0.1, 0.1, 3), rng.uniform(-6, 6, 3))
            y = random_spatial_state(model, rng, pose)
            chords = np.linalg.norm(model.chords(pose), axis=1)
            u = 0.999 * chords if kind is CableInput.LENGTH else rng.uniform(300, 900, model.n)
            want, want_forces = accelerations(model, y, u, kind)
            got, forces, tensions, _ = spatial_kernel(model, y, u, kind)
            scale = np.abs(want).max()
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale)
            np.testing.assert_allclose(forces, want_forces, rtol=0,
                                       atol=1e-12 * np.abs(want_forces).max())  # fmt: skip
            tension = cable_forces(model, y, u, kind).tension
            np.testing.assert_allclose(tensions, np.column_stack([tension.min(1), tension.max(1)]),
                                       rtol=0, atol=1e-12 * tension.max())  # fmt: skip
