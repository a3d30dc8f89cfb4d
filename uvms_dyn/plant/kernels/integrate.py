"""Vector updates of the fixed-step integrator.

Layouts and conventions: :mod:`uvms_dyn.plant.kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def axpy(y, a, x):
    """Return y + a·x (a new array) for float64 vectors of equal shape (n,)."""
    out = np.empty(y.shape[0])
    for i in range(y.shape[0]):
        out[i] = y[i] + a * x[i]
    return out


@njit(cache=True)
def rk4_combine(y, h, k1, k2, k3, k4):
    """Return y + h/6 (k1 + 2 k2 + 2 k3 + k4) (a new array) for float64 vectors of shape (n,)."""
    out = np.empty(y.shape[0])
    w = h / 6.0
    for i in range(y.shape[0]):
        out[i] = y[i] + w * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
    return out
