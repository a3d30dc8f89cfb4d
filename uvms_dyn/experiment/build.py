"""Building a run from a scenario: its plant, and a controller wired to it.

:func:`build_plant` assembles the arm with the scenario's hydrodynamic coefficients and
payload, on the vehicle changed by ``[vehicle]`` and ``[thruster]``, the water with its current
and the actuators with the scenario's overrides;
:func:`make_controller_for` builds a controller, named as users write it (``NAME[@PRESET]``
or ``package.module:NAME[@PRESET]``, :mod:`uvms_dyn.experiment.controller_spec`), with the
scenario's preset and parameters, and hands the context arguments a controller asks for
(the oracle's model, the actuator gains λ and valve deadbands U₀ of the controlled joints).
:func:`preset_name` names the preset a controller's parameters equal, for the run's
provenance.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from uvms_control import make_controller, registered

from uvms_dyn.errors import ControllerError, InputError, ScenarioError
from uvms_dyn.experiment.controller_spec import resolve_controller
from uvms_dyn.experiment.oracle import PaperUnitsPlant
from uvms_dyn.experiment.scenario import Scenario
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.system import replace_vehicle
from uvms_dyn.plant.thrusters import ThrusterBank


def build_plant(scenario: Scenario) -> ActuatedPlant:
    """The scenario's plant: arm (hydrodynamic coefficients, payload), water, current, actuators.

    On a floating base the arm is the one mounted on the vehicle (``scenario.system``), the
    vehicle changed by ``[vehicle]`` and ``[thruster]`` (``scenario.plant_vehicle``, its rigid
    body put into the model by :func:`~uvms_dyn.plant.system.replace_vehicle`), with the
    vehicle's thrusters at work when it holds station (``[base] kind = "dp"``).

    Raises:
        ScenarioError: the actuator, hydrodynamic, payload, vehicle or current parameters are
            rejected by the plant.
    """
    arm = scenario.system
    water = scenario.water
    try:
        if scenario.base.floating:
            arm = replace_vehicle(arm, scenario.plant_vehicle)  # type: ignore[arg-type]
        current = water.current.build()
        fluid = arm.water.replace(density=water.density, gravity=water.gravity, current=current)
        overrides = scenario.actuator.joint_overrides(arm.joint_names)
        bank = ActuatorBank(
            arm, scenario.simulation.plant_step, scenario.actuator.model, overrides
        )
        plant = Plant(arm, fluid, scenario.hydro.applied(arm), scenario.payload.build())
        thrusters = ThrusterBank(arm.vehicle.thrusters) if scenario.base.holding else None
        return ActuatedPlant(plant, bank, thrusters)
    except InputError as exc:
        raise ScenarioError(f"{scenario.path}: {exc}") from None


def make_controller_for(
    scenario: Scenario, name: str, plant: ActuatedPlant, preset: str | None = None
) -> Any:
    """Build controller ``name`` with the scenario's preset and parameters.

    ``computed_torque`` is handed :class:`~uvms_dyn.experiment.oracle.PaperUnitsPlant`, the
    actuator gains λ and the valve deadbands U₀ of the controlled joints.

    Args:
        scenario: The scenario.
        name: Controller: ``NAME``, ``NAME@PRESET``, ``package.module:NAME[@PRESET]``.
        plant: The scenario's plant.
        preset: Overrides the scenario's preset for this controller (a ``@PRESET`` in
            ``name`` overrides both).

    Raises:
        ControllerError: unknown controller, module, preset or parameter.
    """
    spec = resolve_controller(name)
    entry = registered(spec.registry_name)
    choice = scenario.controllers.choice(entry.name)
    if spec.preset is not None:
        preset = spec.preset
    if entry.context_arguments and not entry.cls.__module__.startswith("uvms_control."):
        raise ControllerError(
            f"{entry.name}: asks for {list(entry.context_arguments)}; context arguments are "
            "for the built-in oracle only (a controller sees time, angles, rates, reference)"
        )
    context: dict[str, Any] = {}
    if "model" in entry.context_arguments:
        context["model"] = PaperUnitsPlant(plant, scenario)
    arm = scenario.arm.model
    columns = [arm.joint_index(joint) for joint in scenario.arm.controlled]
    if "actuator_gain" in entry.context_arguments:
        context["actuator_gain"] = plant.actuators.gains[columns]
    if "actuator_deadband" in entry.context_arguments:
        # The deadband acts only in the valve model.
        deadbands = [p.deadband if p.model == "valve" else 0.0 for p in plant.actuators.params]
        context["actuator_deadband"] = np.array(deadbands)[columns]
    return make_controller(
        entry.name,
        scenario.n,
        scenario.simulation.control_period,
        preset if preset is not None else choice.preset,
        **dict(choice.params),
        **context,
    )


def preset_name(controller: Any) -> str:
    """The controller's parameters as the name of the preset they equal, else ``"custom"``."""
    try:
        entry = registered(controller.name)
    except ControllerError:
        return "custom"
    for name, params in entry.presets.items():
        if params == controller.params:
            return name
    return "custom"
