"""Checks of what is handed to the step-wise faces of controllers and plants from outside cdpr
(``controllers.stepwise``, ``plants.base.checked_step``): one-line errors naming the argument,
its value and what is allowed."""

from __future__ import annotations

import numpy as np


class StepInputError(ValueError):
    """An input of a controller's ``step`` or a plant's ``advance`` that it cannot take."""


def kernel_array(value) -> np.ndarray:
    """``value`` as a contiguous, writable float array, as the kernels take it, copied only
    where it is not: numba compiles a kernel apart for read-only arrays (seconds, for a
    plant's tick), where the cache holds the writable ones' code."""
    return np.require(np.asarray(value, dtype=float), requirements=("C_CONTIGUOUS", "WRITEABLE"))


def vector(name: str, value, size: int, meaning: str) -> np.ndarray:
    """``value`` as a ``kernel_array`` of ``size`` finite entries (``meaning`` says what they
    are, for the message)."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        shown = repr(value) if len(repr(value)) <= 60 else f"a {type(value).__name__}"
        raise StepInputError(f"{name} = {shown}: give {size} numbers ({meaning})") from None
    if array.shape != (size,):
        raise StepInputError(f"{name} has shape {array.shape}: give {size} numbers ({meaning})")
    if not np.all(np.isfinite(array)):
        raise StepInputError(f"{name} = {array.tolist()}: every entry must be finite")
    return kernel_array(array)
