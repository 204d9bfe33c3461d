"""The ``[controller]`` section of a scenario: the kind, the sample time, the gains, and the
compensating controllers' terms and cable model (``[controller.model]``)."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from ..cable import LengthLaw
from ..sections import FieldProblem, NonNegative, Positive, Section, Triple
from .pid import PIDGains

DEFAULT_NATURAL_FREQUENCY = 10.0
"""Controller bandwidth used when a scenario gives no gains [rad/s]."""
TERMS = ("length-law", "end-force", "inertia", "midpoint")
"""The corrections of the compensated controller (docs/control.md)."""
Term = Literal["length-law", "end-force", "inertia", "midpoint"]


class ControllerModel(Section):
    """The compensating controllers' own model of the cables: EA [N] and rhoA [kg/m] (default:
    the cables' own, i.e. a perfect model), the modes per cable of the model-based
    controller's internal Galerkin model, and the length law it inverts (default: the massive
    plant's, ``massive.length_law``; the pre-flight says when the two differ)."""

    EA: Positive | None = None
    rhoA: Positive | None = None
    modes: Annotated[int, Field(ge=1, le=64)] = 4
    length_law: LengthLaw | None = None


class ControllerSection(Section):
    """The controller: its kind (``cdpr.controllers``: "pid", the Cartesian PID designed for
    massless cables, by default; "compensated"; "model-based"; "python:MODULE:FACTORY", a
    user's own, ``controllers.user``), sample_time [s], and the gains
    all kinds share: either natural_frequency [rad/s] (with damping_ratio, integral_factor) or
    explicit per-axis gains kp [1/s²], kd [1/s], ki [1/s³]. terms: the corrections the
    compensated controller applies; model: the compensating controllers' cable model."""

    kind: str = "pid"
    sample_time: Annotated[float, Field(ge=1e-6, le=1.0, allow_inf_nan=False)] = 1e-3
    natural_frequency: Positive | None = None
    damping_ratio: Positive = 1.0
    integral_factor: NonNegative = 0.1
    kp: Triple | None = None
    kd: Triple | None = None
    ki: Triple | None = None
    feedforward: bool = True
    integral_limit: Positive = 0.05
    infeasible: Literal["clamp", "error"] = "clamp"
    terms: list[Term] = list(TERMS)
    model: ControllerModel = ControllerModel()

    @model_validator(mode="after")
    def _gains(self) -> ControllerSection:
        from . import controller_kinds, user

        if user.is_user_kind(self.kind):
            problem = user.check_kind(self.kind)
            if problem is not None:
                raise FieldProblem("kind", self.kind, problem)
        elif self.kind not in controller_kinds():
            raise FieldProblem(
                "kind",
                self.kind,
                f"choose one of {', '.join(controller_kinds())}, or a controller of your own "
                "as python:MODULE:FACTORY",
            )
        explicit = [name for name in ("kp", "kd", "ki") if getattr(self, name) is not None]
        if explicit and self.natural_frequency is not None:
            raise FieldProblem(
                explicit[0], getattr(self, explicit[0]), "give either natural_frequency or kp/kd/ki"
            )
        if explicit and len(explicit) != 3:
            missing = next(n for n in ("kp", "kd", "ki") if n not in explicit)
            raise FieldProblem(missing, None, "kp, kd and ki must be given together")
        for name in explicit:
            if min(getattr(self, name)) < 0:
                raise FieldProblem(name, getattr(self, name), "gains must be ≥ 0")
        if len(set(self.terms)) != len(self.terms):
            raise FieldProblem("terms", self.terms, "each term once")
        return self

    def bandwidth(self) -> float:
        """The closed loop's natural frequency [rad/s]: natural_frequency, or √kp of the
        softer translational axis when the gains are explicit."""
        if self.kp is not None:
            return float(np.sqrt(min(self.kp[:2])))
        return float(self.natural_frequency or DEFAULT_NATURAL_FREQUENCY)

    def gains(self) -> PIDGains:
        if self.kp is not None:
            return PIDGains(tuple(self.kp), tuple(self.kd), tuple(self.ki))
        wn = self.natural_frequency or DEFAULT_NATURAL_FREQUENCY
        return PIDGains.from_bandwidth(wn, self.damping_ratio, self.integral_factor)
