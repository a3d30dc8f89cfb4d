"""The paper's evaluation metrics as pure functions (shared/specs/controllers.md §4).

Every function takes sampled signals in paper units — time ``t`` [s], shape
(N,); joint angles [deg] or voltages [V], shape (N, n) with one column per
controlled joint — and returns one value per joint, shape (n,). Signals are
sampled at the controller period T_s; ``t`` must be strictly increasing.

Formulas (the paper states none; these are the spec's recommendations):

* Overshoot [deg]: OS = max(0, max_t (η(t) − η_f)·sgn(η_f − η_0)), in degrees, not %.
* Steady-state error [deg]: mean of |η_f − η(t)| over the last ``window`` seconds
  (default 5 s); :func:`steady_state_offset` gives |η_f − mean η| over the same window.
* Tracking, with e_k = η_d,k − η_k over a window W: MATE = max |e_k|; SDE = std(e_k)
  (a standard deviation, not an RMS); RMSE = sqrt(mean e_k²).
* Motion lag time [s]: least-squares fit y ≈ a sin ωt + b cos ωt + c of η and of η_d,
  phase φ = atan2(b, a), lag = wrap(φ_d − φ_η)/ω. Check: the cross-correlation peak
  over τ ∈ [0, T/4] with parabolic refinement (:func:`lag_time_xcorr`).
* Control voltage [V]: SD = std(U_k); SDDCV = std(ΔU_k), ΔU_k = U_k − U_{k−1}, the
  per-sample difference (its value depends on T_s, which a report must state);
  :func:`sddcv_rate` gives std(ΔU_k/T_s) [V/s].
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
from scipy import signal

from uvms_dyn.errors import InputError


def _time(t: object) -> np.ndarray:
    times = np.asarray(t, dtype=float)
    if times.ndim != 1 or times.size < 2:
        raise InputError(f"t: expected a 1-D array of at least 2 times, got shape {times.shape}")
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0.0):
        raise InputError("t: times must be finite and strictly increasing")
    return times


def _samples(name: str, value: object, count: int | None = None) -> np.ndarray:
    """Return ``value`` as an (N, n) float array; a 1-D signal becomes one column.

    ``count`` is the required N (None: any N >= 1).
    """
    array = np.asarray(value, dtype=float)
    if array.ndim == 1:
        array = array[:, None]
    expected = array.shape[0] if count is None and array.ndim == 2 else count
    if array.ndim != 2 or array.shape[0] != expected or array.shape[0] == 0:
        rows = "N" if count is None else count
        raise InputError(f"{name}: expected shape ({rows}, n), got shape {np.shape(value)}")
    if not np.all(np.isfinite(array)):
        raise InputError(f"{name}: contains NaN or inf")
    return array


def _per_joint(name: str, value: object, n: int) -> np.ndarray:
    """Return ``value`` as a float vector of shape (n,)."""
    array = np.asarray(value, dtype=float)
    if array.shape != (n,):
        raise InputError(f"{name}: expected shape ({n},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InputError(f"{name}: contains NaN or inf")
    return array


def window_mask(t: object, start: float | None = None, end: float | None = None) -> np.ndarray:
    """Boolean mask of the samples with start <= t <= end.

    Args:
        t: Sample times [s], shape (N,).
        start: Window start [s]; None for the first sample.
        end: Window end [s]; None for the last sample.

    Returns:
        Mask, shape (N,).

    Raises:
        InputError: the window holds fewer than 2 samples.
    """
    times = _time(t)
    low = times[0] if start is None else start
    high = times[-1] if end is None else end
    mask = (times >= low - 1e-12) & (times <= high + 1e-12)
    if np.count_nonzero(mask) < 2:
        raise InputError(
            f"window [{low:g}, {high:g}] s holds fewer than 2 samples of t in "
            f"[{times[0]:g}, {times[-1]:g}] s"
        )
    return mask


# --------------------------------------------------------------------------- step response


def overshoot(eta: object, initial: object, target: object) -> np.ndarray:
    """Overshoot beyond the target in the direction of the step [deg], shape (n,).

    Args:
        eta: Joint angles [deg], shape (N, n).
        initial: Initial angles η_0 [deg], shape (n,).
        target: Target angles η_f [deg], shape (n,).

    Returns:
        OS = max(0, max_t (η − η_f)·sgn(η_f − η_0)); 0 for a joint with η_f = η_0.
    """
    angles = _samples("eta", eta)
    n = angles.shape[1]
    goal = _per_joint("target", target, n)
    direction = np.sign(goal - _per_joint("initial", initial, n))
    excess = (angles - goal) * direction
    return np.maximum(0.0, excess.max(axis=0))


def steady_state_error(t: object, eta: object, target: object, window: float = 5.0) -> np.ndarray:
    """Mean absolute error to the target over the last ``window`` seconds [deg], shape (n,).

    Args:
        t: Sample times [s], shape (N,).
        eta: Joint angles [deg], shape (N, n).
        target: Target angles η_f [deg], shape (n,).
        window: Length T_w of the final window [s].
    """
    times = _time(t)
    angles = _samples("eta", eta, times.size)
    goal = _per_joint("target", target, angles.shape[1])
    mask = window_mask(times, times[-1] - window)
    return np.abs(goal - angles[mask]).mean(axis=0)


def steady_state_offset(t: object, eta: object, target: object, window: float = 5.0) -> np.ndarray:
    """|η_f − mean η| over the last ``window`` seconds [deg], shape (n,) (bias without ripple)."""
    times = _time(t)
    angles = _samples("eta", eta, times.size)
    goal = _per_joint("target", target, angles.shape[1])
    mask = window_mask(times, times[-1] - window)
    return np.abs(goal - angles[mask].mean(axis=0))


# --------------------------------------------------------------------------- tracking


def mate(error: object) -> np.ndarray:
    """Maximum absolute tracking error max_k |e_k| [deg], shape (n,); error shape (N, n)."""
    return np.abs(_samples("error", error)).max(axis=0)


def sde(error: object) -> np.ndarray:
    """Standard deviation of the error sqrt(mean (e_k − ē)²) [deg], shape (n,)."""
    return _samples("error", error).std(axis=0)


def rmse(error: object) -> np.ndarray:
    """Root mean square error sqrt(mean e_k²) [deg], shape (n,)."""
    errors = _samples("error", error)
    return np.sqrt(np.mean(errors**2, axis=0))


def sine_phase(t: object, y: object, period: float) -> np.ndarray:
    """Phase φ = atan2(b, a) of the LS fit y ≈ a sin ωt + b cos ωt + c, ω = 2π/period [rad].

    Args:
        t: Sample times [s], shape (N,).
        y: Signal, shape (N, n).
        period: Period T of the sinusoid [s].

    Returns:
        Phases in (−π, π], shape (n,).
    """
    times = _time(t)
    values = _samples("y", y, times.size)
    omega = 2.0 * np.pi / period
    basis = np.column_stack([np.sin(omega * times), np.cos(omega * times), np.ones_like(times)])
    (a, b, _), *_ = np.linalg.lstsq(basis, values, rcond=None)
    return np.arctan2(b, a)


def lag_time(t: object, eta: object, eta_des: object, period: float) -> np.ndarray:
    """Motion lag time by sine fit: wrap(φ_d − φ_η)/ω [s], shape (n,); positive when η lags.

    Args:
        t: Sample times [s], shape (N,).
        eta: Joint angles [deg], shape (N, n).
        eta_des: Desired angles [deg], shape (N, n).
        period: Period T of the reference sinusoid [s].
    """
    omega = 2.0 * np.pi / period
    difference = sine_phase(t, eta_des, period) - sine_phase(t, eta, period)
    wrapped = np.angle(np.exp(1j * difference))
    return wrapped / omega


def lag_time_xcorr(t: object, eta: object, eta_des: object, period: float) -> np.ndarray:
    """Motion lag time by cross-correlation peak over τ ∈ [0, T/4] [s], shape (n,).

    At each shift k the score is the correlation coefficient of η_d[0 : N−k] and
    η[k : N], each segment centred on its own mean and scaled by its own standard
    deviation, so a delayed copy scores exactly 1 at its delay whatever the window
    length. The peak is refined by a parabola through it and its neighbours.
    Needs uniform sampling.

    Raises:
        InputError: non-uniform sampling, or a window shorter than T/4 + 2 samples.
    """
    times = _time(t)
    steps = np.diff(times)
    dt = steps.mean()
    if np.max(np.abs(steps - dt)) > 1e-6 * dt:
        raise InputError("t: cross-correlation lag needs uniformly sampled times")
    actual = _samples("eta", eta, times.size)
    desired = _samples("eta_des", eta_des, times.size)
    size = times.size
    max_shift = int(np.floor(period / 4.0 / dt))
    if max_shift + 2 > size:
        raise InputError(
            f"window of {times[-1] - times[0]:g} s is shorter than a quarter period "
            f"{period / 4:g} s"
        )
    shifts = np.arange(max_shift + 1)
    overlap = size - shifts
    lags = np.empty(actual.shape[1])
    for joint in range(actual.shape[1]):
        # Centring on the window means first keeps the sums below well conditioned.
        x = desired[:, joint] - desired[:, joint].mean()
        y = actual[:, joint] - actual[:, joint].mean()
        # full[size − 1 + k] = Σ_i x[i]·y[i + k]
        cross = signal.correlate(y, x, mode="full", method="fft")[size - 1 + shifts]
        x_sum = np.concatenate([[0.0], np.cumsum(x)])[size - shifts]  # Σ x[0 : N−k]
        x_square = np.concatenate([[0.0], np.cumsum(x * x)])[size - shifts]
        y_sum = np.sum(y) - np.concatenate([[0.0], np.cumsum(y)])[shifts]  # Σ y[k : N]
        y_square = np.sum(y * y) - np.concatenate([[0.0], np.cumsum(y * y)])[shifts]
        covariance = cross - x_sum * y_sum / overlap
        x_variance = np.maximum(x_square - x_sum**2 / overlap, 0.0)
        y_variance = np.maximum(y_square - y_sum**2 / overlap, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            score = np.nan_to_num(covariance / np.sqrt(x_variance * y_variance), nan=-np.inf)
        peak = int(np.argmax(score))
        offset = 0.0
        if 0 < peak < max_shift:
            left, centre, right = score[peak - 1 : peak + 2]
            curvature = left - 2.0 * centre + right
            if curvature < 0.0:
                offset = 0.5 * (left - right) / curvature
        lags[joint] = (peak + offset) * dt
    return lags


# --------------------------------------------------------------------------- control voltage


def voltage_sd(voltage: object) -> np.ndarray:
    """SD of the control voltage std(U_k) [V], shape (n,); voltage shape (N, n)."""
    return _samples("U", voltage).std(axis=0)


def sddcv(voltage: object) -> np.ndarray:
    """SD of the per-sample voltage difference std(U_k − U_{k−1}) [V], shape (n,)."""
    volts = _samples("U", voltage)
    if volts.shape[0] < 3:
        raise InputError(f"U: SDDCV needs at least 3 samples, got {volts.shape[0]}")
    return np.diff(volts, axis=0).std(axis=0)


def sddcv_rate(voltage: object, sample_period: float) -> np.ndarray:
    """SD of the voltage derivative std(ΔU_k/T_s) [V/s], shape (n,)."""
    if not np.isfinite(sample_period) or sample_period <= 0.0:
        raise InputError(f"sample_period: expected a finite number > 0, got {sample_period!r}")
    return sddcv(voltage) / sample_period


def reduced_by(proposed: object, comparison: object) -> np.ndarray:
    """The paper's "reduced by" percentage 100·(comparison − proposed)/comparison, shape (n,).

    NaN where the comparison value is 0.
    """
    new = np.asarray(proposed, dtype=float)
    old = np.asarray(comparison, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(old != 0.0, 100.0 * (old - new) / old, np.nan)


# --------------------------------------------------------------------------- grouped results


class StepMetrics(NamedTuple):
    """Step-response metrics per joint (Tables 2 and 3).

    Attributes:
        overshoot: [deg], shape (n,).
        steady_state_error: Mean |η_f − η| over the final window [deg], shape (n,).
        steady_state_offset: |η_f − mean η| over the final window [deg], shape (n,).
    """

    overshoot: np.ndarray
    steady_state_error: np.ndarray
    steady_state_offset: np.ndarray


class TrackingMetrics(NamedTuple):
    """Sinusoid-tracking metrics per joint over a window (Table 4).

    Attributes:
        mate: [deg], shape (n,).
        sde: [deg], shape (n,).
        rmse: [deg], shape (n,).
        lag_time: Sine-fit lag [s], shape (n,).
        lag_time_xcorr: Cross-correlation lag (check) [s], shape (n,).
    """

    mate: np.ndarray
    sde: np.ndarray
    rmse: np.ndarray
    lag_time: np.ndarray
    lag_time_xcorr: np.ndarray


class VoltageMetrics(NamedTuple):
    """Control-voltage metrics per joint over a window (Table 5).

    Attributes:
        sd: std(U) [V], shape (n,).
        sddcv: std(ΔU) per sample [V], shape (n,).
        sddcv_rate: std(ΔU/T_s) [V/s], shape (n,).
        sample_period: T_s [s] of the differences.
    """

    sd: np.ndarray
    sddcv: np.ndarray
    sddcv_rate: np.ndarray
    sample_period: float


def step_metrics(
    t: object, eta: object, initial: object, target: object, window: float = 5.0
) -> StepMetrics:
    """All step-response metrics of one run (see the module docstring for the formulas)."""
    return StepMetrics(
        overshoot(eta, initial, target),
        steady_state_error(t, eta, target, window),
        steady_state_offset(t, eta, target, window),
    )


def tracking_metrics(
    t: object,
    eta: object,
    eta_des: object,
    period: float,
    start: float | None = None,
    end: float | None = None,
) -> TrackingMetrics:
    """All tracking metrics over the window [start, end] [s] of one run.

    The cross-correlation lag is NaN when the window is not longer than a quarter period.
    """
    times = _time(t)
    mask = window_mask(times, start, end)
    actual = _samples("eta", eta, times.size)[mask]
    desired = _samples("eta_des", eta_des, times.size)[mask]
    error = desired - actual
    window_t = times[mask]
    long_enough = window_t[-1] - window_t[0] > period / 4.0 + 2.0 * (window_t[1] - window_t[0])
    xcorr = (
        lag_time_xcorr(window_t, actual, desired, period)
        if long_enough
        else np.full(actual.shape[1], np.nan)
    )
    return TrackingMetrics(
        mate(error), sde(error), rmse(error), lag_time(window_t, actual, desired, period), xcorr
    )


def voltage_metrics(
    t: object, voltage: object, start: float | None = None, end: float | None = None
) -> VoltageMetrics:
    """All control-voltage metrics over the window [start, end] [s] of one run."""
    times = _time(t)
    mask = window_mask(times, start, end)
    volts = _samples("U", voltage, times.size)[mask]
    period = float(np.mean(np.diff(times[mask])))
    return VoltageMetrics(voltage_sd(volts), sddcv(volts), sddcv_rate(volts, period), period)


def run_metrics(scenario: Any, arrays: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """The paper metrics of one completed run, as plain JSON-ready data.

    Step scenarios give overshoot and steady-state error (Tables 2, 3); sine
    scenarios give MATE, SDE, RMSE and the lag over ``scenario.metrics.window`` (Table 4).
    Both give the control-voltage metrics over the window (Table 5) and, where
    the controller reports Ĥ, the RMS of Ĥ − H_true over the window.

    Args:
        scenario: The :class:`~uvms_dyn.experiment.scenario.Scenario` of the run.
        arrays: The record's arrays ``t``, ``eta``, ``eta_des``, ``eta_ddot``, ``U``,
            ``H_hat`` (shapes as in :mod:`uvms_dyn.experiment.record`).
    """
    t = arrays["t"]
    start, end = scenario.metrics.window
    out: dict[str, Any] = {
        "kind": scenario.kind,
        "joints": list(scenario.arm.controlled),
        "control_period_s": scenario.simulation.control_period,
        "window_s": [start, end],
    }
    if scenario.kind == "step":
        step = step_metrics(
            t, arrays["eta"], scenario.reference.initial, scenario.reference.target,
            scenario.metrics.steady_window,
        )  # fmt: skip
        out |= {
            "steady_window_s": scenario.metrics.steady_window,
            "overshoot_deg": step.overshoot.tolist(),
            "steady_state_error_deg": step.steady_state_error.tolist(),
            "steady_state_offset_deg": step.steady_state_offset.tolist(),
        }
    else:
        tracking = tracking_metrics(
            t, arrays["eta"], arrays["eta_des"], scenario.reference.period, start, end
        )
        out |= {
            "mate_deg": tracking.mate.tolist(),
            "sde_deg": tracking.sde.tolist(),
            "rmse_deg": tracking.rmse.tolist(),
            "lag_time_s": tracking.lag_time.tolist(),
            "lag_time_xcorr_s": tracking.lag_time_xcorr.tolist(),
        }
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
    return out
