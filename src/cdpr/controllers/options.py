"""The ``[controller]`` section of a scenario: the kind, the sample time, the gains, and the
compensating controllers' terms and cable model (``[controller.model]``)."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from ..cable import LengthLaw
from ..sections import FieldProblem, Gains, NonNegative, Positive, Section, key
from .pid import PIDGains

DEFAULT_NATURAL_FREQUENCY = 10.0
"""Controller bandwidth used when a scenario gives no gains [rad/s]."""
TERMS = ("length-law", "end-force", "inertia", "midpoint")
"""The corrections of the compensated controller (docs/control.md)."""
Term = Literal["length-law", "end-force", "inertia", "midpoint"]


class ControllerModel(Section):
    """The compensating controllers' own model of the cables (unset keys: a perfect model;
    the pre-flight says when it differs from the plant)."""

    EA: Annotated[
        Positive | None, key("the model's axial stiffness; unset: the cables' own, cables.EA", "N")
    ] = None
    rhoA: Annotated[
        Positive | None,
        key("the model's mass per unit length; unset: the cables' own, cables.rhoA", "kg/m"),
    ] = None
    modes: Annotated[
        int,
        Field(ge=1, le=64),
        key("modes per cable of the model-based controller's internal Galerkin model", "-"),
    ] = 4
    length_law: Annotated[
        LengthLaw | None,
        key("the length law the controller inverts; unset: the plant's, massive.length_law"),
    ] = None


class ControllerSection(Section):
    """The controller: its kind (``cdpr.controllers``: "pid", the Cartesian PID designed for
    massless cables, by default; "compensated"; "model-based"; "python:MODULE:FACTORY", a
    user's own, ``controllers.user``), its sample time, and the gains all kinds share, from
    natural_frequency or explicit per axis (every key's unit: docs/scenario.md)."""

    kind: Annotated[
        str,
        key(
            'a registered kind (cdpr.controllers): "pid", the Cartesian PID designed for '
            'massless cables; "compensated" and "model-based" model the cables\' mass '
            '(docs/control.md); "python:MODULE:FACTORY", a controller of your own, '
            "FACTORY(scenario, robot, trajectory) in MODULE (imported when the run starts)"
        ),
    ] = "pid"
    sample_time: Annotated[
        float, Field(ge=1e-6, le=1.0, allow_inf_nan=False), key("the controller's tick", "s")
    ] = 1e-3
    natural_frequency: Annotated[
        Positive | None,
        key(
            "ωn, the closed loop's bandwidth: Kp = ωn², Kd = 2ζωn, Ki = κωn³ on every axis; "
            f"unset, with kp, kd, ki unset too: {DEFAULT_NATURAL_FREQUENCY:g} rad/s",
            "rad/s",
        ),
    ] = None
    damping_ratio: Annotated[Positive, key("ζ of the gains from natural_frequency", "-")] = 1.0
    integral_factor: Annotated[NonNegative, key("κ of the gains from natural_frequency", "-")] = 0.1
    kp: Annotated[
        Gains | None,
        key(
            "explicit proportional gains, one per axis: y, z, θ in the plane; x, y, z and "
            "the rotation's three in space (with kd and ki; not with natural_frequency)",
            "1/s²",
        ),
    ] = None
    kd: Annotated[Gains | None, key("explicit derivative gains, one per axis", "1/s")] = None
    ki: Annotated[Gains | None, key("explicit integral gains, one per axis", "1/s³")] = None
    feedforward: Annotated[bool, key("add the reference's acceleration to the command")] = True
    integral_limit: Annotated[
        Positive,
        key("bound on the integral of the pose error, each axis (anti-windup)", "m·s, rad·s"),
    ] = 0.05
    infeasible: Annotated[
        Literal["clamp", "error"],
        key(
            "when no tensions within the limits produce the demanded wrench: clamp them "
            "and go on, or stop the run"
        ),
    ] = "clamp"
    terms: Annotated[
        list[Term],
        key("the corrections the compensated controller applies, each once (docs/control.md)"),
    ] = list(TERMS)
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
            if len(getattr(self, name)) not in (3, 6):
                raise FieldProblem(
                    name, getattr(self, name), "one gain per axis: 3 in the plane, 6 in space"
                )
            if len(getattr(self, name)) != len(self.kp):
                raise FieldProblem(
                    name, getattr(self, name), f"as many gains as kp ({len(self.kp)})"
                )
        if len(set(self.terms)) != len(self.terms):
            raise FieldProblem("terms", self.terms, "each term once")
        return self

    def bandwidth(self) -> float:
        """The closed loop's natural frequency [rad/s]: natural_frequency, or √kp of the
        softest translational axis when the gains are explicit."""
        if self.kp is not None:
            translational = 2 if len(self.kp) == 3 else 3
            return float(np.sqrt(min(self.kp[:translational])))
        return float(self.natural_frequency or DEFAULT_NATURAL_FREQUENCY)

    def bandwidth_text(self) -> str:
        """The bandwidth as cdpr prints it beside natural frequencies: in Hz, and ωn in the
        key's unit in brackets, e.g. "1.59 Hz (ωn = 10 rad/s)"."""
        omega = self.bandwidth()
        return f"{omega / (2 * np.pi):.3g} Hz (ωn = {omega:g} rad/s)"

    def gains(self, dof: int = 3) -> PIDGains:
        """The gains on ``dof`` axes (explicit gains have their own count, which the scenario
        holds to its robot's)."""
        if self.kp is not None:
            return PIDGains(tuple(self.kp), tuple(self.kd), tuple(self.ki))
        wn = self.natural_frequency or DEFAULT_NATURAL_FREQUENCY
        return PIDGains.from_bandwidth(wn, self.damping_ratio, self.integral_factor, dof)
