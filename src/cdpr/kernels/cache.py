"""numba's on-disk cache of the kernels: kept fresh, and safe to fill from several processes.

Freshness: numba invalidates a cached function only when its own source file changes, not
when a kernel it calls (from another file) does; a stale cache then runs old code.
``clear_stale`` hashes the sources of all kernels and clears their cache when the hash
changes.

Several processes: numba saves a cache entry by reading the function's index, naming the
data file after the entries it found, and writing both. Two processes saving different
variants of one function at once (two loops, say) pick the same data file, and the index can
end up pointing a variant at the other's machine code. ``lock_saves`` makes every save hold an
exclusive lock on a file beside the index (``fcntl.flock``; a platform without it saves as
numba does), so that cdpr can compile in a helper process while the main one works
(``cdpr.warmup``, which does so only where ``SAVES_LOCKED``). The lock covers every numba
cache save in the process, cdpr's or not (a ``.lock`` file beside each index); where the lock
file cannot be made or locked, the save goes ahead unlocked, as numba's own. Loading needs no
lock: numba writes each file under a temporary name and renames it, and an entry whose data
file is not there yet loads as missing (and compiles). ``IndexDataCacheFile.save`` is numba
API outside its public namespace; ``SAVES_LOCKED`` says whether this numba still has it (a
test checks).
"""

from __future__ import annotations

import hashlib
import os
import platform
import sys
from pathlib import Path

try:
    import fcntl
except ImportError:  # not a POSIX platform
    fcntl = None


def clear_stale(here: Path) -> str:
    """Clear the cache in ``here/__pycache__`` when the kernels' sources changed; returns the
    digest of the sources."""
    sources = sorted(here.glob("*.py"))
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()
    cache = here / "__pycache__"
    stamp = cache / "kernels.sha256"
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            return digest
        cache.mkdir(exist_ok=True)
        for stale in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
            stale.unlink(missing_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only installation: numba cannot cache there either
        pass
    return digest


def cache_key(here: Path, digest: str) -> str:
    """What numba's cache of the kernels in ``here`` depends on: their sources (``digest``),
    their files' times and sizes (numba's own stamp), numba's and Python's versions and this
    processor; a stamp holding it says that the cache was filled for all of these."""
    import numba

    try:
        from llvmlite.binding import get_host_cpu_name

        cpu = get_host_cpu_name()
    except Exception:  # noqa: BLE001 - llvmlite's API moved: the machine's name serves
        cpu = platform.machine()
    files = [
        f"{p.name}:{p.stat().st_mtime_ns}:{p.stat().st_size}" for p in sorted(here.glob("*.py"))
    ]
    return "\n".join([digest, *files, numba.__version__, sys.version, cpu])


def cache_folder(dispatcher) -> Path | None:
    """The folder of numba's cache for a kernel (``_cache._cache_path``, numba API outside its
    public namespace), or None where it cannot be told."""
    path = getattr(getattr(dispatcher, "_cache", None), "_cache_path", None)
    return Path(path) if isinstance(path, str) else None


def has_entries(dispatcher) -> bool:
    """Whether numba's cache holds an index of ``dispatcher`` for this Python: it was compiled
    here for some signature (by these sources: ``clear_stale`` empties the cache when one
    changes; in a ``NUMBA_CACHE_DIR`` numba itself drops an entry whose source file changed,
    or that another numba wrote, and compiles again: the check then compiles once)."""
    folder = cache_folder(dispatcher)
    function = getattr(dispatcher, "py_func", None)
    if folder is None or function is None:
        return False
    name = f"{function.__module__.rsplit('.', 1)[-1]}.{function.__qualname__}-"
    tag = f".py{sys.version_info.major}{sys.version_info.minor}"  # numba's name for this Python
    try:
        return any(path.name.startswith(name) and tag in path.name for path in folder.glob("*.nbi"))
    except OSError:
        return False


def lock_saves() -> bool:
    """Make numba's cache saves hold a lock on ``INDEX.lock``; returns whether they do."""
    try:
        from numba.core.caching import IndexDataCacheFile
    except ImportError:
        return False
    save = getattr(IndexDataCacheFile, "save", None)
    if fcntl is None or save is None:
        return False
    if getattr(save, "cdpr_locked", False):
        return True

    def locked_save(self, key, data):
        path = getattr(self, "_index_path", None)
        if path is None:  # numba's layout changed: save as it does
            return save(self, key, data)
        try:  # read-only suffices for flock, so a lock file made by another user serves
            lock = os.open(f"{path}.lock", os.O_RDONLY | os.O_CREAT, 0o644)
        except OSError:  # cannot make the lock file here: save as numba does
            return save(self, key, data)
        try:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX)
            except OSError:  # a file system without locks (NFS without lockd, some FUSE)
                return save(self, key, data)
            return save(self, key, data)
        finally:
            os.close(lock)  # closing releases the lock

    locked_save.cdpr_locked = True
    IndexDataCacheFile.save = locked_save
    return True
