"""Building blocks of scenario sections (pydantic): field types in SI units, the section base
class, and the error a validator raises. The schema (``cdpr.scenario.schema``) and the options
sections that plants and controllers own are made of these."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag

from .picklable import PicklableError

LARGEST = 1e10
"""Bound on the magnitude of every number in a scenario (SI units): far beyond any robot, and
far from floating-point overflow in the checks and the simulation."""
Real = Annotated[float, Field(ge=-LARGEST, le=LARGEST, allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, le=LARGEST, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, le=LARGEST, allow_inf_nan=False)]
Limit = Annotated[float, Field(ge=1e-6, le=LARGEST, allow_inf_nan=False)]
Mass = Annotated[float, Field(ge=1e-3, le=LARGEST, allow_inf_nan=False)]
"""An end-effector's mass [kg], at least a gram."""
Inertia = Annotated[float, Field(ge=1e-6, le=LARGEST, allow_inf_nan=False)]
"""An end-effector's moment of inertia [kg·m²]."""
Length = Annotated[float, Field(ge=1e-3, le=LARGEST, allow_inf_nan=False)]
"""A length of the path or the robot [m], at least a millimetre."""
Point = Annotated[list[Real], Field(min_length=2, max_length=2)]
Triple = Annotated[list[Real], Field(min_length=3, max_length=3)]
Coordinates = Annotated[list[Real], Field(min_length=2, max_length=3)]
"""A point: [y, z] of a planar robot or [x, y, z] of a spatial one [m]."""
Moments = Annotated[list[Inertia], Field(min_length=3, max_length=3)]
"""Principal moments of inertia [I_xx, I_yy, I_zz] about the EE frame's axes [kg·m²]."""
Tensor = Annotated[list[Triple], Field(min_length=3, max_length=3)]
"""A full inertia tensor, three rows of three [kg·m²]."""


def _form(value: Any) -> str:
    """The form of a value that may be a number, a list of numbers or a list of rows (the tag
    of its union's member: ``FORM``, and only that member's errors are reported)."""
    if isinstance(value, list | tuple):
        return "as-rows" if value and isinstance(value[0], list | tuple) else "as-list"
    return "as-number"


FORM = Discriminator(_form)
"""Picks a number, list or rows union's member by the value's form (tags ``as-…``, left out of
an error's key)."""
InertiaValue = Annotated[
    Annotated[Inertia, Tag("as-number")]
    | Annotated[Moments, Tag("as-list")]
    | Annotated[Tensor, Tag("as-rows")],
    FORM,
]
"""A planar robot's moment, or a spatial robot's principal moments or tensor [kg·m²]."""
AngleOrAngles = Annotated[
    Annotated[Real, Tag("as-number")] | Annotated[Triple, Tag("as-list")], FORM
]
"""A planar angle θ [rad], or three numbers of a spatial orientation."""
Gains = Annotated[list[NonNegative], Field(min_length=3, max_length=6)]
"""One gain per axis: 3 in the plane (y, z, θ), 6 in space (x, y, z and the rotation's)."""


def key(description: str, unit: str = "") -> Any:
    """A scenario key's description and unit, kept on its field (``Annotated[T, key(...)]``):
    unit "" for text, choices and flags, "-" for a number without one. ``cdpr show``'s
    comments, the key reference (docs/scenario.md, ``cdpr.scenario.reference``) and the error
    messages read them."""
    return Field(description=description, json_schema_extra={"unit": unit})


def unit_of(field) -> str:
    """The unit a field's ``key`` declares ("" for none, and for a field without ``key``)."""
    extra = getattr(field, "json_schema_extra", None)
    return str(extra.get("unit", "")) if isinstance(extra, dict) else ""


def field_of(model: type[BaseModel], dotted: str) -> Any:
    """The pydantic field of ``model`` at a dotted key ("controller.model.EA"; list indices
    such as "robot.anchors[2]" name the list's field), or None when there is none."""
    field = None
    for part in dotted.split("."):
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            return None
        field = model.model_fields.get(part.split("[")[0])
        if field is None:
            return None
        model = field.annotation
    return field


class _Missing:
    """The type of ``MISSING``: one object, also after pickling (by name)."""

    def __repr__(self) -> str:
        return "MISSING"

    def __reduce__(self) -> str:
        return "MISSING"


MISSING = _Missing()
"""Marks an error without a value to show (a missing field, a count, a file)."""


class FieldProblem(PicklableError, ValueError):
    """Raised inside validators: the field (relative to its section) and the problem;
    ``others``: more problems of the same section, found beside it (``of``)."""

    def __init__(self, field: str, value: Any, allowed: str) -> None:
        self.field, self.value, self.allowed = field, value, allowed
        self.others: tuple[FieldProblem, ...] = ()
        super().__init__(f"{field} = {value!r}: {allowed}")

    @classmethod
    def of(cls, problems: list[FieldProblem]) -> FieldProblem:
        """One FieldProblem for ``problems`` (at least one): the first, the others beside it."""
        first, *others = problems
        first.others = tuple(others)
        return first


class Section(BaseModel):
    """A table of a scenario file: unknown keys are errors, values are immutable and strict."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
