"""numba's cache folder follows the version of every compiled source (uvms_dyn/numba_cache.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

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
