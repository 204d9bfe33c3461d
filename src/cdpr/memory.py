"""The memory a run will need, estimated before anything is allocated, and what is available.

A run's memory grows with what it records: ``rows`` controller ticks of ``TICK_BYTES`` each
(time, pose, velocity, reference, four tensions and two flags per cable) and ``shape_rows``
cable shapes of ``shape_points`` points. Writing the result and its figures holds copies of
them; ``RECORD_COPIES`` and ``SHAPE_COPIES`` bound those (measured: ``tests/test_memory.py``
runs a large recording and checks that the peak stays within the estimate). Everything else a
run allocates (plant tables, kernels, the interpreter) is bounded by the schema's limits and
covered by ``FIXED_BYTES``.

Only an estimate whose recorded part (what the scenario's keys control) exceeds
``CHECK_ABOVE`` is compared with the free memory: the fixed part alone is not a reason to
refuse a scenario, and a refusal names a key whose change lets the run load.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

RECORD_COPIES = 5
"""Copies of the recorded ticks held at the peak: the recorder's arrays, the result's
derived series, the CSV and NetCDF writers' buffers, and the figures' lines [-]."""
SHAPE_COPIES = 2
"""Copies of the recorded cable shapes held at the peak: recorder, NetCDF writer [-]."""
FIXED_BYTES = 512 * 2**20
"""Memory a run needs whatever it records: plant tables and the compiled kernels [B]."""
CHECK_ABOVE = 256 * 2**20
"""Estimates whose recorded part (beyond their fixed part) stays below this are not compared
with the machine's free memory [B]."""
USABLE_SHARE = 0.8
"""Share of the available memory a run may plan to use [-]."""


def tick_bytes(cables: int, dimension: int = 2) -> int:
    """Bytes one recorded controller tick takes [B]: time, pose, rate and reference (10
    floats in the plane, 1 + 7 + 6 + 7 = 21 in space: ``dimension`` 2 or 3), n × 4 floats,
    1 + n flags."""
    pose_floats = 10 if dimension == 2 else 21
    return 8 * (pose_floats + 4 * cables) + 1 + cables


@dataclass(frozen=True)
class MemoryEstimate:
    """Peak memory of a run [B], by part: recorded ticks, cable shapes, the fixed rest."""

    ticks: int
    shapes: int
    fixed: int = FIXED_BYTES

    def times(self, runs: int) -> MemoryEstimate:
        """The estimate for ``runs`` such runs whose results are held at once."""
        return MemoryEstimate(self.ticks * runs, self.shapes * runs, self.fixed)

    @property
    def recorded(self) -> int:
        """The part that grows with what the run records [B]."""
        return self.ticks + self.shapes

    @property
    def total(self) -> int:
        return self.recorded + self.fixed

    def describe(self) -> str:
        """'about 596 GiB (recorded ticks 4.2 GiB, cable shapes 592 GiB)'."""
        return (
            f"about {size_text(self.total)} (recorded ticks {size_text(self.ticks)}, "
            f"cable shapes {size_text(self.shapes)})"
        )


def estimate(
    cables: int, rows: int, shape_rows: int, shape_points: int, dimension: int = 2
) -> MemoryEstimate:
    """The estimate for a run that records ``rows`` ticks and ``shape_rows`` shapes of
    ``cables`` cables at ``shape_points`` points each, of ``dimension`` coordinates."""
    return MemoryEstimate(
        ticks=RECORD_COPIES * rows * tick_bytes(cables, dimension),
        shapes=SHAPE_COPIES * shape_rows * (cables * shape_points * dimension * 8 + 8),
    )


CHECK_TICK_BYTES = 512
"""Memory of one controller tick of a pre-flight check, besides its cables' [B]: the
reference (pose, rate, acceleration), the wrench, the times and the flags."""
CHECK_CABLE_BYTES = 40
"""Memory of one cable at one tick of a pre-flight check [B]: its column of W, the
compensated controller's force, the tensions at the margin (measured 2.2 kB a tick for 64
cables, 0.6 kB for 16; ``tests/test_arguments.py``)."""
TEMPORARY_BYTES = 64 * 2**20
"""Bound on the temporaries of the exact tension margin, which takes its wrenches in blocks
(``workspace.feasibility``) [B]."""
CHECK_FIXED_BYTES = FIXED_BYTES + TEMPORARY_BYTES
"""Memory a pre-flight check needs whatever its length: the fixed rest and the margin's
blocks [B]."""


def check_estimate(cables: int, ticks: int) -> int:
    """Peak memory of a pre-flight check of ``ticks`` controller ticks of ``cables`` cables
    [B]: per tick and cable, the margin's blocks, and the fixed rest."""
    return CHECK_FIXED_BYTES + ticks * (CHECK_TICK_BYTES + CHECK_CABLE_BYTES * cables)


def beyond_free(need: int, fixed: int = FIXED_BYTES) -> int | None:
    """The free memory [B] if ``need`` [B] exceeds the share of it a task may plan to use
    (``USABLE_SHARE``), else None. A need whose part beyond ``fixed`` [B] stays within
    ``CHECK_ABOVE`` always fits: the free memory is then not even read."""
    if need - fixed <= CHECK_ABOVE:
        return None
    free = available_bytes()
    if free is None or need <= USABLE_SHARE * free:
        return None
    return free


def available_bytes() -> int | None:
    """Memory the system can give a new allocation without swapping [B] (Linux's
    MemAvailable; the free physical pages elsewhere; None when neither is known)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as file:
            for line in file:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, OSError, ValueError):
        return None


def size_text(nbytes: float) -> str:
    """A byte count for people: '596 GiB', '4.2 MiB', '812 B'."""
    value, unit = float(nbytes), "B"
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if value < 1024 or unit == "PiB":
            break
        value /= 1024
    return f"{value:.0f} {unit}" if unit == "B" or value >= 10 else f"{value:.1f} {unit}"
