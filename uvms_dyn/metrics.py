"""The paper's evaluation metrics as pure functions (formulas and windows in docs/metrics.md).

Every function takes sampled signals in paper units — time ``t`` [s], shape
(N,); joint angles [deg] or voltages [V], shape (N, n) with one column per
controlled joint — and returns one value per joint, shape (n,). Signals are
sampled at the controller period T_s; ``t`` must be strictly increasing.

Formulas (the paper states none; these are the project's readings):

* Overshoot [deg]: OS = max(0, max_t (η(t) − η_f)·sgn(η_f − η_0)), in degrees, not %.
* Steady-state error [deg]: mean of |η_f − η(t)| over the last ``window`` seconds
  (default 5 s); :func:`steady_state_offset` gives |η_f − mean η| over the same window.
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
  :func:`sddcv_rate` gives std(ΔU_k/T_s) [V/s].
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from uvms_dyn.errors import InputError
from uvms_dyn.validate import positive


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


def _angle_pair(eta: object, eta_des: object, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Return (η, η_d) as (N, n) float arrays of the same shape, N = ``count``."""
    actual = _samples("eta", eta, count)
    desired = _samples("eta_des", eta_des, count)
    if actual.shape != desired.shape:
        raise InputError(f"eta_des: expected shape {actual.shape}, got shape {desired.shape}")
    return actual, desired


def _uniform_step(times: np.ndarray, purpose: str) -> float:
    """Return the sample period [s] of uniformly sampled ``times``, else raise for ``purpose``."""
    steps = np.diff(times)
    dt = float(steps.mean())
    if np.max(np.abs(steps - dt)) > 1e-6 * dt:
        raise InputError(f"t: {purpose} needs uniformly sampled times")
    return dt


def _non_negative(name: str, value: float) -> float:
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
    dt = _uniform_step(times, "cross-correlation lag")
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
        cross = _correlation(x, y, shifts)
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


# --------------------------------------------------------------------------- event timing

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
    times = _time(t)
    values = _samples("y", y, times.size)
    if values.shape[1] != 1:
        raise InputError(f"y: expected shape ({times.size},), got shape {np.shape(y)}")
    if not np.isfinite(level):
        raise InputError(f"level: expected a finite number, got {level!r}")
    band = _non_negative("hysteresis", hysteresis)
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
    times = _time(t)
    dt = _uniform_step(times, "the smoothed rate")
    values = _samples("y", y, times.size)
    length = max(3, 2 * round(_non_negative("smoothing", smoothing) / (2.0 * dt)) + 1)
    if length > times.size:
        raise InputError(
            f"smoothing: a window of {smoothing:g} s ({length} samples) is longer than the "
            f"signal ({times.size} samples)"
        )
    return _savitzky_golay_slope(values, length, dt)


# The two numerical kernels below stand in for scipy.signal.correlate and
# scipy.signal.savgol_filter (tests hold them to those): importing scipy.signal costs ~0.9 s,
# most of the start-up of a short `uvms run`.


def _correlation(x: np.ndarray, y: np.ndarray, shifts: np.ndarray) -> np.ndarray:
    """Σ_i x[i]·y[i + k] for each shift k of ``shifts`` (>= 0), by FFT; x, y shape (N,)."""
    length = 1 << int(2 * x.size - 1).bit_length()
    spectrum = np.fft.rfft(y, length) * np.conj(np.fft.rfft(x, length))
    return np.fft.irfft(spectrum, length)[shifts]


def _savitzky_golay_slope(values: np.ndarray, length: int, dt: float) -> np.ndarray:
    """Slope of a least-squares quadratic over a centred window of ``length`` (odd) samples.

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
    times = _time(t)
    values = _samples("y", y, times.size)
    if values.shape[1] != 1:
        raise InputError(f"y: expected shape ({times.size},), got shape {np.shape(y)}")
    band = _non_negative("hysteresis", hysteresis)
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
    times = _time(t)
    actual, desired = _angle_pair(eta, eta_des, times.size)
    band = _non_negative("hysteresis", hysteresis)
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
    times = _time(t)
    actual, desired = _angle_pair(eta, eta_des, times.size)
    n = actual.shape[1]
    if level is None:
        levels = 0.5 * (desired.max(axis=0) + desired.min(axis=0))
    else:
        levels = _per_joint("level", level, n)
    band = _non_negative("hysteresis", hysteresis)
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
    times = _time(t)
    actual, desired = _angle_pair(eta, eta_des, times.size)
    distance = positive("threshold", threshold)
    return np.array(
        [
            _departure_time(times, actual[:, j], distance)
            - _departure_time(times, desired[:, j], distance)
            for j in range(actual.shape[1])
        ]
    )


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
    return sddcv(voltage) / positive("sample_period", sample_period)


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
        reversal_dwell: From η_d's reversals to the joint's [s] (:func:`reversal_dwell`).
        crossing_delay: From η_d's crossings of the offset to the joint's [s]
            (:func:`crossing_delay`).
        onset_delay: Delay of the start of the motion [s], shape (n,), over the whole
            record rather than the window (:func:`onset_delay`).
    """

    mate: np.ndarray
    sde: np.ndarray
    rmse: np.ndarray
    lag_time: np.ndarray
    lag_time_xcorr: np.ndarray
    reversal_dwell: EventDelays
    crossing_delay: EventDelays
    onset_delay: np.ndarray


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
    level: object = None,
) -> TrackingMetrics:
    """All tracking metrics over the window [start, end] [s] of one run.

    The lags use their functions' default settings. The cross-correlation lag is
    NaN when the window is not longer than a quarter period, and the reversal dwell
    when it is shorter than the rate's smoothing window. The onset delay is taken
    from the first sample of the record, whatever the window.

    Args:
        t: Sample times [s], shape (N,).
        eta: Joint angles [deg], shape (N, n).
        eta_des: Desired angles [deg], shape (N, n).
        period: Period T of the reference sinusoid [s].
        start: Window start [s]; None for the first sample.
        end: Window end [s]; None for the last sample.
        level: Level of the crossing delay [deg], shape (n,), the sinusoid's offset;
            None for the midrange of η_d in the window.
    """
    times = _time(t)
    whole_actual, whole_desired = _angle_pair(eta, eta_des, times.size)
    mask = window_mask(times, start, end)
    actual, desired, window_t = whole_actual[mask], whole_desired[mask], times[mask]
    error = desired - actual
    n = actual.shape[1]
    span, step = window_t[-1] - window_t[0], window_t[1] - window_t[0]
    xcorr = (
        lag_time_xcorr(window_t, actual, desired, period)
        if span > period / 4.0 + 2.0 * step
        else np.full(n, np.nan)
    )
    dwell = (
        reversal_dwell(window_t, actual, desired)
        if span >= REVERSAL_SMOOTHING + 2.0 * step
        else _delay_statistics([np.empty(0)] * n)
    )
    return TrackingMetrics(
        mate(error),
        sde(error),
        rmse(error),
        lag_time(window_t, actual, desired, period),
        xcorr,
        dwell,
        crossing_delay(window_t, actual, desired, level),
        onset_delay(times, whole_actual, whole_desired),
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


class RunDefinition(NamedTuple):
    """What the paper metrics of a run need to know besides its arrays.

    Attributes:
        kind: ``"step"`` or ``"sine"``.
        joints: The controlled joints' names, length n.
        control_period: T_s [s].
        window: (start, end) of the tracking and voltage metrics [s].
        steady_window: Final window of the steady-state error [s] (steps).
        initial: Step: η(0) [deg], shape (n,); None for a sine.
        target: Step: η_f [deg], shape (n,); None for a sine.
        period: Sine: its period [s]; None for a step.
        offset: Sine: its offset [deg], shape (n,); None for a step.
        sensor: Whether the measurements differ from the true angles (noise or quantisation).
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
    return {
        "mate_deg": tracking.mate.tolist(),
        "sde_deg": tracking.sde.tolist(),
        "rmse_deg": tracking.rmse.tolist(),
        "lag_time_s": tracking.lag_time.tolist(),
        "lag_time_xcorr_s": tracking.lag_time_xcorr.tolist(),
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
    paired), and the onset delay of the run. Both give the control-voltage metrics over the
    window (Table 5) and, where the controller reports Ĥ, the RMS of Ĥ − H_true over the
    window. The angle metrics are computed from the *measured* angles, as the pool's were;
    with a sensor in the loop (``run.sensor``) the same metrics of the true angles are
    added under ``"true_angles"``.

    Args:
        run: What the run was.
        arrays: The record's arrays ``t``, ``eta``, ``eta_measured``, ``eta_des``,
            ``eta_ddot``, ``U``, ``H_hat`` (shapes as in :mod:`uvms_dyn.experiment.record`).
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
    return out
