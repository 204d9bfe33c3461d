"""Files written atomically: to a temporary name beside the target, then renamed into place."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _read_umask() -> int:
    mask = os.umask(0)  # reading the umask means setting it; put it back at once
    os.umask(mask)
    return mask


_UMASK = _read_umask()  # once, at import: setting it later from a thread would race


def atomic_write(path: str | Path, write) -> Path:
    """Call ``write(tmp_path)`` on a temporary file next to ``path``, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent
    )
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)  # as open() would create it, not mkstemp's 0600
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


class FolderError(ValueError):
    """An output folder that cannot be used; the message names it and why."""


def writable_folder(path: str | Path, label: str = "--out") -> Path:
    """Create the folder ``path`` (and its parents) or raise ``FolderError`` saying why not:
    it is a file, lies under one, cannot be created or is not writable."""
    path = Path(path)
    where = f"{label} {path}"
    if path.exists() and not path.is_dir():
        raise FolderError(f"{where}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except NotADirectoryError:
        raise FolderError(f"{where}: lies under a file") from None
    except OSError as exc:
        raise FolderError(f"{where}: cannot create it ({exc.strerror})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise FolderError(f"{where}: not writable")
    return path
