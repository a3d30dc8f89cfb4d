"""The control voltage: SD and SDDCV (Table 5), and the paper's "reduced by".

Conventions (shapes, units, formulas): :mod:`uvms_dyn.metrics`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from uvms_dyn.errors import InputError
from uvms_dyn.metrics._inputs import (
    checked_per_joint,
    checked_samples,
    checked_times,
    window_mask,
)
from uvms_dyn.validate import positive


def voltage_sd(voltage: object) -> np.ndarray:
    """SD of the control voltage std(U_k) [V], shape (n,); voltage shape (N, n)."""
    return checked_samples("U", voltage).std(axis=0)


def sddcv(voltage: object) -> np.ndarray:
    """SD of the per-sample voltage difference std(U_k − U_{k−1}) [V], shape (n,)."""
    volts = checked_samples("U", voltage)
    if volts.shape[0] < 3:
        raise InputError(f"U: SDDCV needs at least 3 samples, got {volts.shape[0]}")
    return np.diff(volts, axis=0).std(axis=0)


def sddcv_rate(voltage: object, sample_period: float) -> np.ndarray:
    """SD of the voltage derivative std(ΔU_k/T_s) [V/s], shape (n,)."""
    return sddcv(voltage) / positive("sample_period", sample_period)


def saturated(voltage: object, limit: object) -> np.ndarray:
    """Whether each sample is at its joint's limit, |U_k| >= u_max (to 1e-12 relative).

    Args:
        voltage: Control voltages U [V], shape (N, n).
        limit: The controller's limit u_max per joint [V], shape (n,).

    Returns:
        Boolean mask, shape (N, n).
    """
    volts = checked_samples("U", voltage)
    bound = checked_per_joint("u_max", limit, volts.shape[1])
    return np.abs(volts) >= bound * (1.0 - 1e-12)


def reduced_by(proposed: object, comparison: object) -> np.ndarray:
    """The paper's "reduced by" percentage 100·(comparison − proposed)/comparison, shape (n,).

    NaN where the comparison value is 0.
    """
    new = np.asarray(proposed, dtype=float)
    old = np.asarray(comparison, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(old != 0.0, 100.0 * (old - new) / old, np.nan)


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


def voltage_metrics(
    t: object, voltage: object, start: float | None = None, end: float | None = None
) -> VoltageMetrics:
    """All control-voltage metrics over the window [start, end] [s] of one run."""
    times = checked_times(t)
    mask = window_mask(times, start, end)
    volts = checked_samples("U", voltage, times.size)[mask]
    period = float(np.mean(np.diff(times[mask])))
    return VoltageMetrics(voltage_sd(volts), sddcv(volts), sddcv_rate(volts, period), period)
