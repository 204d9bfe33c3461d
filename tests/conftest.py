"""Test session settings: NumPy raises on invalid operations instead of producing NaN silently."""

import os

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(autouse=True)
def strict_numpy():
    old = np.seterr(invalid="raise", divide="raise", over="raise")
    yield
    np.seterr(**old)
