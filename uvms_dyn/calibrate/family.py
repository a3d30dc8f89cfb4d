"""The model family: a point of the unit cube → the plant, sensor, Ts and reading of one run.

A calibration searches, in unit coordinates, one block per controlled joint (its fitted
actuator parameters) and one shared block (the sensor and, when the departure is on, the
scales of the adaptation gains); the reading's discrete options (Ts and the law's
documented options) are chosen apart. :class:`Setting` is a point in physical values,
:class:`Family` maps between the two and turns a setting into a
:class:`~uvms_dyn.calibrate.evaluation.Candidate` run of any scenario and controller.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from uvms_control import preset_params

from uvms_dyn import assets
from uvms_dyn.calibrate.config import SCALED_GAINS, CalibrationConfig, Parameter, plant_step
from uvms_dyn.calibrate.evaluation import Candidate, JointValues
from uvms_dyn.errors import CalibrationError
from uvms_dyn.experiment.scenario import load_scenario

SHARED = "shared"
"""The name of the shared block."""


@dataclass(frozen=True)
class Setting:
    """One point of the family in physical values.

    Attributes:
        joints: Per controlled joint, fitted parameter → value (an actuator field, or a
            per-joint scenario key's parameter such as the joint's rate noise).
        shared: Shared parameter name → value (the sensor).
        scales: Departure scale name → factor on the printed gain (empty: the literal gains).
        reading: Reading option → choice (``control_period`` [s] and the law's options).
    """

    joints: Mapping[str, Mapping[str, float]]
    shared: Mapping[str, float]
    scales: Mapping[str, float] = field(default_factory=dict)
    reading: Mapping[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-ready data (loads back with :meth:`from_dict`)."""
        return {
            "joints": {j: dict(v) for j, v in self.joints.items()},
            "shared": dict(self.shared),
            "scales": dict(self.scales),
            "reading": dict(self.reading),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Setting:
        """The setting of :meth:`as_dict`'s data."""
        return cls(
            {j: dict(v) for j, v in data["joints"].items()},
            dict(data["shared"]),
            dict(data.get("scales", {})),
            dict(data.get("reading", {})),
        )


class Family:
    """The family of a calibration file, on its fitted scenario's controlled joints.

    Args:
        config: The calibration file.
        departure: Whether the departure scales are fitted (else the literal gains).
        urdf: The URDF the plant copies (default: the file's ``arm``). Its overlay applies
            as with ``uvms run --arm`` (:func:`uvms_dyn.assets.arm_overrides`); the fitted
            sensor and T_s override it.
        vehicle: The vehicle file the arm rides in every run (``--vehicle``), or None.

    Raises:
        CalibrationError: per-joint bounds whose count is not the controlled joints'.
    """

    def __init__(
        self,
        config: CalibrationConfig,
        departure: bool,
        urdf: Path | None = None,
        vehicle: Path | None = None,
    ):
        self.config = config
        self.departure = departure
        self.urdf = Path(urdf) if urdf is not None else assets.arm_path(config.arm)
        self.base = (*assets.arm_overrides(self.urdf), *assets.vehicle_overrides(vehicle))
        scenario = load_scenario(config.scenario, list(self.base))
        self.joints = tuple(scenario.arm.controlled)
        self.kinds: dict[str, str] = {config.scenario: scenario.kind}
        for parameter in config.joint_parameters:
            if len(parameter.low) not in (1, len(self.joints)):
                raise CalibrationError(
                    f"{config.path}: joint_parameters.{parameter.name}.bounds: "
                    f"{len(parameter.low)} pairs for the {len(self.joints)} controlled joints "
                    f"{list(self.joints)}"
                )
        self.shared_parameters: tuple[Parameter, ...] = config.shared_parameters + (
            config.departure if departure else ()
        )

    @property
    def blocks(self) -> dict[str, int]:
        """Block name → dimension: one per controlled joint, then ``shared`` (if any)."""
        sizes = {joint: len(self.config.joint_parameters) for joint in self.joints}
        if self.shared_parameters:
            sizes[SHARED] = len(self.shared_parameters)
        return sizes

    def setting(self, units: Mapping[str, Sequence[float]], reading: Mapping[str, Any]) -> Setting:
        """The setting at unit coordinates ``units`` (block → vector) with a reading."""
        joints = {
            joint: {
                p.name: p.value(units[joint][k], index)
                for k, p in enumerate(self.config.joint_parameters)
            }
            for index, joint in enumerate(self.joints)
        }
        shared_units = units.get(SHARED, ())
        values = {
            p.name: p.value(u) for p, u in zip(self.shared_parameters, shared_units, strict=True)
        }
        shared = {p.name: values[p.name] for p in self.config.shared_parameters}
        scales = {p.name: values[p.name] for p in self.config.departure if self.departure}
        return Setting(joints, shared, scales, dict(reading))

    def units(self, setting: Setting) -> dict[str, np.ndarray]:
        """The unit coordinates of a setting, block → vector (the inverse of :meth:`setting`)."""
        out = {
            joint: np.array(
                [p.unit(setting.joints[joint][p.name], i) for p in self.config.joint_parameters]
            )
            for i, joint in enumerate(self.joints)
        }
        if self.shared_parameters:
            values = {**setting.shared, **setting.scales}
            out[SHARED] = np.array([p.unit(values[p.name]) for p in self.shared_parameters])
        return out

    def start_units(
        self, drawn: Mapping[str, np.ndarray], start: Mapping[str, Sequence[float]]
    ) -> dict[str, np.ndarray]:
        """``drawn`` unit coordinates with the physical ``start`` values put in where given."""
        out = {name: np.array(vector, dtype=float) for name, vector in drawn.items()}
        for k, p in enumerate(self.config.joint_parameters):
            if p.name in start:
                for i, joint in enumerate(self.joints):
                    value = start[p.name][i % len(start[p.name])]
                    out[joint][k] = p.unit(value, i)
        for k, p in enumerate(self.shared_parameters):
            if p.name in start:
                out[SHARED][k] = p.unit(start[p.name][0])
        return out

    def candidate(
        self,
        setting: Setting,
        scenario: str | None = None,
        controller: str | None = None,
        extra: Sequence[str] = (),
    ) -> Candidate:
        """The run of ``controller`` (default: the fitted one) on ``scenario`` at a setting.

        Args:
            setting: The plant, sensor, scales and reading.
            scenario: A shipped scenario name or file (default: the fitted scenario).
            controller: The controller, run with the file's preset and the setting's reading.
            extra: More ``key=value`` scenario overrides, applied last.
        """
        controller = controller or self.config.controller
        scenario = scenario or self.config.scenario
        if scenario not in self.kinds:
            self.kinds[scenario] = load_scenario(scenario, list(self.base)).kind
        return Candidate(
            scenario=scenario,
            overrides=(
                *self.base,
                f"controllers.names={json.dumps([controller])}",
                *scenario_overrides(setting, self.config, self.kinds[scenario], self.joints),
                *(
                    f"controllers.options.{controller}.{key}={json.dumps(value)}"
                    for key, value in controller_overrides(setting, controller, self.config).items()
                ),
                *extra,
            ),
            controller=controller,
            preset=self.config.preset,
            actuators=actuator_values(setting, self.config, self.joints),
        )


def actuator_values(
    setting: Setting, config: CalibrationConfig, joints: Sequence[str]
) -> JointValues:
    """Per joint in ``joints`` order, the fixed and fitted actuator fields.

    The per-joint scenario keys (a joint's rate noise, its step smoothing) are not among them.
    """
    keyed = {p.name for p in config.joint_parameters if p.key}
    return tuple(
        (joint, tuple(sorted(
            {**config.fixed, **{k: v for k, v in setting.joints[joint].items() if k not in keyed}}
            .items()
        )))
        for joint in joints
    )  # fmt: skip


def scenario_overrides(
    setting: Setting, config: CalibrationConfig, kind: str, joints: Sequence[str]
) -> list[str]:
    """The sensor, Ts and step smoothing of a setting as overrides (``key=value``).

    A per-joint key's value is the list over the controlled joints.

    Args:
        setting: The setting.
        config: Its calibration file.
        kind: The scenario's kind: a ``reference.*`` key is set on ``step`` scenarios only.
        joints: The controlled joints, in the scenario's order (a per-joint key's list).
    """
    keys = {p.name: p.key for p in config.shared_parameters}
    out = [
        f"{keys[name]}={json.dumps(value)}"
        for name, value in setting.shared.items()
        if kind == "step" or not keys[name].startswith("reference.")
    ]
    out += [
        f"{p.key}={json.dumps([setting.joints[joint][p.name] for joint in joints])}"
        for p in config.joint_parameters
        if p.key and (kind == "step" or not p.key.startswith("reference."))
    ]
    period = setting.reading.get("control_period")
    if period is not None:
        out += [
            f"simulation.plant_step={json.dumps(plant_step(float(period)))}",
            f"simulation.control_period={json.dumps(float(period))}",
        ]
    return out


def controller_overrides(
    setting: Setting, controller: str, config: CalibrationConfig
) -> dict[str, Any]:
    """The parameters of ``controller`` that differ from its literal preset under a setting.

    The reading's options that the controller has, and the printed adaptation gains times
    the setting's departure scales (a gain the controller lacks is left out).
    """
    params = preset_params(controller, config.preset)
    names = params.names()
    out: dict[str, Any] = {
        key: value
        for key, value in setting.reading.items()
        if key != "control_period" and key in names
    }
    for scale, value in setting.scales.items():
        gain = SCALED_GAINS[scale]
        if gain in names:
            printed = getattr(params, gain)
            out[gain] = (
                [float(v) * value for v in printed]
                if isinstance(printed, tuple)
                else float(printed) * value
            )
    return out
