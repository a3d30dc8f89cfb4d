"""Offline best fits (analysis.fits): exact in the span, projection residuals, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import eval_legendre

from uvms_dyn.analysis import fits
from uvms_dyn.errors import InputError

OMEGA = 0.2
PERIOD = 2 * np.pi / OMEGA


def uniform_periods(periods: int, per_period: int) -> np.ndarray:
    """Uniform samples over whole periods of sin(ωt), endpoint excluded (even count per period)."""
    return np.arange(periods * per_period) * (PERIOD / per_period)


def legendre_design(x: np.ndarray, m: int) -> np.ndarray:
    return np.stack([eval_legendre(k, x) for k in range(m + 1)], axis=-1)


def test_signal_in_the_span_is_recovered_exactly():
    t = np.linspace(0.0, 100.0, 10001)
    rng = np.random.default_rng(3)
    m = 7
    coefficients = rng.normal(size=(m + 1, 3))
    signal = legendre_design(np.sin(OMEGA * t), m) @ coefficients
    fit = fits.fit_time_basis(t, signal, m, OMEGA)
    assert np.abs(fit.residual).max() <= 1e-10
    np.testing.assert_allclose(fit.coefficients, coefficients, rtol=0, atol=1e-8)
    np.testing.assert_array_equal(fit.t, t)


def test_out_of_span_component_leaves_exactly_its_own_residual():
    """cos(ωt) is odd under ωt → π − ωt, every function of sin(ωt) is even: over whole periods
    sampled symmetrically its projection is 0, so the residual is cos(ωt) itself."""
    t = uniform_periods(3, 1000)
    rng = np.random.default_rng(4)
    m = 6
    inside = legendre_design(np.sin(OMEGA * t), m) @ rng.normal(size=m + 1)
    outside = 0.7 * np.cos(OMEGA * t)
    fit = fits.fit_time_basis(t, inside + outside, m, OMEGA)
    np.testing.assert_allclose(fit.residual[:, 0], outside, rtol=0, atol=1e-10)
    np.testing.assert_allclose(fit.fitted[:, 0], inside, rtol=0, atol=1e-10)


def test_residual_of_a_sum_is_the_residual_of_the_out_of_span_part():
    t = np.linspace(3.0, 57.0, 5401)
    rng = np.random.default_rng(5)
    m, window = 5, (10.0, 50.0)
    mask = (t >= 10.0) & (t <= 50.0)
    design = legendre_design(np.sin(OMEGA * t[mask]), m)
    inside = legendre_design(np.sin(OMEGA * t), m) @ rng.normal(size=m + 1)
    outside = np.cos(0.37 * t) + 0.2 * t
    # The projection residual of the out-of-span part, by the normal equations.
    c = np.linalg.solve(design.T @ design, design.T @ outside[mask])
    expected = outside[mask] - design @ c
    fit = fits.fit_time_basis(t, inside + outside, m, OMEGA, window)
    np.testing.assert_allclose(fit.residual[:, 0], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(design.T @ fit.residual[:, 0], 0.0, atol=1e-7)
    assert fit.rms[0] == pytest.approx(np.sqrt(np.mean(expected**2)), rel=1e-9)
    assert fit.peak[0] == pytest.approx(np.abs(expected).max(), rel=1e-9)


def test_sweep_errors_do_not_grow_with_the_order():
    t = np.linspace(0.0, 80.0, 4001)
    signal = np.stack([np.sign(np.sin(0.3 * t)), np.exp(np.cos(0.05 * t))], axis=1)
    sweep = fits.sweep_time_basis(t, signal, range(0, 9), [0.1, 0.2], (5.0, 75.0))
    assert sweep.rms.shape == (2, 9, 2) and sweep.peak.shape == (2, 9, 2)
    assert np.all(np.diff(sweep.rms, axis=1) <= 1e-12)
    single = fits.fit_time_basis(t, signal, 4, 0.2, (5.0, 75.0))
    np.testing.assert_allclose(sweep.rms[1, 4], single.rms, rtol=1e-12)
    w, m = sweep.best()
    assert sweep.rms[w, m].mean() == sweep.rms.mean(axis=2).min()


def test_state_basis_recovers_a_polynomial_of_the_own_angle():
    t = np.linspace(0.0, 50.0, 2001)
    eta = np.stack([40.0 + 30.0 * np.sin(0.1 * t), 100.0 + 20.0 * np.cos(0.23 * t)], axis=1)
    x = fits.normalised(eta)
    assert np.allclose(x.min(axis=0), -1.0) and np.allclose(x.max(axis=0), 1.0)
    signal = np.stack([x[:, 0] ** 3 - 2.0 * x[:, 0], 0.5 + x[:, 1] ** 2], axis=1)
    fit = fits.fit_state_basis(t, eta, signal, 3)
    assert np.abs(fit.residual).max() <= 1e-10
    # A dependence on the other joint's angle is outside the 'own' basis, inside 'all'.
    coupled = signal + np.stack([x[:, 1] ** 2, x[:, 0]], axis=1)
    assert fits.fit_state_basis(t, eta, coupled, 3, inputs="own").rms.min() > 0.05
    assert (
        np.abs(fits.fit_state_basis(t, eta, coupled, 3, inputs="all").residual).max() <= 1e-10
    )
    sweep = fits.sweep_state_basis(t, eta, coupled, [1, 2, 3], inputs="all")
    assert sweep.rms.shape == (1, 3, 2) and np.isnan(sweep.omegas).all()


def test_normalised_with_bounds_and_a_joint_that_did_not_move():
    eta = np.array([[10.0, 5.0], [20.0, 5.0], [30.0, 5.0]])
    np.testing.assert_allclose(fits.normalised(eta)[:, 0], [-1.0, 0.0, 1.0])
    np.testing.assert_array_equal(fits.normalised(eta)[:, 1], 0.0)
    bounds = np.array([[0.0, 40.0], [0.0, 10.0]])
    np.testing.assert_allclose(
        fits.normalised(eta, bounds), [[-0.5, 0.0], [0.0, 0.0], [0.5, 0.0]]
    )


@pytest.mark.parametrize("m", [-1, 2.5])
def test_negative_or_fractional_order_is_rejected(m):
    t = np.linspace(0.0, 10.0, 11)
    with pytest.raises(InputError, match="m: expected an integer polynomial order"):
        fits.fit_time_basis(t, np.sin(t), m, OMEGA)
    with pytest.raises(InputError, match="m: expected an integer polynomial order"):
        fits.sweep_state_basis(t, t[:, None], np.sin(t), [2, m])


@pytest.mark.parametrize(
    ("window", "message"),
    [
        ((-1.0, 5.0), r"window: \(-1, 5\) s lies outside the record \[0, 10\] s"),
        ((2.0, 12.0), r"lies outside the record"),
        ((6.0, 4.0), r"start < end"),
        ((4.01, 4.02), r"fewer than two samples"),
    ],
)
def test_window_outside_the_record_is_rejected(window, message):
    t = np.linspace(0.0, 10.0, 11)
    with pytest.raises(InputError, match=message):
        fits.fit_time_basis(t, np.sin(t), 2, OMEGA, window)


T11 = np.linspace(0.0, 10.0, 11)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: fits.fit_time_basis(T11, np.sin(T11), 2, 0.0),
         "omega: expected a finite basis frequency > 0"),
        (lambda: fits.fit_time_basis(T11, np.ones(10), 2, OMEGA),
         r"signal: expected shape \(11,\) or \(11, n\)"),
        (lambda: fits.fit_time_basis(T11, np.full(11, np.nan), 2, OMEGA), "signal: contains NaN"),
        (lambda: fits.fit_state_basis(T11, T11[:, None], np.sin(T11), 2, inputs="both"),
         "inputs: 'both' is not one of"),
        (lambda: fits.fit_state_basis(T11, np.ones((11, 2)), np.sin(T11), 2),
         "eta: 2 joints but signal has 1 columns"),
        (lambda: fits.sweep_time_basis(T11, np.sin(T11), [], [OMEGA]),
         "orders: expected at least one"),
    ],
)  # fmt: skip
def test_other_bad_arguments_are_rejected(call, message):
    with pytest.raises(InputError, match=message):
        call()


def independent_fit(design: np.ndarray, signal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """numpy's minimum-norm least squares on one design: the reference of the nested fits."""
    coefficients, *_ = np.linalg.lstsq(design, signal, rcond=None)
    return coefficients, signal - design @ coefficients


def state_design(x: np.ndarray, v: np.ndarray, m: int, inputs: str, joint: int) -> np.ndarray:
    """The documented state designs, column by column from scipy's Legendre polynomials."""
    if inputs == "own":
        return legendre_design(x[:, joint], m)
    if inputs == "own_state":
        columns = [legendre_design(x[:, joint], m), legendre_design(v[:, joint], m)[:, 1:]]
        return np.concatenate(columns, axis=1)
    columns = [np.ones((x.shape[0], 1))] + [legendre_design(x[:, j], m)[:, 1:] for j in range(2)]
    return np.concatenate(columns, axis=1)


def test_nested_fits_of_every_order_equal_independent_fits():
    t = np.linspace(0.0, 120.0, 6001)
    window = (10.0, 110.0)
    mask = (t >= 10.0) & (t <= 110.0)
    eta = np.stack([30.0 * np.sin(0.21 * t) + 5.0, 20.0 * np.cos(0.13 * t + 0.4)], axis=1)
    eta_dot = np.gradient(eta, t, axis=0)
    signal = np.stack([np.exp(np.sin(0.17 * t)), np.tanh(np.cos(0.3 * t)) + 0.01 * t], axis=1)
    orders = [5, 1, 8, 3]
    sweep = fits.sweep_time_basis(t, signal, orders, [0.2, 0.5], window)
    for w, omega in enumerate([0.2, 0.5]):
        for k, m in enumerate(orders):
            _, residual = independent_fit(legendre_design(np.sin(omega * t[mask]), m), signal[mask])
            np.testing.assert_allclose(sweep.rms[w, k], np.sqrt(np.mean(residual**2, axis=0)),
                                       rtol=1e-10)  # fmt: skip
            np.testing.assert_allclose(sweep.peak[w, k], np.abs(residual).max(axis=0), rtol=1e-10)
    x, v = fits.normalised(eta[mask]), fits.normalised(eta_dot[mask])
    for inputs in fits.STATE_INPUTS:
        sweep = fits.sweep_state_basis(t, eta, signal, orders, window, inputs, eta_dot)
        for k, m in enumerate(orders):
            single = fits.fit_state_basis(t, eta, signal, m, window, inputs, eta_dot)
            for i in range(2):
                c, residual = independent_fit(state_design(x, v, m, inputs, i), signal[mask, i])
                scale = np.abs(c).max()
                np.testing.assert_allclose(single.coefficients[:, i], c, rtol=0, atol=1e-10 * scale)
                np.testing.assert_allclose(single.residual[:, i], residual, rtol=0, atol=1e-12)
                assert sweep.rms[0, k, i] == pytest.approx(np.sqrt(np.mean(residual**2)), rel=1e-10)
                assert sweep.peak[0, k, i] == pytest.approx(np.abs(residual).max(), rel=1e-10)


def test_nested_fits_of_dependent_columns_are_the_minimum_norm_projections():
    rng = np.random.default_rng(8)
    base = rng.normal(size=(400, 3))
    design = np.column_stack([base, base[:, 0] - 2.0 * base[:, 2], rng.normal(size=400)])
    signal = rng.normal(size=(400, 2))
    for (c, fitted), p in zip(fits.nested_least_squares(design, signal, [2, 4, 5]), [2, 4, 5],
                              strict=True):  # fmt: skip
        expected, residual = independent_fit(design[:, :p], signal)
        np.testing.assert_allclose(c, expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(signal - fitted, residual, rtol=0, atol=1e-12)
