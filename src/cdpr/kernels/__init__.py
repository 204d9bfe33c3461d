"""Compiled numerical cores (numba, cached on disk): arrays in, arrays and status codes out.

Kernels never print, raise inside loops, plot or touch files; the orchestration in
``cdpr.simulate`` turns their status codes into exceptions with context.

numba invalidates a cached function only when its own source file changes, not when a kernel
it calls (from another file) does; a stale cache then runs old code. On import this package
therefore hashes the sources of all kernels and clears their cache when the hash changes.
"""

from __future__ import annotations

import hashlib
from pathlib import Path


def _clear_stale_cache() -> None:
    here = Path(__file__).resolve().parent
    sources = sorted(here.glob("*.py"))
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()
    cache = here / "__pycache__"
    stamp = cache / "kernels.sha256"
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            return
        cache.mkdir(exist_ok=True)
        for stale in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
            stale.unlink(missing_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only installation: numba cannot cache there either
        return


_clear_stale_cache()
