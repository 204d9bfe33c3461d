"""Compilation options shared by the kernels.

``FAST`` allows reassociation and contraction only (NaN and infinity keep their meaning, so the
finiteness checks hold). ``NO_REFCOUNTS`` compiles a hot kernel without numba's reference
counting: unpacking parameter tuples and slicing work arrays cost ~46 atomic increments and
decrements per right-hand side (40 % of its time) that numba's pruning pass does not remove.
Such a kernel must not allocate or return arrays; it only reads and writes arrays its caller
owns.

``_nrt`` is a private numba option (numba declined to make it public). It is used only when
this numba still declares it; otherwise the kernels compile with reference counts, slower and
with the same results (``REFCOUNTS_DISABLED`` says which; a test checks the choice).
"""

from __future__ import annotations

FAST = {"reassoc", "contract", "nsz", "arcp"}


def _refcount_option() -> dict[str, bool]:
    try:
        from numba.core.cpu import CPUTargetOptions
    except ImportError:  # numba reorganised its internals: compile with reference counts
        return {}
    return {"_nrt": False} if hasattr(CPUTargetOptions, "_nrt") else {}


NO_REFCOUNTS = _refcount_option()
REFCOUNTS_DISABLED = bool(NO_REFCOUNTS)
"""Whether the hot kernels are compiled without reference counting on this numba."""
