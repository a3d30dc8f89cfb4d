"""The wheel, installed (not editable) in a fresh virtual environment, runs without the checkout.

The environment lies inside another git repository, as a user's project ``.venv``
would, and the commands run from an empty folder in it: the shipped arm, the
scenarios and the paper data must come from the installed package, and the
provenance must not take that repository's commit for uvms-dyn's.

Slow once (the dependencies come from the registry, then from pip's cache);
developers deselect it with ``pytest -m "not install"``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import tomllib
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.support.checkout import copy_checkout

pytestmark = pytest.mark.install

REPOSITORY = Path(__file__).resolve().parents[1]
VERSION = tomllib.loads((REPOSITORY / "pyproject.toml").read_text())["project"]["version"]


@dataclass(frozen=True)
class Installation:
    """A built wheel and the fresh virtual environment it is installed in.

    Attributes:
        source: The copy of the source tree the wheel was built from.
        build_log: What building the wheel printed (pip and setuptools).
        wheel: The wheel file.
        scripts: The environment's ``bin`` folder (``python``, ``uvms``).
        site_packages: Where the wheel's packages went.
        work: An empty folder outside the checkout to run the commands from.
        env: The environment variables of those commands (no ``PYTHONPATH``).
    """

    source: Path
    build_log: str
    wheel: Path
    scripts: Path
    site_packages: Path
    work: Path
    env: dict[str, str]


def _run(command: list[str | Path], cwd: Path, env: dict[str, str] | None = None,
         timeout: float = 600) -> subprocess.CompletedProcess[str]:
    """Run ``command``; fail the test with its output unless it exits 0."""
    result = subprocess.run(
        [str(part) for part in command], cwd=cwd, env=env, capture_output=True, text=True,
        timeout=timeout,
    )
    assert result.returncode == 0, (
        f"{' '.join(map(str, command))} exited {result.returncode}\n"
        f"--- stdout\n{result.stdout[-4000:]}\n--- stderr\n{result.stderr[-4000:]}"
    )
    return result


def _user_repository(folder: Path) -> Path:
    """A git repository with one commit: the user's own project."""
    folder.mkdir()
    (folder / "notes.txt").write_text("the user's project\n")
    identity = ["-c", "user.name=user", "-c", "user.email=user@example.org"]
    _run(["git", "init", "--quiet"], cwd=folder)
    _run(["git", *identity, "add", "notes.txt"], cwd=folder)
    _run(["git", *identity, "commit", "--quiet", "-m", "start"], cwd=folder)
    return folder


@pytest.fixture(scope="module")
def installation() -> Iterator[Installation]:
    # Not pytest's tmp_path: it keeps the last runs, and an environment weighs over 1 GB.
    with tempfile.TemporaryDirectory(prefix="uvms-install-") as folder:
        yield _install(Path(folder))


def _install(root: Path) -> Installation:
    """Build the wheel from a copy of the source, install it in ``root/project/.venv``."""
    source = copy_checkout(root / "source")
    build = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--wheel-dir",
                  root / "dist", source], cwd=root)
    (wheel,) = (root / "dist").glob("uvms_dyn-*.whl")

    project = _user_repository(root / "project")
    _run([sys.executable, "-m", "venv", project / ".venv"], cwd=root)
    scripts = project / ".venv" / "bin"
    env = {name: value for name, value in os.environ.items()
           if name not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["PATH"] = f"{scripts}{os.pathsep}{env.get('PATH', '')}"
    env["VIRTUAL_ENV"] = str(project / ".venv")
    _run([scripts / "python", "-m", "pip", "install", "--quiet", wheel], cwd=root, env=env,
         timeout=1800)
    site_packages = Path(_run(
        [scripts / "python", "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        cwd=root, env=env).stdout.strip())
    work = project / "work"
    work.mkdir()
    build_log = build.stdout + build.stderr
    return Installation(source, build_log, wheel, scripts, site_packages, work, env)


def _uvms(installation: Installation, *arguments: str, timeout: float = 900) -> str:
    return _run([installation.scripts / "uvms", *arguments], cwd=installation.work,
                env=installation.env, timeout=timeout).stdout


def test_the_wheel_holds_every_module_and_every_shipped_data_file(installation):
    names = set(zipfile.ZipFile(installation.wheel).namelist())
    source = installation.source
    expected = {"uvms_dyn/paper.toml"}
    expected |= {str(p.relative_to(source)) for p in (source / "uvms_dyn").rglob("*.py")}
    expected |= {str(p.relative_to(source / "control"))
                 for p in (source / "control" / "uvms_control").rglob("*.py")}
    expected |= {str(p.relative_to(source / "control"))
                 for p in (source / "control" / "uvms_control" / "presets").glob("*.toml")}
    links = sorted((source / "uvms_dyn" / "data").iterdir())
    assert {link.name for link in links} >= {"urdf", "scenarios", "vehicles"}
    for link in links:
        expected |= {f"uvms_dyn/data/{link.name}/{p.relative_to(source / link.name)}"
                     for p in (source / link.name).rglob("*") if p.is_file()}
    assert expected - names == set()
    assert not {name for name in names if name.startswith(("tests/", "benchmarks/"))}


def test_the_wheel_builds_without_setuptools_warnings(installation):
    # A deprecated setting (a license table, data outside any package) warns a year before
    # setuptools stops building it.
    warnings = [line for line in installation.build_log.splitlines()
                if "BuildBackendWarning" in line or "SetuptoolsDeprecationWarning" in line]
    assert warnings == []


def test_python_imports_the_installed_packages(installation):
    printed = _run([installation.scripts / "python", "-c",
                    "import uvms_dyn.assets as a, uvms_control as c; "
                    "print(a.__file__); print(c.__file__); print(a.SCENARIO_DIR)"],
                   cwd=installation.work, env=installation.env).stdout
    for line in printed.split():
        assert Path(line).is_relative_to(installation.site_packages), line


def test_uvms_model_reads_the_shipped_arm(installation):
    shipped_arm = installation.site_packages / "uvms_dyn" / "data" / "urdf" / "uvms_arm.urdf"
    assert str(shipped_arm) in _uvms(installation, "model")


def test_uvms_run_writes_a_run_directory_with_honest_provenance(installation):
    _uvms(installation, "run", "paper_step1", "-c", "pid", "--duration", "2", "--out", "X")
    run = installation.work / "X" / "pid"
    for name in ("trajectory.npz", "metrics.json", "scenario.toml", "run.json"):
        assert (run / name).is_file(), name
    index = json.loads((run / "run.json").read_text())
    assert index["status"] == "completed", index
    assert Path(index["arm_urdf"]).is_relative_to(installation.site_packages)
    assert index["duration_s"] == pytest.approx(2, abs=0.05)
    stored = tomllib.loads((run / "scenario.toml").read_text())["provenance"]
    assert stored["git_revision"] == "unknown"  # not the commit of the repository around it
    assert stored["packages"]["uvms-dyn"] == VERSION


def test_uvms_reproduce_quick_writes_the_report(installation):
    _uvms(installation, "reproduce", "--quick", "--out", "Y", timeout=1800)
    report = installation.work / "Y" / "report.md"
    assert report.is_file()
    text = report.read_text()
    assert "paper_step1" in text and "paper_sine" in text
    assert list((installation.work / "Y").glob("*.png"))
