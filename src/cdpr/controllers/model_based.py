"""The model-based controller: it carries its own Galerkin model of the cables (its own modes,
EA and ρA), driven by the measured EE state and the tensions it commands, predicts the state
half a tick ahead and inverts the model's end-force relation there exactly. Readable face;
the compiled step is ``cdpr.kernels.model_based``.

Per tick: the model's EE state is replaced by the measurement (its cable modes are its own);
the model runs half a tick with the previous command (the prediction); the PID demands an
acceleration at the middle of the tick (reference at t + dt/2, tick-average feed-forward); the
consistent end force of the predicted state, G_i = P_i/L + Q_i + R_i L
(``massive_reference.end_force_parts``) with the end mass ρA L (1/3 − 2 Σ b_k²), gives the
lengths (``inversion.solve_lengths``) and the model's length law (the plant's, unless
``[controller.model] length_law`` states another) the command at the mid-tick chord; then the
model runs the whole tick with that command, from the measured state.
"""

from __future__ import annotations

import numpy as np

from ..plants.base import PlantError
from ..plants.massive import MassivePlant
from ..plants.massive_reference import end_force_parts
from ..robot import GRAVITY, Robot
from ..trajectory import Trajectory
from .base import Command, CompiledController, InfeasiblePolicy, InfeasibleWrenchError
from .inversion import Feedback, Limits, attachment_acceleration, midpoint_references, solve_lengths
from .pid import ControllerSettings
from .stepwise import Stepwise


class ModelBasedController(Stepwise):
    """The model-based controller for one robot (see the module docstring); ``model`` is the
    controller's own massive plant (its parameters may differ from the real one's)."""

    name = "model-based"
    reference_offsets = (0.0, 0.5, 1.0)

    def __init__(
        self,
        model: MassivePlant,
        trajectory: Trajectory,
        settings: ControllerSettings,
        f_min: float,
        f_max: float,
        gravity: float = GRAVITY,
    ) -> None:
        self.model, self.trajectory, self.settings = model, trajectory, settings
        self.robot: Robot = model.model.robot
        self.f_min, self.f_max, self.gravity = f_min, f_max, gravity
        cable = model.model.cable
        self.EA, self.rhoA = cable.EA, cable.rhoA
        self.length_law = model.length_law
        self.limits = Limits(f_min, f_max, cable.EA, self.length_law == "paper")
        g = settings.gains
        self.feedback = Feedback(
            np.asarray(g.kp, float),
            np.asarray(g.kd, float),
            np.asarray(g.ki, float),
            bool(settings.feedforward),
            float(settings.integral_limit),
            float(settings.sample_time),
        )
        self.state = None  # the model's state; ``reset`` (at the start of a run) sets it

    @property
    def stop_on_infeasible(self) -> bool:
        return self.settings.infeasible is InfeasiblePolicy.ERROR

    def reset(self) -> None:
        """The model at rest in its static equilibrium at the trajectory's start."""
        self.feedback.reset()
        start = self.trajectory(0.0)[0]
        self.state = self.model.initial_state(start)
        chord = np.linalg.norm(self.model.model.chords(start), axis=1)
        self.lengths = self.model.initial_lengths.copy()
        self.tensions = self.limits.command(self.lengths, chord)
        self.half = self.model.half_tick()

    def command(self, t, pose, velocity, reference=None) -> Command:
        """Forces for the tick at t [s]; reference (offsets, 3, 3) as the loops sample it, or
        None to sample the trajectory (``reference``). The first command after construction
        resets the controller (its model at rest in its start equilibrium)."""
        if self.state is None:
            self.reset()
        if reference is None:
            reference = self.reference(t)
        model = self.model.model
        measured = self.state.copy()
        measured[:3], measured[3:6] = pose, velocity
        try:
            middle = self.model.step(measured, self.tensions, self.half)
        except PlantError:  # no prediction: evaluate at the measured state
            middle = measured
        target, rate, acceleration = midpoint_references(reference, self.settings.sample_time)
        demand = self.feedback.acceleration(target, rate, acceleration, middle[:3], middle[3:6])
        r = self.robot.attachment_vectors(middle[:3])
        chord = np.linalg.norm(model.chords(middle[:3]), axis=1)
        lengths, forces, feasible = solve_lengths(
            end_force_parts(model, middle),
            self.rhoA * model.basis.end_mass_fraction,
            attachment_acceleration(demand, middle[5], r),
            r,
            chord,
            self.lengths,
            self.robot.mass,
            self.robot.inertia,
            demand,
            self.gravity,
            self.limits,
        )
        self.feedback.last_feasible = feasible
        try:
            self.state = self.model.step(measured, forces, self.model.tick)
        except PlantError:  # the model keeps its modes of the last tick
            pass
        self.lengths, self.tensions = lengths, forces
        if not feasible and self.stop_on_infeasible:
            raise InfeasibleWrenchError(self.infeasible_message(t, pose))
        return Command(forces, feasible)

    def infeasible_message(self, t: float, pose: np.ndarray, state=None) -> str:
        return (
            f"model-based controller: no cable lengths within the tension limits "
            f"[{self.f_min:g}, {self.f_max:g}] N give the demanded wrench at t = {t:.4f} s "
            f"(pose = {np.array2string(pose, precision=4)})"
        )

    def compiled(self) -> CompiledController:
        """The same controller as a compiled step (``cdpr.kernels.model_based``), its model
        at its start equilibrium."""
        from ..kernels import model_based as kernel
        from ..kernels.inversion import FEASIBLE, make_scratch
        from ..kernels.inversion import Feedback as FeedbackParams
        from ..kernels.inversion import Limits as LimitParams
        from ..kernels.massive_plant import make_massive_work
        from ..kernels.protocol import new_failure, new_outputs

        self.reset()
        fb, robot, plant = self.feedback, self.robot, self.model
        size, n = self.state.size, robot.n_cables
        params = kernel.ModelBasedParams(
            gains=FeedbackParams(fb.kp, fb.kd, fb.ki, fb.feedforward, fb.limit, fb.sample_time),
            limits=LimitParams(
                float(self.f_min), float(self.f_max), float(self.EA), self.limits.paper_law
            ),
            anchors=robot.anchors,
            attachments=robot.attachments,
            mass=float(robot.mass),
            inertia=float(robot.inertia),
            gravity=float(self.gravity),
            end_mass_rate=float(self.rhoA * plant.model.basis.end_mass_fraction),
            full=plant.tick,
            half=self.half,
            work=make_massive_work(plant.tick, size, np.linspace(0.0, 1.0, 2)),
            outputs=new_outputs(n),
            failure=new_failure(),
            scratch=make_scratch(n),
            measured=np.zeros(size),
            middle=np.zeros(size),
            feedforward=np.zeros(3),
        )
        state = np.zeros(kernel.state_size(n, size))
        state[FEASIBLE] = 1.0
        state[kernel.TENSIONS : kernel.TENSIONS + n] = self.tensions
        state[kernel.TENSIONS + n : kernel.TENSIONS + 2 * n] = self.lengths
        state[kernel.TENSIONS + 2 * n :] = self.state
        return CompiledController(
            kernel.model_based_step,
            params,
            state,
            name=self.name,
            reference_offsets=self.reference_offsets,
            stop_on_infeasible=self.stop_on_infeasible,
            checked=False,  # cdpr's own step: unchecked, at full speed
        )


def make(scenario, robot: Robot, trajectory: Trajectory) -> ModelBasedController:
    """The scenario's model-based controller: its model is the massive plant built from the
    scenario with the controller's EA, ρA and modes (default: the cables', 4 modes)."""
    from ..plants import make_plant

    c, model = scenario.cables, scenario.controller.model
    own = scenario.override(
        {
            "cables.EA": model.EA or c.EA,
            "cables.rhoA": model.rhoA or c.rhoA,
            "massive.modes": model.modes,
            "massive.quadrature_points": None,
            "massive.length_law": scenario.controller_length_law(),
        }
    )
    return ModelBasedController(
        make_plant(own, "massive", robot, trajectory),
        trajectory,
        scenario.controller_settings(),
        c.f_min,
        c.f_max,
        scenario.simulation.gravity,
    )
