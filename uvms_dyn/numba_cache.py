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

The folders of older versions would pile up, so :func:`use_project_cache` also marks the
current folder used and removes its siblings unused for :data:`MAX_AGE_DAYS` (:func:`prune`).
"Used" is the folder's own mtime, which the import sets to now: numba's reads of a cache
change no mtime (and access times are unreliable: ``noatime``, ``relatime`` mounts), and its
writes go to the index files of the sub-folders (one per source folder), whose times the
folder does not see. So one ``stat`` per folder tells its last use, without walking the
cache files; every checkout of the project marks its own version's folder when it imports.
Worker processes, which inherit the variable, neither mark nor prune.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import re
import sys
import time
import warnings
from collections.abc import Iterable
from pathlib import Path

VARIABLE = "NUMBA_CACHE_DIR"
"""The environment variable numba reads its cache folder from."""

MAX_AGE_DAYS = 7.0
"""A version's folder unused for longer than this [days] is removed."""

VERSION_NAME = re.compile(r"[0-9a-f]{16}")
"""A folder name :func:`source_version` gives: exactly 16 lowercase hex digits."""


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


def prune(parent: Path, keep: str, now: float, max_age_days: float = MAX_AGE_DAYS) -> list[Path]:
    """Remove the version folders in ``parent`` (but ``keep``) unused for ``max_age_days``.

    Args:
        parent: the folder of the version folders (``cache_folder(...).parent``).
        keep: the current version's folder name; it stays whatever its age.
        now: the present time [s since the epoch] (``time.time()``).
        max_age_days: the longest time [days] a folder may go unused; its last use is its
            own mtime (see the module).

    Returns:
        The folders removed, sorted. Only directories named like a version
        (:data:`VERSION_NAME`) are candidates; files, other names and symbolic links (not
        followed) are left alone. A folder or file that another process removes first,
        before or during the removal, is no error.
    """
    cutoff = now - max_age_days * 86400.0
    try:
        entries = list(os.scandir(parent))
    except FileNotFoundError:  # nothing compiled yet
        return []
    removed = []
    for entry in entries:
        if entry.name == keep or not VERSION_NAME.fullmatch(entry.name):
            continue
        try:
            if not entry.is_dir(follow_symlinks=False):
                continue
            used = entry.stat(follow_symlinks=False).st_mtime
        except FileNotFoundError:
            continue
        if used < cutoff:
            _remove_tree(Path(entry.path))
            removed.append(Path(entry.path))
    return sorted(removed)


def _remove_tree(folder: Path) -> None:
    """``shutil.rmtree`` that lets any part of ``folder`` vanish first; other errors raise."""
    import shutil  # here, not at the top: it costs ~2 ms (bz2, lzma) on every import, and is
    # needed only on the rare import that finds a stale folder

    def ignore_missing(function: object, path: str, error: BaseException) -> None:
        if not isinstance(error, FileNotFoundError):
            raise error

    if sys.version_info >= (3, 12):
        shutil.rmtree(folder, onexc=ignore_missing)
    else:  # onerror is deprecated from 3.12 on; it is given sys.exc_info()
        shutil.rmtree(
            folder, onerror=lambda function, path, info: ignore_missing(function, path, info[1])
        )


def use_project_cache() -> None:
    """Point numba at this version's cache folder, mark it used, prune the stale ones.

    See the module. Costs one ``listdir`` of the parent and one ``stat`` per version folder.
    """
    if VARIABLE in os.environ:
        return
    package = Path(__file__).resolve().parent
    roots = [package]
    spec = importlib.util.find_spec("uvms_control")
    if spec is not None and spec.origin is not None:
        roots.append(Path(spec.origin).resolve().parent)
    folder = cache_folder(source_version(roots))
    os.environ[VARIABLE] = str(folder)
    config = sys.modules.get("numba.core.config")
    if config is not None:  # numba was imported first: it has read the variable already
        config.CACHE_DIR = str(folder)
    try:
        os.utime(folder)  # its mtime marks its last use
    except FileNotFoundError:  # numba creates it when it first compiles, with a fresh mtime
        pass
    try:
        prune(folder.parent, folder.name, time.time())
    except OSError as exc:  # housekeeping never stops the import (another user's folder)
        warnings.warn(f"numba cache: could not prune {folder.parent}: {exc}", stacklevel=2)
