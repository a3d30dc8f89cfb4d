"""A second checkout: a copy of this one somewhere else, and the environment that runs from it."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parents[2]


def copy_checkout(destination: Path) -> Path:
    """Copy the files git sees in the checkout (tracked or new, not ignored), symlinks as such.

    The copy holds no ``.git``; ``uvms_dyn/data``'s relative links point into the copy.

    Returns:
        ``destination``.
    """
    listing = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=REPOSITORY, capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    for name in filter(None, listing.split("\0")):
        origin = REPOSITORY / name
        if os.path.lexists(origin):  # a tracked file deleted in the work tree is not copied
            (destination / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(origin, destination / name, follow_symlinks=False)
    return destination


def checkout_environment(root: Path) -> dict[str, str]:
    """This process's environment with ``root`` (and its ``control``) first on ``PYTHONPATH``."""
    paths = [str(root), str(root / "control"), os.environ.get("PYTHONPATH", "")]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in paths if p)}
