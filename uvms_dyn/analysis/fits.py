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

The bases of lower orders are leading column blocks of the higher ones (the state bases
with their columns ordered by polynomial degree), so a sweep over the orders factorises
only the largest design, once (:func:`nested_least_squares`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import scipy.linalg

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


def nested_least_squares(
    design: np.ndarray, signal: np.ndarray, sizes: Sequence[int]
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Minimum-norm least squares of ``signal`` on every leading column block of ``design``.

    One Householder QR of the whole design, A = QR, serves every block: the first p columns
    are A_p = Q R[:, :p], so with z = Qᵀ signal the block's problem is the small one of
    R[:, :p]. Its singular value decomposition U Σ Vᵀ is that of A_p; singular values at or
    below ε·max(N, p)·σ_max are dropped, as ``numpy.linalg.lstsq`` does, so a rank-deficient
    block (a window where its columns are dependent) gets the minimum-norm solution
    c = V Σ⁺ Uᵀ z. The fitted values are A_p c, as ``lstsq`` forms them: signal − A_p c is the
    residual of actual coefficients on the basis itself, whose RMS exceeds the optimum only to
    second order in their rounding errors however ill-conditioned the block (the projection
    Q U Uᵀ z would be off to first order in ε times its condition number).

    Args:
        design: Basis values at the samples, shape (N, P).
        signal: Signals, shape (N, n).
        sizes: Block widths p (1 <= p <= P), in any order.

    Returns:
        Per size: (coefficients shape (p, n), fitted values shape (N, n)).
    """
    count = design.shape[0]
    projected, r = scipy.linalg.qr_multiply(design, signal.T, mode="right")  # zᵀ, R
    out = []
    for p in sizes:
        rows = min(p, r.shape[0])  # the rows of R[:, :p] below p are zero
        u, sigma, vt = np.linalg.svd(r[:rows, :p], full_matrices=False)
        keep = sigma > np.finfo(float).eps * max(count, p) * sigma[0]
        weights = (u[:, keep].T @ projected[:, :rows].T) / sigma[keep, None]
        coefficients = vt[keep].T @ weights
        out.append((coefficients, design[:, :p] @ coefficients))
    return out


def least_squares(design: np.ndarray, signal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-norm least-squares coefficients of ``signal`` on the columns of ``design``.

    Args:
        design: Basis values at the samples, shape (N, p).
        signal: Signals, shape (N, n).

    Returns:
        (coefficients shape (p, n), fitted values shape (N, n)). Rank-deficient
        designs (a window where the basis columns are dependent) get the
        minimum-norm solution; the fitted values are still the projection
        (:func:`nested_least_squares` with the whole design).
    """
    return nested_least_squares(design, signal, [design.shape[1]])[0]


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
    return _time_fits(t, signal, [legendre.checked_order(m)], omega, window)[0]


def _time_fits(
    t: np.ndarray,
    signal: np.ndarray,
    orders: Sequence[int],
    omega: float,
    window: tuple[float, float] | None,
) -> list[BestFit]:
    """:func:`fit_time_basis` for every order (checked orders), from one factorisation."""
    if not (isinstance(omega, int | float | np.floating) and math.isfinite(omega) and omega > 0):
        raise InputError(f"omega: expected a finite basis frequency > 0 [rad/s], got {omega!r}")
    t = np.asarray(t, dtype=float)
    mask = window_mask(t, window)
    values = _signal(signal, t.size)[mask]
    design = _basis_columns(np.sin(omega * t[mask]), max(orders))
    fits = nested_least_squares(design, values, [m + 1 for m in orders])
    return [BestFit(t[mask], c, fitted, values - fitted) for c, fitted in fits]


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
    return _state_fits(t, eta, signal, [legendre.checked_order(m)], window, inputs, eta_dot)[0]


def _state_fits(
    t: np.ndarray,
    eta: np.ndarray,
    signal: np.ndarray,
    orders: Sequence[int],
    window: tuple[float, float] | None,
    inputs: str,
    eta_dot: np.ndarray | None,
) -> list[BestFit]:
    """:func:`fit_state_basis` for every order (checked orders), from one factorisation each.

    The nested designs order their columns by degree: ``own`` [P₀, P₁(x_i), …];
    ``own_state`` [P₀, P₁(x_i), P₁(v_i), P₂(x_i), P₂(v_i), …]; ``all`` [P₀, P₁(x_1), …,
    P₁(x_n), P₂(x_1), …], so that order m is the first 1 + m, 1 + 2m or 1 + n·m columns.
    The coefficients are returned in the documented layout of :func:`fit_state_basis`.
    """
    if inputs not in STATE_INPUTS:
        raise InputError(f"inputs: {inputs!r} is not one of {list(STATE_INPUTS)}")
    t = np.asarray(t, dtype=float)
    mask = window_mask(t, window)
    values = _signal(signal, t.size)[mask]
    angles = _signal(eta, t.size)[mask]
    if angles.shape[1] != values.shape[1]:
        raise InputError(f"eta: {angles.shape[1]} joints but signal has {values.shape[1]} columns")
    count, n = values.shape
    top = max(orders)
    phi = _basis_columns(normalised(angles), top)  # (N_w, n, top+1)
    if inputs == "own_state":
        if eta_dot is None:
            raise InputError("eta_dot: the 'own_state' basis needs the joint rates")
        rates = _signal(eta_dot, t.size)[mask]
        if rates.shape != angles.shape:
            raise InputError(f"eta_dot: shape {rates.shape}, expected {angles.shape}")
        phi_rates = _basis_columns(normalised(rates), top)
    if inputs == "all":
        design = np.empty((count, 1 + n * top), order="F")
        design[:, 0] = phi[:, 0, 0]
        for degree in range(1, top + 1):
            design[:, 1 + (degree - 1) * n : 1 + degree * n] = phi[:, :, degree]
        fits = nested_least_squares(design, values, [1 + n * m for m in orders])
        layouts = [_all_layout(n, m) for m in orders]
        return [
            BestFit(t[mask], c[layout], fitted, values - fitted)
            for (c, fitted), layout in zip(fits, layouts, strict=True)
        ]
    coefficients = [np.empty((_own_width(inputs, m), n)) for m in orders]
    fitted = [np.empty_like(values) for _ in orders]
    for i in range(n):
        if inputs == "own":
            design = phi[:, i, :]
        else:
            design = np.empty((count, 1 + 2 * top), order="F")
            design[:, 0] = phi[:, i, 0]
            design[:, 1::2] = phi[:, i, 1:]
            design[:, 2::2] = phi_rates[:, i, 1:]
        sizes = [_own_width(inputs, m) for m in orders]
        for k, (c, f) in enumerate(nested_least_squares(design, values[:, i : i + 1], sizes)):
            layout = np.arange(sizes[k]) if inputs == "own" else _own_state_layout(orders[k])
            coefficients[k][:, i], fitted[k][:, i] = c[layout, 0], f[:, 0]
    return [
        BestFit(t[mask], c, f, values - f) for c, f in zip(coefficients, fitted, strict=True)
    ]


def _basis_columns(x: np.ndarray, m: int) -> np.ndarray:
    """φ(x) of :func:`uvms_dyn.legendre.basis`, shape x.shape + (m+1,), in reversed memory order.

    Each P_k(x) is one contiguous block (the recursion writes whole blocks, and a design
    φ(x)[..., :] of 1-D ``x`` is the Fortran-ordered matrix that LAPACK factorises as it is).
    """
    block = np.empty((m + 1, *x.shape[::-1]))
    return legendre.basis(x, m, out=block.T)


def _own_width(inputs: str, m: int) -> int:
    """Columns of the per-joint state basis of order m: 1 + m (``own``), 1 + 2m (``own_state``)."""
    return 1 + m if inputs == "own" else 1 + 2 * m


def _own_state_layout(m: int) -> np.ndarray:
    """Nested column of each documented ``own_state`` coefficient [1, φ₁..φ_m(x), φ₁..φ_m(v)]."""
    degrees = np.arange(1, m + 1)
    return np.concatenate([[0], 2 * degrees - 1, 2 * degrees])


def _all_layout(n: int, m: int) -> np.ndarray:
    """Nested column of each documented ``all`` coefficient [1, φ₁..φ_m(x_1), …, φ_m(x_n)]."""
    joint, degree = np.divmod(np.arange(n * m), m)  # documented order: joint-major
    return np.concatenate([[0], 1 + degree * n + joint])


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
    fits = [_time_fits(t, signal, m_values.tolist(), float(w), window) for w in omegas]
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
    fits = _state_fits(t, eta, signal, m_values.tolist(), window, inputs, eta_dot)
    return FitSweep(
        m_values,
        np.array([np.nan]),
        np.array([[fit.rms for fit in fits]]),
        np.array([[fit.peak for fit in fits]]),
    )
