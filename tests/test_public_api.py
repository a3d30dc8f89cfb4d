"""The chosen public API of ``uvms_dyn``: every name resolves, lazily."""

from __future__ import annotations

import subprocess
import sys

import uvms_dyn
from uvms_dyn import errors


def test_every_public_name_resolves_to_the_object_of_its_module():
    for name in uvms_dyn.__all__:
        assert getattr(uvms_dyn, name) is not None, name
    lazy = set(uvms_dyn._LAZY)
    exported = {n for n in uvms_dyn.__all__ if n not in lazy}
    kinds = (errors.UvmsError, errors.UvmsWarning)
    assert exported == {n for n in dir(errors) if isinstance(getattr(errors, n), type)
                        and issubclass(getattr(errors, n), kinds)}  # fmt: skip


def test_importing_the_package_or_the_controllers_loads_no_plant():
    code = (
        "import sys, uvms_dyn, uvms_control; "
        "print(any(m in sys.modules for m in ('pinocchio', 'uvms_dyn.plant.dynamics')))"
    )
    printed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True).stdout.strip()  # fmt: skip
    assert printed == "False"


def test_an_unknown_name_is_an_attribute_error():
    try:
        uvms_dyn.no_such_thing  # noqa: B018
    except AttributeError as exc:
        assert "no_such_thing" in str(exc)
    else:
        raise AssertionError("no AttributeError")
