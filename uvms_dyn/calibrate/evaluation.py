"""One calibration run as an evaluation of the campaign engine: simulate, flatten the metrics.

A :class:`Candidate` is a scenario with ``key=value`` overrides (the arm, the sensor, Ts, the
controller's reading) plus per-joint actuator values, which the scenario's ``[actuator]``
table cannot hold (it sets one value for every joint); :func:`evaluate` builds the
scenario's plant, replaces those joints' actuator parameters, runs the controller and
returns the row ``status``, ``message`` and every per-joint paper metric as
``<metric>_<joint>`` (:func:`uvms_dyn.campaign.evaluation.metric_columns`). A diverged run is
a ``diverged`` row without metrics; a candidate the scenario, plant or controller rejects is
``failed`` at once. The key of a candidate is the SHA-256 of its content, every file in it
named by its own content (:func:`~uvms_dyn.experiment.overrides.portable_override`), so an
evaluation that is stored is never run again, from this checkout or another (the resumable
store of the campaign engine).
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, dataclass
from typing import Any

from uvms_dyn.campaign.engine import Evaluation
from uvms_dyn.campaign.evaluation import metric_columns
from uvms_dyn.errors import SimulationDiverged, SimulationInterrupted, UvmsError
from uvms_dyn.experiment.build import build_plant
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.overrides import portable_override, portable_value
from uvms_dyn.experiment.scenario import Scenario, load_scenario
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank

JointValues = tuple[tuple[str, tuple[tuple[str, float], ...]], ...]
"""Per joint name, (actuator field, value) pairs."""


@dataclass(frozen=True)
class Candidate:
    """One closed-loop run of a calibration, as plain picklable data.

    Attributes:
        scenario: A shipped scenario name or an absolute scenario file path.
        overrides: ``key=value`` scenario overrides, applied in order.
        controller: Controller registry name.
        preset: Its preset (the scenario's parameter overrides apply on top).
        actuators: Actuator parameters per joint (joint name, ((field, value), ...)),
            replacing the URDF's and the scenario's for those joints.
    """

    scenario: str
    overrides: tuple[str, ...]
    controller: str
    preset: str
    actuators: JointValues = ()

    def key(self) -> str:
        """The content key: ``run-`` and the SHA-256 of the candidate's JSON (24 hex digits).

        A scenario file and a file an override names by absolute path (the arm's URDF, a
        vehicle) enter by their content: the key holds no path.
        """
        content = asdict(self) | {
            "scenario": portable_value(self.scenario),
            "overrides": [portable_override(text) for text in self.overrides],
        }
        text = json.dumps(content, sort_keys=True)
        return "run-" + hashlib.sha256(text.encode("utf-8")).hexdigest()[:24]


def candidate_plant(scenario: Scenario, actuators: JointValues) -> ActuatedPlant:
    """The scenario's plant with the candidate's actuator values on its joints.

    Raises:
        ScenarioError: the scenario's actuator or current values are rejected.
        InputError: an unknown joint or actuator field, or a value the actuator rejects.
    """
    plant = build_plant(scenario)
    arm = scenario.arm.model
    overrides = scenario.actuator.joint_overrides(arm.joint_names)
    for joint, values in actuators:
        overrides.setdefault(joint, {}).update(dict(values))
    bank = ActuatorBank(arm, scenario.simulation.plant_step, scenario.actuator.model, overrides)
    return ActuatedPlant(plant.plant, bank)


def evaluate(candidate: Candidate) -> Evaluation:
    """Simulate one candidate and return its row (no artifact).

    The row's ``cpu_time_s`` is the worker's processor time for the run [s]: on a machine
    shared with other work it measures the cost that the wall time (``wall_time_s``,
    added by the engine) inflates.

    Raises:
        SimulationInterrupted: the run was interrupted (the engine cancels or retries it).
    """
    began = time.process_time()
    try:
        scenario = load_scenario(candidate.scenario, candidate.overrides)
        plant = candidate_plant(scenario, candidate.actuators)
        record = simulate(
            scenario, candidate.controller, preset=candidate.preset, plant=plant, progress=False
        )
    except SimulationInterrupted:
        raise
    except SimulationDiverged as exc:
        row: dict[str, Any] = {"status": "diverged", "message": str(exc)}
    except UvmsError as exc:
        row = {"status": "failed", "message": f"{type(exc).__name__}: {exc}"}
    else:
        row = {"status": "ok", "message": "", **metric_columns(record.metrics)}
    return Evaluation({**row, "cpu_time_s": time.process_time() - began})
