"""``[vehicle]`` and ``[thruster]``: the vehicle of ``base.vehicle`` changed from its file.

As ``[hydro]`` changes the arm's links, these change the loaded vehicle: ``[vehicle]`` its
rigid body (a factor on the mass and inertia, the CG moved) and its hydrodynamics (factors on
the added mass and the damping, the CB moved); ``[thruster]`` every thruster's limits, dead
band and model parameters, and ``[thruster.<name>]`` one thruster's, which win there. Absent
keys keep the file's values (a factor of 1). The changes apply when the plant is built
(:func:`uvms_dyn.experiment.build.build_plant`: the rigid body through
:func:`uvms_dyn.plant.system.replace_vehicle`, the rest as the plant's data), so that a
campaign's nominal scenario, the one without its draws, is the file's vehicle: the model the
DP knows (:func:`uvms_dyn.experiment.dp_loop.dp_loop`).

Every key needs a vehicle (``base.vehicle``). With ``base.kind = "fixed"`` they are accepted
and not used (the vehicle is recorded, not simulated), so that one campaign can draw them for
a fixed and a floating variant of the same sample.

Frames and units: the body frame FLU of :mod:`uvms_dyn.plant.vehicle`; SI.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvms_dyn.errors import InputError
from uvms_dyn.experiment.schema import (
    Context,
    Section,
    custom,
    keys,
    optional_number,
    optional_numbers,
)
from uvms_dyn.experiment.sections import per_name, set_values, write_per_name
from uvms_dyn.experiment.tomlio import Table
from uvms_dyn.plant.vehicle import Vehicle, override_thruster, override_vehicle

VEHICLE_FACTORS = (
    "mass_scale", "added_mass_scale", "damping_linear_scale", "damping_quadratic_scale"
)  # fmt: skip
"""The keys of ``[vehicle]`` that are factors (absent: 1); the others are points."""


def _needs_vehicle(table: Table, context: Context, changes: Mapping[str, Any]) -> None:
    """Refuse changes without a vehicle to change (the first key named)."""
    if changes and context["base"].model is None:
        name, value = next(iter(changes.items()))
        shown = value.tolist() if isinstance(value, np.ndarray) else value
        raise table.error(
            table.key(name), shown, "changes the vehicle, but the scenario has none (base.vehicle)"
        )


@dataclass(frozen=True, eq=False, kw_only=True)
class VehicleSection(Section):
    """``[vehicle]``: the vehicle's rigid body and hydrodynamics changed from its file.

    Attributes:
        mass_scale: Factor s > 0 on the rigid mass and the inertia about the CG (the same
            shape and CG, s times as dense; the volume kept), or None (1).
        added_mass_scale: Factor >= 0 on the added mass M_A, or None (1).
        damping_linear_scale: Factor >= 0 on the linear damping D_l, or None (1).
        damping_quadratic_scale: Factor >= 0 on the quadratic damping D_q, or None (1).
        center_of_gravity: The CG moved to this point, body frame [m], shape (3,), the mass
            and the inertia about the CG kept; or None (the file's).
        center_of_buoyancy: The CB, body frame [m], shape (3,), or None (the file's).
    """

    mass_scale: float | None = optional_number(
        doc="factor on the rigid mass and the inertia about the CG (the volume kept); "
        "absent: 1", minimum=0.0,
    )  # fmt: skip
    added_mass_scale: float | None = optional_number(
        doc="factor on the added mass M_A; absent: 1", minimum=0.0, strict=False
    )
    damping_linear_scale: float | None = optional_number(
        doc="factor on the linear damping D_l; absent: 1", minimum=0.0, strict=False
    )
    damping_quadratic_scale: float | None = optional_number(
        doc="factor on the quadratic damping D_q; absent: 1", minimum=0.0, strict=False
    )
    center_of_gravity: np.ndarray | None = optional_numbers(
        doc="the CG moved here (body frame), the mass and inertia about it kept; absent: the "
        "file's", unit="m", size=3,
    )  # fmt: skip
    center_of_buoyancy: np.ndarray | None = optional_numbers(
        doc="the CB (body frame); absent: the file's", unit="m", size=3
    )

    def changes(self) -> dict[str, Any]:
        """Every key set: name → value (a float, or an array of shape (3,))."""
        return {
            name: getattr(self, name)
            for name, _ in keys(type(self))
            if getattr(self, name) is not None
        }

    def applied(self, vehicle: Vehicle) -> Vehicle:
        """``vehicle`` with these changes (itself when none is set).

        Raises:
            InputError: a change the vehicle refuses (:func:`~uvms_dyn.plant.vehicle.
                override_vehicle`).
        """
        changes = self.changes()
        return override_vehicle(vehicle, changes) if changes else vehicle

    def value(self, vehicle: Vehicle, name: str) -> float | list[float]:
        """The resolved value of key ``name``: set here, else 1 (a factor) or the file's point."""
        given = getattr(self, name)
        if given is not None:
            return given.tolist() if isinstance(given, np.ndarray) else float(given)
        if name in VEHICLE_FACTORS:
            return 1.0
        return [float(x) for x in getattr(vehicle, name)]

    def check(self, table: Table, context: Context) -> None:
        """A vehicle to change, and changes it accepts."""
        changes = self.changes()
        _needs_vehicle(table, context, changes)
        if changes:
            try:
                self.applied(context["base"].model)
            except InputError as exc:
                name = next(iter(changes))
                raise table.error(table.key(name), changes[name], str(exc)) from None


@dataclass(frozen=True, eq=False, kw_only=True)
class OneThrusterSection(Section):
    """``[thruster.<name>]``: one thruster's parameters, each absent for the file's.

    ``[thruster]`` itself holds the same keys for every thruster; a thruster's own table
    wins. Units as :class:`~uvms_dyn.plant.vehicle.Thruster`.
    """

    f_min: float | None = optional_number(doc="most negative (reverse) thrust, <= 0", unit="N")
    f_max: float | None = optional_number(
        doc="largest forward thrust, >= 0 and > f_min", unit="N", minimum=0.0, strict=False
    )
    deadband: float | None = optional_number(
        doc="commands below this give no thrust", unit="N", minimum=0.0, strict=False
    )
    time_constant: float | None = optional_number(
        doc="first_order: the lag of the thrust", unit="s", minimum=0.0
    )
    alpha: float | None = optional_number(
        doc="yoerger: the propeller's quadratic drag", unit="1/rad", minimum=0.0
    )
    beta: float | None = optional_number(
        doc="yoerger: the torque gain", unit="rad/(s^2 N m)", minimum=0.0
    )
    thrust_coefficient: float | None = optional_number(
        doc="yoerger: C_t, thrust per Omega|Omega|", unit="N s^2/rad^2", minimum=0.0
    )


def _thruster_names(context: Context) -> tuple[str, ...]:
    vehicle = context["base"].model
    return () if vehicle is None else tuple(t.name for t in vehicle.thrusters)


@dataclass(frozen=True, eq=False, kw_only=True)
class ThrusterSection(OneThrusterSection):
    """``[thruster]``: parameters for every thruster of the vehicle, and tables per thruster.

    Attributes:
        thrusters: Thruster name → its own parameters (``[thruster.<name>]``), which win
            over the ones of every thruster; only the thrusters that have a table.

    The parameters of :class:`OneThrusterSection` here set every thruster.
    """

    thrusters: Mapping[str, OneThrusterSection] = custom(
        per_name(OneThrusterSection, _thruster_names), write_per_name, inline=True,
        doc="[thruster.<name>]: the keys above for one thruster; win over the ones of every "
        "thruster",
    )  # fmt: skip

    def overrides_for(self, name: str) -> dict[str, float]:
        """Parameter → value of thruster ``name``: its own table over every thruster's."""
        own = self.thrusters.get(name)
        return {**set_values(self), **(set_values(own) if own is not None else {})}

    def applied(self, vehicle: Vehicle) -> Vehicle:
        """``vehicle`` with its thrusters changed (itself when nothing is set).

        Raises:
            InputError: a change a thruster refuses (:func:`~uvms_dyn.plant.vehicle.
                override_thruster`).
        """
        changes = {t.name: self.overrides_for(t.name) for t in vehicle.thrusters}
        if not any(changes.values()):
            return vehicle
        thrusters = tuple(override_thruster(t, changes[t.name]) for t in vehicle.thrusters)
        return dataclasses.replace(vehicle, thrusters=thrusters)

    def value(self, vehicle: Vehicle, name: str, param: str) -> float:
        """The parameter ``param`` of thruster ``name``: set here, else the file's."""
        declared = next(t for t in vehicle.thrusters if t.name == name)
        return float(self.overrides_for(name).get(param, getattr(declared, param)))

    def check(self, table: Table, context: Context) -> None:
        """A vehicle to change; every thruster's resolved parameters valid (f_min < f_max too)."""
        every = set_values(self)
        _needs_vehicle(table, context, every)
        vehicle = context["base"].model
        for thruster in () if vehicle is None else vehicle.thrusters:
            changes = self.overrides_for(thruster.name)
            own = self.thrusters.get(thruster.name)

            def key(param: str, name: str = thruster.name, own: Any = own) -> str:
                mine = own is not None and getattr(own, param) is not None
                return table.key(f"{name}.{param}" if mine else param)

            try:
                override_thruster(thruster, changes)
            except InputError as exc:
                named = [name for name in changes if f"{name}=" in str(exc)] or list(changes)
                raise table.error(key(named[0]), changes[named[0]], str(exc)) from None
