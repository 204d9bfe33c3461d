"""The ``[massive]`` section of a scenario: the options of the massive-cable plant."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from ..cable import LengthLaw
from ..sections import FieldProblem, Section

MAX_MODES = 64
MAX_QUADRATURE = 1024


class MassiveOptions(Section):
    """Options of the massive-cable plant: modes per cable, quadrature points, tension-only law,
    length law ("paper" or "exact"), end force ("consistent" or "paper"), integrator, and the
    strain above which a cable is reported as overstretched [-] (the run goes on; a strain of 1
    stops it as a runaway)."""

    modes: Annotated[int, Field(ge=1, le=MAX_MODES)] = 8
    quadrature_points: Annotated[int, Field(ge=2, le=MAX_QUADRATURE)] | None = None
    tension_only: bool = True
    length_law: LengthLaw = "paper"
    end_force: Literal["consistent", "paper"] = "consistent"
    integrator: Literal["auto", "rk4", "etdrk4"] = "auto"
    strain_limit: Annotated[float, Field(gt=0, le=0.5, allow_inf_nan=False)] = 0.05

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
