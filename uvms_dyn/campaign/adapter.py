"""The campaign's one door to the experiment wing: scenarios with overrides, and one simulation.

Everything a campaign asks of a scenario goes through here, in the words of the
``--set`` overrides that ``uvms run`` accepts: a drawn plant is the scenario with
``key=value`` overrides, a sweep point is more overrides, a sample's disturbance and
noise seed is ``simulation.seed``. A campaign's duration is applied after loading, as
``uvms run --duration`` does (the metric windows are clipped to it).

A key that sets one value for every joint (``actuator.<param>``), every hydrodynamic link
(``hydro.<param>``) or every thruster of the vehicle (``thruster.<param>``) stands for its
per-joint (per-link, per-thruster) keys (:func:`targets`), so that a campaign can draw each
one's value apart.

The oracle ``computed_torque`` is handed a model of the plant, and so is the DP of a vehicle
in ``dp`` (its restoring rows, arm-reaction feedforward and allocation). A campaign hands
both the *nominal* model by default (the scenario without the drawn perturbations):
:func:`simulate_run` hands the loop the drawn plant and them the nominal plant
(``simulate(..., oracle_plant=...)``).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uvms_control import make_vehicle_controller, registered

from uvms_dyn.experiment.build import build_plant
from uvms_dyn.experiment.controller_spec import resolve_controller
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.record import RunRecord, write_run
from uvms_dyn.experiment.scenario import Scenario, load_scenario, resolve_path, with_duration
from uvms_dyn.experiment.schema import keys
from uvms_dyn.experiment.sections import JointActuatorSection, LinkHydroSection
from uvms_dyn.experiment.vehicle_section import OneThrusterSection, VehicleSection

ACTUATOR_KEYS = tuple(name for name, _ in keys(JointActuatorSection))
"""The actuator parameters of a scenario: ``actuator.<param>`` for every joint (the URDF's when
absent), ``actuator.<joint>.<param>`` for one."""
HYDRO_KEYS = tuple(name for name, _ in keys(LinkHydroSection))
"""The hydrodynamic coefficients of a scenario: ``hydro.<param>`` for every link,
``hydro.<link>.<param>`` for one."""
VEHICLE_KEYS = tuple(name for name, _ in keys(VehicleSection))
"""The changes of the vehicle: ``vehicle.<param>`` (factors, and the CG and CB as 3 numbers)."""
THRUSTER_KEYS = tuple(name for name, _ in keys(OneThrusterSection))
"""The thruster parameters: ``thruster.<param>`` for every thruster, ``thruster.<name>.<param>``
for one."""


@dataclass(frozen=True)
class RunRequest:
    """One closed-loop run of a campaign, as plain picklable data.

    Attributes:
        scenario: A shipped scenario name or an absolute scenario file path.
        overrides: ``key=value`` scenario overrides (arm, controllers, sweep point,
            drawn parameters, seed), applied in order.
        duration: Simulated time [s] replacing the scenario's, or None.
        controller: Controller: a registry name or a user's ``package.module:NAME``.
        preset: Controller preset, or None for the scenario's (else the default).
        oracle_overrides: Overrides of the scenario whose plant is handed to a
            model-based controller as its model (the nominal plant), or None to hand
            it the plant of the run itself.
    """

    scenario: str
    overrides: tuple[str, ...]
    duration: float | None
    controller: str
    preset: str | None = None
    oracle_overrides: tuple[str, ...] | None = None


def scenario_reference(text: str, base: Path) -> str:
    """How workers find a scenario: an absolute file path, or a shipped scenario's name.

    Args:
        text: As written in a campaign file: a path (relative to ``base``) or a shipped name.
        base: The campaign file's folder.

    Raises:
        ScenarioError: neither a file nor a shipped scenario.
    """
    candidate = Path(text)
    if not candidate.is_absolute():
        candidate = base / candidate
    if candidate.is_file():
        return str(candidate.resolve())
    resolve_path(text)
    return text


def load(scenario: str, overrides: Sequence[str] = (), duration: float | None = None) -> Scenario:
    """The validated scenario with ``overrides`` applied and, if given, another duration [s].

    Raises:
        ScenarioError: the file, an override or the resulting scenario is invalid.
    """
    loaded = load_scenario(scenario, overrides)
    return loaded if duration is None else with_duration(loaded, duration)


def check(scenario: str, overrides: Sequence[str] = (), duration: float | None = None) -> Scenario:
    """:func:`load`, and build the scenario's plant (which checks the actuator and current).

    Raises:
        ScenarioError: as :func:`load`, or the plant rejects the actuator or current values.
    """
    loaded = load(scenario, overrides, duration)
    build_plant(loaded)
    return loaded


def digest(scenario: Scenario) -> str:
    """SHA-256 of the scenario file and its arm's URDF: what a campaign's results depend on."""
    content = hashlib.sha256()
    for path in (scenario.path, scenario.arm.urdf):
        content.update(Path(path).read_bytes() if path is not None else b"")
    return content.hexdigest()


def targets(scenario: Scenario, key: str) -> tuple[str, ...] | None:
    """The per-name keys that a key for every joint, link or thruster stands for, else None.

    ``actuator.<param>`` stands for ``actuator.<joint>.<param>`` of every joint of the arm,
    ``hydro.<param>`` for ``hydro.<link>.<param>`` of every hydrodynamic link,
    ``thruster.<param>`` for ``thruster.<name>.<param>`` of every thruster of the vehicle
    (None without a vehicle).
    """
    table, _, param = key.partition(".")
    arm = scenario.arm.model
    if table == "actuator" and param in ACTUATOR_KEYS:
        return tuple(f"actuator.{joint}.{param}" for joint in arm.joint_names)
    if table == "hydro" and param in HYDRO_KEYS:
        return tuple(f"hydro.{link.link}.{param}" for link in arm.links)
    vehicle = scenario.base.model
    if table == "thruster" and param in THRUSTER_KEYS and vehicle is not None:
        return tuple(f"thruster.{thruster.name}.{param}" for thruster in vehicle.thrusters)
    return None


def nominal_value(scenario: Scenario, key: str) -> Any:
    """The value a dotted scenario key has in ``scenario`` (a number or list), else None.

    A per-joint actuator, per-link hydrodynamic or per-thruster key has its resolved value:
    the joint's (link's, thruster's) own, else the one for every joint (link, thruster), else
    the file's (an added-mass scale of 1). A key for every joint, link or thruster has the list
    of its :func:`targets`' values. A ``vehicle.*`` key has its resolved value (a factor of 1,
    the file's CG or CB). A ``base.dp.*`` parameter of the vehicle controller has the value its
    preset and overrides give (``base.dp.period``: the resolved DP period).
    """
    per_name = targets(scenario, key)
    if per_name is not None:
        return [nominal_value(scenario, target) for target in per_name]
    parts = key.split(".")
    arm = scenario.arm.model
    vehicle = scenario.base.model
    if len(parts) == 3 and parts[0] == "actuator" and parts[2] in ACTUATOR_KEYS:
        if parts[1] in arm.joint_names:
            return scenario.actuator.value(arm, parts[1], parts[2])
    if len(parts) == 3 and parts[0] == "hydro" and parts[2] in HYDRO_KEYS:
        if parts[1] in {link.link for link in arm.links}:
            return scenario.hydro.value(arm, parts[1], parts[2])
    if vehicle is not None and len(parts) == 2 and parts[0] == "vehicle":
        return scenario.vehicle.value(vehicle, parts[1]) if parts[1] in VEHICLE_KEYS else None
    if vehicle is not None and len(parts) == 3 and parts[0] == "thruster":
        if parts[2] in THRUSTER_KEYS and parts[1] in {t.name for t in vehicle.thrusters}:
            return scenario.thruster.value(vehicle, parts[1], parts[2])
    if len(parts) == 3 and parts[:2] == ["base", "dp"]:
        return _dp_value(scenario, parts[2])
    node: Any = scenario.to_mapping()
    for part in parts:
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _dp_value(scenario: Scenario, name: str) -> Any:
    """The resolved value of ``base.dp.<name>``: a key of the section, or a law parameter."""
    dp = scenario.base.dp
    if name == "period":
        return dp.resolved_period(scenario.simulation.control_period)
    written = dp.to_table()
    if name in written:
        return written[name]
    controller = make_vehicle_controller(dp.controller, 1.0, dp.preset, **dp.params)
    if name not in controller.params.names():
        return None
    value = getattr(controller.params, name)
    return list(value) if isinstance(value, tuple) else value


def override(key: str, value: Any) -> str:
    """The ``key=value`` override text of a number, bool, string or (nested) list."""
    return f"{key}={json.dumps(value)}"


def simulate_run(request: RunRequest) -> RunRecord:
    """Run one controller on the requested scenario, without a progress line.

    Raises:
        SimulationDiverged: the run diverged (``.record`` holds the partial run).
        SimulationInterrupted: Ctrl-C.
        ScenarioError: an override or the drawn scenario is invalid.
        ControllerError: unknown controller, preset or parameter.
    """
    scenario = load(request.scenario, request.overrides, request.duration)
    entry = registered(resolve_controller(request.controller).registry_name)
    wants_model = "model" in entry.context_arguments or scenario.base.holding
    oracle_plant = None
    if wants_model and request.oracle_overrides is not None:
        nominal = load(request.scenario, request.oracle_overrides, request.duration)
        oracle_plant = build_plant(nominal)
    return simulate(
        scenario, request.controller, preset=request.preset, progress=False,
        oracle_plant=oracle_plant,
    )  # fmt: skip


def write_record(record: RunRecord, directory: Path) -> None:
    """Write a run record as a run directory (replacing an earlier one of the same task)."""
    write_run(record, directory, force=True)
