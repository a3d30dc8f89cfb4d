"""Output directories built atomically: a staging folder beside the target, moved in at the end.

Run directories, bound analyses and the reproduce report are all written this way, so
that a reader never sees half a directory, a failure leaves nothing behind and an
existing directory is replaced only when asked (``force``).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from uvms_dyn.errors import RunRecordError


@contextmanager
def new_directory(target: Path, force: bool) -> Iterator[Path]:
    """Build a directory atomically: yield a staging folder beside ``target``, then move it in.

    On a normal exit the staging folder replaces ``target`` (an existing ``target`` only
    when ``force``); on any exception it is removed and ``target`` is left as it was.

    Args:
        target: The directory to create.
        force: Replace an existing ``target``.

    Raises:
        RunRecordError: ``target`` exists and ``force`` is false, ``target`` is not a
            directory, or the parent cannot be written.
    """
    if target.exists() and not force:
        raise RunRecordError(f"{target}: already exists; choose another --out or pass --force")
    if target.exists() and not target.is_dir():
        raise RunRecordError(f"{target}: exists and is not a directory")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    except OSError as exc:
        raise RunRecordError(f"{target}: cannot create the directory: {exc}") from None
    try:
        yield staging
        _move_into_place(staging, target, force)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def _move_into_place(staging: Path, target: Path, force: bool) -> None:
    if not target.exists():
        try:
            os.rename(staging, target)
        except OSError as exc:
            message = f"{target}: cannot move the new directory into place: {exc}"
            raise RunRecordError(message) from None
        return
    if not force:
        raise RunRecordError(f"{target}: appeared while writing; not overwritten")
    old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent))
    os.rename(target, old / "previous")
    os.rename(staging, target)
    shutil.rmtree(old, ignore_errors=True)
