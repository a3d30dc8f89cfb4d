"""The controller of a saved run, from its record: its parameters and its FAT basis.

A run record keeps the controller's registry name, the preset its parameters equal
(``"custom"`` when none does) and the scenario's options of that controller; the offline
analyses (:mod:`uvms_dyn.analysis.bounds`, :mod:`uvms_dyn.analysis.lyapunov`) rebuild the
parameters from them.
"""

from __future__ import annotations

from typing import Any

from uvms_control import preset_params

from uvms_dyn.errors import ControllerError, RunRecordError
from uvms_dyn.experiment.controller_spec import resolve_controller


def controller_basis(record: Any) -> tuple[int, float] | None:
    """(m, ω) of the run's FAT controller, or None for a controller without one."""
    params = controller_params(record)
    if not hasattr(params, "omega") or not hasattr(params, "m"):
        return None
    return int(params.m), float(params.omega)


def controller_params(record: Any) -> Any:
    """The run's controller parameters.

    They are the recorded preset's, or, for ``"custom"``, the scenario's preset and
    overrides of that controller.

    Raises:
        RunRecordError: parameters the controller rejects.
    """
    preset = str(record.provenance.get("preset", "")) if record.provenance else ""
    options = record.scenario.get("controllers", {}).get("options", {}).get(record.controller, {})
    try:
        # a user's controller: import the module the run named (-c package.module:NAME)
        resolve_controller(str((record.provenance or {}).get("controller", record.controller)))
        if preset and preset != "custom":
            params = preset_params(record.controller, preset)
        else:
            overrides = {k: v for k, v in options.items() if k != "preset"}
            params = preset_params(record.controller, options.get("preset"), **overrides)
    except ControllerError as exc:
        raise RunRecordError(
            f"{record.path or 'run record'}: controller parameters: {exc}"
        ) from None
    return params
