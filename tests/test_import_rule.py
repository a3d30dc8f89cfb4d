"""uvms_control must not import anything from uvms_dyn that holds the plant or ground truth.

Allowed: the pure modules uvms_dyn.errors, uvms_dyn.validate and uvms_dyn.legendre.
The oracle (computed_torque) receives its model as an argument.
"""

import ast
from pathlib import Path

import pytest
import uvms_control

ALLOWED = {"uvms_dyn.errors", "uvms_dyn.validate", "uvms_dyn.legendre"}
PACKAGE_DIR = Path(uvms_control.__file__).parent


def forbidden_imports(source: str) -> list[str]:
    """Every uvms_dyn import of ``source`` outside ALLOWED, plus any dynamic import."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.split(".")[0] == "uvms_dyn"]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module == "uvms_dyn":  # `from uvms_dyn import x`: x is a module or a re-export
                found += [f"uvms_dyn.{a.name}" for a in node.names]
            elif node.module.split(".")[0] == "uvms_dyn":
                found.append(node.module)
        elif isinstance(node, ast.Call):
            name = getattr(node.func, "attr", getattr(node.func, "id", ""))
            if name in ("import_module", "__import__"):
                found.append(f"dynamic import at line {node.lineno}")
    return [name for name in found if name not in ALLOWED]


def test_the_checker_catches_forbidden_imports():
    assert forbidden_imports("from uvms_dyn.dynamics import Plant") == ["uvms_dyn.dynamics"]
    assert forbidden_imports("import uvms_dyn.model as m") == ["uvms_dyn.model"]
    assert forbidden_imports("import uvms_dyn") == ["uvms_dyn"]
    assert forbidden_imports("from uvms_dyn import load_arm, legendre") == ["uvms_dyn.load_arm"]
    assert forbidden_imports("import importlib\nimportlib.import_module('uvms_dyn.simulate')")
    assert forbidden_imports("from uvms_dyn import legendre\nfrom uvms_dyn.errors import X") == []
    assert forbidden_imports("from .base import register\nimport numpy") == []


MODULES = sorted(PACKAGE_DIR.rglob("*.py"))


def test_the_package_has_the_expected_modules():
    names = {path.name for path in MODULES}
    assert {"base.py", "asmc_pid_fat.py", "fat_zirkohi.py", "pid.py", "smc.py"} <= names


@pytest.mark.parametrize("path", MODULES, ids=[p.name for p in MODULES])
def test_controller_module_imports_no_plant(path):
    assert forbidden_imports(path.read_text(encoding="utf-8")) == []


# --------------------------------------------------------------------------- the floors of uvms_dyn

import graphlib  # noqa: E402

import uvms_dyn  # noqa: E402

ROOT = Path(uvms_dyn.__file__).parent
#: Floors from the ground up; a module may import only from lower floors or from its own wing.
FLOORS = {
    "leaves": 0,  # errors, validate, legendre, metrics, assets, paper, numba_cache
    "uvms_control": 1,  # the controllers (they import leaves only, tested above)
    "plant": 2,
    "experiment": 3,
    "analysis": 4,
    "viz": 4,
    "testing": 4,
    "reproduce": 5,
    "campaign": 5,
    "calibrate": 6,  # evaluates through the campaign engine and store
    "cli": 7,
}
LEAF_MODULES = {"errors", "validate", "legendre", "metrics", "assets", "paper", "numba_cache"}


def _module_name(path: Path) -> str:
    parts = ("uvms_dyn", *path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts).removesuffix(".__init__")


MODULE_PATHS = {_module_name(path): path for path in sorted(ROOT.rglob("*.py"))}


def _wing(module: str) -> str:
    if module.startswith("uvms_control"):
        return "uvms_control"
    part = module.split(".")[1] if "." in module else ""
    return "leaves" if part in LEAF_MODULES else part


def _edges(module: str, path: Path) -> list[tuple[str, int]]:
    """Every project module ``module`` imports (anywhere in the file), with its line."""
    found = []
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, *([base] if base else [])])
            # `from package import module` depends on the module; `from m import name` on m
            modules = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in MODULE_PATHS]
            targets = modules if len(modules) == len(node.names) else [base, *modules]
        else:
            continue
        for target in targets:
            if target in MODULE_PATHS or target.startswith("uvms_control"):
                found.append((target, node.lineno))
    return found


def test_the_floors_test_sees_every_wing():
    assert {_wing(m) for m in MODULE_PATHS} - {""} <= set(FLOORS)
    assert {"plant", "experiment", "analysis", "viz", "reproduce", "cli"} <= {
        _wing(m) for m in MODULE_PATHS
    }


def _upward(module: str, edges: list[tuple[str, int]]) -> list[str]:
    """The imports of ``module`` that do not run down the floors (nor stay in its wing)."""
    wing = _wing(module)
    return [
        f"{module}:{line}: (floor {wing}) imports {target} (floor {_wing(target)})"
        for target, line in edges
        if target != "uvms_dyn" and _wing(target) != wing and FLOORS[_wing(target)] >= FLOORS[wing]
    ]


def test_the_floor_check_catches_upward_and_sideways_imports():
    assert _upward("uvms_dyn.plant.dynamics", [("uvms_dyn.experiment.loop", 3)])
    assert _upward("uvms_dyn.viz.scene", [("uvms_dyn.analysis.bounds", 7)])
    assert _upward("uvms_dyn.metrics.run", [("uvms_dyn.experiment.scenario", 1)])
    assert not _upward("uvms_dyn.cli.run", [("uvms_dyn.experiment.loop", 9)])
    assert not _upward("uvms_dyn.plant.urdf", [("uvms_dyn.plant.arm", 2), ("uvms_dyn.errors", 1)])


@pytest.mark.parametrize("module", sorted(m for m in MODULE_PATHS if m != "uvms_dyn"))
def test_imports_run_down_the_floors_only(module):
    """Arrows run down only: a module imports lower floors or its own wing, never a sibling."""
    assert _upward(module, _edges(module, MODULE_PATHS[module])) == []


def test_there_is_no_import_circle():
    """Lazy and TYPE_CHECKING imports count too: none may exist to dodge a circle."""
    graph = {
        module: {t for t, _ in _edges(module, path) if t in MODULE_PATHS and t != module}
        for module, path in MODULE_PATHS.items()
        if module != "uvms_dyn"  # the lazy public API imports every wing by name only
    }
    for deps in graph.values():
        deps.discard("uvms_dyn")
    graphlib.TopologicalSorter(graph).prepare()  # raises CycleError naming the circle
