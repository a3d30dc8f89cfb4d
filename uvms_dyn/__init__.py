"""uvms-dyn: a model-accurate dynamics testbed for a hydraulic underwater manipulator.

The names below are imported on first use (module ``__getattr__``), so
``import uvms_dyn`` (and ``import uvms_control``, which needs only the errors)
loads neither Pinocchio nor the plant.
"""

from __future__ import annotations

import importlib
from typing import Any

from uvms_dyn.errors import (
    CampaignError,
    CampaignInterrupted,
    ControllerError,
    InputError,
    ModelError,
    RunRecordError,
    ScenarioError,
    SimulationDiverged,
    SimulationInterrupted,
    SimulationStopped,
    UvmsError,
    UvmsWarning,
    ViewerError,
)

#: Public name → module that defines it.
_LAZY = {
    "ArmModel": "uvms_dyn.plant.arm",
    "load_arm": "uvms_dyn.plant.urdf",
}

__all__ = [
    "ArmModel",
    "CampaignError",
    "CampaignInterrupted",
    "ControllerError",
    "InputError",
    "ModelError",
    "RunRecordError",
    "ScenarioError",
    "SimulationDiverged",
    "SimulationInterrupted",
    "SimulationStopped",
    "UvmsError",
    "UvmsWarning",
    "ViewerError",
    "load_arm",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'uvms_dyn' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
