"""The Lyapunov matrix P0 shared by the two Legendre-FAT controllers, and their discretisation.

P0 solves AᵀP0 + P0·A = −Q for the error dynamics Ė = A·E + B·w with
E = [e, ė]ᵀ and B = [0, 1]ᵀ (eq. 17); it is computed per joint with
as a 4×4 linear system (its Kronecker form) and accepted only when A is Hurwitz
and P0 is positive definite. The term γ = BᵀP0·E = p12·e + p22·ė is what the
paper writes as (P0B)ᵀE.

Discretisation (the paper gives none): an adaptive law dθ/dt = λ·(d − σ·θ) is
advanced over one sample by θ ← (θ + Ts·λ·d_k)/(1 + Ts·λ·σ), implicit in the
leakage term (stable for any Ts·λ·σ). With ``adaptation_step = "backward"`` the
controllers take this step with the newest measurement (in d_k) before computing
U, so U_k uses θ_k (backward Euler in the measured signals); with ``"forward"``
they take it after U, so U_k uses θ_{k−1} (explicit Euler, one more sample of
delay in the adaptation loop). The step is :func:`uvms_control.laws.adapt_column`, inside
the compiled laws.
"""

from __future__ import annotations

import numpy as np

from uvms_dyn.errors import ControllerError


def lyapunov_p0(A: np.ndarray, Q: np.ndarray, where: str) -> np.ndarray:
    """Solve AᵀP0 + P0·A = −Q and check that a positive definite solution exists.

    Args:
        A: Error-dynamics matrix, shape (2, 2).
        Q: Symmetric positive definite weight, shape (2, 2).
        where: Context for error messages, e.g. ``"asmc_pid_fat joint 2"``.

    Returns:
        P0, symmetric positive definite, shape (2, 2).

    Raises:
        ControllerError: A is not Hurwitz (then no positive definite P0 exists),
            or the solution is not positive definite; the message shows A and
            its eigenvalues.
    """
    A = np.asarray(A, dtype=float)
    eigenvalues = np.linalg.eigvals(A)
    shown = ", ".join(
        f"{v.real:+.3g}" if v.imag == 0 else f"{v.real:+.3g}{v.imag:+.3g}j"
        for v in sorted(np.asarray(eigenvalues, dtype=complex), key=lambda v: -v.real)
    )
    if np.max(eigenvalues.real) >= 0.0:
        raise ControllerError(
            f"{where}: A = {A.tolist()} is not Hurwitz (eigenvalues {shown}), so "
            f"AᵀP0 + P0·A = −Q has no positive definite solution P0"
        )
    # vec(AᵀP + PA) = (I ⊗ Aᵀ + Aᵀ ⊗ I) vec(P): a 4×4 linear system (scipy.linalg's solver
    # would cost ~0.26 s of import at every start-up for this 2×2 equation)
    identity = np.eye(2)
    operator = np.kron(identity, A.T) + np.kron(A.T, identity)
    vector = np.linalg.solve(operator, -np.asarray(Q, dtype=float).reshape(4, order="F"))
    P0 = vector.reshape(2, 2, order="F")
    P0 = 0.5 * (P0 + P0.T)
    if np.min(np.linalg.eigvalsh(P0)) <= 0.0:
        raise ControllerError(
            f"{where}: the Lyapunov solution P0 = {P0.tolist()} is not positive definite"
        )
    return P0


def stacked_p0(A_per_joint: np.ndarray, Q: np.ndarray, controller: str) -> np.ndarray:
    """P0 for every joint.

    Args:
        A_per_joint: Error-dynamics matrices, shape (n, 2, 2).
        Q: Weight, shape (2, 2).
        controller: Controller name for error messages.

    Returns:
        P0 per joint, shape (n, 2, 2).
    """
    return np.stack(
        [lyapunov_p0(A, Q, f"{controller} joint {i}") for i, A in enumerate(A_per_joint)]
    )
