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
    """Commit of the source tree the package was imported from, or None outside a checkout."""
    here = Path(__file__).resolve().parent
    try:
        done = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if done.returncode != 0:
        return None
    dirty = subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=no"],
        cwd=here,
        capture_output=True,
        text=True,
        timeout=5,
    ).stdout.strip()
    return done.stdout.strip() + ("+dirty" if dirty else "")
