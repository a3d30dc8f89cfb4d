"""What an installed uvms-dyn needs: declared dependencies, shipped data, honest provenance.

Every third-party module that ``uvms_dyn/`` and ``control/`` import must come from
a distribution that ``pyproject.toml`` declares in ``dependencies``; modules that
only ``tests/`` and ``benchmarks/`` import may come from the ``dev`` extra instead.
A package that arrives only through another one (``lxml`` through yourdfpy) can
vanish with that package's next release.
"""

from __future__ import annotations

import ast
import functools
import importlib.util
import os
import re
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

from uvms_dyn import assets
from uvms_dyn.experiment.provenance import provenance

REPOSITORY = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((REPOSITORY / "pyproject.toml").read_text())
RUNTIME_FOLDERS = ("uvms_dyn", "control")
DEV_FOLDERS = ("tests", "benchmarks")
#: Top-level modules of this repository: its packages and the test package.
FIRST_PARTY = {*PYPROJECT["tool"]["setuptools"]["package-dir"], "tests"}


def canonical(name: str) -> str:
    """A distribution name in its normalized form (``tomli_w`` -> ``tomli-w``)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def declared(*extras: str) -> set[str]:
    """Canonical names of pyproject's ``dependencies`` plus those of ``extras``."""
    requirements = list(PYPROJECT["project"]["dependencies"])
    for extra in extras:
        requirements += PYPROJECT["project"]["optional-dependencies"][extra]
    return {canonical(re.match(r"[A-Za-z0-9][A-Za-z0-9._-]*", r.strip()).group()) for r in
            requirements}


def imported_modules(source: str) -> set[str]:
    """Top-level names of every absolute import of ``source``.

    Counts ``import x.y``, ``from x.y import z`` and literal dynamic imports
    (``importlib.import_module("x")``, ``__import__("x")``); relative imports
    are the package's own.
    """
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module)
        elif isinstance(node, ast.Call) and node.args:
            name = getattr(node.func, "attr", getattr(node.func, "id", ""))
            argument = node.args[0]
            if name in ("import_module", "__import__") and isinstance(argument, ast.Constant):
                found.add(str(argument.value))
    return {name.split(".")[0] for name in found if not name.startswith(".")}


def _top_level(source: str) -> str:
    """The source's top-level statements only (what importing the module runs)."""
    tree = ast.parse(source)
    tree.body = [node for node in tree.body if isinstance(node, ast.Import | ast.ImportFrom)]
    return ast.unparse(tree)


def third_party(modules: set[str]) -> set[str]:
    """``modules`` less the standard library and this repository's own."""
    return {m for m in modules if m not in sys.stdlib_module_names and m not in FIRST_PARTY}


_packages_distributions = functools.cache(metadata.packages_distributions)


@functools.cache
def distributions_of(module: str) -> frozenset[str]:
    """Canonical names of the installed distributions that provide top-level ``module``.

    Distributions built with cmeel (``pin`` provides ``pinocchio``) install their
    modules below ``cmeel.prefix/``, which ``packages_distributions`` takes for the
    top-level name; for those the module's file is looked up in the records.
    """
    names = _packages_distributions().get(module)
    if names:
        return frozenset(map(canonical, names))
    spec = importlib.util.find_spec(module)
    if spec is None:
        return frozenset()
    origin = spec.origin if spec.has_location else next(iter(spec.submodule_search_locations))
    target = Path(origin).resolve()
    for distribution in metadata.distributions():
        for file in distribution.files or ():
            located = Path(distribution.locate_file(file))
            if file.name == target.name and located.resolve() == target:
                return frozenset({canonical(distribution.metadata["Name"])})
    return frozenset()


def undeclared(sources: dict[str, str], allowed: set[str]) -> list[str]:
    """One line per third-party import of ``sources`` (path -> text) not provided by ``allowed``."""
    problems = []
    for path, source in sorted(sources.items()):
        for module in sorted(third_party(imported_modules(source))):
            providers = distributions_of(module)
            if not providers:
                problems.append(f"{path}: imports {module!r}, which no installed distribution "
                                "provides")
            elif not providers & allowed:
                problems.append(f"{path}: imports {module!r} from {sorted(providers)}, which "
                                "pyproject.toml does not declare")
    return problems


def sources_of(*folders: str) -> dict[str, str]:
    """Every ``.py`` file below ``folders`` of the repository: relative path -> text."""
    return {
        str(path.relative_to(REPOSITORY)): path.read_text(encoding="utf-8")
        for folder in folders
        for path in sorted((REPOSITORY / folder).rglob("*.py"))
    }


def test_the_import_parser_sees_every_form_of_import():
    source = (
        "import os, lxml.etree\nfrom trimesh import Trimesh\nfrom . import sibling\n"
        "from .base import x\nimport importlib\nimportlib.import_module('zmq')\n"
        "__import__('umsgpack')\nfrom uvms_dyn.errors import UvmsError\n"
    )
    assert imported_modules(source) == {
        "os", "lxml", "trimesh", "importlib", "zmq", "umsgpack", "uvms_dyn"}
    assert third_party(imported_modules(source)) == {"lxml", "trimesh", "zmq", "umsgpack"}


def test_the_checker_flags_an_undeclared_and_a_missing_distribution():
    # pluggy arrives with pytest and is declared nowhere; the second name is installed nowhere.
    sources = {"synthetic.py": "import numpy\nimport pluggy\nimport no_such_module_anywhere\n"}
    assert undeclared(sources, declared("dev")) == [
        "synthetic.py: imports 'no_such_module_anywhere', which no installed distribution "
        "provides",
        "synthetic.py: imports 'pluggy' from ['pluggy'], which pyproject.toml does not declare",
    ]
    assert undeclared({"synthetic.py": "import numpy\nfrom uvms_control import pid\n"},
                      declared()) == []


def test_dev_only_distributions_do_not_count_for_the_runtime():
    assert undeclared({"synthetic.py": "import pytest"}, declared()) != []
    assert undeclared({"synthetic.py": "import pytest"}, declared("dev")) == []


def test_a_cmeel_module_maps_to_its_distribution():
    assert distributions_of("pinocchio") == {"pin"}


def test_the_package_imports_only_declared_runtime_dependencies():
    """The optional extras are imported only on demand: ``check`` (MuJoCo for ``uvms check``)
    and ``analysis`` (python-control for the linearized loop)."""
    sources = sources_of(*RUNTIME_FOLDERS)
    assert len(sources) > 20
    assert undeclared(sources, declared("check", "analysis")) == []
    optional = set(declared("check", "analysis")) - set(declared())
    assert optional == {"mujoco", "control"}
    for path, source in sources.items():
        top = {n.split(".")[0] for n in imported_modules(_top_level(source))}
        for module in optional & imported_modules(source):
            assert module not in top, f"{path}: imports the optional {module} at top level"


def test_tests_and_benchmarks_import_only_declared_dependencies():
    sources = sources_of(*DEV_FOLDERS)
    assert len(sources) > 10
    assert undeclared(sources, declared("dev")) == []


# --- shipped data: uvms_dyn/data/ holds one symlink per shipped top-level folder


def test_each_data_entry_links_a_top_level_folder_of_the_same_name():
    entries = sorted(assets.DATA_DIR.iterdir())
    assert {entry.name for entry in entries} >= {"urdf", "scenarios", "vehicles"}
    for entry in entries:
        assert entry.is_symlink(), f"{entry}: a symlink to ../../{entry.name}, not a copy"
        assert Path(os.readlink(entry)) == Path("..", "..", entry.name)
        assert entry.resolve() == REPOSITORY / entry.name
        assert (REPOSITORY / entry.name).is_dir()


def test_assets_find_the_shipped_data_inside_the_package():
    assert assets.URDF_DIR == REPOSITORY / "urdf"
    assert assets.SCENARIO_DIR == REPOSITORY / "scenarios"
    assert assets.VEHICLE_DIR == REPOSITORY / "vehicles"
    assert assets.SHIPPED_ARM.is_file()
    assert (assets.SCENARIO_DIR / "paper_step1.toml").is_file()


# --- provenance: the git revision only of a uvms-dyn checkout


def _git(folder: Path, *arguments: str) -> str:
    return subprocess.run(
        ["git", "-c", "user.name=test", "-c", "user.email=test@example.org", *arguments],
        cwd=folder, capture_output=True, text=True, check=True,
    ).stdout.strip()


def _repository(root: Path, package: str) -> Path:
    """A git repository at ``root`` with one commit and a ``package`` folder; returns it."""
    folder = root / package
    folder.mkdir(parents=True)
    (folder / "assets.py").write_text("")
    _git(root, "init", "--quiet")
    _git(root, "add", ".")
    _git(root, "commit", "--quiet", "-m", "one")
    return folder


@pytest.fixture
def isolated_git(monkeypatch, tmp_path):
    """Git never looks above ``tmp_path`` for a repository."""
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path))
    return tmp_path


def test_provenance_names_the_commit_of_the_checkout_it_runs_from(monkeypatch, isolated_git):
    package = _repository(isolated_git / "checkout", "uvms_dyn")
    monkeypatch.setattr(assets, "PACKAGE_DIR", package)
    assert provenance(1)["git_revision"] == _git(package.parent, "rev-parse", "HEAD")
    (package / "assets.py").write_text("changed")
    assert provenance(1)["git_revision"] == _git(package.parent, "rev-parse", "HEAD") + "-dirty"


def test_provenance_ignores_a_repository_around_an_installed_package(monkeypatch, isolated_git):
    # A wheel in a virtual environment inside the user's own project repository.
    package = _repository(isolated_git / "project", ".venv/lib/site-packages/uvms_dyn")
    monkeypatch.setattr(assets, "PACKAGE_DIR", package)
    assert provenance(1)["git_revision"] == "unknown"


def test_provenance_without_repository_or_git_is_unknown(monkeypatch, isolated_git):
    package = isolated_git / "site-packages" / "uvms_dyn"
    package.mkdir(parents=True)
    monkeypatch.setattr(assets, "PACKAGE_DIR", package)
    assert provenance(1)["git_revision"] == "unknown"
    _repository(isolated_git / "elsewhere", "uvms_dyn")
    monkeypatch.setattr(assets, "PACKAGE_DIR", isolated_git / "elsewhere" / "uvms_dyn")
    monkeypatch.setenv("PATH", str(isolated_git / "no-git-here"))
    assert provenance(1)["git_revision"] == "unknown"
