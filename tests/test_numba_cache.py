"""numba's cache folder follows the version of every compiled source; old versions' folders go.

(uvms_dyn/numba_cache.py)
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
import types
from pathlib import Path

import pytest

from uvms_dyn import numba_cache

PRINT_FOLDER = (
    "import os, uvms_dyn, numba.core.config as c; print(os.environ['NUMBA_CACHE_DIR']); "
    "print(c.CACHE_DIR)"
)


def _tree(root: Path) -> Path:
    package = root / "pkg"
    package.mkdir(parents=True)
    (package / "kernel.py").write_text("from numba import njit\n\n@njit(cache=True)\ndef f(x):\n"
                                       "    return x + 1\n")  # fmt: skip
    (package / "plain.py").write_text("def g(x):\n    return x\n")
    return package


def test_the_version_changes_with_a_compiled_source_only(tmp_path):
    package = _tree(tmp_path / "a")
    first = numba_cache.source_version([package])
    assert first == numba_cache.source_version([_tree(tmp_path / "b")])  # same sources elsewhere
    (package / "plain.py").write_text("def g(x):\n    return 2 * x\n")
    assert numba_cache.source_version([package]) == first
    (package / "kernel.py").write_text((package / "kernel.py").read_text() + "# changed\n")
    assert numba_cache.source_version([package]) != first


def _run(code: str, tmp_path: Path, **extra: str) -> list[str]:
    env = {k: v for k, v in os.environ.items() if k != numba_cache.VARIABLE}
    env.update(XDG_CACHE_HOME=str(tmp_path), **extra)
    result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                            text=True, check=True)  # fmt: skip
    return result.stdout.split()


def test_importing_the_package_points_numba_at_this_versions_folder(tmp_path):
    import uvms_control

    roots = [Path(numba_cache.__file__).resolve().parent,
             Path(uvms_control.__file__).resolve().parent]  # fmt: skip
    expected = str(tmp_path / "uvms-dyn" / "numba" / numba_cache.source_version(roots))
    assert _run(PRINT_FOLDER, tmp_path) == [expected, expected]
    # numba imported first (it has read the variable already): its config is set too
    assert _run("import numba; " + PRINT_FOLDER, tmp_path) == [expected, expected]


def test_a_users_cache_folder_is_left_alone(tmp_path):
    own = str(tmp_path / "mine")
    assert _run(PRINT_FOLDER, tmp_path, NUMBA_CACHE_DIR=own) == [own, own]


# ------------------------------------------------------------------------ pruning the old versions

NOW = 1_800_000_000.0  # [s since the epoch]
DAY = 86400.0  # [s]
CURRENT, RECENT, OLD = "0123456789abcdef", "1111111111111111", "2222222222222222"


def _folder(parent: Path, name: str, age_days: float, now: float = NOW) -> Path:
    """A version folder as numba leaves it (a sub-folder of index files), last used then."""
    folder = parent / name
    (folder / "kernels_0a1b").mkdir(parents=True)
    (folder / "kernels_0a1b" / "dynamics.f-1.py311.nbi").write_bytes(b"index")
    os.utime(folder, (now - age_days * DAY, now - age_days * DAY))
    return folder


def test_an_old_version_goes_a_recent_one_and_the_current_one_stay(tmp_path):
    current = _folder(tmp_path, CURRENT, age_days=30)
    recent = _folder(tmp_path, RECENT, age_days=6.9)
    old = _folder(tmp_path, OLD, age_days=7.1)
    assert numba_cache.prune(tmp_path, CURRENT, NOW) == [old]
    assert sorted(tmp_path.iterdir()) == [current, recent]
    assert numba_cache.prune(tmp_path, CURRENT, NOW, max_age_days=1) == [recent]


def test_only_folders_named_like_a_version_are_touched(tmp_path):
    others = [_folder(tmp_path, name, age_days=30)
              for name in ("notes", "0123", "0123456789ABCDEF", "0123456789abcdef0")]  # fmt: skip
    version_file = tmp_path / OLD
    version_file.write_text("a file, not a folder")
    os.utime(version_file, (NOW - 30 * DAY, NOW - 30 * DAY))
    assert numba_cache.prune(tmp_path, CURRENT, NOW) == []
    assert sorted(tmp_path.iterdir()) == sorted([*others, version_file])


def test_a_symlink_named_like_a_version_is_not_followed(tmp_path):
    target = _folder(tmp_path / "elsewhere", "target", age_days=30)
    link = tmp_path / "cache" / OLD
    link.parent.mkdir()
    link.symlink_to(target, target_is_directory=True)
    os.utime(link, (NOW - 30 * DAY, NOW - 30 * DAY), follow_symlinks=False)
    assert numba_cache.prune(link.parent, CURRENT, NOW) == []
    assert link.is_symlink() and (target / "kernels_0a1b" / "dynamics.f-1.py311.nbi").exists()


def test_a_folder_another_process_removes_first_is_no_error(tmp_path, monkeypatch):
    old = _folder(tmp_path, OLD, age_days=30)
    rmtree = shutil.rmtree

    def removed_by_another_process_first(path, **kwargs):
        rmtree(path)  # between prune's listing and its removal
        rmtree(path, **kwargs)

    monkeypatch.setattr(shutil, "rmtree", removed_by_another_process_first)
    assert numba_cache.prune(tmp_path, CURRENT, NOW) == [old]
    assert not old.exists()


def test_a_file_another_process_removes_during_the_removal_is_no_error(tmp_path, monkeypatch):
    old = _folder(tmp_path, OLD, age_days=30)
    unlink = os.unlink

    def raced(path, *, dir_fd=None):
        unlink(path, dir_fd=dir_fd)  # the other process's
        unlink(path, dir_fd=dir_fd)  # rmtree's own: FileNotFoundError

    monkeypatch.setattr(os, "unlink", raced)
    assert numba_cache.prune(tmp_path, CURRENT, NOW) == [old]
    assert not old.exists()


def test_any_other_error_of_the_removal_is_raised(tmp_path, monkeypatch):
    _folder(tmp_path, OLD, age_days=30)

    def refused(path, *, dir_fd=None):
        raise PermissionError(13, "Permission denied", path)

    monkeypatch.setattr(os, "unlink", refused)
    with pytest.raises(PermissionError):
        numba_cache.prune(tmp_path, CURRENT, NOW)


def test_no_cache_yet_is_nothing_to_prune(tmp_path):
    assert numba_cache.prune(tmp_path / "absent", CURRENT, NOW) == []


def test_importing_the_package_marks_its_folder_used_and_prunes_the_old_ones(tmp_path):
    folder = Path(_run(PRINT_FOLDER, tmp_path)[0])
    now = time.time()
    long_ago = now - 30 * DAY
    current = _folder(folder.parent, folder.name, age_days=30, now=now)
    old = _folder(folder.parent, OLD, age_days=30, now=now)
    _run(PRINT_FOLDER, tmp_path)
    assert current.stat().st_mtime >= now - 1 and not old.exists()
    # a user's own NUMBA_CACHE_DIR: nothing is marked or pruned
    old = _folder(folder.parent, OLD, age_days=30, now=now)
    os.utime(current, (long_ago, long_ago))
    _run(PRINT_FOLDER, tmp_path, NUMBA_CACHE_DIR=str(tmp_path / "mine"))
    assert old.exists() and current.stat().st_mtime == long_ago


def test_an_error_while_pruning_is_a_warning_not_a_failed_import(tmp_path, monkeypatch):
    monkeypatch.delenv(numba_cache.VARIABLE, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))

    def refuse(*args, **kwargs):
        raise PermissionError("not yours")

    monkeypatch.setattr(numba_cache, "prune", refuse)
    # numba's own config keeps the session's folder: a stand-in takes the new one
    monkeypatch.setitem(sys.modules, "numba.core.config", types.SimpleNamespace())
    with pytest.warns(UserWarning, match="numba cache: could not prune .*not yours"):
        numba_cache.use_project_cache()
    assert os.environ[numba_cache.VARIABLE].startswith(str(tmp_path))
