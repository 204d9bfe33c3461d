"""Files written atomically: to a temporary file beside the target, then moved into place.

Where the system can (Linux's ``O_TMPFILE``), the temporary file has no name while it is
written: a process that ends in the middle, however (SIGTERM, SIGKILL, a crash, the machine
stopping), leaves nothing behind, the kernel frees it. It is given a name only once written,
and at once renamed onto the target. Elsewhere it is a hidden ``.NAME.*.tmp.SUFFIX`` removed
when the write raises (Ctrl-C or SIGTERM included). A write that fails (a full disk, a quota,
an I/O error) leaves the target as it was and raises ``OutputError`` naming the file: what was
written before stays valid. Binary formats whose libraries handle a failed write badly (HDF5
can crash the process when the disk fills while it closes a file) are built in memory and
written here as bytes.
"""

from __future__ import annotations

import errno
import os
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path


def _read_umask() -> int:
    mask = os.umask(0)  # reading the umask means setting it; put it back at once
    os.umask(mask)
    return mask


_UMASK = _read_umask()  # once, at import: setting it later from a thread would race


class OutputError(OSError):
    """A file cdpr could not write (the disk is full, say); the message names the file."""

    def __str__(self) -> str:
        return f"{self.filename}: cannot be written ({self.strerror})"


WRITE_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS}
"""Errors of a write itself (as opposed to a path that cannot be created)."""


def atomic_write(path: str | Path, write, named: bool = False) -> Path:
    """Call ``write(tmp_path)`` on a temporary file next to ``path``, then rename it into place;
    a failed write raises ``OutputError`` (see the module docstring). ``named``: the writer
    needs a temporary path with ``path``'s suffix (it infers the format from it), which an
    unnamed file's path (``/proc/self/fd/N``) has not."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = None if named else _unnamed(path.parent)
    if fd is not None:
        try:
            with writing(path):
                write(f"/proc/self/fd/{fd}")
                os.fchmod(fd, 0o666 & ~_UMASK)
                _name(fd, path)
        finally:
            os.close(fd)
        return path
    try:
        fd, tmp = tempfile.mkstemp(
            prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent
        )
    except OSError as exc:
        raise OutputError(exc.errno, exc.strerror, str(path)) from None
    os.close(fd)
    try:
        with writing(path):
            write(tmp)
            os.chmod(tmp, 0o666 & ~_UMASK)  # as open() would create it, not mkstemp's 0600
            os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _unnamed(folder: Path) -> int | None:
    """A descriptor of a new file without a name in ``folder`` (``O_TMPFILE``), or None where
    the system or the file system has none (the caller then names its temporary file)."""
    flag = getattr(os, "O_TMPFILE", None)
    if flag is None or not os.path.isdir("/proc/self/fd"):
        return None
    try:
        return os.open(folder, flag | os.O_RDWR, 0o600)
    except OSError:  # EOPNOTSUPP, EISDIR (a kernel without it), EINVAL
        return None


def _name(fd: int, path: Path) -> None:
    """Give the unnamed file ``fd`` a temporary name beside ``path``, then rename it onto
    ``path`` (a link cannot replace a file); the name is removed if the rename fails."""
    tmp = path.with_name(f".{path.stem}.{os.urandom(6).hex()}.tmp{path.suffix}")
    folder = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
    try:  # with a folder's descriptor os.link calls linkat, which can follow the magic link
        os.link(f"/proc/self/fd/{fd}", tmp.name, dst_dir_fd=folder, follow_symlinks=True)
    finally:
        os.close(folder)
    try:
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextmanager
def writing(path: str | Path):
    """Within the block, a failed write (``WRITE_ERRORS``) is an ``OutputError`` naming
    ``path``: for files written in place (a journal) or by a library (a Zarr store)."""
    try:
        yield
    except OutputError:
        raise
    except OSError as exc:
        if exc.errno not in WRITE_ERRORS:
            raise
        raise OutputError(exc.errno, exc.strerror or os.strerror(exc.errno), str(path)) from None


def write_bytes(path: str | Path, data: bytes | memoryview) -> Path:
    """Write ``data`` to ``path`` atomically (``atomic_write``), synced before the rename."""

    def write(tmp: str) -> None:
        with open(tmp, "wb") as file:
            file.write(data)
            file.flush()
            os.fsync(file.fileno())  # a full disk shows here at the latest, not after rename

    return atomic_write(path, write)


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


def netcdf_bytes(dataset) -> memoryview:
    """The xarray ``dataset`` as the bytes of a NetCDF-4 file (h5netcdf), built in memory.
    With Dask's distributed client active in this process, xarray would take a cluster lock
    named after the target file, which a memory target has not: the lock is then a thread's
    (the dataset holds NumPy arrays, nothing is computed on the cluster)."""
    if "distributed" not in sys.modules:
        return dataset.to_netcdf(engine="h5netcdf")
    import dask

    with dask.config.set(scheduler="synchronous"):
        return dataset.to_netcdf(engine="h5netcdf")
