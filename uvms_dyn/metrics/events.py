"""Event timing of a tracking run: level crossings, reversals and the delays between them.

The readings of the paper's motion lag that are timed on events (docs/metrics.md): the
reversal dwell, the crossing delay and the onset delay.

Conventions (shapes, units, formulas): :mod:`uvms_dyn.metrics`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from uvms_dyn.errors import InputError
from uvms_dyn.metrics._inputs import (
    checked_angle_pair,
    checked_per_joint,
    checked_samples,
    checked_times,
    non_negative,
    uniform_step,
)
from uvms_dyn.validate import positive

REVERSAL_SMOOTHING = 1.0
"""Default window of the Savitzky–Golay rate that times reversals [s]."""


REVERSAL_HYSTERESIS = 1.0
"""Default move back from an extreme that confirms a reversal [deg]."""


CROSSING_HYSTERESIS = 0.5
"""Default half-width of the hysteresis band around a crossed level [deg]."""


ONSET_THRESHOLD = 0.5
"""Default distance from the first sample that marks the start of a motion [deg]."""


class Events(NamedTuple):
    """Timed events of one signal (level crossings or reversals), each with its direction.

    Attributes:
        times: Event times [s], increasing, shape (m,).
        directions: +1 where the signal turns or crosses upwards, −1 downwards, shape (m,);
            consecutive events alternate.
    """

    times: np.ndarray
    directions: np.ndarray


class EventDelays(NamedTuple):
    """Per-joint statistics of the delays from the reference's events to the joint's.

    Attributes:
        mean: Mean delay [s], shape (n,); NaN for a joint without a paired event.
        median: Median delay [s], shape (n,); NaN likewise.
        count: Number of paired events, shape (n,).
    """

    mean: np.ndarray
    median: np.ndarray
    count: np.ndarray


def _leaving_times(
    times: np.ndarray,
    values: np.ndarray,
    level: float,
    confirmed: np.ndarray,
    directions: np.ndarray,
) -> np.ndarray:
    """When ``values`` last left ``level`` towards each direction, at or before each index [s].

    For direction +1 this is the last pair v_k ≤ level < v_{k+1} with k < ``confirmed``
    (mirrored for −1), linearly interpolated; values within rounding of the level count
    as on it, so a signal resting on the level is timed when it leaves. An event whose
    signal was not on the old side in the sample before its confirmation is timed within
    that last sample step.
    """
    index = np.arange(values.size)
    rounding = 1e-9 * np.max(np.abs(values - level))
    last_not_above = np.maximum.accumulate(np.where(values <= level + rounding, index, -1))
    last_not_below = np.maximum.accumulate(np.where(values >= level - rounding, index, -1))
    before = np.where(directions > 0, last_not_above[confirmed], last_not_below[confirmed])
    before = np.where((before < 0) | (before >= confirmed), confirmed - 1, before)
    step = values[before + 1] - values[before]
    with np.errstate(divide="ignore", invalid="ignore"):
        fraction = np.clip(np.nan_to_num((level - values[before]) / step, nan=1.0), 0.0, 1.0)
    return times[before] + fraction * (times[before + 1] - times[before])


def _crossings(times: np.ndarray, values: np.ndarray, level: float, band: float) -> Events:
    """:func:`level_crossings` on validated arrays: times and values shape (N,)."""
    index = np.arange(values.size)
    marker = np.where(values > level + band, 1, np.where(values < level - band, -1, 0))
    last_marked = np.maximum.accumulate(np.where(marker != 0, index, -1))
    state = np.where(last_marked >= 0, marker[np.maximum(last_marked, 0)], 0)
    confirmed = np.flatnonzero(state[1:] * state[:-1] < 0) + 1
    directions = state[confirmed]
    return Events(_leaving_times(times, values, level, confirmed, directions), directions)


def level_crossings(t: object, y: object, level: float, hysteresis: float) -> Events:
    """Crossings of ``level`` by one signal, confirmed by a hysteresis band (Schmitt trigger).

    The signal is *above* once y > level + hysteresis and *below* once
    y < level − hysteresis, and keeps its state inside the band; each change of
    state is one event, timed when y last left the level before it (the pair
    y_k ≤ level < y_{k+1} upwards, mirrored downwards, linearly interpolated).
    Wiggles inside the band neither add events nor move them past the band, and
    a signal resting on the level is timed when it leaves. The first state reached
    is not an event.

    Args:
        t: Sample times [s], shape (N,).
        y: Signal, shape (N,), any unit.
        level: The level, in the unit of y.
        hysteresis: Half-width of the band, >= 0, in the unit of y.

    Returns:
        The crossings, direction +1 upwards.
    """
    times = checked_times(t)
    values = checked_samples("y", y, times.size)
    if values.shape[1] != 1:
        raise InputError(f"y: expected shape ({times.size},), got shape {np.shape(y)}")
    if not np.isfinite(level):
        raise InputError(f"level: expected a finite number, got {level!r}")
    band = non_negative("hysteresis", hysteresis)
    return _crossings(times, values[:, 0], float(level), band)


def smoothed_rate(t: object, y: object, smoothing: float = REVERSAL_SMOOTHING) -> np.ndarray:
    """Rate of change by a centred Savitzky–Golay derivative [unit of y per s], shape (N, n).

    A quadratic is fitted over a centred window of the odd number of samples
    nearest ``smoothing``/T_s (at least 3, so ``smoothing`` = 0 gives the central
    difference); the rate is its slope at the centre. The window is symmetric, so
    the rate of a signal symmetric about an extremum vanishes exactly there. The
    first and last half-windows take the fit of the first and last full window.

    Args:
        t: Uniformly sampled times [s], shape (N,).
        y: Signal, shape (N, n) (or (N,)).
        smoothing: Window length [s], >= 0.

    Raises:
        InputError: non-uniform sampling, or a window longer than the signal.
    """
    times = checked_times(t)
    dt = uniform_step(times, "the smoothed rate")
    values = checked_samples("y", y, times.size)
    length = max(3, 2 * round(non_negative("smoothing", smoothing) / (2.0 * dt)) + 1)
    if length > times.size:
        raise InputError(
            f"smoothing: a window of {smoothing:g} s ({length} samples) is longer than the "
            f"signal ({times.size} samples)"
        )
    return _savitzky_golay_slope(values, length, dt)


def _savitzky_golay_slope(values: np.ndarray, length: int, dt: float) -> np.ndarray:
    """Slope of a least-squares quadratic over a centred window of ``length`` (odd) samples.

    It stands in for ``scipy.signal.savgol_filter(..., deriv=1, mode="interp")`` (a test
    holds it to it): importing scipy.signal costs ~0.9 s of start-up.

    At the centre of a symmetric window the quadratic's slope is the linear fit's,
    Σ_j j·y_{k+j} / (dt Σ_j j²); the first and last half-windows take the slope of the
    quadratic fitted to the first and last full window.

    Args:
        values: Signal, shape (N,) or (N, n).
        length: Odd window length >= 3, at most N.
        dt: Sample period [s].

    Returns:
        The slopes [unit per s], the shape of ``values``.
    """
    half = length // 2
    offsets = np.arange(-half, half + 1, dtype=float)
    flat = values.reshape(values.shape[0], -1)
    slope = np.empty_like(flat)
    weights = offsets / (dt * float(np.sum(offsets * offsets)))
    for column in range(flat.shape[1]):
        slope[half : flat.shape[0] - half, column] = np.correlate(flat[:, column], weights, "valid")
    design = np.vander(offsets, 3, increasing=True)  # fit y = c0 + c1 j + c2 j²
    for window, rows in ((flat[:length], slice(0, half)), (flat[-length:], slice(-half, None))):
        c = np.linalg.lstsq(design, window, rcond=None)[0]
        at = offsets[:half] if rows.start == 0 else offsets[-half:]
        slope[rows] = (c[1][None, :] + 2.0 * c[2][None, :] * at[:, None]) / dt
    return slope.reshape(values.shape)


def _turns(values: np.ndarray, band: float) -> tuple[np.ndarray, np.ndarray]:
    """Where ``values`` has moved ``band`` back from its extreme since the previous turn.

    Returns:
        (confirmation indices, directions), +1 for a minimum (the signal turns upwards).
        The first direction reached is not a turn.
    """
    confirmed: list[int] = []
    directions: list[int] = []
    direction, high, low = 0, values[0], values[0]
    for k, value in enumerate(values):
        high, low = max(high, value), min(low, value)
        if direction >= 0 and value < high - band:
            if direction > 0:
                confirmed.append(k)
                directions.append(-1)
            direction, low = -1, value
        elif direction <= 0 and value > low + band:
            if direction < 0:
                confirmed.append(k)
                directions.append(1)
            direction, high = 1, value
    return np.array(confirmed, dtype=int), np.array(directions, dtype=int)


def _reversal_events(
    times: np.ndarray, values: np.ndarray, rate: np.ndarray, band: float
) -> Events:
    """:func:`reversals` on validated arrays: times, values and their rate, shape (N,)."""
    confirmed, directions = _turns(values, band)
    return Events(_leaving_times(times, rate, 0.0, confirmed, directions), directions)


def reversals(
    t: object,
    y: object,
    smoothing: float = REVERSAL_SMOOTHING,
    hysteresis: float = REVERSAL_HYSTERESIS,
) -> Events:
    """Reversals of one signal, confirmed by a move back from the extreme and timed by its rate.

    A reversal counts once the signal has moved ``hysteresis`` back from its
    extreme since the previous reversal (a move that noise and quantisation well
    below ``hysteresis`` cannot make), and is timed where the :func:`smoothed_rate`
    last left zero towards the new direction before that. So a smooth extremum is
    timed at the extremum, and a signal that holds still and then moves off is
    timed when it moves off: up to half the smoothing window early for a sharp
    start (the centred window sees it that soon), and a flat top of quantised
    samples longer than the window counts as a hold. The first direction reached
    is not a reversal.

    Args:
        t: Uniformly sampled times [s], shape (N,).
        y: Signal [deg], shape (N,).
        smoothing: Window of the rate [s], >= 0.
        hysteresis: Move back from the extreme that confirms a reversal [deg], >= 0.

    Returns:
        The reversals, direction +1 at a minimum (the signal turns upwards), −1 at a maximum.
    """
    times = checked_times(t)
    values = checked_samples("y", y, times.size)
    if values.shape[1] != 1:
        raise InputError(f"y: expected shape ({times.size},), got shape {np.shape(y)}")
    band = non_negative("hysteresis", hysteresis)
    rate = smoothed_rate(times, values, smoothing)
    return _reversal_events(times, values[:, 0], rate[:, 0], band)


def paired_delays(reference: Events, response: Events) -> np.ndarray:
    """Delay from each reference event to the nearest response event of the same direction [s].

    A pair counts only within half the shortest spacing of consecutive reference
    events (a quarter period for a sinusoid's reversals or crossings; no limit with
    a single reference event), so each response event answers at most one
    reference event; reference events without a partner are left out.

    Args:
        reference: Events of the desired signal.
        response: Events of the joint.

    Returns:
        Delays [s], positive when the joint is late, shape (k,), k <= reference events.
    """
    limit = 0.5 * np.min(np.diff(reference.times)) if reference.times.size > 1 else np.inf
    delays = []
    for time, direction in zip(reference.times, reference.directions, strict=True):
        candidates = response.times[response.directions == direction] - time
        if candidates.size:
            nearest = candidates[np.argmin(np.abs(candidates))]
            if abs(nearest) <= limit:
                delays.append(nearest)
    return np.asarray(delays, dtype=float)


def _delay_statistics(delays: list[np.ndarray]) -> EventDelays:
    """Mean, median and count of each joint's delays; NaN where a joint has none."""
    count = np.array([d.size for d in delays])
    mean = np.array([d.mean() if d.size else np.nan for d in delays])
    median = np.array([np.median(d) if d.size else np.nan for d in delays])
    return EventDelays(mean, median, count)


def reversal_dwell(
    t: object,
    eta: object,
    eta_des: object,
    smoothing: float = REVERSAL_SMOOTHING,
    hysteresis: float = REVERSAL_HYSTERESIS,
) -> EventDelays:
    """Reversal dwell: from each reversal of η_d to the joint's own reversal [s].

    Both signals' reversals are found by :func:`reversals` with the same settings,
    and each of η_d's is paired with the joint's nearest reversal of the same kind
    (:func:`paired_delays`). A pure delay τ gives τ; a joint that tracks but holds
    still for d after each reversal gives d, less up to half the smoothing window
    for a sharp start (see :func:`reversals`).

    Args:
        t: Uniformly sampled times [s], shape (N,).
        eta: Joint angles [deg], shape (N, n).
        eta_des: Desired angles [deg], shape (N, n).
        smoothing: Window of the rate [s], >= 0.
        hysteresis: Move back from the extreme that confirms a reversal [deg], >= 0.

    Returns:
        Statistics over η_d's reversals in the samples given; NaN for a joint where
        η_d does not reverse, or where the joint has no reversal of the same kind
        within a quarter period (for a sinusoid) of η_d's.
    """
    times = checked_times(t)
    actual, desired = checked_angle_pair(eta, eta_des, times.size)
    band = non_negative("hysteresis", hysteresis)
    actual_rate = smoothed_rate(times, actual, smoothing)
    desired_rate = smoothed_rate(times, desired, smoothing)
    delays = [
        paired_delays(
            _reversal_events(times, desired[:, joint], desired_rate[:, joint], band),
            _reversal_events(times, actual[:, joint], actual_rate[:, joint], band),
        )
        for joint in range(actual.shape[1])
    ]
    return _delay_statistics(delays)


def crossing_delay(
    t: object,
    eta: object,
    eta_des: object,
    level: object = None,
    hysteresis: float = CROSSING_HYSTERESIS,
) -> EventDelays:
    """Crossing delay: from each crossing of a level by η_d to the joint's crossing [s].

    Crossings are found by :func:`level_crossings` with the same level and band on
    both signals, and each of η_d's is paired with the joint's nearest crossing in
    the same direction (:func:`paired_delays`). For a sinusoid the level is its
    offset, where the reference moves fastest, so a hold at the reversals does not
    move the crossings; a pure delay τ gives τ.

    Args:
        t: Sample times [s], shape (N,).
        eta: Joint angles [deg], shape (N, n).
        eta_des: Desired angles [deg], shape (N, n).
        level: Crossed level per joint [deg], shape (n,); None for the midrange
            (max + min)/2 of η_d in the samples given (the offset over whole half periods).
        hysteresis: Half-width of the band around the level [deg], >= 0.

    Returns:
        Statistics over η_d's crossings in the samples given; NaN for a joint where
        η_d does not cross the band, or the joint has no crossing in the same
        direction within a quarter period (for a sinusoid) of η_d's.
    """
    times = checked_times(t)
    actual, desired = checked_angle_pair(eta, eta_des, times.size)
    n = actual.shape[1]
    if level is None:
        levels = 0.5 * (desired.max(axis=0) + desired.min(axis=0))
    else:
        levels = checked_per_joint("level", level, n)
    band = non_negative("hysteresis", hysteresis)
    delays = [
        paired_delays(
            _crossings(times, desired[:, joint], levels[joint], band),
            _crossings(times, actual[:, joint], levels[joint], band),
        )
        for joint in range(n)
    ]
    return _delay_statistics(delays)


def _departure_time(times: np.ndarray, values: np.ndarray, threshold: float) -> float:
    """First time |y − y_0| reaches ``threshold`` (interpolated) [s]; NaN if it never does."""
    distance = np.abs(values - values[0])
    beyond = np.flatnonzero(distance >= threshold)
    if not beyond.size:
        return np.nan
    k = beyond[0]
    fraction = (threshold - distance[k - 1]) / (distance[k] - distance[k - 1])
    return float(times[k - 1] + fraction * (times[k] - times[k - 1]))


def onset_delay(
    t: object, eta: object, eta_des: object, threshold: float = ONSET_THRESHOLD
) -> np.ndarray:
    """Onset delay: when the joint starts to move, less when η_d does [s], shape (n,).

    Each signal starts to move when it first lies ``threshold`` away from its own
    first sample. A pure delay τ of a reference that starts at the first sample
    gives τ. NaN for a joint where either signal never moves that far.

    Args:
        t: Sample times [s], shape (N,), from the start of the motion.
        eta: Joint angles [deg], shape (N, n).
        eta_des: Desired angles [deg], shape (N, n).
        threshold: Distance from the first sample [deg], > 0.
    """
    times = checked_times(t)
    actual, desired = checked_angle_pair(eta, eta_des, times.size)
    distance = positive("threshold", threshold)
    return np.array(
        [
            _departure_time(times, actual[:, j], distance)
            - _departure_time(times, desired[:, j], distance)
            for j in range(actual.shape[1])
        ]
    )
