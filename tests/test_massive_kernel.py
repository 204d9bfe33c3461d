"""The compiled massive-plant kernel against its readable NumPy reference."""

import numpy as np
import pytest
from massive_helpers import model_for, planar_kernel, random_state

from cdpr.integrate import rk4
from cdpr.kernels.massive_rk4 import make_step_work, massive_step
from cdpr.kernels.protocol import new_failure, new_outputs
from cdpr.kernels.status import Status
from cdpr.plants.equilibrium import cable_statics
from cdpr.plants.massive_model import CableInput
from cdpr.plants.massive_reference import accelerations, rhs_reference


@pytest.mark.parametrize("consistent", [True, False])
@pytest.mark.parametrize("tension_only", [True, False])
@pytest.mark.parametrize("kind", list(CableInput))
def test_kernel_agrees_with_reference(consistent, tension_only, kind):
    """To 1e-13 of the largest acceleration and 1e-14 of the largest end force (measured
    1.7e-14 and 6.7e-16 over these states)."""
    model = model_for(modes=6, consistent=consistent, tension_only=tension_only, damping=0.4)
    rng = np.random.default_rng(3)
    for _ in range(10):
        y = random_state(model, rng, spread=rng.choice([1e-4, 1e-2]))
        tensions = rng.uniform(500, 4000, size=model.n)
        u = (
            tensions
            if kind is not CableInput.LENGTH
            else model.lengths(y[:3], tensions, CableInput.TENSION_EXACT)
        )
        ref, ref_forces = accelerations(model, y, u, kind)
        out, forces, lowest, slack = planar_kernel(model, y, u, kind)
        assert np.abs(out - ref).max() <= 1e-13 * np.abs(ref).max()
        assert np.abs(forces - ref_forces).max() <= 1e-14 * np.abs(ref_forces).max()


@pytest.mark.parametrize("tension_only", [True, False])
def test_kernel_reports_tension_range_and_slack(tension_only):
    from cdpr.plants.massive_reference import cable_forces

    model = model_for(modes=4, tension_only=tension_only)
    rng = np.random.default_rng(5)
    y = random_state(model, rng, spread=0.05)
    u = rng.uniform(500, 4000, size=model.n)
    _, _, tensions, slack = planar_kernel(model, y, u, CableInput.TENSION_PAPER)
    tension = cable_forces(model, y, u, CableInput.TENSION_PAPER).tension  # clamped if tension-only
    np.testing.assert_allclose(tensions[:, 0], tension.min(axis=1), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(tensions[:, 1], tension.max(axis=1), rtol=1e-12, atol=1e-9)
    bilateral = cable_forces(
        model_for(modes=4, tension_only=False), y, u, CableInput.TENSION_PAPER
    ).tension
    np.testing.assert_array_equal(slack, bilateral.min(axis=1) < 0)
    assert slack.any()  # the random state has slack parts to report


def test_compiled_tick_matches_reference_rk4():
    model = model_for(modes=4, damping=0.2)
    rng = np.random.default_rng(8)
    y = random_state(model, rng, spread=1e-3)
    u = np.array([900.0, 1500.0, 2500.0, 1100.0])
    h, steps = 2.5e-4, 4
    new = y.copy()
    work = make_step_work(y.size, model.n, model.m, model.basis.quadrature)
    status = massive_step(
        new, u, 0, h, steps, model.params, new_failure(), work, new_outputs(model.n), True
    )
    assert status == Status.OK
    slow = rk4(lambda t, s: rhs_reference(model, s, u, CableInput.TENSION_PAPER), y, 0.0, h, steps)
    # to 1e-15 of the state's largest entry (measured 4.6e-17)
    np.testing.assert_allclose(new, slow, rtol=0, atol=1e-15 * np.abs(slow).max())


def test_static_jacobian_matches_finite_differences():
    model = model_for(modes=5)
    q0 = np.array([17.3, 4.6])
    rng = np.random.default_rng(2)
    q = rng.normal(size=(5, 2)) * 1e-3
    length = 17.7
    st = cable_statics(model, q0, q, length)
    fd = np.empty_like(st.jacobian)
    for j in range(q.size):
        step = np.zeros(q.size)
        step[j] = 1e-7
        up = cable_statics(model, q0, q + step.reshape(q.shape), length).residual.ravel()
        down = cable_statics(model, q0, q - step.reshape(q.shape), length).residual.ravel()
        fd[:, j] = (up - down) / 2e-7
    np.testing.assert_allclose(st.jacobian, fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


@pytest.mark.parametrize("consistent", [True, False])
@pytest.mark.parametrize("tension_only", [True, False])
def test_compiled_statics_matches_reference_and_finite_differences(consistent, tension_only):
    from cdpr.plants.equilibrium import compiled_statics

    model = model_for(modes=5, consistent=consistent, tension_only=tension_only)
    q0 = np.array([17.3, 4.6])
    q = np.random.default_rng(4).normal(size=(5, 2)) * 2e-3
    length = 17.7
    residual, jacobian, d_length, force, d_force = compiled_statics(model, q0, q, length)
    ref = cable_statics(model, q0, q, length)
    # to 1e-14 of each one's largest entry (measured 4.5e-16, 1.8e-16, 1.4e-16)
    np.testing.assert_allclose(
        residual, ref.residual.ravel(), rtol=0, atol=1e-14 * np.abs(ref.residual).max()
    )
    np.testing.assert_allclose(
        jacobian, ref.jacobian, rtol=0, atol=1e-14 * np.abs(ref.jacobian).max()
    )
    np.testing.assert_allclose(
        force, ref.end_force, rtol=0, atol=1e-14 * np.abs(ref.end_force).max()
    )
    # derivatives with respect to L and of the end force by central differences
    h = 1e-7
    up, down = cable_statics(model, q0, q, length + h), cable_statics(model, q0, q, length - h)
    np.testing.assert_allclose(
        d_length,
        (up.residual - down.residual).ravel() / (2 * h),
        rtol=1e-5,
        atol=1e-6 * np.abs(d_length).max(),
    )
    np.testing.assert_allclose(
        d_force[:, -1], (up.end_force - down.end_force) / (2 * h), rtol=1e-5, atol=1e-6
    )
    for j in range(q.size):
        step = np.zeros(q.size)
        step[j] = h
        plus = cable_statics(model, q0, q + step.reshape(q.shape), length).end_force
        minus = cable_statics(model, q0, q - step.reshape(q.shape), length).end_force
        np.testing.assert_allclose(
            d_force[:, j], (plus - minus) / (2 * h), rtol=1e-5, atol=1e-6 * np.abs(d_force).max()
        )
