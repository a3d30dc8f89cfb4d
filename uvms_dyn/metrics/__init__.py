"""The paper's evaluation metrics as pure functions (formulas and windows in docs/metrics.md).

Every function takes sampled signals in paper units — time ``t`` [s], shape
(N,); joint angles [deg] or voltages [V], shape (N, n) with one column per
controlled joint — and returns one value per joint, shape (n,). Signals are
sampled at the controller period T_s; ``t`` must be strictly increasing.

Formulas (the paper states none; these are the project's readings):

* Overshoot [deg]: OS = max(0, max_t (η(t) − η_f)·sgn(η_f − η_0)), in degrees, not %.
* Steady-state error [deg]: mean of |η_f − η(t)| over the last ``window`` seconds
  (default 5 s, :func:`final_window`); :func:`steady_state_offset` gives |η_f − mean η| over
  the same window.
* Tracking, with e_k = η_d,k − η_k over a window W: MATE = max |e_k|; SDE = std(e_k)
  (a standard deviation, not an RMS); RMSE = sqrt(mean e_k²).
* Motion lag time [s], four readings:

  - sine fit (primary): least-squares fit y ≈ a sin ωt + b cos ωt + c of η and of η_d,
    phase φ = atan2(b, a), lag = wrap(φ_d − φ_η)/ω;
  - cross-correlation (:func:`lag_time_xcorr`): the correlation peak over τ ∈ [0, T/4]
    with parabolic refinement;
  - reversal dwell (:func:`reversal_dwell`): from each reversal of η_d to the joint's own
    reversal, where its smoothed rate changes sign (:func:`reversals`);
  - crossing delay (:func:`crossing_delay`): from each crossing of a level (the offset)
    by η_d to the joint's crossing in the same direction (:func:`level_crossings`);

  and the onset delay (:func:`onset_delay`) at the start of the motion.
* Control voltage [V]: SD = std(U_k); SDDCV = std(ΔU_k), ΔU_k = U_k − U_{k−1}, the
  per-sample difference (its value depends on T_s, which a report must state);
  :func:`sddcv_rate` gives std(ΔU_k/T_s) [V/s]; :func:`saturated` marks the samples at the
  controller's limit, |U_k| >= u_max.

* A floating base (:mod:`uvms_dyn.metrics.vehicle`): the vehicle's position and attitude
  errors from its set-point, and the tool's position error, maximum and RMS.

The functions live by concept in the submodules (``step``, ``tracking``, ``events``,
``voltage``, ``vehicle``, ``run``, checks of the inputs in ``_inputs``) and are re-exported
here.
"""

from __future__ import annotations

from uvms_dyn.metrics._inputs import (
    window_mask,
)
from uvms_dyn.metrics.events import (
    CROSSING_HYSTERESIS,
    ONSET_THRESHOLD,
    REVERSAL_HYSTERESIS,
    REVERSAL_SMOOTHING,
    EventDelays,
    Events,
    crossing_delay,
    level_crossings,
    onset_delay,
    paired_delays,
    reversal_dwell,
    reversals,
    smoothed_rate,
)
from uvms_dyn.metrics.run import (
    RunDefinition,
    run_metrics,
)
from uvms_dyn.metrics.step import (
    StepMetrics,
    final_window,
    overshoot,
    steady_state_error,
    steady_state_offset,
    step_metrics,
)
from uvms_dyn.metrics.tracking import (
    TrackingMetrics,
    lag_time,
    lag_time_xcorr,
    mate,
    rmse,
    sde,
    sine_phase,
    tracking_metrics,
)
from uvms_dyn.metrics.vehicle import (
    VehicleMetrics,
    attitude_error,
    vehicle_metrics,
)
from uvms_dyn.metrics.voltage import (
    VoltageMetrics,
    reduced_by,
    saturated,
    sddcv,
    sddcv_rate,
    voltage_metrics,
    voltage_sd,
)

__all__ = [
    "CROSSING_HYSTERESIS",
    "ONSET_THRESHOLD",
    "REVERSAL_HYSTERESIS",
    "REVERSAL_SMOOTHING",
    "EventDelays",
    "Events",
    "RunDefinition",
    "StepMetrics",
    "TrackingMetrics",
    "VehicleMetrics",
    "VoltageMetrics",
    "attitude_error",
    "crossing_delay",
    "final_window",
    "lag_time",
    "lag_time_xcorr",
    "level_crossings",
    "mate",
    "onset_delay",
    "overshoot",
    "paired_delays",
    "reduced_by",
    "reversal_dwell",
    "reversals",
    "rmse",
    "run_metrics",
    "saturated",
    "sddcv",
    "sddcv_rate",
    "sde",
    "sine_phase",
    "smoothed_rate",
    "steady_state_error",
    "steady_state_offset",
    "step_metrics",
    "tracking_metrics",
    "vehicle_metrics",
    "voltage_metrics",
    "voltage_sd",
    "window_mask",
]
