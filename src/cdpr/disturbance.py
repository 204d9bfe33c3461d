"""The Cartesian PID's answer to a disturbance wrench on a rigid EE: the pre-flight check's
estimate of the error the cables' mass causes.

A PID designed for massless cables commands the tensions T of the wrench it wants, W T. With
massive cables the EE follows its reference only under other commands T* (the sagging cables'
end force, their weight and inertia, the length law), so the PID must add d = W T* − w* to its
feed-forward wrench w*, and only its feedback can. Linearised about the reference, the pose
error e = p* − p obeys, per axis (mass M for y and z, inertia J for θ),

    ë + kd ė + kp e + ki ∫e = d / M

with the PID's own law on the error (``controllers.inversion.Feedback``: gains, the integral's
bound, the sample time) and each tick's d held over the tick, integrated exactly for the rigid
EE. Measured against the runs of the gallery and the paper's cases in docs/workspace.md.
"""

from __future__ import annotations

import numpy as np

from .controllers.inversion import Feedback


def pid_error(disturbance, mass: float, inertia: float, settings) -> np.ndarray:
    """Pose error [m, m, rad] (ticks, 3) of the PID of ``settings`` (``ControllerSettings``) at
    each tick, from rest, under the disturbance wrench [N, N, N·m] (ticks, 3) it must supply
    beyond its feed-forward; the EE a rigid body of mass [kg] and inertia [kg·m²]."""
    gains, dt = settings.gains, settings.sample_time
    feedback = Feedback(
        np.asarray(gains.kp, float),
        np.asarray(gains.kd, float),
        np.asarray(gains.ki, float),
        False,
        float(settings.integral_limit),
        float(dt),
    )
    inertias = np.array([mass, mass, inertia])
    disturbance = np.asarray(disturbance, float)
    errors = np.zeros_like(disturbance)
    error, rate, zero = np.zeros(3), np.zeros(3), np.zeros(3)
    for k, wrench in enumerate(disturbance):
        errors[k] = error
        demand = feedback.acceleration(zero, zero, zero, -error, -rate)  # kp e + kd ė + ki ∫e
        acceleration = wrench / inertias - demand  # ë = a* − p̈
        error = error + rate * dt + 0.5 * acceleration * dt * dt
        rate = rate + acceleration * dt
    return errors
