"""One campaign run as an evaluation: simulate, then flatten its paper metrics into a row.

The row of a run holds ``status`` (``ok``, ``diverged`` or ``failed``), ``message``
(the divergence or error message, else empty) and every per-joint paper metric as one
column named ``<metric>_<joint>`` (``mate_neck``), in the units of :data:`METRIC_UNITS`.
A diverged run has no metrics. A run the scenario or controller rejects (a drawn value
out of range, say) is ``failed`` at once, without retries: it would fail again. Any
other exception, and an interrupted run, propagates, so the engine retries it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from uvms_dyn.campaign.adapter import RunRequest, simulate_run
from uvms_dyn.campaign.engine import Evaluation
from uvms_dyn.errors import SimulationDiverged, SimulationInterrupted, UvmsError

METRIC_UNITS = {
    "overshoot": "deg",
    "steady_state_error": "deg",
    "steady_state_offset": "deg",
    "mate": "deg",
    "sde": "deg",
    "rmse": "deg",
    "lag_time": "s",
    "lag_time_xcorr": "s",
    "voltage_sd": "V",
    "sddcv": "V",
    "sddcv_rate": "V/s",
    "H_error_rms": "V",
}
"""Short metric name → unit, in table order (the run metrics' names without their unit)."""
_SUFFIXES = ("_V_per_s", "_deg", "_s", "_V")


@dataclass(frozen=True)
class RunTask:
    """The payload of one campaign run.

    Attributes:
        request: What to simulate.
        keep_record: Return the run record to the client (``--keep-records``).
    """

    request: RunRequest
    keep_record: bool = False


def metric_name(key: str) -> str:
    """The short metric name of a run-metrics key (``mate_deg`` → ``mate``)."""
    for suffix in _SUFFIXES:
        if key.endswith(suffix) and key[: -len(suffix)] in METRIC_UNITS:
            return key[: -len(suffix)]
    return key


def metric_columns(metrics: Mapping[str, Any]) -> dict[str, float | None]:
    """Every per-joint metric of a run's metrics as ``<metric>_<joint>`` → value.

    Args:
        metrics: ``RunRecord.metrics``: ``joints`` and lists of one value per joint.
    """
    joints = list(metrics.get("joints", []))
    out: dict[str, float | None] = {}
    for key, values in metrics.items():
        if key == "joints" or not isinstance(values, list) or len(values) != len(joints):
            continue
        name = metric_name(key)
        for joint, value in zip(joints, values, strict=True):
            out[f"{name}_{joint}"] = None if value is None else float(value)
    return out


def evaluate_run(task: RunTask) -> Evaluation:
    """Simulate one campaign run and return its row (and its record when kept).

    Raises:
        SimulationInterrupted: the run was interrupted (the engine cancels or retries it).
    """
    try:
        record = simulate_run(task.request)
    except SimulationInterrupted:
        raise
    except SimulationDiverged as exc:
        kept = exc.record if task.keep_record else None
        return Evaluation({"status": "diverged", "message": str(exc)}, kept)
    except UvmsError as exc:
        return Evaluation({"status": "failed", "message": f"{type(exc).__name__}: {exc}"})
    row = {"status": "ok", "message": "", **metric_columns(record.metrics)}
    return Evaluation(row, record if task.keep_record else None)
