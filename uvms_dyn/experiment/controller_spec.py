"""Controllers as users name them: ``NAME[@PRESET]`` and ``package.module:NAME[@PRESET]``.

One syntax for ``uvms run -c``, ``uvms bounds -c``, campaigns' ``controllers`` lists and
:func:`~uvms_dyn.experiment.loop.simulate`:

* ``NAME`` is a registered controller (``uvms_control.controller_names()``), or one an
  installed package registers through the entry-point group :data:`ENTRY_POINT_GROUP`
  (the entry point's name is the controller's name; loading it imports the module that
  calls ``uvms_control.register``);
* ``package.module:NAME`` imports ``package.module`` first (from ``sys.path``, to which
  the working directory is added, as ``python -m`` does), which registers ``NAME``;
* ``@PRESET`` picks one of the controller's parameter presets.

A user's controller is a :class:`uvms_control.ControllerBase` subclass registered with
:func:`uvms_control.register`; it gets what the registry gives every controller (the joint
count, the sample period, its parameters) and runs through the loop's per-sample Python
path (it has no compiled law). The loader lives here, not in ``uvms_control``, whose
modules may not import dynamically (``tests/test_import_rule.py``).
"""

from __future__ import annotations

import importlib
import os
import re
import sys
from dataclasses import dataclass
from importlib import metadata
from typing import Any

from uvms_control import controller_names, preset_params, registered

from uvms_dyn.errors import ControllerError, UvmsError, did_you_mean

#: The entry-point group through which installed packages register controllers.
ENTRY_POINT_GROUP = "uvms.controllers"

_IDENTIFIER = r"[A-Za-z_][A-Za-z0-9_]*"
_SPEC = re.compile(
    rf"(?:(?P<module>{_IDENTIFIER}(?:\.{_IDENTIFIER})*):)?(?P<name>{_IDENTIFIER})"
    r"(?:@(?P<preset>[A-Za-z0-9_.-]+))?"
)


@dataclass(frozen=True)
class ControllerSpec:
    """One controller as written: ``[package.module:]NAME[@PRESET]``.

    Attributes:
        name: ``NAME`` or ``package.module:NAME``: what any process resolves to the
            controller (:func:`resolve_controller`).
        preset: ``PRESET``, or None for the scenario's preset (else the controller's default).
    """

    name: str
    preset: str | None = None

    @property
    def label(self) -> str:
        """``name`` or ``name@PRESET``, as written."""
        return self.name if self.preset is None else f"{self.name}@{self.preset}"

    @property
    def module(self) -> str | None:
        """The module to import first, or None."""
        module, _, _ = self.name.rpartition(":")
        return module or None

    @property
    def registry_name(self) -> str:
        """The name the controller is registered under."""
        return self.name.rpartition(":")[2]


def parse_controller(text: str) -> ControllerSpec:
    """Read ``[package.module:]NAME[@PRESET]`` (syntax only; nothing is imported).

    Raises:
        ControllerError: anything else (the message shows the expected form).
    """
    match = _SPEC.fullmatch(text.strip()) if isinstance(text, str) else None
    if match is None:
        raise ControllerError(
            f"controller {text!r}: expected NAME, NAME@PRESET or package.module:NAME[@PRESET]"
        )
    module, name, preset = match.group("module", "name", "preset")
    return ControllerSpec(f"{module}:{name}" if module else name, preset)


def _entry_points() -> dict[str, Any]:
    return {point.name: point for point in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def _import(module: str, text: str) -> None:
    if os.getcwd() not in sys.path:  # as `python -m`: the working directory's modules
        sys.path.insert(0, os.getcwd())
    try:
        importlib.import_module(module)
    except ModuleNotFoundError as exc:
        raise ControllerError(
            f"controller {text!r}: no module {exc.name!r} (on sys.path and in the working "
            "directory)"
        ) from None
    except UvmsError:
        raise
    except Exception as exc:  # the user's module failed while importing: name it
        raise ControllerError(
            f"controller {text!r}: importing {module!r} failed: {type(exc).__name__}: {exc}"
        ) from None


def resolve_controller(text: str | ControllerSpec) -> ControllerSpec:
    """Make sure the controller is registered (importing what it names) and has the preset.

    Args:
        text: ``[package.module:]NAME[@PRESET]``, or a parsed :class:`ControllerSpec`.

    Returns:
        The :class:`ControllerSpec`.

    Raises:
        ControllerError: bad syntax, a module that does not import or registers no such
            controller, an unknown name (with the nearest valid one) or preset.
    """
    spec = parse_controller(text) if isinstance(text, str) else text
    name = spec.registry_name
    if spec.module is not None:
        _import(spec.module, spec.label)
        if name not in controller_names():
            raise ControllerError(
                f"controller {spec.label!r}: module {spec.module!r} registers no controller "
                f"{name!r} (registered: {', '.join(controller_names())}); call "
                "uvms_control.register(cls, presets, default_preset) in it"
            )
    elif name not in controller_names():
        points = _entry_points()
        if name in points:
            try:
                points[name].load()
            except Exception as exc:  # an installed package's entry point failed
                raise ControllerError(
                    f"controller {name!r}: entry point {points[name].value!r} of group "
                    f"{ENTRY_POINT_GROUP!r} failed: {type(exc).__name__}: {exc}"
                ) from None
        if name not in controller_names():
            valid = sorted({*controller_names(), *points})
            raise ControllerError(
                f"unknown controller {name!r}{did_you_mean(name, valid)}; valid controllers: "
                f"{', '.join(valid)}; or name a module: package.module:NAME"
            )
    if spec.preset is not None:
        preset_params(name, spec.preset)
    registered(name)
    return spec
