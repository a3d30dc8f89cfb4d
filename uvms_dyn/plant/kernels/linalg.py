"""Small dense linear algebra: a Cholesky solve of a symmetric positive definite system.

Layouts and conventions: :mod:`uvms_dyn.plant.kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy", _nrt=False)
def cholesky_into(matrix):
    """Factor a symmetric positive definite matrix in place: its lower triangle becomes L.

    Only the lower triangle (with the diagonal) is read and written; M = L Lᵀ.

    Args:
        matrix: Shape (n, n), overwritten.

    Returns:
        True, or False if the matrix is not positive definite (the factor is then incomplete).
    """
    n = matrix.shape[0]
    for j in range(n):
        s = matrix[j, j]
        for k in range(j):
            s -= matrix[j, k] * matrix[j, k]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        matrix[j, j] = d
        for i in range(j + 1, n):
            t = matrix[i, j]
            for k in range(j):
                t -= matrix[i, k] * matrix[j, k]
            matrix[i, j] = t / d
    return True


@njit(cache=True, error_model="numpy", _nrt=False)
def cholesky_solve_into(factor, rhs, out):
    """Solve L Lᵀ · out = rhs with the factor L of :func:`cholesky_into` (its lower triangle)."""
    n = rhs.shape[0]
    for i in range(n):
        t = rhs[i]
        for k in range(i):
            t -= factor[i, k] * out[k]
        out[i] = t / factor[i, i]
    for i in range(n - 1, -1, -1):
        t = out[i]
        for k in range(i + 1, n):
            t -= factor[k, i] * out[k]
        out[i] = t / factor[i, i]


@njit(cache=True, error_model="numpy", _nrt=False)
def solve_spd(matrix, rhs, out):
    """Solve matrix · out = rhs by Cholesky (matrix overwritten); NaN if not positive definite."""
    if cholesky_into(matrix):
        cholesky_solve_into(matrix, rhs, out)
    else:
        for i in range(out.shape[0]):
            out[i] = np.nan
