"""``asmc_pid_fat`` linearized about e = ė = 0 at one time: a discrete LTI controller per joint.

The law (``control/uvms_control/asmc_pid_fat.py``, docs/controllers.md) is advanced once per
sample Ts. Linearized about a tracking point (e = ė = 0, the integral z* = 0 so s* = 0, P̂* and
ρ̂* frozen) with the basis φ = φ(sin ω t*) frozen at the operating time (it turns with period
2π/ω = 31 s for the paper's ω = 0.2 rad/s, slow against any loop of the arm), per joint:

    s_k = kp·e_k + ki·z_k + kd·ė_k,          z_k = z_{k−1} + Ts·e_k
    d_k = kd·s_k + p12·e_k + p22·ė_k          (the drive of eq. 19)
    Ĥ_k = leak_P·(Ĥ_{k−1} + Ts·λ1·|φ|²·d_k)    (φᵀ of the P̂ update: only Ĥ = φᵀP̂ enters U)
    δU_k = Ĥ_k + [kp·ė_k + ki·e_k + c·s_k]/kd,  c = ρ̂*·r'(0) + h·[u_c ≠ "cancel"]

with the ``backward`` step (``"forward"``: s, Ĥ and U use z_{k−1}, Ĥ_{k−1}, and the states
advance after U). The m + 1 coefficients P̂ enter U only through Ĥ = φᵀP̂; with φ frozen the
other m directions are neither driven to U nor seen by it, so one state Ĥ per joint carries the
adaptation of eq. 19: a discrete integrator of gain Ts·λ1·|φ|² on d, |φ|² ∈ [1.39, 5] for m = 4.
The feedforward kd·η̈_d/kd is an input of the operating point, not of the loop.

Terms without a finite slope at the point, left out (their describing functions are not used):

* ρ̂ (eq. 20): dρ̂/dt = λ2·(s + γ/kd)·r(s) is quadratic in (s, γ) at s = γ = 0, so its slope is 0
  and ρ̂ stays at ρ̂*, a parameter of the linear law (default ``rho_initial``, 0). Its projection
  onto [0, ρ_max] is a kink at ρ̂ = 0, where ρ̂ only rises.
* the power-rate term K2·|s|^α·sig(s) of r(s): with the sigmoid and 0 < α its slope at s = 0
  is 0 (exactly, not left out); with ``sig = "sign"`` and α < 1 it is infinite (a relay-like
  term whose describing function K2·c_α·A^(α−1) grows without bound as the amplitude A → 0)
  and is left out. With α = 0 the sigmoid's slope K2·a/2 is kept, with the sign and α = 1
  (K2·s) the slope K2.
* ``u_c = "literal"``: −(h/kd)·‖s‖₁ has the kink of |s| at s = 0 (mean one-sided slope 0) and is
  left out; its h·s/kd is kept.
* the conditional anti-windup acts only on a saturated sample and is off at an unsaturated point.
"""

from __future__ import annotations

from typing import NamedTuple, cast

import numpy as np
from uvms_control.asmc_pid_fat import AsmcPidFat, AsmcPidFatParams

from uvms_dyn import legendre
from uvms_dyn.errors import ControllerError


class LinearLaw(NamedTuple):
    """The linearized law of n joints: x⁺ = A x + B w, δU = C x + D w, sampled every Ts.

    States x = [z (n) [deg s], Ĥ (n) [V]] at the previous sample; inputs w = [e (n) [deg],
    ė (n) [deg/s]]; outputs δU (n) [V], the deviation from the operating point's command.

    Attributes:
        A: shape (2n, 2n).
        B: shape (2n, 2n).
        C: shape (n, 2n).
        D: shape (n, 2n).
        period: Ts [s].
        basis_norm: |φ(sin ω t*)|², the adaptation's gain factor at the operating time.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    period: float
    basis_norm: float


def reach_slope(controller: AsmcPidFat) -> np.ndarray:
    """r'(0) per joint [per unit of s], the terms with an infinite slope left out (docstring).

    K1, plus K2·a/2 for the sigmoid with α = 0, plus K2 for the sign with α = 1 (K2·s).
    """
    p = cast(AsmcPidFatParams, controller.params)
    slope = controller.K1.copy()
    if p.sig == "sigmoid" and p.alpha == 0.0:
        slope += controller.K2 * 0.5 * p.sigmoid_slope
    elif p.sig == "sign" and p.alpha == 1.0:
        slope += controller.K2
    return slope


def linear_law(controller: AsmcPidFat, t: float, rho_hat: np.ndarray | None = None) -> LinearLaw:
    """The law of ``controller`` linearized about e = ė = z = 0 at time t (module docstring).

    Args:
        controller: An ``asmc_pid_fat`` controller (its parameters, n and Ts are read; it is
            not called).
        t: Operating time t* [s]; the basis is φ(sin ω t*).
        rho_hat: ρ̂* per joint, shape (n,); default the controller's ``rho_initial``.

    Raises:
        ControllerError: not an ``asmc_pid_fat`` controller, or ρ̂* outside [0, ρ_max].
    """
    if not isinstance(controller, AsmcPidFat):
        raise ControllerError(
            f"linear_law: expected an asmc_pid_fat controller, got {type(controller).__name__}"
        )
    p, n, Ts = cast(AsmcPidFatParams, controller.params), controller.n, controller.Ts
    rho = controller.rho_initial if rho_hat is None else np.asarray(rho_hat, dtype=float)
    if rho.shape != (n,) or np.any(rho < 0.0) or np.any(rho > controller.rho_max):
        raise ControllerError(
            f"linear_law: rho_hat = {rho.tolist()}, expected {n} values in [0, rho_max = "
            f"{controller.rho_max.tolist()}]"
        )
    phi = legendre.basis(float(np.sin(p.omega * t)), p.m)
    norm = float(phi @ phi)
    kp, ki, kd = controller.kp, controller.ki, controller.kd
    lambda1, sigma = p.joint_values("lambda1", n), p.joint_values("sigma", n)
    leak = 1.0 / (1.0 + Ts * lambda1 * sigma)
    gain = Ts * lambda1 * norm
    p12, p22 = controller.P0[:, 0, 1], controller.P0[:, 1, 1]
    c = reach_slope(controller) * rho + (controller.h if p.u_c != "cancel" else 0.0)
    backward = p.adaptation_step == "backward"
    # Each signal as (coefficient on z_{k-1}, on e_k, on ė_k), per joint.
    z_used = (np.ones(n), Ts * np.ones(n) if backward else np.zeros(n), np.zeros(n))
    s = (ki * z_used[0], kp + ki * z_used[1], kd)
    d = (kd * s[0], kd * s[1] + p12, kd * s[2] + p22)
    # Ĥ_k = leak·(Ĥ_{k-1} + gain·d_k): coefficients on (Ĥ_{k-1}; z_{k-1}, e_k, ė_k)
    h_next = (leak, leak * gain * d[0], leak * gain * d[1], leak * gain * d[2])
    if backward:
        h_used = h_next
    else:
        h_used = (np.ones(n), np.zeros(n), np.zeros(n), np.zeros(n))
    u = (
        h_used[0],
        h_used[1] + c * s[0] / kd,
        h_used[2] + (ki + c * s[1]) / kd,
        h_used[3] + (kp + c * s[2]) / kd,
    )
    eye = np.eye(n)
    A = np.block([[eye, 0.0 * eye], [np.diag(h_next[1]), np.diag(h_next[0])]])
    B = np.block([[Ts * eye, 0.0 * eye], [np.diag(h_next[2]), np.diag(h_next[3])]])
    C = np.hstack([np.diag(u[1]), np.diag(u[0])])
    D = np.hstack([np.diag(u[2]), np.diag(u[3])])
    return LinearLaw(A, B, C, D, Ts, norm)
