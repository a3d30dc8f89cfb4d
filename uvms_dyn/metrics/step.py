"""Step response: overshoot and steady-state error (Tables 2 and 3).

Conventions (shapes, units, formulas): :mod:`uvms_dyn.metrics`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from uvms_dyn.metrics._inputs import checked_per_joint, checked_samples, checked_times, window_mask


def overshoot(eta: object, initial: object, target: object) -> np.ndarray:
    """Overshoot beyond the target in the direction of the step [deg], shape (n,).

    Args:
        eta: Joint angles [deg], shape (N, n).
        initial: Initial angles η_0 [deg], shape (n,).
        target: Target angles η_f [deg], shape (n,).

    Returns:
        OS = max(0, max_t (η − η_f)·sgn(η_f − η_0)); 0 for a joint with η_f = η_0.
    """
    angles = checked_samples("eta", eta)
    n = angles.shape[1]
    goal = checked_per_joint("target", target, n)
    direction = np.sign(goal - checked_per_joint("initial", initial, n))
    excess = (angles - goal) * direction
    return np.maximum(0.0, excess.max(axis=0))


def final_window(t: object, window: float) -> tuple[float, float]:
    """(start, end) [s] of the last ``window`` seconds of the samples ``t`` [s], shape (N,).

    The window of :func:`steady_state_error` and :func:`steady_state_offset`.
    """
    times = checked_times(t)
    return float(times[-1] - window), float(times[-1])


def steady_state_error(t: object, eta: object, target: object, window: float = 5.0) -> np.ndarray:
    """Mean absolute error to the target over the last ``window`` seconds [deg], shape (n,).

    Args:
        t: Sample times [s], shape (N,).
        eta: Joint angles [deg], shape (N, n).
        target: Target angles η_f [deg], shape (n,).
        window: Length T_w of the final window [s].
    """
    times = checked_times(t)
    angles = checked_samples("eta", eta, times.size)
    goal = checked_per_joint("target", target, angles.shape[1])
    mask = window_mask(times, *final_window(times, window))
    return np.abs(goal - angles[mask]).mean(axis=0)


def steady_state_offset(t: object, eta: object, target: object, window: float = 5.0) -> np.ndarray:
    """|η_f − mean η| over the last ``window`` seconds [deg], shape (n,) (bias without ripple)."""
    times = checked_times(t)
    angles = checked_samples("eta", eta, times.size)
    goal = checked_per_joint("target", target, angles.shape[1])
    mask = window_mask(times, *final_window(times, window))
    return np.abs(goal - angles[mask].mean(axis=0))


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


def step_metrics(
    t: object, eta: object, initial: object, target: object, window: float = 5.0
) -> StepMetrics:
    """All step-response metrics of one run (see the module docstring for the formulas)."""
    return StepMetrics(
        overshoot(eta, initial, target),
        steady_state_error(t, eta, target, window),
        steady_state_offset(t, eta, target, window),
    )
