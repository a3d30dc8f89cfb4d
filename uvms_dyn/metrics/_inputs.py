"""Checks of the metrics' inputs: times, per-joint samples, windows.

Conventions (shapes, units, formulas): :mod:`uvms_dyn.metrics`.
"""

from __future__ import annotations

import numpy as np

from uvms_dyn.errors import InputError


def checked_times(t: object) -> np.ndarray:
    """Return ``t`` [s] as a float array of shape (N,), N >= 2, finite and increasing."""
    times = np.asarray(t, dtype=float)
    if times.ndim != 1 or times.size < 2:
        raise InputError(f"t: expected a 1-D array of at least 2 times, got shape {times.shape}")
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0.0):
        raise InputError("t: times must be finite and strictly increasing")
    return times


def checked_samples(name: str, value: object, count: int | None = None) -> np.ndarray:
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


def checked_per_joint(name: str, value: object, n: int) -> np.ndarray:
    """Return ``value`` as a float vector of shape (n,)."""
    array = np.asarray(value, dtype=float)
    if array.shape != (n,):
        raise InputError(f"{name}: expected shape ({n},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InputError(f"{name}: contains NaN or inf")
    return array


def checked_angle_pair(eta: object, eta_des: object, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Return (η, η_d) as (N, n) float arrays of the same shape, N = ``count``."""
    actual = checked_samples("eta", eta, count)
    desired = checked_samples("eta_des", eta_des, count)
    if actual.shape != desired.shape:
        raise InputError(f"eta_des: expected shape {actual.shape}, got shape {desired.shape}")
    return actual, desired


def uniform_step(times: np.ndarray, purpose: str) -> float:
    """Return the sample period [s] of uniformly sampled ``times``, else raise for ``purpose``."""
    steps = np.diff(times)
    dt = float(steps.mean())
    if np.max(np.abs(steps - dt)) > 1e-6 * dt:
        raise InputError(f"t: {purpose} needs uniformly sampled times")
    return dt


def non_negative(name: str, value: float) -> float:
    """Return ``value`` as a float after checking it is finite and >= 0."""
    number = float(value)
    if not np.isfinite(number) or number < 0.0:
        raise InputError(f"{name}: expected a finite number >= 0, got {value!r}")
    return number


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
    times = checked_times(t)
    low = times[0] if start is None else start
    high = times[-1] if end is None else end
    mask = (times >= low - 1e-12) & (times <= high + 1e-12)
    if np.count_nonzero(mask) < 2:
        raise InputError(
            f"window [{low:g}, {high:g}] s holds fewer than 2 samples of t in "
            f"[{times[0]:g}, {times[-1]:g}] s"
        )
    return mask
