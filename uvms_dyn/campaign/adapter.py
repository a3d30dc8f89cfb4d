"""The campaign's one door to the experiment wing: scenarios with overrides, and one simulation.

Everything a campaign asks of a scenario goes through here, in the words of the
``--set`` overrides that ``uvms run`` accepts: a drawn plant is the scenario with
``key=value`` overrides, a sweep point is more overrides, a sample's disturbance and
noise seed is ``simulation.seed``. A campaign's duration is applied after loading, as
``uvms run --duration`` does (the metric windows are clipped to it).

The oracle ``computed_torque`` is handed a model of the plant. A campaign hands it the
*nominal* model by default (the scenario without the drawn perturbations):
:func:`simulate_run` hands the loop the drawn plant and the oracle the nominal plant
(``simulate(..., oracle_plant=...)``).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uvms_control import registered

from uvms_dyn.experiment.build import build_plant
from uvms_dyn.experiment.controller_spec import resolve_controller
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.record import RunRecord, write_run
from uvms_dyn.experiment.scenario import Scenario, load_scenario, resolve_path, with_duration

ACTUATOR_KEYS = ("dead_time", "spool_time_constant", "deadband", "voltage_max")
"""The ``[actuator]`` keys of a scenario: one value for every joint (the URDF's when absent)."""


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


def nominal_value(scenario: Scenario, key: str) -> Any:
    """The value a dotted scenario key has in ``scenario`` (a number or list), else None.

    An ``actuator.<param>`` key the scenario does not set has the URDF's value, the
    same for every joint; when the joints differ there is no single nominal value.
    """
    node: Any = scenario.to_mapping()
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            node = None
            break
        node = node[part]
    if node is not None:
        return node
    table, _, param = key.partition(".")
    if table == "actuator" and param in ACTUATOR_KEYS:
        values = {float(getattr(joint.actuator, param)) for joint in scenario.arm.model.joints}
        return values.pop() if len(values) == 1 else None
    return None


def names_every_joint(key: str) -> bool:
    """Whether a key sets one value shared by every joint (today's ``actuator.<param>`` keys)."""
    table, _, param = key.partition(".")
    return table == "actuator" and param in ACTUATOR_KEYS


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
    wants_model = "model" in entry.context_arguments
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
