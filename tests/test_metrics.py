"""The paper's metrics on signals with known answers, and against python-control."""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uvms_dyn import metrics
from uvms_dyn.errors import InputError
from uvms_dyn.paper import paper_data


def second_order_step(zeta: float, omega_n: float, t: np.ndarray) -> np.ndarray:
    """Unit step response of ω_n²/(s² + 2ζω_n s + ω_n²), 0 < ζ < 1 (closed form)."""
    root = np.sqrt(1.0 - zeta**2)
    return 1.0 - np.exp(-zeta * omega_n * t) / root * np.sin(omega_n * root * t + np.arccos(zeta))


@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.8])
def test_overshoot_of_second_order_step_is_analytic(zeta):
    t = np.arange(0.0, 20.0, 1e-4)
    unit = second_order_step(zeta, 2.0, t)
    initial = np.array([45.0, 120.0])  # one step up by 70 deg, one down by 85 deg
    target = np.array([115.0, 35.0])
    eta = initial + np.outer(unit, target - initial)
    expected = np.abs(target - initial) * np.exp(-zeta * np.pi / np.sqrt(1.0 - zeta**2))
    np.testing.assert_allclose(metrics.overshoot(eta, initial, target), expected, rtol=1e-6)


@pytest.mark.parametrize(("zeta", "omega_n", "amplitude"), [(0.3, 1.0, 70.0), (0.6, 3.0, -72.0)])
def test_overshoot_agrees_with_python_control_step_info(zeta, omega_n, amplitude):
    system = amplitude * control.tf([omega_n**2], [1.0, 2.0 * zeta * omega_n, omega_n**2])
    t = np.linspace(0.0, 30.0, 30001)
    response = control.step_response(system, t)
    y = np.asarray(response.outputs).ravel()
    info = control.step_info(y, t, final_output=amplitude)
    ours = metrics.overshoot(y, [0.0], [amplitude])
    np.testing.assert_allclose(ours, info["Overshoot"] / 100.0 * abs(amplitude), rtol=1e-9)
    assert ours[0] > 0.0


def test_no_overshoot_for_overdamped_approach_and_for_undershoot():
    t = np.linspace(0.0, 10.0, 1001)
    rising = 10.0 * (1.0 - np.exp(-t))  # never reaches 10
    falling_short = 10.0 * (1.0 - np.exp(-t)) - 0.5 * np.sin(t) * np.exp(-t)
    eta = np.column_stack([rising, falling_short])
    np.testing.assert_array_equal(metrics.overshoot(eta, [0.0, 0.0], [10.0, 10.0]), [0.0, 0.0])


def test_steady_state_error_and_offset_of_offset_plus_ripple():
    t = np.arange(0.0, 30.0, 0.001)
    target = np.array([100.0, 10.0])
    ripple = 0.2 * np.sin(2.0 * np.pi * t)  # whole periods in the last 5 s
    eta = np.column_stack([target[0] + 0.05 + 0.0 * t, target[1] + ripple])
    # The last 5 s: [25, 30] holds 5 periods plus one sample.
    sse = metrics.steady_state_error(t, eta, target, window=5.0)
    np.testing.assert_allclose(sse, [0.05, 0.2 * 2.0 / np.pi], rtol=1e-3)
    offset = metrics.steady_state_offset(t, eta, target, window=5.0)
    np.testing.assert_allclose(offset, [0.05, 0.0], atol=1e-6)


def test_steady_state_error_uses_only_the_final_window():
    t = np.linspace(0.0, 20.0, 2001)
    eta = np.where(t < 14.0, 50.0, 10.0)[:, None]  # far away early, exactly on target late
    np.testing.assert_allclose(metrics.steady_state_error(t, eta, [10.0], window=5.0), [0.0])
    assert metrics.steady_state_error(t, eta, [10.0], window=7.0)[0] > 1.0


def test_final_window_is_the_window_of_the_steady_state_error():
    t = np.linspace(0.0, 20.0, 2001)
    assert metrics.final_window(t, 5.0) == (15.0, 20.0)
    eta = np.where(t < 15.0, 50.0, 10.0 + 0.25)[:, None]  # 0.25 off from t = 15 s on exactly
    np.testing.assert_allclose(metrics.steady_state_error(t, eta, [10.0], 5.0), [0.25], rtol=1e-12)


def test_mate_sde_rmse_of_biased_sine_error():
    t = np.arange(0.0, 100.0, 0.01)
    bias, amplitude = 0.4, 1.5
    error = (bias + amplitude * np.sin(2.0 * np.pi * t / 10.0))[:, None]  # 10 whole periods
    np.testing.assert_allclose(metrics.mate(error), [bias + amplitude], rtol=1e-9)
    np.testing.assert_allclose(metrics.sde(error), [amplitude / np.sqrt(2.0)], rtol=1e-9)
    np.testing.assert_allclose(
        metrics.rmse(error), [np.sqrt(bias**2 + amplitude**2 / 2.0)], rtol=1e-9
    )


@pytest.mark.parametrize("lag", [0.0, 3.0, 4.37, 5.5])
def test_lag_time_of_delayed_sine(lag):
    period = 100.0
    omega = 2.0 * np.pi / period
    t = np.arange(100.0, 300.0, 0.01)
    amplitude = np.array([50.0, 30.0, 50.0, 30.0])
    offset = np.array([90.0, 90.0, 120.0, 150.0])
    eta_des = offset + amplitude * np.sin(omega * t)[:, None]
    eta = offset + 0.97 * amplitude * np.sin(omega * (t - lag))[:, None]  # attenuated too
    np.testing.assert_allclose(metrics.lag_time(t, eta, eta_des, period), lag, atol=1e-9)
    np.testing.assert_allclose(metrics.lag_time_xcorr(t, eta, eta_des, period), lag, atol=2e-3)


def test_lag_time_sign_and_wrap():
    period = 10.0
    t = np.arange(0.0, 40.0, 0.005)
    desired = np.sin(2.0 * np.pi * t / period)[:, None]
    leading = np.sin(2.0 * np.pi * (t + 1.0) / period)[:, None]
    np.testing.assert_allclose(metrics.lag_time(t, leading, desired, period), [-1.0], atol=1e-9)
    # A lag of 0.7 periods wraps to a lead of 0.3 periods.
    late = np.sin(2.0 * np.pi * (t - 7.0) / period)[:, None]
    np.testing.assert_allclose(metrics.lag_time(t, late, desired, period), [-3.0], atol=1e-9)


def test_lag_time_is_robust_to_seeded_noise():
    rng = np.random.default_rng(5)
    period = 100.0
    t = np.arange(0.0, 200.0, 0.01)
    desired = 50.0 * np.sin(2.0 * np.pi * t / period)[:, None]
    actual = 50.0 * np.sin(2.0 * np.pi * (t - 3.0) / period)[:, None]
    noisy = actual + rng.normal(0.0, 0.5, actual.shape)
    np.testing.assert_allclose(metrics.lag_time(t, noisy, desired, period), [3.0], atol=0.02)


def test_voltage_sd_and_sddcv_of_alternating_signal():
    samples = 1001
    volts = 2.5 * (-1.0) ** np.arange(samples)  # odd length: mean 2.5/1001
    expected_sd = np.sqrt(2.5**2 - (2.5 / samples) ** 2)
    np.testing.assert_allclose(metrics.voltage_sd(volts[:, None]), [expected_sd], rtol=1e-12)
    # Differences alternate ±5 V, 1000 of them, mean 0.
    np.testing.assert_allclose(metrics.sddcv(volts[:, None]), [5.0], rtol=1e-12)
    np.testing.assert_allclose(metrics.sddcv_rate(volts[:, None], 0.01), [500.0], rtol=1e-12)


def test_voltage_sd_and_sddcv_of_ramp():
    samples = 400
    volts = (0.03 * np.arange(samples))[:, None]
    np.testing.assert_allclose(
        metrics.voltage_sd(volts), [0.03 * np.sqrt((samples**2 - 1) / 12.0)], rtol=1e-12
    )
    np.testing.assert_allclose(metrics.sddcv(volts), [0.0], atol=1e-14)


def test_saturated_marks_the_samples_at_each_joints_limit():
    volts = np.array([[40.0, -10.0], [-40.0, 10.0], [39.9, -10.0 * (1.0 - 1e-13)], [0.0, 12.0]])
    expected = [[True, True], [True, True], [False, True], [False, True]]
    np.testing.assert_array_equal(metrics.saturated(volts, [40.0, 10.0]), expected)


def test_voltage_metrics_window_and_sample_period():
    t = np.arange(0.0, 10.0, 0.02)
    volts = np.where(t < 5.0, 100.0 * (-1.0) ** np.arange(t.size), 1.0)[:, None]
    result = metrics.voltage_metrics(t, volts, start=5.0)
    np.testing.assert_allclose(result.sd, [0.0], atol=1e-12)
    np.testing.assert_allclose(result.sddcv, [0.0], atol=1e-12)
    assert result.sample_period == pytest.approx(0.02, rel=1e-9)


def test_tracking_metrics_window():
    period = 20.0
    t = np.arange(0.0, 60.0, 0.01)
    desired = 30.0 * np.sin(2.0 * np.pi * t / period)[:, None]
    actual = desired.copy()
    actual[t < 20.0] += 10.0  # transient outside the window
    result = metrics.tracking_metrics(t, actual, desired, period, start=20.0, end=60.0)
    np.testing.assert_allclose(result.mate, [0.0], atol=1e-12)
    np.testing.assert_allclose(result.lag_time, [0.0], atol=1e-9)
    assert metrics.tracking_metrics(t, actual, desired, period).mate[0] == pytest.approx(10.0)


@pytest.mark.parametrize(
    ("table", "metric"),
    [
        ("table2", "overshoot"),
        ("table2", "steady_state_error"),
        ("table3", "overshoot"),
        ("table4", "mate"),
        ("table4", "sde"),
        ("table5", "sd"),
        ("table5", "sddcv"),
    ],
)
def test_reduced_by_reproduces_the_papers_percentages(table, metric):
    """Our formula gives the paper's percentages within the rounding of its printed values."""
    row = paper_data()["tables"][table][metric]
    proposed, comparison = np.array(row["proposed"]), np.array(row["comparison"])
    decimals = max(len(repr(x).split(".")[1]) for x in row["proposed"] + row["comparison"])
    half_unit = 0.5 * 10.0**-decimals
    corners = [
        metrics.reduced_by(proposed + a * half_unit, comparison + b * half_unit)
        for a in (-1, 1)
        for b in (-1, 1)
    ]
    low, high = np.min(corners, axis=0), np.max(corners, axis=0)
    paper = np.array(row["reduced_percent"])
    assert np.all((low - 0.005 <= paper) & (paper <= high + 0.005)), (low, paper, high)
    np.testing.assert_allclose(metrics.reduced_by(proposed, comparison), paper, atol=0.1)


def test_reduced_by_zero_comparison_is_nan():
    assert np.isnan(metrics.reduced_by([1.0], [0.0])[0])


EVEN_T = np.arange(0.0, 5.0, 0.5)
EVEN_Y = np.column_stack([np.sin(EVEN_T), np.cos(EVEN_T)])
UNEVEN_T = np.array([0.0, 1.0, 3.0, 4.0])
UNEVEN_Y = np.zeros((4, 1))


@pytest.mark.parametrize(
    ("call", "fragment"),
    [
        (lambda: metrics.mate(np.zeros((0, 4))), "error: expected shape"),
        (lambda: metrics.overshoot(np.zeros((5, 4)), [0.0] * 3, [1.0] * 4), "initial"),
        (lambda: metrics.steady_state_error([0.0, 1.0, 1.0], np.zeros((3, 1)), [0.0]), "t:"),
        (lambda: metrics.steady_state_error([0.0, 1.0], np.zeros((3, 1)), [0.0]), "eta"),
        (lambda: metrics.sde(np.array([[np.nan], [1.0]])), "NaN"),
        (lambda: metrics.window_mask(np.arange(10.0), 20.0, 30.0), "fewer than 2"),
        (lambda: metrics.sddcv(np.zeros((2, 1))), "at least 3"),
        (lambda: metrics.saturated(np.zeros((5, 2)), [40.0]), "u_max: expected shape"),
        (lambda: metrics.sddcv_rate(np.zeros((5, 1)), 0.0), "sample_period"),
        (
            lambda: metrics.lag_time_xcorr(
                np.array([0.0, 1.0, 3.0]), np.zeros((3, 1)), np.zeros((3, 1)), 4.0
            ),
            "uniformly",
        ),
        (lambda: metrics.reversal_dwell(UNEVEN_T, UNEVEN_Y, UNEVEN_Y), "uniformly"),
        (lambda: metrics.reversal_dwell(EVEN_T, EVEN_Y, EVEN_Y, smoothing=-1.0), "smoothing"),
        (lambda: metrics.reversal_dwell(EVEN_T, EVEN_Y, EVEN_Y, smoothing=10.0), "smoothing"),
        (lambda: metrics.reversal_dwell(EVEN_T, EVEN_Y, EVEN_Y, hysteresis=-0.1), "hysteresis"),
        (lambda: metrics.reversal_dwell(EVEN_T, EVEN_Y, EVEN_Y[:, :1]), "eta_des"),
        (lambda: metrics.crossing_delay(EVEN_T, EVEN_Y, EVEN_Y, level=[0.0]), "level"),
        (lambda: metrics.crossing_delay(EVEN_T, EVEN_Y, EVEN_Y, hysteresis=np.nan), "hysteresis"),
        (lambda: metrics.crossing_delay(EVEN_T[:-1], EVEN_Y, EVEN_Y), "eta"),
        (lambda: metrics.onset_delay(EVEN_T, EVEN_Y, EVEN_Y, threshold=0.0), "threshold"),
        (lambda: metrics.level_crossings(EVEN_T, EVEN_Y, 0.0, 0.1), "y:"),
        (lambda: metrics.level_crossings(EVEN_T, EVEN_Y[:, 0], np.nan, 0.1), "level"),
        (lambda: metrics.reversals(EVEN_T, EVEN_Y[:, 0] * np.nan), "NaN"),
    ],
)
def test_bad_input_is_an_input_error(call, fragment):
    with pytest.raises(InputError, match=fragment):
        call()


# --------------------------------------------------------------------------- event-based lags

PERIOD = 100.0
OMEGA = 2.0 * np.pi / PERIOD
AMPLITUDE = np.array([50.0, 30.0, 50.0, 30.0])  # eq. 32
OFFSET = np.array([90.0, 90.0, 120.0, 150.0])


def eq32(t: np.ndarray) -> np.ndarray:
    """The reference of eq. 32 [deg], shape (N, 4)."""
    return OFFSET + AMPLITUDE * np.sin(OMEGA * t)[:, None]


def delayed(t: np.ndarray, tau: float) -> np.ndarray:
    """eq. 32 delayed by tau [s], at rest at the offset until tau [deg], shape (N, 4)."""
    return eq32(np.maximum(t - tau, 0.0))


def held_at_reversals(t: np.ndarray, dwell: float) -> np.ndarray:
    """eq. 32 tracked exactly except for a hold of ``dwell`` [s] at each reversal, then a jump.

    The reversals of eq. 32 are at t_r = T/4 + kT/2; the follower holds η_d(t_r) on
    [t_r, t_r + dwell) and is back on η_d from t_r + dwell on.
    """
    eta = eq32(t)
    for k in range(int(np.floor(t[-1] / (PERIOD / 2.0))) + 1):
        turn = PERIOD / 4.0 + k * PERIOD / 2.0
        held = (t >= turn) & (t < turn + dwell)
        eta[held] = eq32(np.array([turn]))[0]
    return eta


def sine_fit_lag_of_hold(dwell: float) -> float:
    """Sine-fit lag [s] of :func:`held_at_reversals` over whole periods, in closed form.

    The error e = η_d − η is A(cos θ − 1) on each hold after a maximum (θ = ω(t − t_r),
    0 ≤ θ ≤ δ = ω·dwell) and its mirror after each minimum, so the fundamental of η is
    (A − a_e) sin ωt − b_e cos ωt with a_e = (2A/π)(δ/2 + sin 2δ/4 − sin δ) and
    b_e = (2A/π)(1 − cos δ − sin²δ/2); its lag is atan2(b_e, A − a_e)/ω for every A.
    """
    delta = OMEGA * dwell
    a_e = 2.0 / np.pi * (delta / 2.0 + np.sin(2.0 * delta) / 4.0 - np.sin(delta))
    b_e = 2.0 / np.pi * (1.0 - np.cos(delta) - np.sin(delta) ** 2 / 2.0)
    return float(np.arctan2(b_e, 1.0 - a_e) / OMEGA)


WINDOW_T = np.arange(100.0, 300.0 + 0.005, 0.01)  # the paper_sine window, T_s = 10 ms
"""Two whole periods: reversals at 125, 175, 225, 275 s, crossings at 150, 200, 250 s."""


@pytest.mark.parametrize("tau", [0.0, 3.0, 4.37])
def test_every_lag_of_a_pure_delay_is_the_delay(tau):
    t = WINDOW_T
    eta, eta_des = delayed(t, tau), eq32(t)
    np.testing.assert_allclose(metrics.lag_time(t, eta, eta_des, PERIOD), tau, atol=1e-9)
    np.testing.assert_allclose(metrics.lag_time_xcorr(t, eta, eta_des, PERIOD), tau, atol=2e-3)
    dwell = metrics.reversal_dwell(t, eta, eta_des)
    np.testing.assert_allclose(dwell.mean, tau, atol=1e-4)
    np.testing.assert_allclose(dwell.median, tau, atol=1e-4)
    np.testing.assert_array_equal(dwell.count, 4)
    crossing = metrics.crossing_delay(t, eta, eta_des, OFFSET)
    np.testing.assert_allclose(crossing.mean, tau, atol=1e-6)
    np.testing.assert_array_equal(crossing.count, 3)
    # The largest error of a pure delay, the relation the paper's Table 4 contradicts.
    np.testing.assert_allclose(
        metrics.mate(eta_des - eta), 2.0 * AMPLITUDE * np.sin(np.pi * tau / PERIOD), rtol=1e-6
    )


@pytest.mark.parametrize("tau", [0.5, 3.0])
def test_onset_delay_of_a_delayed_start_is_the_delay(tau):
    t = np.arange(0.0, 20.0, 0.01)
    np.testing.assert_allclose(metrics.onset_delay(t, delayed(t, tau), eq32(t)), tau, atol=1e-6)


@pytest.mark.parametrize("dwell", [3.0, 4.4])
def test_a_hold_at_each_reversal_is_a_dwell_without_phase_delay(dwell):
    t, step = WINDOW_T, 0.01
    eta, eta_des = held_at_reversals(t, dwell), eq32(t)
    # The central difference (smoothing 0) sees the jump one sample early, and the last held
    # sample is one before t_r + dwell: within two samples of the dwell.
    sharp = metrics.reversal_dwell(t, eta, eta_des, smoothing=0.0)
    np.testing.assert_allclose(sharp.mean, dwell, atol=2.0 * step)
    # A centred window of length w sees the jump w/2 early.
    smooth = metrics.reversal_dwell(t, eta, eta_des)
    expected = dwell - metrics.REVERSAL_SMOOTHING / 2.0
    np.testing.assert_allclose(smooth.mean, expected, atol=2.0 * step)
    np.testing.assert_array_equal(smooth.count, 4)
    # Mid-swing the follower is on the reference: no crossing delay.
    np.testing.assert_allclose(metrics.crossing_delay(t, eta, eta_des, OFFSET).mean, 0.0, atol=1e-9)
    # The sine fit barely sees the holds; the discrete fit differs from the integral by O(T_s).
    np.testing.assert_allclose(
        metrics.lag_time(t, eta, eta_des, PERIOD), sine_fit_lag_of_hold(dwell), atol=1e-4
    )
    assert sine_fit_lag_of_hold(dwell) < 0.01


def noisy_and_quantised(eta: np.ndarray, seed: int, noise: float, quantum: float) -> np.ndarray:
    """η plus seeded white noise of SD ``noise`` [deg], rounded to multiples of ``quantum``."""
    rng = np.random.default_rng(seed)
    return quantum * np.round((eta + rng.normal(0.0, noise, eta.shape)) / quantum)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_lags_of_a_pure_delay_are_robust_to_noise_and_quantisation(seed):
    t, tau = WINDOW_T, 3.0
    eta = noisy_and_quantised(delayed(t, tau), seed, noise=0.05, quantum=0.05)
    eta_des = eq32(t)
    dwell = metrics.reversal_dwell(t, eta, eta_des)
    np.testing.assert_array_equal(dwell.count, 4)  # no reversal added or lost
    np.testing.assert_allclose(dwell.mean, tau, atol=0.15)
    crossing = metrics.crossing_delay(t, eta, eta_des, OFFSET)
    np.testing.assert_array_equal(crossing.count, 3)
    np.testing.assert_allclose(crossing.mean, tau, atol=0.05)
    np.testing.assert_allclose(metrics.lag_time(t, eta, eta_des, PERIOD), tau, atol=2e-3)
    np.testing.assert_allclose(metrics.lag_time_xcorr(t, eta, eta_des, PERIOD), tau, atol=3e-3)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_dwell_of_a_hold_is_robust_to_noise_and_quantisation(seed):
    t, dwell = WINDOW_T, 3.0
    eta = noisy_and_quantised(held_at_reversals(t, dwell), seed, noise=0.05, quantum=0.05)
    result = metrics.reversal_dwell(t, eta, eq32(t))
    np.testing.assert_array_equal(result.count, 4)
    # On a noisy hold the rate's last zero crossing wanders by up to about half a window.
    expected = dwell - metrics.REVERSAL_SMOOTHING / 2.0
    np.testing.assert_allclose(result.median, expected, atol=0.4)
    np.testing.assert_allclose(metrics.crossing_delay(t, eta, eq32(t), OFFSET).mean, 0.0, atol=0.05)


def test_a_window_longer_than_a_quantised_flat_top_times_the_extremum():
    t, tau, quantum = WINDOW_T, 3.0, 0.1
    eta = quantum * np.round(delayed(t, tau) / quantum)
    # Flat tops last up to 2·sqrt(2q/(Aω²)) = 2.0 s (A = 50°) and 2.6 s (A = 30°).
    result = metrics.reversal_dwell(t, eta, eq32(t), smoothing=3.0)
    np.testing.assert_allclose(result.mean, tau, atol=0.02)


def test_lags_are_nan_where_the_window_holds_no_event():
    t = np.arange(100.0, 300.0, 0.01)
    eta, eta_des = delayed(t, 3.0), eq32(t)
    # [100, 120] s: η_d rises from the offset towards its maximum at 125 s.
    result = metrics.tracking_metrics(t, eta, eta_des, PERIOD, 100.0, 120.0, level=OFFSET)
    for delays in (result.reversal_dwell, result.crossing_delay):
        assert np.all(np.isnan(delays.mean)) and np.all(np.isnan(delays.median))
        np.testing.assert_array_equal(delays.count, 0)
    # A joint that never moves has no reversal to pair with η_d's.
    still = np.full_like(eta, 100.0)
    assert np.all(np.isnan(metrics.reversal_dwell(t, still, eta_des).mean))
    assert np.all(np.isnan(metrics.onset_delay(t, still, eta_des)))


@settings(max_examples=15, deadline=None)
@given(
    fraction=st.floats(0.0, 0.2),
    amplitude=st.floats(5.0, 80.0),
    period=st.floats(20.0, 100.0),
)
def test_event_lags_of_any_pure_delay_are_the_delay(fraction, amplitude, period):
    """Any delay up to a fifth of a period (pairs are sought within a quarter period)."""
    tau, omega = fraction * period, 2.0 * np.pi / period
    t = np.arange(period, 3.0 * period, 0.01)  # two whole periods after one
    eta_des = (100.0 + amplitude * np.sin(omega * t))[:, None]
    eta = (100.0 + amplitude * np.sin(omega * (t - tau)))[:, None]
    dwell = metrics.reversal_dwell(t, eta, eta_des)
    np.testing.assert_allclose(dwell.mean, tau, atol=1e-3)
    assert dwell.count[0] >= 3
    crossing = metrics.crossing_delay(t, eta, eta_des, [100.0])
    np.testing.assert_allclose(crossing.mean, tau, atol=1e-3)
    assert crossing.count[0] >= 2


def test_smoothed_rate_of_a_sine_is_its_least_squares_slope():
    t = np.arange(0.0, 50.0, 0.01)
    omega = np.array([0.3, 2.0])
    y = np.array([30.0, 5.0]) * np.sin(omega * t[:, None])
    derivative = np.array([30.0, 5.0]) * omega * np.cos(omega * t[:, None])
    # A 1 s window holds the 101 samples s_i = −0.5 … 0.5 s; the least-squares slope of
    # sin ω(t + s_i) over them is ω cos ωt · Σ s_i sin(ω s_i) / (ω Σ s_i²).
    offsets = np.arange(-50, 51) * 0.01
    factor = (offsets @ np.sin(np.outer(offsets, omega))) / (omega * (offsets @ offsets))
    inner = slice(50, -50)  # away from the first and last half windows
    rate = metrics.smoothed_rate(t, y, smoothing=1.0)
    np.testing.assert_allclose(rate[inner], (factor * derivative)[inner], rtol=0, atol=1e-9)
    assert np.max(np.abs(rate - derivative)[inner, 1]) > 0.5  # the window is felt at ω = 2
    # The central difference: ω cos ωt · sin(ωΔt)/(ωΔt).
    central = metrics.smoothed_rate(t, y, smoothing=0.0)[1:-1]
    expected = derivative * np.sin(omega * 0.01) / (omega * 0.01)
    np.testing.assert_allclose(central, expected[1:-1], rtol=0, atol=1e-9)


def test_level_crossings_hysteresis_and_timing():
    t = np.arange(0.0, 10.0, 0.1)
    # Up through 0 at 2.5 s; a wiggle inside the band at 4.0-4.4 s; down through 0 at
    # 6.05 s; resting on the level over 8.0-8.2 s, then up.
    corners = [0, 2, 3, 3.9, 4.0, 4.4, 4.5, 5.5, 6.0, 6.1, 7.0, 7.9, 8.0, 8.2, 8.3, 10]
    values = [-2, -2, 2, 2, 0.3, 0.3, 2, 2, 0.1, -0.1, -2, -2, 0, 0, 1, 1]
    y = np.interp(t, corners, values)
    y[40:45] = [0.3, -0.3, 0.3, -0.3, 0.3]
    events = metrics.level_crossings(t, y, 0.0, 0.5)
    np.testing.assert_array_equal(events.directions, [1, -1, 1])
    np.testing.assert_allclose(events.times, [2.5, 6.05, 8.2], atol=1e-9)
    # Without a band every wiggle counts.
    assert metrics.level_crossings(t, y, 0.0, 0.0).times.size == 7


def test_reversals_of_a_triangle_wave_are_its_corners():
    t = np.arange(0.0, 40.0, 0.01)
    y = 10.0 * np.abs(((t - 5.0) / 10.0) % 2.0 - 1.0)  # maxima at 5, 25 s, minima at 15, 35 s
    events = metrics.reversals(t, y, smoothing=0.5, hysteresis=1.0)
    np.testing.assert_array_equal(events.directions, [-1, 1, -1, 1])
    np.testing.assert_allclose(events.times, [5.0, 15.0, 25.0, 35.0], atol=1e-9)


def test_paired_delays_pair_same_directions_within_half_the_spacing():
    reference = metrics.Events(np.array([10.0, 20.0, 30.0]), np.array([1, -1, 1]))
    response = metrics.Events(np.array([12.0, 16.0, 26.0, 41.0]), np.array([1, -1, -1, 1]))
    # 10 → 12 (+2); 20 → 16 (−4; 26 is +6, farther); 30 → 41 is beyond 5 s: left out.
    np.testing.assert_allclose(metrics.paired_delays(reference, response), [2.0, -4.0])


def test_run_metrics_adds_the_event_lags_beside_the_unchanged_keys():
    t = np.arange(0.0, 300.0 + 0.005, 0.01)
    eta, eta_des = delayed(t, 3.0), eq32(t)
    n = eta.shape[1]
    run = metrics.RunDefinition(
        kind="sine", joints=("a", "b", "c", "d"), control_period=0.01, window=(100.0, 300.0),
        steady_window=5.0, period=PERIOD, offset=OFFSET,
    )  # fmt: skip
    arrays = {
        "t": t, "eta": eta, "eta_measured": eta, "eta_des": eta_des,
        "eta_ddot": np.zeros((t.size, n)),
        "U": np.sin(t)[:, None] * np.ones(n), "H_hat": np.full((t.size, n), np.nan),
    }  # fmt: skip
    out = metrics.run_metrics(run, arrays)
    window = (t >= 100.0 - 1e-9) & (t <= 300.0 + 1e-9)
    error = eta_des[window] - eta[window]
    np.testing.assert_allclose(out["mate_deg"], metrics.mate(error), rtol=0, atol=0)
    np.testing.assert_allclose(out["sde_deg"], metrics.sde(error), rtol=0, atol=0)
    lag = metrics.lag_time(t[window], eta[window], eta_des[window], PERIOD)
    np.testing.assert_allclose(out["lag_time_s"], lag, rtol=0, atol=0)
    for key in ("reversal_dwell_s", "reversal_dwell_median_s", "crossing_delay_s",
                "crossing_delay_median_s", "onset_delay_s"):  # fmt: skip
        np.testing.assert_allclose(out[key], 3.0, atol=1e-4, err_msg=key)
    assert out["reversal_count"] == [4] * n and out["crossing_count"] == [3] * n


def test_a_table_run_gets_the_tracking_metrics_but_the_lags_that_need_a_period():
    """A recorded table has no period: no sine-fit or cross-correlation lag; the rest as a sine.

    Over two whole periods of eq. 32 the midrange of η_d is the offset, so the table's
    crossing level is the sine's and every metric they share agrees.
    """
    t = np.arange(0.0, 300.0 + 0.005, 0.01)
    eta, eta_des = delayed(t, 3.0), eq32(t)
    n = eta.shape[1]
    arrays = {
        "t": t, "eta": eta, "eta_measured": eta, "eta_des": eta_des,
        "eta_ddot": np.zeros((t.size, n)),
        "U": np.sin(t)[:, None] * np.ones(n), "H_hat": np.full((t.size, n), np.nan),
    }  # fmt: skip
    common = {"joints": ("a", "b", "c", "d"), "control_period": 0.01,
              "window": (100.0, 300.0), "steady_window": 5.0}  # fmt: skip
    sine = metrics.run_metrics(
        metrics.RunDefinition(kind="sine", period=PERIOD, offset=OFFSET, **common), arrays
    )
    table = metrics.run_metrics(metrics.RunDefinition(kind="table", **common), arrays)
    assert table["kind"] == "table"
    assert set(sine) - set(table) == {"lag_time_s", "lag_time_xcorr_s"}
    for key in set(table) - {"kind", "joints", "window_s"}:
        np.testing.assert_allclose(table[key], sine[key], rtol=1e-9, atol=1e-9, err_msg=key)
    np.testing.assert_allclose(table["crossing_delay_s"], 3.0, atol=1e-4)


@pytest.mark.parametrize(("samples", "length"), [(7, 7), (50, 3), (301, 11), (1000, 101)])
def test_the_smoothed_slope_is_scipys_savitzky_golay_derivative(samples, length):
    from scipy import signal

    y = np.cumsum(np.random.default_rng(samples).normal(size=(samples, 4)), axis=0)
    ours = metrics.events._savitzky_golay_slope(y, length, 0.01)
    theirs = signal.savgol_filter(y, length, 2, deriv=1, delta=0.01, axis=0, mode="interp")
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12 * np.abs(theirs).max())


def test_the_fft_correlation_is_scipys():
    from scipy import signal

    rng = np.random.default_rng(5)
    x, y, shifts = rng.normal(size=500), rng.normal(size=500), np.arange(120)
    theirs = signal.correlate(y, x, mode="full", method="fft")[499 + shifts]
    ours = metrics.tracking._correlation(x, y, shifts)
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)
