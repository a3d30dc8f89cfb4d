"""Where a run came from: package versions, git revision, seed, command line, date."""

from __future__ import annotations

import datetime
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path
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
    """``<commit>`` of the checkout uvms_dyn runs from (``-dirty`` with local changes).

    A checkout is a git work tree whose top folder holds the ``uvms_dyn`` package.
    An installed wheel has none, even in a virtual environment that lies inside
    some other git repository: then, or without git, ``"unknown"`` (the installed
    version is in the provenance's ``packages``).
    """
    checkout = assets.PACKAGE_DIR.parent

    def git(*arguments: str) -> str:
        return subprocess.run(
            ["git", *arguments],
            cwd=checkout,
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()

    try:
        if Path(git("rev-parse", "--show-toplevel")).resolve() != checkout:
            return "unknown"
        commit = git("rev-parse", "HEAD")
        status = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return f"{commit}-dirty" if status else commit
