"""The vehicle-controller protocol and its registry, beside the joint controllers' own.

A vehicle controller holds the vehicle's pose with its thrusters: once per sample it turns
the measured pose and twist, a set-point and the nominal model's wrenches into the body
wrench the thrust allocation should produce. It is built with its sample period and called

    wrench = controller(t, pose, twist, setpoint, restoring, feedforward)

* ``t``: sample time [s]; successive calls exactly ``period`` apart (the controller
  integrates its states with that step; ``reset()`` starts a new run).
* ``pose``: the measured pose of the body frame in the world, [p_W (3) [m], quaternion
  (x, y, z, w)], shape (7,); ``twist``: the measured body twist ν = [v_b; ω_b]
  [m/s, rad/s], shape (6,); ``setpoint``: the pose to hold, as ``pose``, shape (7,).
* ``restoring``, ``feedforward``: body wrenches [X Y Z K M N] [N, N m], shape (6,) (the
  controller's module says what each means and with which sign it enters).
* ``wrench``: the demanded body wrench [X Y Z K M N] [N, N m], shape (6,), FLU.

Frames and units are the plant's (:mod:`uvms_dyn.plant.vehicle`): world z up, body frame
FLU, ν the LOCAL twist of the free flyer, the DOFs in the order surge, sway, heave, roll,
pitch, yaw. Its ``compiled`` attribute gives the packed arrays its compiled kernel takes, so
a compiled closed loop runs the same arithmetic without Python and then calls
``synchronise(t)``.

The registry is separate from the joint controllers' (:func:`uvms_control.make_controller`,
the ``-c`` of the command line): :func:`make_vehicle_controller` builds a vehicle
controller by name and preset, :func:`vehicle_controller_names` lists them. A controller's
module registers it when imported (``dp_pid``: :mod:`uvms_control.dp_pid`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from uvms_dyn.errors import ControllerError, did_you_mean

from .params import ParameterSet
from .registry import check_registration, controller_names


@runtime_checkable
class VehicleController(Protocol):
    """What a closed loop relies on (the module docstring gives units, frames and shapes)."""

    name: ClassVar[str]
    period: float
    params: ParameterSet

    @property
    def compiled(self) -> tuple[np.ndarray, ...]:
        """The packed arrays the controller's compiled kernel takes (its own, in place)."""
        ...

    def reset(self) -> None:
        """Restore the initial state: the next call is a first call."""

    def synchronise(self, t: float) -> None:
        """Set the time of the last sample after a compiled loop advanced the states to t."""

    def __call__(
        self,
        t: float,
        pose: Any,
        twist: Any,
        setpoint: Any,
        restoring: Any,
        feedforward: Any,
    ) -> np.ndarray:
        """Return the demanded body wrench [N, N m], shape (6,), for one sample."""
        ...


@dataclass(frozen=True)
class RegisteredVehicleController:
    """A registry entry.

    Attributes:
        name: Registry name (:func:`make_vehicle_controller`'s first argument).
        cls: The controller class, built as ``cls(params, period)``.
        presets: Preset name → parameter instance.
        default_preset: The preset used when none is named.
    """

    name: str
    cls: type[Any]
    presets: Mapping[str, ParameterSet]
    default_preset: str


_REGISTRY: dict[str, RegisteredVehicleController] = {}


def register_vehicle_controller(
    cls: type[Any], presets: Mapping[str, ParameterSet], default_preset: str
) -> None:
    """Add a vehicle controller class to the registry under ``cls.name``.

    Raises:
        ControllerError: The name is taken, or the default preset is not among the presets.
    """
    check_registration(cls.name, presets, default_preset, _REGISTRY)
    _REGISTRY[cls.name] = RegisteredVehicleController(cls.name, cls, dict(presets), default_preset)


def vehicle_controller_names() -> tuple[str, ...]:
    """The registered vehicle controller names, sorted."""
    return tuple(sorted(_REGISTRY))


def registered_vehicle_controller(name: str) -> RegisteredVehicleController:
    """The registry entry of a vehicle controller.

    Raises:
        ControllerError: Unknown name, with the nearest valid one and the list; a joint
            controller's name is pointed to ``make_controller``.
    """
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        pass
    valid = vehicle_controller_names()
    if name in controller_names():
        raise ControllerError(
            f"{name!r} is a joint controller (uvms_control.make_controller); "
            f"vehicle controllers: {', '.join(valid)}"
        )
    raise ControllerError(
        f"unknown vehicle controller {name!r}{did_you_mean(name, valid)}; "
        f"vehicle controllers: {', '.join(valid)}"
    )


def vehicle_preset_params(name: str, preset: str | None = None, **params: Any) -> ParameterSet:
    """The parameters of a vehicle controller's preset, with optional overrides.

    Args:
        name: Vehicle controller name.
        preset: Preset name, or None for the controller's default preset.
        **params: Parameter names to values (validated; unknown names rejected).

    Raises:
        ControllerError: Unknown controller, preset or parameter (each with the nearest
            valid name), or an invalid value.
    """
    entry = registered_vehicle_controller(name)
    preset = entry.default_preset if preset is None else preset
    if preset not in entry.presets:
        raise ControllerError(
            f"{name}: unknown preset {preset!r}{did_you_mean(preset, entry.presets)}; "
            f"valid presets: {', '.join(sorted(entry.presets))}"
        )
    return entry.presets[preset].with_overrides(params)


def make_vehicle_controller(
    name: str, period: float, preset: str | None = None, **params: Any
) -> VehicleController:
    """Build a registered vehicle controller.

    Args:
        name: One of :func:`vehicle_controller_names`.
        period: Sample period [s] (> 0).
        preset: Parameter preset, or None for the controller's default.
        **params: Parameter overrides (numbers, or one number per DOF).

    Returns:
        A ready controller (reset: its next call is a first call).

    Raises:
        ControllerError: Unknown controller, preset or parameter, or an invalid value or
            period (each message names what was wrong).
    """
    entry = registered_vehicle_controller(name)
    return entry.cls(vehicle_preset_params(name, preset, **params), period)
