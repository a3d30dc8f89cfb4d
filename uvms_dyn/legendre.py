"""The Legendre basis of the paper's function approximation technique (eqs. 6-10).

One basis for the whole project: the FAT controllers evaluate it online at every
sample, and the offline fits (:mod:`uvms_dyn.analysis.fits`) project recorded signals
onto it. Pure mathematics; no plant.

The basis vector of order m is φ(x) = [P₀(x), P₁(x), …, P_m(x)]ᵀ with the
three-term recursion of eq. 7,

    P₀(x) = 1,   P₁(x) = x,   (k+1)·P_{k+1}(x) = (2k+1)·x·P_k(x) − k·P_{k−1}(x),

whose first five members are written out in eq. 10. The P_k are orthogonal on
[−1, 1] with ∫ P_i P_j dx = A_i·δ_ij, A_i = 2/(2i+1) (eq. 6c). The paper feeds
the basis with x = sin(ωt) (Note 2), so the estimate Ĥ = P̂ᵀφ(sin ωt) is a
function of time with period 2π/ω.

The recursion is written once, in the compiled :func:`basis_into` that the controllers'
kernels call at every sample; :func:`basis` uses it for a scalar x and applies the same
expression elementwise to arrays, so every path gives the same bits.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uvms_dyn.errors import InputError


def checked_order(m: object) -> int:
    """``m`` as a polynomial order, an integer >= 0.

    Raises:
        InputError: ``m`` is not a non-negative integer.
    """
    if isinstance(m, bool) or not isinstance(m, int | np.integer) or m < 0:
        raise InputError(f"m: expected an integer polynomial order >= 0, got {m!r}")
    return int(m)


@njit(cache=True)
def basis_into(x: float, m: int, out: np.ndarray) -> None:
    """Write φ(x) = [P₀(x) … P_m(x)] into ``out[0 : m+1]`` by the recursion of eq. 7 (compiled).

    No checks: the caller guarantees m >= 0 and at least m + 1 entries in ``out``
    (:func:`basis` is the checked entry point).

    Args:
        x: Basis input, one number.
        m: Highest polynomial order, >= 0.
        out: Float array of shape (>= m+1,), written in place.
    """
    out[0] = 1.0
    if m >= 1:
        out[1] = x
    for k in range(1, m):
        out[k + 1] = ((2 * k + 1) * x * out[k] - k * out[k - 1]) / (k + 1)


def basis(x: float | np.ndarray, m: int, out: np.ndarray | None = None) -> np.ndarray:
    """Evaluate φ(x) = [P₀(x) … P_m(x)] by the recursion of eq. 7.

    Args:
        x: Basis input, a number or an array of any shape S. Orthogonality holds
            on [−1, 1]; outside it the polynomials are still evaluated.
        m: Highest polynomial order, an integer >= 0 (m + 1 basis terms).
        out: Optional preallocated float array of shape S + (m+1,) to write
            into (so that repeated calls allocate nothing).

    Returns:
        The basis values, shape S + (m+1,); the last axis runs over k = 0..m.
        This is ``out`` when it was given.

    Raises:
        InputError: ``m`` is not a non-negative integer, or ``out`` has the
            wrong shape.
    """
    if type(m) is not int:
        m = checked_order(m)
    elif m < 0:
        checked_order(m)
    if isinstance(x, float | int | np.floating | np.integer):
        if out is None:
            out = np.empty(m + 1)
        elif out.shape != (m + 1,):
            raise InputError(f"out: expected shape ({m + 1},), got {out.shape}")
        if out.dtype == np.float64 and out.flags.c_contiguous:
            basis_into(float(x), m, out)
        else:  # one compiled signature for basis_into: go through a float64 buffer
            values = np.empty(m + 1)
            basis_into(float(x), m, values)
            out[...] = values
        return out
    xa = np.asarray(x, dtype=float)
    shape = (*xa.shape, m + 1)
    if out is None:
        out = np.empty(shape)
    elif out.shape != shape:
        raise InputError(f"out: expected shape {shape}, got {out.shape}")
    out[..., 0] = 1.0
    if m >= 1:
        out[..., 1] = xa
    for k in range(1, m):  # basis_into's expression, elementwise: the same bits
        out[..., k + 1] = ((2 * k + 1) * xa * out[..., k] - k * out[..., k - 1]) / (k + 1)
    return out


def norms(m: int) -> np.ndarray:
    """The orthogonality constants A_i = ∫₋₁¹ P_i(x)² dx = 2/(2i+1) of eq. 6c.

    Args:
        m: Highest polynomial order, an integer >= 0.

    Returns:
        A_0 … A_m, shape (m+1,).
    """
    m = checked_order(m)
    return 2.0 / (2.0 * np.arange(m + 1) + 1.0)


def sine_input(t: float | np.ndarray, omega: float) -> float | np.ndarray:
    """The paper's basis input x = sin(ωt) ∈ [−1, 1] (Note 2).

    Args:
        t: Time [s], a number or an array.
        omega: The predefined constant ω [rad/s] (the paper uses 0.2).

    Returns:
        sin(ωt), a float for a scalar ``t``, else an array of the shape of ``t``.
    """
    if isinstance(t, float | int | np.floating | np.integer):
        return math.sin(omega * float(t))
    return np.sin(omega * np.asarray(t, dtype=float))
