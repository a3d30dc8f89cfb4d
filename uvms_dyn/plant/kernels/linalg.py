"""Small dense linear algebra: a Cholesky solve of a symmetric positive definite system.

Layouts and conventions: :mod:`uvms_dyn.plant.kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def solve_spd(matrix, rhs, out):
    """Solve matrix · out = rhs by Cholesky (matrix overwritten); NaN if not positive definite."""
    n = rhs.shape[0]
    for j in range(n):
        s = matrix[j, j]
        for k in range(j):
            s -= matrix[j, k] * matrix[j, k]
        if not s > 0.0:
            out[:] = np.nan
            return
        d = np.sqrt(s)
        matrix[j, j] = d
        for i in range(j + 1, n):
            t = matrix[i, j]
            for k in range(j):
                t -= matrix[i, k] * matrix[j, k]
            matrix[i, j] = t / d
    for i in range(n):
        t = rhs[i]
        for k in range(i):
            t -= matrix[i, k] * out[k]
        out[i] = t / matrix[i, i]
    for i in range(n - 1, -1, -1):
        t = out[i]
        for k in range(i + 1, n):
            t -= matrix[k, i] * out[k]
        out[i] = t / matrix[i, i]
