"""uvms-control: joint controllers for the underwater arm, in paper units (deg, V).

Build one with :func:`make_controller` (``controller_names()`` lists them) and
call it once per sample: ``U = controller(t, eta, eta_dot, Reference(...))``.
See :mod:`uvms_control.base` for the protocol, units and conventions.

Bring your own: subclass :class:`ControllerBase` (parameters from
:class:`uvms_control.params.ControllerParams`), call :func:`register` with its presets
when the module is imported, and run it with ``uvms run SCENARIO -c package.module:NAME``
(``examples/`` holds one).

The vehicle's dynamic positioning has its own registry: :func:`make_vehicle_controller`
(``vehicle_controller_names()`` lists them, ``dp_pid``) builds a controller that is called
once per sample as ``wrench = controller(t, pose, twist, setpoint, restoring, feedforward)``
(:mod:`uvms_control.vehicle_base`); :class:`RateFilter` estimates the joint accelerations
its arm-reaction feedforward needs.
"""

from . import asmc_pid_fat, computed_torque, dp_pid, fat_zirkohi, pid, rate_filter, smc
from .base import Controller, ControllerBase, Diagnostics, Estimates, Reference
from .computed_torque import PaperUnitsModel
from .rate_filter import RateFilter
from .registry import controller_names, make_controller, preset_params, register, registered
from .vehicle_base import (
    VehicleController,
    make_vehicle_controller,
    vehicle_controller_names,
    vehicle_preset_params,
)

__all__ = [
    "Controller",
    "ControllerBase",
    "Diagnostics",
    "Estimates",
    "PaperUnitsModel",
    "RateFilter",
    "Reference",
    "VehicleController",
    "asmc_pid_fat",
    "computed_torque",
    "controller_names",
    "dp_pid",
    "fat_zirkohi",
    "make_controller",
    "make_vehicle_controller",
    "pid",
    "preset_params",
    "rate_filter",
    "register",
    "registered",
    "smc",
    "vehicle_controller_names",
    "vehicle_preset_params",
]
