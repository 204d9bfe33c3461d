"""Compiled numerical cores (numba, cached on disk): arrays in, arrays and status codes out.

Kernels never print, raise inside loops, plot or touch files; the orchestration in
``cdpr.simulate`` turns their status codes into exceptions with context. On import this
package keeps numba's cache of them fresh and safe to fill from several processes
(``cdpr.kernels.cache``).
"""

from __future__ import annotations

from pathlib import Path

from .cache import clear_stale, lock_saves

SOURCES = clear_stale(Path(__file__).resolve().parent)
"""The digest of the kernels' sources (their cache is cleared when it changes)."""
SAVES_LOCKED = lock_saves()
"""Whether numba's cache saves hold a lock, so that processes may compile side by side."""
