"""The ``[controller]`` section of a scenario: the kind, the sample time, the PID's gains."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from ..sections import FieldProblem, NonNegative, Positive, Section, Triple
from .pid import PIDGains

DEFAULT_NATURAL_FREQUENCY = 10.0
"""Controller bandwidth used when a scenario gives no gains [rad/s]."""


class ControllerSection(Section):
    """The controller: its kind (``cdpr.controllers``; "pid", the Cartesian PID, by default),
    sample_time [s], and the PID's gains: either natural_frequency [rad/s] (with damping_ratio,
    integral_factor) or explicit per-axis gains kp [1/s²], kd [1/s], ki [1/s³]."""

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

    @model_validator(mode="after")
    def _gains(self) -> ControllerSection:
        from . import controller_kinds

        if self.kind not in controller_kinds():
            raise FieldProblem("kind", self.kind, f"choose one of {', '.join(controller_kinds())}")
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
        return self

    def gains(self) -> PIDGains:
        if self.kp is not None:
            return PIDGains(tuple(self.kp), tuple(self.kd), tuple(self.ki))
        wn = self.natural_frequency or DEFAULT_NATURAL_FREQUENCY
        return PIDGains.from_bandwidth(wn, self.damping_ratio, self.integral_factor)
