"""The paper metrics of one run, from its record's arrays.

Conventions (shapes, units, formulas): :mod:`uvms_dyn.metrics`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from uvms_dyn.metrics._inputs import window_mask
from uvms_dyn.metrics.step import step_metrics
from uvms_dyn.metrics.thrusters import thruster_metrics
from uvms_dyn.metrics.tracking import tracking_metrics
from uvms_dyn.metrics.vehicle import vehicle_metrics
from uvms_dyn.metrics.voltage import voltage_metrics


class RunDefinition(NamedTuple):
    """What the paper metrics of a run need to know besides its arrays.

    Attributes:
        kind: ``"step"``, ``"sine"`` or ``"table"`` (a recorded trajectory).
        joints: The controlled joints' names, length n.
        control_period: T_s [s].
        window: (start, end) of the tracking and voltage metrics [s].
        steady_window: Final window of the steady-state error [s] (steps).
        initial: Step: η(0) [deg], shape (n,); None for the others.
        target: Step: η_f [deg], shape (n,); None for the others.
        period: Sine: its period [s]; None for the others.
        offset: Sine: its offset [deg], shape (n,); None for the others (a table's crossing
            level is the midrange of η_d over the window).
        sensor: Whether the measurements differ from the true angles (noise or quantisation).
        setpoint: A floating base's set-point pose [m, quaternion (x, y, z, w)], shape (7,):
            the DP's for a vehicle in DP, else its start pose; None on a fixed base.
        thruster_limits: A vehicle in DP: each thruster's (f_min, f_max) [N], shape (2, nt);
            None without DP.
    """

    kind: str
    joints: tuple[str, ...]
    control_period: float
    window: tuple[float, float]
    steady_window: float
    initial: np.ndarray | None = None
    target: np.ndarray | None = None
    period: float | None = None
    offset: np.ndarray | None = None
    sensor: bool = False
    setpoint: np.ndarray | None = None
    thruster_limits: np.ndarray | None = None


def _angle_metrics(run: RunDefinition, t: np.ndarray, eta: np.ndarray, eta_des: np.ndarray):
    start, end = run.window
    if run.kind == "step":
        step = step_metrics(t, eta, run.initial, run.target, run.steady_window)
        return {
            "steady_window_s": run.steady_window,
            "overshoot_deg": step.overshoot.tolist(),
            "steady_state_error_deg": step.steady_state_error.tolist(),
            "steady_state_offset_deg": step.steady_state_offset.tolist(),
        }
    tracking = tracking_metrics(t, eta, eta_des, run.period, start, end, run.offset)
    lags = (
        {}
        if tracking.lag_time is None or tracking.lag_time_xcorr is None
        else {
            "lag_time_s": tracking.lag_time.tolist(),
            "lag_time_xcorr_s": tracking.lag_time_xcorr.tolist(),
        }
    )
    return {
        "mate_deg": tracking.mate.tolist(),
        "sde_deg": tracking.sde.tolist(),
        "rmse_deg": tracking.rmse.tolist(),
        **lags,
        "reversal_dwell_s": tracking.reversal_dwell.mean.tolist(),
        "reversal_dwell_median_s": tracking.reversal_dwell.median.tolist(),
        "reversal_count": tracking.reversal_dwell.count.tolist(),
        "crossing_delay_s": tracking.crossing_delay.mean.tolist(),
        "crossing_delay_median_s": tracking.crossing_delay.median.tolist(),
        "crossing_count": tracking.crossing_delay.count.tolist(),
        "onset_delay_s": tracking.onset_delay.tolist(),
    }


def run_metrics(run: RunDefinition, arrays: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """The paper metrics of one completed run, as plain JSON-ready data.

    Step runs give overshoot and steady-state error (Tables 2, 3); sine runs give MATE,
    SDE, RMSE and the lags over ``run.window`` (Table 4): sine fit, cross-correlation,
    reversal dwell and crossing delay of the offset (mean, median and the number of events
    paired), and the onset delay of the run. Table runs (a recorded trajectory) give the
    same but the two lags that need a period (sine fit, cross-correlation); their crossing
    level is the midrange of η_d over the window. Both give the control-voltage metrics over the
    window (Table 5) and, where the controller reports Ĥ, the RMS of Ĥ − H_true over the
    window. The angle metrics are computed from the *measured* angles, as the pool's were;
    with a sensor in the loop (``run.sensor``) the same metrics of the true angles are
    added under ``"true_angles"``.

    Args:
        run: What the run was.
        arrays: The record's arrays ``t``, ``eta``, ``eta_measured``, ``eta_des``,
            ``eta_ddot``, ``U``, ``H_hat`` (shapes as in :mod:`uvms_dyn.experiment.run_arrays`);
            on a floating base (``run.setpoint``) also ``vehicle_pose`` (N, 7) and
            ``tool_error`` (N,) [m], which add the base's metrics
            (:mod:`uvms_dyn.metrics.vehicle`); for a vehicle in DP (``run.thruster_limits``)
            also ``thrust`` (N, nt) [N] (:mod:`uvms_dyn.metrics.thrusters`).
    """
    t = arrays["t"]
    start, end = run.window
    out: dict[str, Any] = {
        "kind": run.kind,
        "joints": list(run.joints),
        "control_period_s": run.control_period,
        "window_s": [start, end],
    }
    out |= _angle_metrics(run, t, arrays["eta_measured"], arrays["eta_des"])
    if run.sensor:
        out["true_angles"] = _angle_metrics(run, t, arrays["eta"], arrays["eta_des"])
    voltage = voltage_metrics(t, arrays["U"], start, end)
    out |= {
        "voltage_sd_V": voltage.sd.tolist(),
        "sddcv_V": voltage.sddcv.tolist(),
        "sddcv_rate_V_per_s": voltage.sddcv_rate.tolist(),
    }
    mask = window_mask(t, start, end)
    h_hat = arrays["H_hat"][mask]
    if np.all(np.isfinite(h_hat)):
        h_true = arrays["U"][mask] - arrays["eta_ddot"][mask]
        out["H_error_rms"] = np.sqrt(np.mean((h_hat - h_true) ** 2, axis=0)).tolist()
    if run.setpoint is not None:
        base = vehicle_metrics(
            t, arrays["vehicle_pose"], run.setpoint, arrays["tool_error"], start, end
        )
        out |= {
            "vehicle_position_error_max_m": base.position_max,
            "vehicle_position_error_rms_m": base.position_rms,
            "vehicle_attitude_error_max_deg": base.attitude_max,
            "vehicle_attitude_error_rms_deg": base.attitude_rms,
            "tool_position_error_max_m": base.tool_max,
            "tool_position_error_rms_m": base.tool_rms,
        }
    if run.thruster_limits is not None:
        low, high = run.thruster_limits
        effort = thruster_metrics(t, arrays["thrust"], low, high, start, end)
        out |= {
            "thrust_rms_n": effort.thrust_rms.tolist(),
            "thruster_saturation_fraction": effort.saturation_fraction.tolist(),
            "thruster_energy_j": effort.energy,
        }
    return out
