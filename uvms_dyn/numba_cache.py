"""numba's on-disk cache in one folder per version of the project's compiled sources.

numba (``cache=True``) checks a cached function against its own source file's time stamp
only. A compiled function that calls a compiled function of another file keeps, in its
cache, the machine code of that callee as it was when the caller was compiled: after the
callee's file changes, the caller runs the old code until its own file changes too. This
happened here: after stiction was added to ``plant/kernels/actuator.py``, the cached ẏ of
``plant/kernels/dynamics.py`` (whose file had not changed) still ran without it, 3e-3 off
the compiled plant, until its cache was removed.

:func:`use_project_cache`, called when ``uvms_dyn`` is imported (and so before any of its
or ``uvms_control``'s functions is compiled), sets ``NUMBA_CACHE_DIR`` to a folder named by
a hash of every source file of both packages that uses numba: a change to any of them
compiles everything once, afresh, and each version keeps its own cache. A ``NUMBA_CACHE_DIR``
the user set is left alone (and with it the caveat above). The variable is inherited by
worker processes (``uvms reproduce``, campaigns), so they share the folder.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from collections.abc import Iterable
from pathlib import Path

VARIABLE = "NUMBA_CACHE_DIR"
"""The environment variable numba reads its cache folder from."""


def source_version(roots: Iterable[Path]) -> str:
    """16 hex digits of SHA-256 over every ``*.py`` file under ``roots`` that uses numba.

    Each file enters with its path relative to its root's parent and its bytes, in sorted
    order, so the same sources give the same version wherever they are installed.
    """
    digest = hashlib.sha256()
    for root in roots:
        for path in sorted(root.rglob("*.py")):
            data = path.read_bytes()
            if b"numba" in data:
                digest.update(path.relative_to(root.parent).as_posix().encode() + b"\0")
                digest.update(data + b"\0")
    return digest.hexdigest()[:16]


def cache_folder(version: str) -> Path:
    """``$XDG_CACHE_HOME/uvms-dyn/numba/<version>`` (``~/.cache`` without XDG_CACHE_HOME)."""
    home = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(home) / "uvms-dyn" / "numba" / version


def use_project_cache() -> None:
    """Point numba at the cache folder of this version's compiled sources (see the module)."""
    if VARIABLE in os.environ:
        return
    package = Path(__file__).resolve().parent
    roots = [package]
    spec = importlib.util.find_spec("uvms_control")
    if spec is not None and spec.origin is not None:
        roots.append(Path(spec.origin).resolve().parent)
    folder = str(cache_folder(source_version(roots)))
    os.environ[VARIABLE] = folder
    config = sys.modules.get("numba.core.config")
    if config is not None:  # numba was imported first: it has read the variable already
        config.CACHE_DIR = folder
