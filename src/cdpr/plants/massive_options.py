"""The ``[massive]`` section of a scenario: the options of the massive-cable plant."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from ..cable import LengthLaw
from ..sections import FieldProblem, Section, key

MAX_MODES = 64
MAX_QUADRATURE = 1024


class MassiveOptions(Section):
    """Options of the massive-cable plant (cables with mass and elasticity, Galerkin modes;
    docs/model.md)."""

    modes: Annotated[
        int, Field(ge=1, le=MAX_MODES), key("Galerkin modes per cable (the sag's shapes)", "-")
    ] = 8
    quadrature_points: Annotated[
        Annotated[int, Field(ge=2, le=MAX_QUADRATURE)] | None,
        key(
            "Gauss–Legendre points along each cable, at least 2·modes + 4; unset: 2·modes + 4", "-"
        ),
    ] = None
    tension_only: Annotated[
        bool, key("a cable pulls but never pushes (a slack cable carries no compression)")
    ] = True
    length_law: Annotated[
        LengthLaw,
        key(
            'stretch under tension: "paper", the first-order L = l (1 − T/EA), or "exact", '
            "L = l/(1 + T/EA)"
        ),
    ] = "paper"
    end_force: Annotated[
        Literal["consistent", "paper"],
        key(
            'the cable\'s force on the EE: "consistent", from the Galerkin equations, or '
            '"paper", the tension at the end of the series'
        ),
    ] = "consistent"
    integrator: Annotated[
        Literal["auto", "rk4", "etdrk4"],
        key('"auto": the cheaper of RK4 and exponential RK4 for the cables\' stiffness'),
    ] = "auto"
    strain_limit: Annotated[
        float,
        Field(gt=0, le=0.5, allow_inf_nan=False),
        key(
            "a strain above it is reported as overstretched (the run goes on; a strain of 1 "
            "stops it as a runaway)",
            "-",
        ),
    ] = 0.05

    @model_validator(mode="after")
    def _quadrature(self) -> MassiveOptions:
        q = self.quadrature_points
        if q is not None and q < 2 * self.modes + 4:
            raise FieldProblem(
                "quadrature_points", q, f"must be ≥ 2·modes + 4 = {2 * self.modes + 4}"
            )
        return self

    @property
    def quadrature(self) -> int:
        """Gauss–Legendre points along each cable [-]."""
        return self.quadrature_points or 2 * self.modes + 4
