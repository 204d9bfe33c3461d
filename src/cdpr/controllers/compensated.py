"""The compensated controller: the PID's demand, with the cables' mass and elasticity taken
into account algebraically (no internal dynamics). Readable NumPy face; the compiled step is
``cdpr.kernels.compensated``. Terms (``controller.terms``), each switchable:

- ``length-law``: the command is the T that yields the wanted unstretched length under the
  plant's length law (``length_law``). Under the paper's L = l (1 − T/EA) the force a straight
  cable carries is T/(1 − T/EA), not T; under the exact L = l / (1 + T/EA) it is T, and the
  term changes nothing.
- ``end-force``: the force of a sagging cable at the EE is the static consistent end force
  F = EA q₀/L − EA ∫ t̂ dσ + ρA L g e_z/2: part of the cable's weight hangs on the EE and the
  end direction differs from the chord. The sag shape is the linearised Galerkin statics,
  q_k = 2 w⊥ L l (1 − (−1)^k) / (τ (kπ)³) across the chord, with the previous tick's tension.
- ``inertia``: a third of each cable's mass moves with its attachment point, F += ρA L q̈₀/3.
- ``midpoint``: the command is held over the tick, so it is computed for its middle: the state
  predicted half a tick ahead, the reference at t + dt/2, the tick-average reference
  acceleration.

Without any term it is the Cartesian PID (``pid``).
"""

from __future__ import annotations

import numpy as np

from ..cable import check_length_law
from ..robot import GRAVITY, Robot
from ..trajectory import Trajectory
from .base import Command, CompiledController
from .inversion import (
    Feedback,
    Limits,
    attachment_acceleration,
    midpoint_references,
    solve_lengths,
)
from .options import TERMS
from .pid import ControllerSettings
from .stepwise import Stepwise


def static_sag(EA, rhoA, gravity, k_pi, end_sign, q0, lengths, tension) -> np.ndarray:
    """The linearised static sag of each cable: modes (n, m, 2) [m] across its chord for the
    tension τ [N] and unstretched length L [m] (Galerkin statics with the weight across the
    chord as the load; a taut string)."""
    chord = np.linalg.norm(q0, axis=1)
    along = q0 / chord[:, None]
    across = np.array([0.0, -1.0])[None, :] + along[:, 1:2] * along
    size = np.linalg.norm(across, axis=1)
    direction = across / np.maximum(size, 1e-300)[:, None]
    load = rhoA * gravity * size  # weight across the chord per unstretched length [N/m]
    amplitude = (2.0 * load * lengths * chord / tension)[:, None] * (1 - end_sign) / k_pi**3
    return amplitude[:, :, None] * direction[:, None, :]


def static_parts(EA, rhoA, gravity, basis, q0, lengths, tension, sag: bool):
    """(P, Q, R) of ``inversion`` for cables at rest: F = EA q₀/L − EA ∫ t̂ dσ + ρA L g e_z/2
    with the sag of ``static_sag`` (``sag``), or a straight cable along its chord."""
    P = EA * q0
    R = np.zeros_like(q0)
    if not sag:
        return P, -EA * q0 / np.linalg.norm(q0, axis=1)[:, None], R
    modes = static_sag(EA, rhoA, gravity, basis.k_pi, basis.end_sign, q0, lengths, tension)
    slope = q0[:, None, :] + np.einsum("k,kq,nkc->nqc", basis.k_pi, basis.cos_table, modes)
    unit = slope / np.linalg.norm(slope, axis=-1)[..., None]
    R[:, 1] = 0.5 * rhoA * gravity
    return P, -EA * np.einsum("q,nqc->nc", basis.weights, unit), R


class CompensatedController(Stepwise):
    """The compensated controller for one robot (see the module docstring).

    EA [N], rhoA [kg/m]: the controller's model of the cables; modes: Galerkin modes of its
    static sag shape; terms: the corrections it applies (a subset of ``TERMS``); length_law:
    the law ("paper" or "exact") by which the plant turns the command into a length."""

    name = "compensated"

    def __init__(
        self,
        robot: Robot,
        trajectory: Trajectory,
        settings: ControllerSettings,
        f_min: float,
        f_max: float,
        EA: float,
        rhoA: float,
        terms=TERMS,
        modes: int = 8,
        gravity: float = GRAVITY,
        length_law: str = "paper",
    ) -> None:
        from ..plants.galerkin import GalerkinBasis

        unknown = set(terms) - set(TERMS)
        if unknown:
            raise ValueError(f"terms: unknown {sorted(unknown)}; choose from {', '.join(TERMS)}")
        self.robot, self.trajectory, self.settings = robot, trajectory, settings
        self.f_min, self.f_max, self.EA, self.rhoA, self.gravity = f_min, f_max, EA, rhoA, gravity
        self.terms = tuple(t for t in TERMS if t in terms)
        self.basis = GalerkinBasis.build(modes)
        self.length_law = check_length_law(length_law)
        paper_law = "length-law" in self.terms and length_law == "paper"
        self.limits = Limits(f_min, f_max, EA, paper_law)
        self.midpoint = "midpoint" in self.terms
        self.reference_offsets = (0.0, 0.5, 1.0) if self.midpoint else (0.0,)
        g = settings.gains
        self.feedback = Feedback(
            np.asarray(g.kp, float),
            np.asarray(g.kd, float),
            np.asarray(g.ki, float),
            bool(settings.feedforward),
            float(settings.integral_limit),
            float(settings.sample_time),
        )
        self.reset()

    @property
    def stop_on_infeasible(self) -> bool:
        from .base import InfeasiblePolicy

        return self.settings.infeasible is InfeasiblePolicy.ERROR

    def reset(self) -> None:
        self.feedback.reset()
        n = self.robot.n_cables
        self.acceleration = np.zeros(3)  # demanded at the last tick [m/s², rad/s²]
        self.tension = np.full(n, 0.5 * (self.f_min + self.f_max))  # of the last tick [N]
        self.lengths = np.zeros(n)  # of the last tick [m]; zero: none yet

    def command(self, t, pose, velocity, reference=None) -> Command:
        """Forces for the tick at t [s]; reference (offsets, 3, 3) as the loops sample it, or
        None to sample the trajectory (``reference``)."""
        if reference is None:
            reference = self.reference(t)
        dt = self.settings.sample_time
        if self.midpoint:
            pose = pose + 0.5 * dt * velocity + 0.125 * dt * dt * self.acceleration
            velocity = velocity + 0.5 * dt * self.acceleration
            target, rate, acceleration = midpoint_references(reference, dt)
        else:
            target, rate, acceleration = reference[0]
        demand = self.feedback.acceleration(target, rate, acceleration, pose, velocity)
        robot = self.robot
        r = robot.attachment_vectors(pose)
        q0 = -robot.cable_vectors(pose)  # anchor → attachment
        chord = np.linalg.norm(q0, axis=1)
        if not self.lengths.any():
            self.lengths = chord / (1.0 + self.tension / self.EA)
        parts = static_parts(
            self.EA,
            self.rhoA,
            self.gravity,
            self.basis,
            q0,
            self.lengths,
            self.tension,
            "end-force" in self.terms,
        )
        end_mass = self.rhoA / 3.0 if "inertia" in self.terms else 0.0
        q0dd = attachment_acceleration(demand, velocity[2], r)
        lengths, forces, feasible = solve_lengths(
            parts,
            end_mass,
            q0dd,
            r,
            chord,
            self.lengths,
            robot.mass,
            robot.inertia,
            demand,
            self.gravity,
            self.limits,
        )
        self.feedback.last_feasible = feasible
        self.acceleration, self.lengths = demand, lengths
        self.tension = self.EA * (chord / lengths - 1.0)
        if not feasible and self.stop_on_infeasible:
            from .base import InfeasibleWrenchError

            raise InfeasibleWrenchError(self.infeasible_message(t, pose))
        return Command(forces, feasible)

    def infeasible_message(self, t: float, pose: np.ndarray, state=None) -> str:
        return (
            f"compensated controller: no cable lengths within the tension limits "
            f"[{self.f_min:g}, {self.f_max:g}] N give the demanded wrench at t = {t:.4f} s "
            f"(pose = {np.array2string(pose, precision=4)})"
        )

    def compiled(self) -> CompiledController:
        """The same controller as a compiled step (``cdpr.kernels.compensated``)."""
        from ..kernels import compensated as kernel
        from ..kernels.inversion import Feedback as FeedbackParams
        from ..kernels.inversion import Limits as LimitParams
        from ..kernels.inversion import make_scratch

        fb, robot, basis = self.feedback, self.robot, self.basis
        params = kernel.CompensatedParams(
            gains=FeedbackParams(fb.kp, fb.kd, fb.ki, fb.feedforward, fb.limit, fb.sample_time),
            limits=LimitParams(
                float(self.f_min), float(self.f_max), float(self.EA), self.limits.paper_law
            ),
            anchors=robot.anchors,
            attachments=robot.attachments,
            mass=float(robot.mass),
            inertia=float(robot.inertia),
            gravity=float(self.gravity),
            EA=float(self.EA),
            rhoA=float(self.rhoA),
            k_pi=basis.k_pi,
            end_sign=basis.end_sign,
            kpi_cos=np.ascontiguousarray(basis.k_pi[:, None] * basis.cos_table),
            weights=basis.weights,
            end_force="end-force" in self.terms,
            end_mass="inertia" in self.terms,
            midpoint=self.midpoint,
            scratch=make_scratch(robot.n_cables),
            pose=np.zeros(3),
            velocity=np.zeros(3),
            feedforward=np.zeros(3),
        )
        n = robot.n_cables
        state = np.zeros(kernel.state_size(n))
        state[kernel.FEASIBLE] = 1.0
        state[kernel.TENSIONS : kernel.TENSIONS + n] = 0.5 * (self.f_min + self.f_max)
        return CompiledController(
            kernel.compensated_step,
            params,
            state,
            name=self.name,
            reference_offsets=self.reference_offsets,
            stop_on_infeasible=self.stop_on_infeasible,
            checked=False,  # cdpr's own step: unchecked, at full speed
        )


def make(scenario, robot: Robot, trajectory: Trajectory) -> CompensatedController:
    """The scenario's compensated controller (its cable model defaults to the cables)."""
    c, model = scenario.cables, scenario.controller.model
    return CompensatedController(
        robot,
        trajectory,
        scenario.controller_settings(),
        c.f_min,
        c.f_max,
        model.EA or c.EA,
        model.rhoA or c.rhoA,
        scenario.controller.terms,
        scenario.massive.modes,
        scenario.simulation.gravity,
        scenario.controller_length_law(),
    )
