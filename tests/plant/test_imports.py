"""The plant's import structure: no circles, hydro and water are leaves, nothing from above.

Read from the sources (``ast``), so a lazy import inside a function or a
``TYPE_CHECKING`` block counts like any other import and is itself refused.
"""

from __future__ import annotations

import ast
import graphlib
from pathlib import Path

import pytest

import uvms_dyn.plant

PLANT_DIR = Path(uvms_dyn.plant.__file__).parent
MODULES = {
    ".".join(("uvms_dyn", *path.relative_to(PLANT_DIR.parent).with_suffix("").parts)).removesuffix(
        ".__init__"
    ): path
    for path in sorted(PLANT_DIR.rglob("*.py"))
}
#: Shared leaves the plant may use; everything else of uvms_dyn must be inside the plant.
LEAVES = {"uvms_dyn", "uvms_dyn.errors", "uvms_dyn.validate", "uvms_dyn.assets"}


def _imports(path: Path) -> list[tuple[str, ast.stmt, bool]]:
    """(module, node, at top level) of every uvms_dyn import in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
            if node.module in MODULES:  # `from uvms_dyn.plant import water` imports a module
                names += [
                    f"{node.module}.{a.name}"
                    for a in node.names
                    if f"{node.module}.{a.name}" in MODULES
                ]
        found += [(n, node, id(node) in top) for n in names if n.split(".")[0] == "uvms_dyn"]
    return found


def _graph() -> dict[str, set[str]]:
    return {
        module: {name for name, _, _ in _imports(path) if name in MODULES and name != module}
        for module, path in MODULES.items()
    }


def test_the_plant_modules_are_found():
    assert {"uvms_dyn.plant.arm", "uvms_dyn.plant.urdf", "uvms_dyn.plant.hydro"} <= set(MODULES)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_plant_module_imports_only_the_plant_and_the_shared_leaves_at_top_level(module):
    path = MODULES[module]
    source = path.read_text(encoding="utf-8")
    assert "TYPE_CHECKING" not in source
    for name, node, at_top in _imports(path):
        assert at_top, f"{path.name}:{node.lineno}: {name} imported inside a block"
        assert name in LEAVES or name in MODULES, f"{path.name}:{node.lineno}: imports {name}"


def test_the_plant_has_no_import_circle():
    graphlib.TopologicalSorter(_graph()).prepare()  # raises CycleError on a circle


def test_hydro_and_water_are_leaves_and_the_reader_sits_on_top():
    graph = _graph()
    plant = "uvms_dyn.plant"
    assert graph[f"{plant}.hydro"] == set()
    assert graph[f"{plant}.water"] == set()
    assert graph[f"{plant}.envelope"] == {f"{plant}.hydro", f"{plant}.water"}
    assert {f"{plant}.{m}" for m in ("arm", "actuator", "envelope", "hydro", "water")} <= graph[
        f"{plant}.urdf"
    ]
    assert not any(f"{plant}.urdf" in imported for imported in graph.values())
