"""Where a run came from: package versions, git revision, seed, command line, date."""

from __future__ import annotations

import datetime
import platform
import subprocess
import sys
from importlib import metadata
from typing import Any

from uvms_dyn import assets


def provenance(seed: int, command: list[str] | None = None) -> dict[str, Any]:
    """Where a run came from: package versions, git revision, seed, command line, date.

    Args:
        seed: The scenario's seed.
        command: The command line (default ``sys.argv``).
    """
    versions = {}
    for package in ("uvms-dyn", "numpy", "scipy", "pin", "numba", "matplotlib"):
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = "not installed"
    return {
        "seed": seed,
        "git_revision": _git_revision(),
        "command": " ".join(sys.argv if command is None else command),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "packages": versions,
    }


def _git_revision() -> str:
    """``<commit>`` of the checkout (``-dirty`` with local changes), or ``"unknown"``."""
    def git(*arguments: str) -> str:
        return subprocess.run(
            ["git", *arguments],
            cwd=assets.PROJECT_ROOT,
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()

    try:
        commit = git("rev-parse", "HEAD")
        status = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return f"{commit}-dirty" if status else commit
