"""Offline best fits of recorded signals on the Legendre basis over a time window.

The least-squares projection of a recorded signal h(t) (e.g. the true H of a run)
onto a basis over a window is the best any fixed coefficients P could do, so its
residual ε_m(t) = h − Pᵀφ is the irreducible approximation error of eq. 6a, the
smallest bound any ρ could be. Sampled uniformly, the discrete least squares is the
L2(dt) projection over the window. Two families of bases: the controllers' own
φ(sin ωt) (:func:`fit_time_basis`), and Legendre polynomials of the normalised joint
state (:func:`fit_state_basis`, Note 2 of the paper); :func:`sweep_time_basis` and
:func:`sweep_state_basis` sweep the order m and ω. The basis itself is the one the
controllers use, :mod:`uvms_dyn.legendre`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from uvms_dyn import legendre
from uvms_dyn.errors import InputError


class BestFit(NamedTuple):
    """A least-squares fit of a signal on a basis over a window.

    Attributes:
        t: Sample times of the window [s], shape (N_w,).
        coefficients: Best coefficients, shape (p, n): p basis columns, n signals
            (for the per-joint state basis, column i holds joint i's own coefficients).
        fitted: Pᵀφ at the window's samples, shape (N_w, n).
        residual: ε_m = signal − fitted, shape (N_w, n).
    """

    t: np.ndarray
    coefficients: np.ndarray
    fitted: np.ndarray
    residual: np.ndarray

    @property
    def rms(self) -> np.ndarray:
        """Root mean square of ε_m per signal, shape (n,)."""
        return np.sqrt(np.mean(self.residual**2, axis=0))

    @property
    def peak(self) -> np.ndarray:
        """Largest |ε_m| per signal, shape (n,): the smallest constant bound ρ over the window."""
        return np.max(np.abs(self.residual), axis=0)


class FitSweep(NamedTuple):
    """Best-fit errors over a grid of orders (and basis frequencies).

    Attributes:
        orders: Polynomial orders m, shape (n_m,).
        omegas: Basis frequencies ω [rad/s], shape (n_ω,) (one NaN for a state basis).
        rms: RMS of ε_m, shape (n_ω, n_m, n).
        peak: Largest |ε_m|, shape (n_ω, n_m, n).
    """

    orders: np.ndarray
    omegas: np.ndarray
    rms: np.ndarray
    peak: np.ndarray

    def best(self) -> tuple[int, int]:
        """Indices (of ω, of m) of the fit with the smallest RMS error averaged over signals."""
        w, m = np.unravel_index(np.argmin(self.rms.mean(axis=2)), self.rms.shape[:2])
        return int(w), int(m)


def window_mask(t: np.ndarray, window: tuple[float, float] | None = None) -> np.ndarray:
    """The samples of a time window, checked against the record.

    Args:
        t: Sample times [s], increasing, shape (N,).
        window: (start, end) [s], inclusive; None for the whole record.

    Returns:
        Boolean mask, shape (N,).

    Raises:
        InputError: the window is not start < end, lies (partly) outside
            [t[0], t[-1]], or holds fewer than two samples.
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise InputError(f"t: expected at least two sample times, got shape {t.shape}")
    if window is None:
        return np.ones(t.size, dtype=bool)
    start, end = (float(x) for x in window)
    slack = 1e-9 * max(1.0, abs(float(t[-1])))
    if not (math.isfinite(start) and math.isfinite(end) and start < end):
        raise InputError(f"window: expected (start, end) with start < end [s], got {window!r}")
    if start < t[0] - slack or end > t[-1] + slack:
        raise InputError(
            f"window: ({start:g}, {end:g}) s lies outside the record [{t[0]:g}, {t[-1]:g}] s"
        )
    mask = (t >= start - slack) & (t <= end + slack)
    if np.count_nonzero(mask) < 2:
        raise InputError(f"window: ({start:g}, {end:g}) s holds fewer than two samples")
    return mask


def least_squares(design: np.ndarray, signal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-norm least-squares coefficients of ``signal`` on the columns of ``design``.

    Args:
        design: Basis values at the samples, shape (N, p).
        signal: Signals, shape (N, n).

    Returns:
        (coefficients shape (p, n), fitted values shape (N, n)). Rank-deficient
        designs (a window where the basis columns are dependent) get the
        minimum-norm solution; the fitted values are still the projection.
    """
    coefficients, *_ = np.linalg.lstsq(design, signal, rcond=None)
    return coefficients, design @ coefficients


def _signal(signal: object, count: int) -> np.ndarray:
    array = np.asarray(signal, dtype=float)
    if array.ndim == 1:
        array = array[:, None]
    if array.ndim != 2 or array.shape[0] != count:
        raise InputError(f"signal: expected shape ({count},) or ({count}, n), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InputError("signal: contains NaN or inf samples")
    return array


def fit_time_basis(
    t: np.ndarray,
    signal: np.ndarray,
    m: int,
    omega: float,
    window: tuple[float, float] | None = None,
) -> BestFit:
    """Project a signal onto the controller's time basis φ(sin ωt) of order m.

    Args:
        t: Sample times [s], shape (N,).
        signal: h(t), shape (N,) or (N, n) (e.g. H_true of every joint [V]).
        m: Legendre order (m + 1 basis terms), >= 0.
        omega: Basis frequency ω [rad/s], > 0.
        window: (start, end) [s] of the fit; None for the whole record.

    Returns:
        The best fit over the window (coefficients shape (m+1, n)).

    Raises:
        InputError: bad order, ω, window or signal shape.
    """
    m = legendre.checked_order(m)
    if not (isinstance(omega, int | float | np.floating) and math.isfinite(omega) and omega > 0):
        raise InputError(f"omega: expected a finite basis frequency > 0 [rad/s], got {omega!r}")
    t = np.asarray(t, dtype=float)
    mask = window_mask(t, window)
    values = _signal(signal, t.size)[mask]
    design = legendre.basis(np.sin(omega * t[mask]), m)
    coefficients, fitted = least_squares(design, values)
    return BestFit(t[mask], coefficients, fitted, values - fitted)


def normalised(eta: np.ndarray, bounds: np.ndarray | None = None) -> np.ndarray:
    """Map angles onto [−1, 1] per joint: x = (2η − (high + low))/(high − low).

    Args:
        eta: Joint angles [deg], shape (N, n).
        bounds: (low, high) per joint [deg], shape (n, 2); default: the samples'
            own range, so that x fills [−1, 1].

    Returns:
        x, shape (N, n); 0 for a joint whose range is empty (it did not move).
    """
    eta = np.asarray(eta, dtype=float)
    if bounds is None:
        low, high = eta.min(axis=0), eta.max(axis=0)
    else:
        low, high = np.asarray(bounds, dtype=float).T
    span = high - low
    safe = np.where(span > 0.0, span, 1.0)
    return np.where(span > 0.0, (2.0 * eta - (high + low)) / safe, 0.0)


STATE_INPUTS = ("own", "own_state", "all")
"""State bases (x: normalised angles, v: normalised rates): ``own``: joint i's H on φ(x_i);
``own_state``: on the additive basis [1, φ₁..φ_m(x_i), φ₁..φ_m(v_i)] of its own angle and
rate; ``all``: every joint's H on [1, φ₁..φ_m(x_1), …, φ₁..φ_m(x_n)], all the angles."""


def fit_state_basis(
    t: np.ndarray,
    eta: np.ndarray,
    signal: np.ndarray,
    m: int,
    window: tuple[float, float] | None = None,
    inputs: str = "own",
    eta_dot: np.ndarray | None = None,
) -> BestFit:
    """Project a signal onto Legendre polynomials of the normalised joint state (Note 2).

    The paper feeds the basis with sin(ωt) because the state does not lie in
    [−1, 1]; normalising the angles (and rates) over the window
    (:func:`normalised`, each on its own range there) is the alternative, which
    makes Pᵀφ a map of the motion state instead of time.

    Args:
        t: Sample times [s], shape (N,).
        eta: Joint angles η [deg], shape (N, n).
        signal: h(t) per joint, shape (N, n) (same n as ``eta``).
        m: Legendre order, >= 0.
        window: (start, end) [s]; None for the whole record.
        inputs: One of :data:`STATE_INPUTS`.
        eta_dot: Joint rates η̇ [deg/s], shape (N, n); needed for ``own_state``.

    Returns:
        The best fit; coefficients shape (m+1, n) for ``own``, (1 + 2m, n) for
        ``own_state`` and (1 + n·m, n) for ``all``.

    Raises:
        InputError: bad order, window, inputs or shapes, or ``own_state`` without rates.
    """
    m = legendre.checked_order(m)
    if inputs not in STATE_INPUTS:
        raise InputError(f"inputs: {inputs!r} is not one of {list(STATE_INPUTS)}")
    t = np.asarray(t, dtype=float)
    mask = window_mask(t, window)
    values = _signal(signal, t.size)[mask]
    angles = _signal(eta, t.size)[mask]
    if angles.shape[1] != values.shape[1]:
        raise InputError(f"eta: {angles.shape[1]} joints but signal has {values.shape[1]} columns")
    x = normalised(angles)
    phi = legendre.basis(x, m)  # (N_w, n, m+1)
    if inputs == "own_state":
        if eta_dot is None:
            raise InputError("eta_dot: the 'own_state' basis needs the joint rates")
        rates = _signal(eta_dot, t.size)[mask]
        if rates.shape != angles.shape:
            raise InputError(f"eta_dot: shape {rates.shape}, expected {angles.shape}")
        phi = np.concatenate([phi, legendre.basis(normalised(rates), m)[:, :, 1:]], axis=2)
    if inputs == "all":
        design = np.concatenate(
            [np.ones((x.shape[0], 1)), phi[:, :, 1:].reshape(x.shape[0], -1)], axis=1
        )
        coefficients, fitted = least_squares(design, values)
        return BestFit(t[mask], coefficients, fitted, values - fitted)
    coefficients = np.empty((phi.shape[2], values.shape[1]))
    fitted = np.empty_like(values)
    for i in range(values.shape[1]):
        c, f = least_squares(phi[:, i, :], values[:, i : i + 1])
        coefficients[:, i], fitted[:, i] = c[:, 0], f[:, 0]
    return BestFit(t[mask], coefficients, fitted, values - fitted)


def _orders(orders: Sequence[int]) -> np.ndarray:
    values = [legendre.checked_order(m) for m in orders]
    if not values:
        raise InputError("orders: expected at least one polynomial order")
    return np.array(values, dtype=int)


def sweep_time_basis(
    t: np.ndarray,
    signal: np.ndarray,
    orders: Sequence[int],
    omegas: Sequence[float],
    window: tuple[float, float] | None = None,
) -> FitSweep:
    """Best-fit errors of :func:`fit_time_basis` for every (ω, m) pair.

    Args:
        t: Sample times [s], shape (N,).
        signal: h(t), shape (N,) or (N, n).
        orders: Orders m (each >= 0).
        omegas: Basis frequencies ω [rad/s] (each > 0).
        window: (start, end) [s]; None for the whole record.

    Returns:
        The sweep; rms and peak have shape (len(omegas), len(orders), n).
    """
    m_values = _orders(orders)
    fits = [[fit_time_basis(t, signal, int(m), float(w), window) for m in m_values] for w in omegas]
    return FitSweep(
        m_values,
        np.array(omegas, dtype=float),
        np.array([[fit.rms for fit in row] for row in fits]),
        np.array([[fit.peak for fit in row] for row in fits]),
    )


def sweep_state_basis(
    t: np.ndarray,
    eta: np.ndarray,
    signal: np.ndarray,
    orders: Sequence[int],
    window: tuple[float, float] | None = None,
    inputs: str = "own",
    eta_dot: np.ndarray | None = None,
) -> FitSweep:
    """Best-fit errors of :func:`fit_state_basis` for every order (``omegas`` is [NaN]).

    Args:
        t: Sample times [s], shape (N,).
        eta: Joint angles [deg], shape (N, n).
        signal: h(t) per joint, shape (N, n).
        orders: Orders m (each >= 0).
        window: (start, end) [s]; None for the whole record.
        inputs: One of :data:`STATE_INPUTS`.
        eta_dot: Joint rates η̇ [deg/s], shape (N, n) (for ``own_state``).

    Returns:
        The sweep; rms and peak have shape (1, len(orders), n).
    """
    m_values = _orders(orders)
    fits = [fit_state_basis(t, eta, signal, int(m), window, inputs, eta_dot) for m in m_values]
    return FitSweep(
        m_values,
        np.array([np.nan]),
        np.array([[fit.rms for fit in fits]]),
        np.array([[fit.peak for fit in fits]]),
    )
