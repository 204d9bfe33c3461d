"""Drive cdpr's controllers tick by tick against a plant written outside cdpr.

The plant here is someone else's: a rigid end-effector on straight, elastic, massless cables,
written from scratch in NumPy with its own RK4, with two kinds of winch. Force-controlled
winches keep the commanded tension over the tick (what cdpr's massless plant does, so its run
must come out the same). Length-controlled winches set an unstretched length once per tick
and hold it: the cable then pulls with EA (l/L − 1), which changes as the end-effector moves
within the tick. cdpr supplies only the controller, through its step-wise face:
``cdpr.make_controller`` (no cdpr plant is built), ``reset``, ``step`` with the measured pose
and velocity, and ``cdpr.cable.commanded_length`` to turn the commanded tensions into the
lengths the winches set (the exact law L = l / (1 + T/EA), under which a straight cable
carries the commanded tension at the start of the tick).

    python examples/external_plant.py

prints the maximum tracking error of the PID on both winches, beside the PID's on cdpr's own
massless plant: held lengths make a stiff spring of every cable within the tick, and a PID
designed for force-controlled cables meets it as a disturbance.
"""

from __future__ import annotations

import numpy as np

import cdpr


class ElasticStrings:
    """A rigid EE (y, z, θ) on straight elastic cables; state (6,): pose [m, m, rad] and its
    rate. winch "force": the commanded tensions are held over the tick; "length": the
    unstretched lengths are."""

    def __init__(self, scenario: cdpr.Scenario, winch: str, substeps: int = 1) -> None:
        self.winch = winch
        robot = scenario.make_robot()
        self.anchors, self.attachments = robot.anchors, robot.attachments
        self.mass, self.inertia = robot.mass, robot.inertia
        self.EA, self.gravity = scenario.cables.EA, scenario.simulation.gravity
        self.substeps = substeps

    def cables(self, pose):
        """Attachment vectors r_i (rotated) and the vectors from attachment to anchor (n, 2)."""
        c, s = np.cos(pose[2]), np.sin(pose[2])
        r = self.attachments @ np.array([[c, s], [-s, c]])
        return r, self.anchors - pose[:2] - r

    def chords(self, pose):
        return np.linalg.norm(self.cables(pose)[1], axis=1)

    def derivative(self, state, held):
        """ẏ with the winches' held inputs (tensions [N] or unstretched lengths [m])."""
        pose, rate = state[:3], state[3:]
        r, towards = self.cables(pose)
        chord = np.linalg.norm(towards, axis=1)
        if self.winch == "force":
            tension = held
        else:
            tension = np.maximum(self.EA * (chord / held - 1.0), 0.0)  # cables cannot push
        pull = (tension / chord)[:, None] * towards
        force = pull.sum(axis=0)
        torque = np.sum(r[:, 0] * pull[:, 1] - r[:, 1] * pull[:, 0])
        acceleration = [
            force[0] / self.mass,
            force[1] / self.mass - self.gravity,
            torque / self.inertia,
        ]
        return np.concatenate([rate, acceleration])

    def step(self, state, tensions, dt):
        """The state after a tick of dt [s] commanded ``tensions`` [N]."""
        held = tensions
        if self.winch == "length":
            held = cdpr.cable.commanded_length(
                tensions, self.chords(state[:3]), self.EA, law="exact"
            )
        h = dt / self.substeps
        for _ in range(self.substeps):
            k1 = self.derivative(state, held)
            k2 = self.derivative(state + 0.5 * h * k1, held)
            k3 = self.derivative(state + 0.5 * h * k2, held)
            k4 = self.derivative(state + h * k3, held)
            state = state + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return state


def track(scenario: cdpr.Scenario, winch: str) -> float:
    """Maximum tracking error [m] of the scenario's controller on the external plant."""
    controller = cdpr.make_controller(scenario)
    controller.reset()
    plant = ElasticStrings(scenario, winch)
    trajectory = scenario.make_trajectory()
    dt = scenario.controller.sample_time
    ticks = int(np.ceil(scenario.duration / dt - 1e-9))  # as cdpr's runs
    state = np.concatenate([trajectory(0.0)[0], np.zeros(3)])
    worst = 0.0
    for k in range(ticks + 1):
        t = k * dt
        pose, velocity = state[:3], state[3:]
        worst = max(worst, float(np.linalg.norm(trajectory(t)[0][:2] - pose[:2])))
        command = controller.step(t, pose, velocity)
        state = plant.step(state, command.forces, dt)
    return worst


def main() -> dict[str, float]:
    base = cdpr.load("paper-case1").override({"controller.natural_frequency": 10.0})
    errors = {
        "pid, force-controlled winches": track(base, "force"),
        "pid, cdpr's massless plant": cdpr.simulate(base, "massless").max_tracking_error,
        "pid, length-controlled winches": track(base, "length"),
    }
    for label, error in errors.items():
        print(f"{label}: max tracking error {1e3 * error:.3f} mm")
    return errors


if __name__ == "__main__":
    main()
