"""Output directories built atomically: a staging folder beside the target, moved in at the end.

Run directories, bound analyses and the reproduce report are all written this way, so
that a reader never sees half a directory, a failure leaves nothing behind and an
existing directory is replaced only when asked (``force``).

A staging folder is named ``.<target>.staging.<host>.<pid>.<random>`` after the process
that writes it. A writer killed outright (SIGKILL, a power cut) cannot remove its own; the
next :func:`new_directory` in the same parent folder removes those of this host whose
process is gone, and never one whose writer still runs (reproduce workers and campaigns
write side by side). Readers refuse a staging folder (:func:`is_staging`). Folders are
created with the permissions the umask leaves, as ``mkdir`` does.
"""

from __future__ import annotations

import os
import re
import secrets
import shutil
import signal
import socket
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from uvms_dyn.errors import RunRecordError

_STAGING = re.compile(r"^\..+\.staging\.(?P<host>[A-Za-z0-9_-]+)\.(?P<pid>\d+)\.[0-9a-f]{8}$")


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9_-]", "_", socket.gethostname()) or "host"


def safe_name(text: str) -> str:
    """``text`` as one plain file name: letters, digits and ``._-``, no leading dot.

    For output names made of scenario or controller names, which must not leave their folder.
    """
    name = re.sub(r"[^A-Za-z0-9._-]", "_", text).lstrip(".")
    return name or "unnamed"


def staging_name(target: Path) -> str:
    """A fresh staging folder name for ``target``, owned by this process."""
    return f".{target.name}.staging.{_host()}.{os.getpid()}.{secrets.token_hex(4)}"


def is_staging(path: Path) -> bool:
    """Whether ``path`` is a staging folder (being written, or left by a killed writer)."""
    return _STAGING.match(Path(path).name) is not None


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # EPERM: someone else's live process
        return True
    return True


def remove_abandoned(parent: Path) -> list[Path]:
    """Remove the staging folders in ``parent`` whose writer (on this host) is gone.

    Returns:
        The folders removed.
    """
    removed = []
    host = _host()
    try:
        entries = list(parent.iterdir())
    except OSError:
        return removed
    for entry in entries:
        match = _STAGING.match(entry.name)
        if match is None or match["host"] != host or _alive(int(match["pid"])):
            continue
        shutil.rmtree(entry, ignore_errors=True)
        removed.append(entry)
    return removed


def check_target(target: Path, force: bool) -> None:
    """Refuse ``target`` before any work is done: it exists (without ``force``), or is a file.

    Raises:
        RunRecordError: as :func:`new_directory` would at its start.
    """
    if target.exists() and not force:
        raise RunRecordError(f"{target}: already exists; choose another --out or pass --force")
    if target.exists() and not target.is_dir():
        raise RunRecordError(f"{target}: exists and is not a directory")
    for parent in target.parents:
        if parent.exists():
            if not parent.is_dir():
                raise RunRecordError(f"{target}: cannot be created: {parent} is not a directory")
            break


@contextmanager
def new_directory(target: Path, force: bool) -> Iterator[Path]:
    """Build a directory atomically: yield a staging folder beside ``target``, then move it in.

    On a normal exit the staging folder replaces ``target`` (an existing ``target`` only
    when ``force``); on any exception it is removed and ``target`` is left as it was.
    Staging folders of dead writers in the same parent are removed first.

    Args:
        target: The directory to create.
        force: Replace an existing ``target``.

    Raises:
        RunRecordError: ``target`` exists and ``force`` is false, ``target`` is not a
            directory, or the parent cannot be written.
    """
    check_target(target, force)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        remove_abandoned(target.parent)
        staging = target.parent / staging_name(target)
        staging.mkdir()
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
    old = target.parent / staging_name(target)
    old.mkdir()
    os.rename(target, old / "previous")
    os.rename(staging, target)
    shutil.rmtree(old, ignore_errors=True)


@contextmanager
def deferred_interrupt() -> Iterator[None]:
    """Hold Ctrl-C (SIGINT) back until the block is done, then raise ``KeyboardInterrupt``.

    For short writes that must not be cut in half (a finished run's record). Outside the
    main thread, or when SIGINT is not Python's default handler, the block runs as is.
    """
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield
        return
    caught: list[int] = []
    signal.signal(signal.SIGINT, lambda number, frame: caught.append(number))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if caught:
        raise KeyboardInterrupt
