"""Cables with mass and axial elasticity: the Galerkin plant coupled to the end-effector.

Per tick the controller's forces T set the unstretched lengths through the length law,
evaluated at every integrator stage from the current chord (the controller holds T, not L).
The plant integrates a tick with RK4 substeps or ETDRK4 steps, chosen with their count from
the frequencies of the linearised plant at the start equilibrium, scaled to the shortest
chord the reference path reaches (on a spatial robot RK4 only). Its compiled faces are
``cdpr.kernels.massive_plant`` (planar) and ``cdpr.kernels.massive_spatial``.
"""

from __future__ import annotations

import threading

import numpy as np

from ..cable import CableProperties, check_length_law
from ..geometry import planar
from ..integrate import RK4_STABILITY_LIMIT
from ..kernels import massive as kernel
from ..kernels import massive_plant as face
from ..kernels import massive_spatial as spatial_face
from ..kernels.protocol import PlantFace, new_failure, new_outputs
from ..kernels.status import Scheme, Status
from ..robot import GRAVITY, Robot
from ..step_inputs import kernel_array
from .base import IntegrationInfo, PlantError, PlantOutputs, checked_step, compiled_face
from .equilibrium import MEMO_SIZE, Equilibrium, memoised_equilibrium
from .galerkin import GalerkinBasis
from .massive_model import CableInput, MassiveModel

DEFAULT_OMEGA_STEP = 2.75
"""Target |ω_max h| for the automatic plant step [-]. Classical RK4 is stable up to 2√2 ≈ 2.83;
ω_max is the plant's own largest eigenvalue scaled to the shortest chord of the path, and a
run that still diverges stops with an error. At this step the highest modes are damped by the
integrator, while the EE path and end tensions agree with 8× smaller steps (tests)."""

ETD_ACCURACY = 0.7
"""Largest |ω h| left to the explicit part of ETDRK4 (the remainder's highest frequency) [-].
At 0.7 the case-2 closed loop agrees with 32 RK4 substeps to 1e-7 m and 2 mN (tests)."""
ETD_COST = 1.8
"""Cost of one ETDRK4 step relative to one RK4 step, used by the automatic choice [-]:
measured 1.5–2 on this project's benchmark machine (four right-hand sides, as RK4, plus the
ETD coefficients and the modal rotations)."""
DAMPING_STEP = 2.5
"""Largest (c/ρA) h: both schemes treat the cable damping explicitly (RK4's real-axis limit
is 2.79) [-]."""
FREQUENCY_MARGIN = 1.01
"""Factor on the cables' own highest frequency for the coupling to the end-effector [-]."""
MAX_SUBSTEPS = 10_000
"""Most RK4 substeps per controller tick the automatic step may choose [-]."""

_STATUS = {
    Status.NON_POSITIVE_LENGTH: "the length law gave an unstretched length ≤ 0 (tension ≥ EA)",
    Status.DEGENERATE_CABLE: "the cable folded onto a point (|∂p/∂σ| = 0)",
    Status.STATE_NOT_FINITE: "the state became non-finite (the integration diverged)",
    Status.STRAIN_LIMIT: "the strain passed 1 (the cable doubled its length): a runaway",
}


_frequency_memo: dict[int, tuple[Equilibrium, tuple[float, float]]] = {}
_frequency_lock = threading.Lock()


def _remembered_frequencies(plant, eq: Equilibrium) -> tuple[float, float]:
    """``plant.frequencies(eq)`` remembered for the remembered equilibria (one object per
    model, pose and limits: ``memoised_equilibrium``); the entry holds ``eq``, so its id
    stays its own."""
    with _frequency_lock:
        found = _frequency_memo.get(id(eq))
    if found is not None and found[0] is eq:
        return found[1]
    value = plant.frequencies(eq)
    with _frequency_lock:
        _frequency_memo[id(eq)] = (eq, value)
        while len(_frequency_memo) > MEMO_SIZE:
            _frequency_memo.pop(next(iter(_frequency_memo)))
    return value


class MassivePlant:
    """The massive elastic cable plant (see module docstring).

    substeps: plant steps per controller tick, or None to choose them from the spectrum.
    path_chords [m]: shortest chord of each cable along the reference path (for the step).
    strain_limit [-]: strain above which a cable is reported as overstretched (an event).
    """

    name = "massive"
    label = "MC (massive cables)"
    color = "tab:red"

    def __init__(
        self,
        robot: Robot,
        cable: CableProperties,
        sample_time: float,
        *,
        modes: int = 8,
        quadrature: int | None = None,
        tension_only: bool = True,
        length_law: str = "paper",
        end_force: str = "consistent",
        f_min: float = 0.0,
        f_max: float = np.inf,
        substeps: int | None = None,
        integrator: str = "auto",
        omega_step: float = DEFAULT_OMEGA_STEP,
        path_chords: np.ndarray | None = None,
        gravity: float = GRAVITY,
        strain_limit: float = 0.05,
    ) -> None:
        check_length_law(length_law)
        if end_force not in ("paper", "consistent"):
            raise ValueError(f"end_force = {end_force!r}: choose 'paper' or 'consistent'")
        if integrator not in ("auto", "rk4", "etdrk4"):
            raise ValueError(f"integrator = {integrator!r}: choose 'auto', 'rk4' or 'etdrk4'")
        if integrator == "etdrk4" and robot.pattern is not planar:
            raise ValueError(
                "integrator = 'etdrk4': ETDRK4 is planar only so far; a spatial robot's massive "
                "plant integrates by RK4 (choose 'auto' or 'rk4')"
            )
        self.scheme = integrator
        if not 0 < omega_step < RK4_STABILITY_LIMIT:
            raise ValueError(
                f"omega_step = {omega_step}: must be in (0, {RK4_STABILITY_LIMIT:.3f}) for RK4"
            )
        self.model = MassiveModel(
            robot,
            cable,
            GalerkinBasis.build(modes, quadrature),
            gravity,
            tension_only,
            end_force == "consistent",
        )
        self.length_law = length_law
        self.kind = CableInput.TENSION_PAPER if length_law == "paper" else CableInput.TENSION_EXACT
        self.sample_time = sample_time
        self.f_min, self.f_max = f_min, f_max
        self._substeps = substeps
        self.omega_step = omega_step
        self.path_chords = path_chords
        self.strain_limit = strain_limit
        self._failure = new_failure()
        self._scratch = new_outputs(robot.n_cables)
        self._fallbacks = np.zeros(1, dtype=np.int64)
        self.start: Equilibrium | None = None
        self.integration = IntegrationInfo("rk4", substeps or 0, 0.0)
        self.tick = self._tick("rk4", substeps or 1, substeps or 1)
        self._work = self._new_work(np.linspace(0.0, 1.0, 2))

    @property
    def _planar(self) -> bool:
        return self.model.robot.pattern is planar

    def _tick(self, scheme: str, steps: int, rk4_steps: int):
        """The tick's settings: a ``MassiveTick``, or on a spatial robot a
        ``SpatialMassiveTick`` (RK4 only)."""
        settings = (int(self.kind), float(self.sample_time), scheme == "etdrk4", int(steps),
                    int(rk4_steps))  # fmt: skip
        if self._planar:
            return face.MassiveTick(self.model.params, *settings)
        body = self.model.robot.body
        inertia = np.ascontiguousarray(body.inertia, dtype=float)
        com = np.ascontiguousarray(body.com, dtype=float)
        return spatial_face.SpatialMassiveTick(self.model.params, inertia, com, *settings)

    def _new_work(self, sigma: np.ndarray):
        make = face.make_massive_work if self._planar else spatial_face.make_spatial_massive_work
        work = make(self.tick, self.model.state_size, sigma)
        return work._replace(fallbacks=self._fallbacks)

    def _kernels(self, tick) -> tuple:
        """(advance, evaluate, shapes) of the compiled face for ``tick``'s scheme."""
        if self._planar:
            return face.advance_kernel(tick), face.evaluate, face.shapes
        return spatial_face.rk4_tick, spatial_face.evaluate, spatial_face.shapes

    # -- set-up ---------------------------------------------------------------------------
    def equilibrium(self, pose: np.ndarray, shape_points: int = 21) -> Equilibrium:
        """Static equilibrium at ``pose`` (the pattern's), tensions nearest the static ICF forces
        (remembered: read-only arrays)."""
        return memoised_equilibrium(self.model, pose, self.f_min, self.f_max, shape_points)

    def initial_state(self, pose: np.ndarray) -> np.ndarray:
        """The static equilibrium at ``pose``; also chooses the integrator and its step and
        resets the run's counters."""
        self._fallbacks = np.zeros(1, dtype=np.int64)
        self.start = self.equilibrium(pose)
        omega, slow = _remembered_frequencies(self, self.start)
        shortest = float(self.start.unstretched_lengths.min())
        reach = shortest if self.path_chords is None else float(np.min(self.path_chords))
        factor = max(1.0, shortest / reach)  # frequencies grow like 1/L along the path
        damping = self.model.cable.damping / self.model.cable.rhoA  # modal damping rate [1/s]
        ts = self.sample_time
        rk4_steps = max(
            1,
            int(np.ceil(ts * omega * factor / self.omega_step)),
            int(np.ceil(ts * damping / DAMPING_STEP)),
        )
        etd_steps = max(
            1,
            int(np.ceil(ts * slow * factor / ETD_ACCURACY)),
            int(np.ceil(ts * damping / DAMPING_STEP)),
        )
        scheme = self.scheme if self._planar else "rk4"  # ETDRK4: planar only so far
        if scheme == "auto":
            fixed = self._substeps is not None
            scheme = "etdrk4" if not fixed and ETD_COST * etd_steps < rk4_steps else "rk4"
        if self._substeps is not None:
            steps = self._substeps
        else:
            steps = etd_steps if scheme == "etdrk4" else rk4_steps
            if steps > MAX_SUBSTEPS:
                raise PlantError(
                    f"the highest modal frequency {omega * factor / (2 * np.pi):.3g} Hz needs "
                    f"{steps} {scheme} steps per tick (at most {MAX_SUBSTEPS}): reduce "
                    "massive.modes or check cables.EA and cables.rhoA"
                )
        self.tick = self._tick(scheme, steps, rk4_steps)
        self._work = self._new_work(np.linspace(0.0, 1.0, 2))
        self.integration = IntegrationInfo(
            scheme,
            steps,
            ts / steps,
            {
                "omega_max": omega,
                "omega_max_on_path": omega * factor,
                "omega_step": omega * factor * ts / steps,
                "omega_remainder": slow * factor,
                "rk4_substeps": rk4_steps,
                "etd_steps": etd_steps,
                "equilibrium_residual": self.start.residual,
                "modes": self.model.m,
                "quadrature_points": self.model.basis.quadrature,
                "end_force": "consistent" if self.model.consistent else "paper",
                "length_law": self.length_law,
                "tension_only": str(self.model.tension_only),
            },
        )
        return self.start.state.copy()

    def frequencies(self, eq: Equilibrium) -> tuple[float, float]:
        """(highest, remainder) frequencies at an equilibrium [rad/s], from each cable's
        2m × 2m statics Jacobian with both ends fixed (stiffness K), times FREQUENCY_MARGIN.

        highest: an upper estimate of the largest |λ| of the linearised plant, the cables'
        axial modes (the coupling to the EE raises it by at most 0.2 % in the paper's cases;
        tests compare with the eigenvalues of the whole plant's Jacobian, ``jacobian``).
        remainder: the largest frequency left to the explicit part of ETDRK4, K minus the
        frozen modal oscillators (axial and transverse)."""
        from .equilibrium import compiled_statics
        from .massive_reference import modal_oscillators

        chords, planes = self.model.robot.pattern.cable_planes(self.model.chords(eq.pose))
        if self._planar:
            axes, omega = modal_oscillators(
                self.model, eq.state, eq.unstretched_lengths, CableInput.LENGTH
            )
        highest = remainder = 0.0
        for i in range(self.model.n):
            # a cable at rest lies in its vertical plane: its modes there, (m, 2)
            in_plane = eq.modes[i] @ planes[i].T
            statics = compiled_statics(self.model, chords[i], in_plane, eq.unstretched_lengths[i])
            stiffness = -2.0 * statics[1]
            highest = max(highest, _largest_frequency(stiffness))
            if not self._planar:  # out of its plane a cable swings as a taut string, below its
                continue  # in-plane modes; and no ETD remainder in space
            frozen = sum(
                np.kron(np.diag(omega[i, :, d] ** 2), np.outer(axes[i, d], axes[i, d]))
                for d in range(2)
            )
            remainder = max(remainder, _largest_frequency(stiffness - frozen))
        if not self._planar:
            remainder = highest
        return FREQUENCY_MARGIN * highest, FREQUENCY_MARGIN * remainder

    @property
    def initial_lengths(self) -> np.ndarray:
        """Unstretched lengths of the start equilibrium [m]."""
        if self.start is None:
            raise RuntimeError("call initial_state first")
        return self.start.unstretched_lengths

    def jacobian(self, state: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """∂ẏ/∂y with the unstretched lengths held, by central differences [SI]."""
        if not self._planar:
            raise PlantError("the massive plant is linearised on planar robots only so far")
        out = np.empty((state.size, state.size))
        status = kernel.jacobian(  # writable copies: one signature for every caller
            np.array(state, dtype=float),
            np.array(lengths, dtype=float),
            int(CableInput.LENGTH),
            self.model.params,
            out,
        )
        if status != Status.OK:
            reason = _STATUS.get(Status(status), Status(status).name.lower())
            raise PlantError(f"the plant cannot be linearised at this state: {reason}")
        return out

    def highest_frequency(self, eq: Equilibrium) -> float:
        """Upper estimate of the largest |λ| of the linearised plant [rad/s] (``frequencies``)."""
        return self.frequencies(eq)[0]

    # -- evaluation -----------------------------------------------------------------------
    def _checked(self, state, u, kind) -> tuple[np.ndarray, np.ndarray]:
        """(state, u) checked and as the kernels take them (``checked_step``); u is lengths
        for ``CableInput.LENGTH``, else tensions."""
        what = "lengths [m]" if kind == CableInput.LENGTH else "tensions [N]"
        return checked_step("massive", state, self.model.state_size, u, self.model.n, what)

    def _evaluate(self, state, u, kind):
        state, u = self._checked(state, u, kind)
        step = self._work.step
        out = np.empty_like(state)
        self._failure.substep[0] = -1  # not in a step
        status, highest = self.model.compiled_rhs(
            state, u, kind, out, step.forces, step.lowest, step.slack, step.rhs, self._failure
        )
        if status != Status.OK:
            raise self.failure(status, self._failure)
        tensions = np.column_stack([step.lowest, highest])
        return out, step.forces.copy(), tensions, step.slack.copy()

    def rhs(self, state: np.ndarray, u: np.ndarray, kind: CableInput | None = None):
        """ẏ for input u (tensions under the length law by default) [SI]."""
        return self._evaluate(state, u, self.kind if kind is None else kind)[0]

    def failure(self, status: int, where) -> PlantError:
        """The error for a kernel status, naming the cable and, in a step, which scheme ran
        it, its size and its |ω h| against the scheme's stability limit (also as the error's
        ``stability``: |ω h|, limit)."""
        cable, substep, scheme = (int(a[0]) for a in (where.cable, where.substep, where.scheme))
        prefix = f"cable {cable + 1}: " if cable >= 0 else ""
        if substep < 0:
            return PlantError(f"{prefix}{_STATUS[status]}")
        error = PlantError(f"{prefix}{_STATUS[status]} in {self.describe_step(substep, scheme)}")
        error.stability = self._stability(scheme)[:2]
        return error

    def _stability(self, scheme: int) -> tuple[float, float, float, int]:
        """(|ω h|, its limit, h [s], steps per tick) of a step of ``scheme``: for RK4 with the
        plant's highest frequency on the path, for ETDRK4 with the frequencies it leaves to
        its explicit part (against RK4's limit, nominally)."""
        info, ts = self.integration, self.sample_time
        if scheme == Scheme.ETDRK4:
            omega = float(info.notes.get("omega_remainder", 0.0))
            steps = info.substeps
        else:
            omega = float(info.notes.get("omega_max_on_path", 0.0))
            fallback = info.scheme == "etdrk4"
            steps = int(info.notes.get("rk4_substeps", 1)) if fallback else info.substeps
        h = ts / steps
        return omega * h, RK4_STABILITY_LIMIT, h, steps

    def describe_step(self, substep: int, scheme: int) -> str:
        """'RK4 substep 3 of 5 (…)': the failing step, its size and stability in words."""
        omega_h, limit, h, steps = self._stability(scheme)
        if scheme == Scheme.ETDRK4:
            return (
                f"ETDRK4 step {substep + 1} of {steps} (step {h:.3g} s; the stiff cable modes "
                f"are integrated exactly, the rest has |ω h| = {omega_h:.2f})"
            )
        where = f"RK4 substep {substep + 1} of {steps} per tick"
        if self.integration.scheme == "etdrk4":
            where += " (ETDRK4 hands a tick with a slack cable to RK4)"
        side = "within" if omega_h <= limit else "beyond"
        return f"{where}: step {h:.3g} s, |ω_max h| = {omega_h:.2f}, {side} RK4's limit {limit:.2f}"

    def _advance(self, state, u, kind):
        if self.start is None:
            from ..step_inputs import StepInputError

            raise StepInputError(
                "massive plant: call initial_state(pose) before advance (it finds the start "
                "equilibrium and chooses the integrator's step)"
            )
        state, u = self._checked(state, u, kind)
        params = self.tick if kind == self.kind else self.tick._replace(law=int(kind))
        return self.step(state, u, params)

    def step(self, state: np.ndarray, u: np.ndarray, tick: face.MassiveTick) -> np.ndarray:
        """The state after the interval of ``tick`` (a ``MassiveTick``, e.g. ``half_tick()``)
        with the input u held (tensions under the plant's length law)."""
        new = np.array(state, dtype=float)
        u = kernel_array(u)
        advance = self._kernels(tick)[0]
        status = advance(tick, new, u, self._work, self._scratch, self._failure)
        if status != Status.OK:
            raise self.failure(status, self._failure)
        return new

    def half_tick(self) -> face.MassiveTick:
        """The plant's tick settings for half a controller tick (half the steps, at least one,
        so that no step is longer than in a whole tick)."""
        t = self.tick
        return t._replace(
            tick=0.5 * t.tick,
            steps=max(1, -(-t.steps // 2)),
            rk4_steps=max(1, -(-t.rk4_steps // 2)),
        )

    def face_arguments(self, sigma: np.ndarray) -> tuple:
        """(params, work, outputs, failure) of the compiled face's kernels, the work fresh and
        for cable points at σ [-]: what ``compiled`` holds, without compiling anything."""
        return self.tick, self._new_work(sigma), new_outputs(self.model.n), new_failure()

    def compiled(self, sigma: np.ndarray) -> PlantFace:
        return compiled_face(self._kernels(self.tick), *self.face_arguments(sigma), "massive")

    @property
    def fallback_ticks(self) -> int:
        """Ticks of the current run that ETDRK4 handed to RK4 because a cable was slack [-]."""
        return int(self._fallbacks[0])

    def notes(self) -> dict[str, float | str]:
        if self.integration.scheme != "etdrk4":
            return {}
        return {"etd_fallback_ticks": self.fallback_ticks}

    def setup_events(self) -> list[dict]:
        """An RK4 step forced beyond its stability limit (``simulation.substeps``)."""
        info = self.integration
        omega_step = float(info.notes.get("omega_step", 0.0))
        if info.scheme != "rk4" or omega_step <= RK4_STABILITY_LIMIT:
            return []
        return [
            {
                "kind": "unstable-step",
                "time": 0.0,
                "cable": None,
                "value": omega_step,
                "message": f"|ω_max h| = {omega_step:.2f} exceeds RK4's stability limit "
                f"{RK4_STABILITY_LIMIT:.2f} with {info.substeps} substeps per "
                'tick: expect divergence (use simulation.substeps = "auto")',
            }
        ]

    def events(self, result) -> list[dict]:
        """Cables stretched beyond ``strain_limit`` (largest tension along the cable / EA)."""
        found = []
        if not result.tensions_max.size:
            return found
        t, limit = result.t, self.strain_limit
        strain = result.tensions_max / self.model.cable.EA
        for cable in range(strain.shape[1]):
            over = strain[:, cable] > limit
            if over.any():
                k = int(np.argmax(over))
                peak = float(strain[:, cable].max())
                found.append(
                    {
                        "kind": "overstretch",
                        "time": float(t[k]),
                        "cable": cable + 1,
                        "value": peak,
                        "message": f"cable {cable + 1} stretched beyond the strain limit "
                        f"{limit:g} at t = {t[k]:.3f} s (peak strain {peak:.3g})",
                    }
                )
        return found

    def advance(self, state: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        return self._advance(state, tensions, self.kind)

    def commanded_lengths(self, state: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        """The unstretched lengths [m] this plant sets for the commanded ``tensions`` [N] at the
        state's pose, by its length law (``cdpr.cable.commanded_length``)."""
        state, tensions = checked_step(
            "massive", state, self.model.state_size, tensions, self.model.n
        )
        return self.model.lengths(self._pose(state), tensions, self.kind)

    def advance_lengths(self, state: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """One tick with the unstretched lengths [m] held (direct dynamics, no controller)."""
        return self._advance(state, lengths, CableInput.LENGTH)

    def _pose(self, state: np.ndarray) -> np.ndarray:
        return state[: self.model.robot.pattern.POSE_SIZE]

    def pose_velocity(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pose, rate, _, _ = self.model.split(np.asarray(state))
        return pose.copy(), rate.copy()

    def _outputs(self, state, u, kind) -> PlantOutputs:
        _, forces, tensions, slack = self._evaluate(state, u, kind)
        return PlantOutputs(
            np.linalg.norm(forces, axis=1), tensions[:, 0], slack.copy(), tensions[:, 1]
        )

    def outputs(self, state: np.ndarray, tensions: np.ndarray) -> PlantOutputs:
        return self._outputs(state, tensions, self.kind)

    def outputs_lengths(self, state: np.ndarray, lengths: np.ndarray) -> PlantOutputs:
        return self._outputs(state, lengths, CableInput.LENGTH)

    def tensions_for_lengths(self, state: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """Tension a straight cable of length L would carry at the current chord [N]."""
        chord = np.linalg.norm(self.model.chords(self._pose(state)), axis=1)
        return self.model.cable.EA * (chord / lengths - 1)

    def cable_shapes(self, state: np.ndarray, points: int) -> np.ndarray:
        pose, _, q, _ = self.model.split(state)
        q0 = self.model.chords(pose)
        sigma = np.linspace(0.0, 1.0, points)
        anchors = self.model.robot.anchors
        return np.array(
            [anchors[i] + self.model.basis.shape(q0[i], q[i], sigma) for i in range(self.model.n)]
        )

    def energy(self, state: np.ndarray, lengths: np.ndarray) -> dict[str, float]:
        """Kinetic, elastic and gravitational energy with held lengths [J]."""
        from .massive_reference import energy

        return energy(self.model, state, lengths)


def _largest_frequency(stiffness: np.ndarray) -> float:
    """√ of the largest |eigenvalue| of a stiffness matrix [rad/s]."""
    return float(np.sqrt(np.abs(np.linalg.eigvals(stiffness)).max()))
