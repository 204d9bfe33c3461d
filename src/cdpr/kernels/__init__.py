"""Compiled numerical cores (numba, cached on disk): arrays in, arrays and status codes out.

Kernels never print, raise inside loops, plot or touch files; the orchestration in
``cdpr.simulate`` turns their status codes into exceptions with context. On import this
package keeps numba's cache of them fresh and safe to fill from several processes
(``cdpr.kernels.cache``).
"""

from __future__ import annotations

from pathlib import Path

from .cache import cache_key, clear_stale, lock_saves

_HERE = Path(__file__).resolve().parent
SOURCES = clear_stale(_HERE)
"""The digest of the kernels' sources (their cache is cleared when it changes)."""
SAVES_LOCKED = lock_saves()
"""Whether numba's cache saves hold a lock, so that processes may compile side by side."""


def compiled_for() -> str:
    """What a filled cache of the kernels was filled for (``cache.cache_key``)."""
    return cache_key(_HERE, SOURCES)
