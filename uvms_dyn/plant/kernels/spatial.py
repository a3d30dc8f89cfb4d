"""Spatial-algebra helpers: 3-vector cross products and Featherstone's ν ×* f.

Twists ν = [v; ω], wrenches f = [f; n], linear part first, as Pinocchio's.

Layouts and conventions: :mod:`uvms_dyn.plant.kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy", _nrt=False)
def cross(a0, a1, a2, b0, b1, b2):
    """The cross product a × b of two 3-vectors given by components."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, error_model="numpy", _nrt=False)
def dot6(row, start, x0, x1, x2, x3, x4, x5):
    """Σ_k row[start + k] x_k, k = 0 … 5, summed left to right (one row of a 6×6 product).

    Kernels that take a 6×6 matrix times several 6-vectors load each vector into scalars
    once and call this per row: the rows are independent sums the processor can overlap.
    """
    return (
        row[start] * x0
        + row[start + 1] * x1
        + row[start + 2] * x2
        + row[start + 3] * x3
        + row[start + 4] * x4
        + row[start + 5] * x5
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def add_force_cross(nu, f, out):
    """Add ν ×* f = [ω × f; ω × n + v × f] to out (twist ν = [v; ω], wrench f = [f; n])."""
    a0, a1, a2 = cross(nu[3], nu[4], nu[5], f[0], f[1], f[2])
    n0, n1, n2 = cross(nu[3], nu[4], nu[5], f[3], f[4], f[5])
    m0, m1, m2 = cross(nu[0], nu[1], nu[2], f[0], f[1], f[2])
    out[0] += a0
    out[1] += a1
    out[2] += a2
    out[3] += n0 + m0
    out[4] += n1 + m1
    out[5] += n2 + m2


@njit(cache=True)
def force_cross(nu, f):
    """Featherstone's ν ×* f for a twist ν = [v; ω] and a wrench f = [f; n], shape (6,)."""
    out = np.zeros(6)
    add_force_cross(nu, f, out)
    return out
