"""Opening files safely: the files cdpr keeps in folders it writes (a sweep's journal, lock and
summary, a run's or a map's results), and the files it reads whole (scenarios, results).

In a folder cdpr writes, an entry it manages is never followed through a symbolic link and must
be what cdpr made it (a regular file, or a folder): a link planted there would make a write,
an append or a clean-up act on another place; a FIFO would make the read wait forever. A file
read whole is a regular file of a bounded size (a 40 GiB file ends in a clear error, not a
``MemoryError``). Every refusal is a ``FileRefusedError`` whose one line names the path, what
it is, and what to do.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from .atomic import FolderError
from .memory import size_text


class FileRefusedError(FolderError):
    """A file or folder cdpr will not open as it stands; the message names it and why."""


KINDS = {
    stat.S_IFREG: "a regular file",
    stat.S_IFDIR: "a folder",
    stat.S_IFLNK: "a symbolic link",
    stat.S_IFIFO: "a FIFO",
    stat.S_IFSOCK: "a socket",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
}


def _kind(mode: int) -> str:
    return KINDS.get(stat.S_IFMT(mode), "not a regular file")


def check_entry(path: str | Path, folder: bool = False) -> Path:
    """``path``, an entry of a folder cdpr writes: missing, or a regular file (a real folder
    with ``folder``), not a symbolic link. Raises ``FileRefusedError`` otherwise."""
    path = Path(path)
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return path
    except OSError as exc:
        raise FileRefusedError(f"{path}: cannot be examined ({exc.strerror})") from None
    wanted = stat.S_IFDIR if folder else stat.S_IFREG
    if stat.S_IFMT(mode) != wanted:
        raise FileRefusedError(
            f"{path}: is {_kind(mode)}, where cdpr keeps {KINDS[wanted]} of its own "
            "(cdpr follows no links in the folders it writes); remove it or choose another --out"
        )
    return path


def owned_folder(path: str | Path) -> Path:
    """The folder ``path`` inside a folder cdpr writes, created if missing; refused if it is
    a link or not a folder (``check_entry``)."""
    path = check_entry(path, folder=True)
    path.mkdir(exist_ok=True)
    return path


def _open_regular(path: Path, flags: int, follow: bool) -> int:
    """A descriptor of the regular file ``path``: opened without blocking (a FIFO does not
    wait for a writer) and, unless ``follow``, not through a final symbolic link."""
    flags |= os.O_NONBLOCK | os.O_CLOEXEC | (0 if follow else os.O_NOFOLLOW)
    try:
        fd = os.open(path, flags, 0o666)
    except OSError:
        if not follow and os.path.islink(path):
            check_entry(path)  # names the link
        raise
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise FileRefusedError(f"{path}: is {_kind(mode)}, not a regular file")
    os.set_blocking(fd, True)
    return fd


def check_regular(path: str | Path) -> Path:
    """``path`` if it is a regular file (links followed): a FIFO, a device or a folder is a
    ``FileRefusedError``, found without waiting on it; for files a library opens itself."""
    os.close(_open_regular(Path(path), os.O_RDONLY, follow=True))
    return Path(path)


def open_owned(path: str | Path, mode: str = "r"):
    """The regular file ``path`` of a folder cdpr writes, opened as text in ``mode`` ("r",
    or "a" to append and create), never through a symbolic link, never waiting on a FIFO."""
    flags = {"r": os.O_RDONLY, "a": os.O_WRONLY | os.O_APPEND | os.O_CREAT}[mode]
    fd = _open_regular(Path(path), flags, follow=False)
    return os.fdopen(fd, mode, encoding="utf-8", errors="replace" if mode == "r" else "strict")


def read_whole(path: str | Path, limit: int, what: str, follow: bool = True) -> bytes:
    """The bytes of the regular file ``path`` (a ``what``, e.g. "a scenario file"), at most
    ``limit`` bytes [B]; a larger file, a FIFO or a device is a ``FileRefusedError``. Links
    are followed (a file the user names) unless ``follow`` is false (a file cdpr keeps)."""
    path = Path(path)
    fd = _open_regular(path, os.O_RDONLY, follow)
    with os.fdopen(fd, "rb") as file:
        size = os.fstat(fd).st_size
        if size > limit:
            raise FileRefusedError(
                f"{path}: {size_text(size)}, more than {what} may have ({size_text(limit)})"
            )
        data = file.read(limit + 1)
    if len(data) > limit:  # grew while read
        raise FileRefusedError(f"{path}: more than {what} may have ({size_text(limit)})")
    return data
