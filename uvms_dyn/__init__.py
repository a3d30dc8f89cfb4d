"""uvms-dyn: a model-accurate dynamics testbed for a hydraulic underwater manipulator.

What a user builds with, in one namespace::

    from uvms_dyn import load_arm, Plant, Water, load_scenario, simulate, decompose

* the arm and its plant: :func:`load_arm`, :class:`ArmModel`, :class:`Plant` (forward and
  inverse dynamics, every term apart), :class:`ActuatedPlant` and :class:`ActuatorBank`
  (the hydraulic actuators), :class:`Water` and :func:`make_current` (the currents);
* a vehicle for the arm to ride (a floating base): :func:`load_vehicle` → a
  :class:`Vehicle`, :func:`mount_arm` (or ``load_arm(..., vehicle=...)``);
* an experiment: :func:`load_scenario`, :class:`Scenario`, :func:`simulate` → a
  :class:`RunRecord`, :func:`write_run` / :func:`load_run` (run directories);
* what a run shows: :func:`decompose` (the exact split of H of eq. 5) and :func:`analyse`
  (Ĥ and ρ̂ held against the true H);
* the errors (every one a :class:`UvmsError`) and the warning :class:`UvmsWarning`.

The names are imported on first use (module ``__getattr__``), so ``import uvms_dyn``
(and ``import uvms_control``, which needs only the errors) loads neither Pinocchio nor
the plant.
"""

from __future__ import annotations

import importlib
from typing import Any

from uvms_dyn import numba_cache
from uvms_dyn.errors import (
    CalibrationError,
    CampaignError,
    CampaignInterrupted,
    ControllerError,
    InputError,
    ModelError,
    OptionalDependencyError,
    RunRecordError,
    ScenarioError,
    SimulationDiverged,
    SimulationInterrupted,
    SimulationStopped,
    UvmsError,
    UvmsWarning,
    ViewerError,
)

numba_cache.use_project_cache()  # before any function of uvms_dyn or uvms_control compiles

#: Public name → module that defines it.
_LAZY = {
    "ArmModel": "uvms_dyn.plant.arm",
    "load_arm": "uvms_dyn.plant.urdf",
    "Plant": "uvms_dyn.plant.dynamics",
    "ActuatedPlant": "uvms_dyn.plant.actuated",
    "ActuatorBank": "uvms_dyn.plant.actuator",
    "Water": "uvms_dyn.plant.water",
    "make_current": "uvms_dyn.plant.water",
    "Vehicle": "uvms_dyn.plant.vehicle",
    "load_vehicle": "uvms_dyn.plant.vehicle_urdf",
    "mount_arm": "uvms_dyn.plant.system",
    "Scenario": "uvms_dyn.experiment.scenario",
    "load_scenario": "uvms_dyn.experiment.scenario",
    "simulate": "uvms_dyn.experiment.loop",
    "RunRecord": "uvms_dyn.experiment.record",
    "write_run": "uvms_dyn.experiment.record",
    "load_run": "uvms_dyn.experiment.record",
    "decompose": "uvms_dyn.analysis.uncertainty",
    "analyse": "uvms_dyn.analysis.bounds",
}

__all__ = [
    "ActuatedPlant",
    "ActuatorBank",
    "ArmModel",
    "CalibrationError",
    "CampaignError",
    "CampaignInterrupted",
    "ControllerError",
    "InputError",
    "ModelError",
    "OptionalDependencyError",
    "Plant",
    "RunRecord",
    "RunRecordError",
    "Scenario",
    "ScenarioError",
    "SimulationDiverged",
    "SimulationInterrupted",
    "SimulationStopped",
    "UvmsError",
    "UvmsWarning",
    "Vehicle",
    "ViewerError",
    "Water",
    "analyse",
    "decompose",
    "load_arm",
    "load_run",
    "load_scenario",
    "load_vehicle",
    "make_current",
    "mount_arm",
    "simulate",
    "write_run",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'uvms_dyn' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
