"""The registry of the joint controllers: names → classes and parameter presets.

Each controller module registers its class (:func:`register`) when :mod:`uvms_control` is
imported; :func:`make_controller` is the one factory the simulator and scenarios use.
The vehicle controllers have their own registry (:mod:`uvms_control.vehicle_base`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from uvms_dyn.errors import ControllerError

from .base import ControllerBase
from .params import ControllerParams


@dataclass(frozen=True)
class RegisteredController:
    """A registry entry.

    Attributes:
        name: Registry name (``make_controller``'s first argument).
        cls: The controller class.
        presets: Preset name → parameter instance.
        default_preset: The preset used when none is named.
        context_arguments: Constructor keyword arguments that are not parameters
            (e.g. the oracle's plant model), passed through by ``make_controller``.
    """

    name: str
    cls: type[ControllerBase]
    presets: Mapping[str, ControllerParams]
    default_preset: str
    context_arguments: tuple[str, ...] = ()


_REGISTRY: dict[str, RegisteredController] = {}


def check_registration(
    name: str, presets: Mapping[str, Any], default_preset: str, taken: Mapping[str, Any]
) -> None:
    """Check a new registry entry: ``name`` not in ``taken``, ``default_preset`` in ``presets``.

    The joint controllers' registry and the vehicle controllers'
    (:mod:`uvms_control.vehicle_base`) check their entries with it.

    Raises:
        ControllerError: The name is taken, or the default preset is not among the presets.
    """
    if name in taken:
        raise ControllerError(f"controller {name!r} is already registered")
    if default_preset not in presets:
        raise ControllerError(f"{name}: default preset {default_preset!r} not in {sorted(presets)}")


def register(
    cls: type[ControllerBase],
    presets: Mapping[str, ControllerParams],
    default_preset: str,
    context_arguments: tuple[str, ...] = (),
) -> None:
    """Add a controller class to the registry under ``cls.name``.

    Raises:
        ControllerError: The name is taken, or the default preset is not among the presets.
    """
    check_registration(cls.name, presets, default_preset, _REGISTRY)
    _REGISTRY[cls.name] = RegisteredController(
        cls.name, cls, dict(presets), default_preset, context_arguments
    )


def controller_names() -> tuple[str, ...]:
    """The registered controller names, sorted."""
    return tuple(sorted(_REGISTRY))


def registered(name: str) -> RegisteredController:
    """The registry entry of a controller.

    Raises:
        ControllerError: Unknown name (the message lists the valid ones).
    """
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ControllerError(
            f"unknown controller {name!r}; valid controllers: {', '.join(controller_names())}"
        ) from None


def preset_params(name: str, preset: str | None = None, **overrides: Any) -> ControllerParams:
    """The parameters of a preset, with optional overrides.

    Args:
        name: Controller name.
        preset: Preset name, or None for the controller's default preset.
        **overrides: Parameter names to values (validated; unknown names rejected).

    Raises:
        ControllerError: Unknown controller, preset or parameter, or an invalid value.
    """
    entry = registered(name)
    preset = entry.default_preset if preset is None else preset
    if preset not in entry.presets:
        raise ControllerError(
            f"{name}: unknown preset {preset!r}; valid presets: {', '.join(sorted(entry.presets))}"
        )
    return entry.presets[preset].with_overrides(overrides)


def make_controller(
    name: str, n: int, Ts: float, preset: str | None = None, **overrides: Any
) -> ControllerBase:
    """Build a registered controller.

    Args:
        name: Controller name, one of :func:`controller_names`.
        n: Number of controlled joints.
        Ts: Sample period [s].
        preset: Parameter preset, or None for the controller's default.
        **overrides: Parameter overrides (numbers, per-joint sequences, option
            names), plus the controller's context arguments (only
            ``computed_torque``: ``model``, ``actuator_gain`` and ``actuator_deadband``).

    Returns:
        A ready controller (already reset).

    Raises:
        ControllerError: Unknown controller, preset, parameter or option, or
            invalid values (each message names what was wrong).
    """
    entry = registered(name)
    context = {key: overrides.pop(key) for key in entry.context_arguments if key in overrides}
    params = preset_params(name, preset, **overrides)
    return entry.cls(params, n, Ts, **context)
