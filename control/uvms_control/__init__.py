"""uvms-control: joint controllers for the underwater arm, in paper units (deg, V).

Build one with :func:`make_controller` (``controller_names()`` lists them) and
call it once per sample: ``U = controller(t, eta, eta_dot, Reference(...))``.
See :mod:`uvms_control.base` for the protocol, units and conventions.

Bring your own: subclass :class:`ControllerBase` (parameters from
:class:`uvms_control.params.ControllerParams`), call :func:`register` with its presets
when the module is imported, and run it with ``uvms run SCENARIO -c package.module:NAME``
(``examples/`` holds one).
"""

from . import asmc_pid_fat, computed_torque, fat_zirkohi, pid, smc
from .base import (
    Controller,
    ControllerBase,
    Diagnostics,
    Estimates,
    Reference,
    controller_names,
    make_controller,
    preset_params,
    register,
    registered,
)
from .computed_torque import PaperUnitsModel

__all__ = [
    "Controller",
    "ControllerBase",
    "Diagnostics",
    "Estimates",
    "PaperUnitsModel",
    "Reference",
    "asmc_pid_fat",
    "computed_torque",
    "controller_names",
    "fat_zirkohi",
    "make_controller",
    "pid",
    "preset_params",
    "register",
    "registered",
    "smc",
]
