"""Where a result came from: package versions and the git commit of the source, if any."""

from __future__ import annotations

import platform
import subprocess
from functools import cache
from importlib import metadata
from pathlib import Path


@cache
def versions() -> dict[str, str]:
    """Versions of Python, cdpr and the numerical libraries."""
    out = {"python": platform.python_version()}
    for package in ("cdpr", "numpy", "scipy", "numba"):
        try:
            out[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            out[package] = "unknown"
    commit = git_commit()
    if commit:
        out["git_commit"] = commit
    return out


@cache
def git_commit() -> str | None:
    """Commit of the source tree the package was imported from, or None when this package is
    not a tracked part of a git checkout (an installed package)."""
    return source_commit(Path(__file__).resolve().parent)


def source_commit(package: Path) -> str | None:
    """The commit of the git checkout that tracks ``package/__init__.py`` (``+dirty`` with
    uncommitted changes), or None. A directory merely inside some repository (an installed
    package in a virtual environment under the user's project) is not part of its source."""

    def git(*args: str) -> subprocess.CompletedProcess | None:
        try:
            return subprocess.run(
                ["git", *args], cwd=package, capture_output=True, text=True, timeout=5
            )
        except (OSError, subprocess.SubprocessError):
            return None

    tracked = git("ls-files", "--error-unmatch", "__init__.py")
    if tracked is None or tracked.returncode != 0:
        return None
    head = git("rev-parse", "HEAD")
    if head is None or head.returncode != 0:
        return None
    status = git("status", "--porcelain", "--untracked-files=no", "--", ".")
    dirty = status is not None and status.stdout.strip()
    return head.stdout.strip() + ("+dirty" if dirty else "")
