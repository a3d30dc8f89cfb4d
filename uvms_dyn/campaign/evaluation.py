"""One campaign run as an evaluation: simulate, then flatten its paper metrics into a row.

The row of a run holds ``status`` (``ok``, ``diverged`` or ``failed``), ``message``
(the divergence or error message, else empty) and every per-joint paper metric as one
column named ``<metric>_<joint>`` (``mate_neck``), in the units of :data:`METRIC_UNITS`;
on a floating base also the vehicle's metrics (one value per run, a column named by the
metric, :data:`VEHICLE_UNITS`) and, per joint, the vehicle group of the split of H
(:func:`uvms_dyn.analysis.uncertainty.group_share`) over the metric window:
``H_vehicle_rms_<joint>`` [V] and its ratio to the RMS of H, ``H_vehicle_share_<joint>``,
sampled every :data:`SPLIT_SPACING` seconds. A diverged run has no metrics. A run the
scenario or controller rejects (a drawn value out of range, say) is ``failed`` at once,
without retries: it would fail again. Any other exception, and an interrupted run,
propagates, so the engine retries it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from uvms_dyn.analysis.uncertainty import group_share
from uvms_dyn.campaign.adapter import RunRequest, simulate_run
from uvms_dyn.campaign.engine import Evaluation
from uvms_dyn.errors import SimulationDiverged, SimulationInterrupted, UvmsError
from uvms_dyn.experiment.record import RunRecord

METRIC_UNITS = {
    "overshoot": "deg",
    "steady_state_error": "deg",
    "steady_state_offset": "deg",
    "mate": "deg",
    "sde": "deg",
    "rmse": "deg",
    "lag_time": "s",
    "lag_time_xcorr": "s",
    "reversal_dwell": "s",
    "voltage_sd": "V",
    "sddcv": "V",
    "sddcv_rate": "V/s",
    "H_error_rms": "V",
    "H_vehicle_rms": "V",
    "H_vehicle_share": "1",
}
"""Per-joint metric → unit, in table order (the run metrics' names without their unit; the
two ``H_vehicle`` ones the campaign's, of a floating base)."""
VEHICLE_UNITS = {
    "vehicle_position_error_rms": "m",
    "vehicle_position_error_max": "m",
    "vehicle_attitude_error_rms": "deg",
    "vehicle_attitude_error_max": "deg",
    "tool_position_error_rms": "m",
    "tool_position_error_max": "m",
    "thruster_energy": "J",
}
"""The vehicle's metrics (:mod:`uvms_dyn.metrics.vehicle`, :mod:`uvms_dyn.metrics.thrusters`):
one value per run of a floating base, its column named by the metric."""
UNITS = {**METRIC_UNITS, **VEHICLE_UNITS}
"""Every metric a campaign row can hold → its unit."""
VEHICLE = "vehicle"
"""What a vehicle metric is of, where a per-joint metric names its joint (statistics, claims)."""
SPLIT_SPACING = 0.1
"""Spacing [s] of the samples the vehicle group of H is taken at over the metric window."""
_SUFFIXES = ("_V_per_s", "_deg", "_s", "_V", "_m", "_j")
_PER_THRUSTER = ("thrust_rms_n", "thruster_saturation_fraction")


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
        if key.endswith(suffix) and key[: -len(suffix)] in UNITS:
            return key[: -len(suffix)]
    return key


def metric_columns(metrics: Mapping[str, Any]) -> dict[str, float | None]:
    """Every per-joint metric of a run as ``<metric>_<joint>`` → value, a vehicle one's by name.

    The vehicle metrics are those of :data:`VEHICLE_UNITS` (one value per run).

    Args:
        metrics: ``RunRecord.metrics``: ``joints``, lists of one value per joint, and the
            vehicle's numbers on a floating base.
    """
    joints = list(metrics.get("joints", []))
    out: dict[str, float | None] = {}
    for key, values in metrics.items():
        name = metric_name(key)
        if name in VEHICLE_UNITS and isinstance(values, int | float):
            out[name] = float(values)
            continue
        if key in ("joints", *_PER_THRUSTER) or not isinstance(values, list):
            continue
        if len(values) != len(joints):
            continue
        for joint, value in zip(joints, values, strict=True):
            out[f"{name}_{joint}"] = None if value is None else float(value)
    return out


def vehicle_group_columns(record: RunRecord) -> dict[str, float]:
    """``H_vehicle_rms_<joint>`` [V] and ``H_vehicle_share_<joint>`` of a floating base's run.

    The vehicle group of the split of H over the metric window, at samples
    :data:`SPLIT_SPACING` apart (:func:`~uvms_dyn.analysis.uncertainty.group_share`); empty
    on a fixed base, where the group is zero.
    """
    if not record.floating:
        return {}
    start, end = record.metrics["window_s"]
    period = float(record.metrics["control_period_s"])
    every = max(1, round(SPLIT_SPACING / (period * record.record_every)))
    share = group_share(record, "vehicle", start, end, every)
    out = {}
    for joint, rms, ratio in zip(share.joints, share.rms, share.share, strict=True):
        out[f"H_vehicle_rms_{joint}"] = float(rms)
        out[f"H_vehicle_share_{joint}"] = float(ratio)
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
    row = {
        "status": "ok", "message": "", **metric_columns(record.metrics),
        **vehicle_group_columns(record),
    }  # fmt: skip
    return Evaluation(row, record if task.keep_record else None)
