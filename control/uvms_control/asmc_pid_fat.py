"""``asmc_pid_fat``: the paper's adaptive sliding-mode PID controller with Legendre FAT.

Yang et al. 2020, eqs. 13 and 18-20, in the resolved form given in
``docs/controllers.md`` (asmc_pid_fat). Per joint i (vector form stacked over i,
products elementwise), in degrees and volts, with the nominal model
U = η̈ + H(η, t) of eq. 4:

    e = η_d − η,  ė = η̇_d − η̇,  z = ∫ e dt                      (13b)
    s = kp·e + ki·z + kd·ė                                       (13a)
    γ = BᵀP0·E = p12·e + p22·ė,   AᵀP0 + P0·A = −Q               (17, solved)
    φ = [P₀(x) … P_m(x)]ᵀ,  x = sin(ωt)                          (7, 10)
    Ĥ = P̂ᵀφ                                                      (18c)
    r(s) = K1·s + K2·|s|^α·sig(s)                                 (reaching function, [27])
    U = kd⁻¹[kp·ė + ki·e + kd·η̈_d + kd·Ĥ + h·s + ρ̂·r(s)] + u_c  (18a)
    dP̂/dt = λ1·φ·(kd·s + γ)ᵀ                                      (19)
    dρ̂/dt = λ2·(s + γ/kd)·r(s),  ρ̂ projected onto [0, ρ_max]      (20, α for the paper's ρ exponent)

Departures from the literal paper and their reasons (numbered as in
``docs/controllers.md#departures-from-the-paper``; each choice is an option of
:class:`AsmcPidFatParams`):

* A is built from the gains, A = [[0, 1], [−ki/kd, −kp/kd]] (companion form
  of eq. 16, departure 7). The paper's listed A = [0 1; 0.5 0.1] has eigenvalues
  +0.759 and −0.659, so no positive definite P0 exists; ``a_matrix =
  "paper_literal"`` is rejected with that message (departure 8); ``"paper_order"``
  is the sensitivity variant [[0, 1], [−kp/kd, −ki/kd]].
* u_c = −(h/kd)·s (``"cancel"``, departure 9): the only reading that makes the
  paper's V1 ≤ 0 claim true; h then has no effect. ``"none"``: u_c = 0;
  ``"literal"``: u_c = −(h/kd)·sᵀsign(s), the scalar ‖s‖₁ added to every joint.
* sig is a sigmoid tanh(a·s/2) (``"sigmoid"``, departure 12) or ``"sign"``; K2, α,
  m are not given by the paper (our choice: K2 = K1 = 1.5, α = 0.5, m = 4;
  departures 12 and 16).
* ρ̂ is one value per joint (departure 10) and is projected onto [0, ρ_max]
  (departure 14) with ρ_max = u_max/(K1 + K2) unless given; optional
  σ-modification (σ > 0, a flagged deviation) adds −σλ1P̂ and −σλ2ρ̂.
* Eq. 20 uses r(s) where the proof (eqs. 26-27) needs sign(s): the published
  law is implemented and the guarantee is uniform ultimate boundedness at best
  (departure 13).
* Not in the paper: the integral z is held (conditional integration) and so
  are P̂ and ρ̂, joint by joint, while the previous sample was saturated and
  integrating would push U further into the limit (``anti_windup``); the
  adaptive states are advanced with step Ts by the backward rule before U is
  computed (``adaptation_step = "backward"``) or after it (``"forward"``, the
  plain explicit Euler; its extra sample of delay makes the paper's gains
  chatter at every Ts tried, see ``PAPER``); departures 19 and 18.

Initial states: z = 0, P̂ = 0, ρ̂ = ``rho_initial`` (0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from uvms_dyn.errors import ControllerError

from .base import CompiledLawController
from .fat import stacked_p0
from .laws import ASMC_PARAMS, ASMC_PID_FAT, ASMC_STATE, U_C_CODES, CompiledLaw, reach
from .params import (
    ControllerParams,
    Matrix2,
    PerJoint,
    integer,
    option,
    per_joint,
    scalar,
    weight_matrix,
)
from .presets import data_presets
from .registry import register

_PAPER_LITERAL_A = ((0.0, 1.0), (0.5, 0.1))


@dataclass(frozen=True)
class AsmcPidFatParams(ControllerParams):
    """Parameters of ``asmc_pid_fat``; the defaults are the literal ``paper`` preset.

    Attributes:
        omega: ω of the basis input x = sin(ωt) [rad/s] (paper 0.2).
        m: Legendre order; m + 1 basis terms (not in the paper; 4, departure 16).
        kp: Surface gain on e (paper 0.5), per joint, > 0.
        ki: Surface gain on ∫e (paper 0.1), per joint, >= 0 (0 makes A singular).
        kd: Surface gain on ė (paper 1), per joint, > 0 (the law divides by kd).
        h: Gain of the h·s term (paper 1), per joint, >= 0; no effect with u_c = cancel.
        lambda1: Adaptation gain of P̂ (paper 10), per joint, >= 0.
        lambda2: Adaptation gain of ρ̂ (paper 1), per joint, >= 0 (0 = fixed bound).
        Q: Lyapunov weight, 2×2 symmetric positive definite (paper diag(400, 400)).
        K1: Linear gain of the reaching function (paper 1.5), per joint, >= 0.
        K2: Power-rate gain of the reaching function (not in the paper; 1.5 = K1,
            departure 12), per joint, >= 0.
        alpha: Exponent α of |s|^α, in [0, 1] (not in the paper; 0.5, power-rate laws
            use 0 < α < 1).
        sig: ``"sigmoid"`` (tanh(a·s/2)) or ``"sign"``.
        sigmoid_slope: The sigmoid's slope a [per unit of s] (not in the paper; 10).
        u_c: ``"cancel"`` (−(h/kd)·s), ``"none"`` or ``"literal"`` (−(h/kd)·‖s‖₁).
        a_matrix: ``"from_gains"``, ``"paper_order"`` or ``"paper_literal"`` (rejected).
        rho_max: Upper projection bound of ρ̂, per joint, or None for u_max/(K1 + K2).
        rho_initial: ρ̂(0), per joint, in [0, ρ_max] (not in the paper; 0).
        sigma: σ-modification leakage, per joint, >= 0 (0 = off, the paper).
        anti_windup: ``"conditional"`` (hold integrators while saturated) or ``"none"``.
        adaptation_step: ``"backward"`` (update states, then U) or ``"forward"``.
        u_max: Voltage limit [V] (40).
    """

    controller: ClassVar[str] = "asmc_pid_fat"

    omega: float = scalar(0.2, "positive")
    m: int = integer(4, minimum=0)
    kp: PerJoint = per_joint(0.5, "positive")
    ki: PerJoint = per_joint(0.1, "nonnegative")
    kd: PerJoint = per_joint(1.0, "positive")
    h: PerJoint = per_joint(1.0, "nonnegative")
    lambda1: PerJoint = per_joint(10.0, "nonnegative")
    lambda2: PerJoint = per_joint(1.0, "nonnegative")
    Q: Matrix2 = weight_matrix((400.0, 400.0))
    K1: PerJoint = per_joint(1.5, "nonnegative")
    K2: PerJoint = per_joint(1.5, "nonnegative")
    alpha: float = scalar(0.5, "unit_interval")
    sig: str = option("sigmoid", ("sigmoid", "sign"))
    sigmoid_slope: float = scalar(10.0, "positive")
    u_c: str = option("cancel", ("cancel", "none", "literal"))
    a_matrix: str = option("from_gains", ("from_gains", "paper_order", "paper_literal"))
    rho_max: PerJoint | None = per_joint(None, "positive", optional=True)
    rho_initial: PerJoint = per_joint(0.0, "nonnegative")
    sigma: PerJoint = per_joint(0.0, "nonnegative")
    anti_windup: str = option("conditional", ("conditional", "none"))
    adaptation_step: str = option("backward", ("backward", "forward"))


PAPER = AsmcPidFatParams()
"""The literal Section 4 values, plus our K2 = 1.5, α = 0.5, m = 4 (not in the paper).

Measured on the unit-gain 1-DOF plant η̈ = U − H(t) (H in the basis span, the
eq. 32 sine for one joint, 5° initial error, 30 s): with the backward step it
tracks without chattering for Ts <= 3 ms (max |e| 5.5e-4° over the last 10 s at
1 ms; std ΔU 1.4e-4 V) and chatters at Ts = 5 ms (std ΔU 38 V, 40 % of samples
saturated); with the forward step it chatters at every Ts tried, 0.5-5 ms
(43-98 % saturated, bang-bang but bounded by the saturation).
"""

SIM = AsmcPidFatParams(
    kp=3.0, ki=3.6, kd=1.0, Q=(10.0, 10.0), lambda1=4.7,
    lambda2=0.1, K1=1.5, K2=0.5, rho_max=0.03,
)  # fmt: skip
"""The paper's law tuned for the shipped arm by ``benchmarks/tune_presets.py`` (a grid search).

Changed from ``PAPER``: kp = 3, ki = 3.6 (the paper's error dynamics s² + (kp/kd)·s + ki/kd
made 6 times faster, its damping 0.79 kept), Q = 10·I, λ1 = 4.7, λ2 = 0.1, K2 = 0.5 and
ρ_max = 0.03; ω, m, kd, h, K1, α, sig and the options are ``PAPER``'s.

Why: the arm's valves make each joint a velocity source, η̇ ≈ k·(U − U₀·sgn U) with
k ≈ 0.39 deg/s per V, behind ≈ 0.1 s of lag (dead time, spool, ZOH, M/B_h). There the
adaptation (19) acts through Ĥ as a proportional gain ≈ λ1·|φ|²·(kd² + p22) on e
(|φ|² ∈ [1, 5] for m = 4): ~10⁵ V/deg with the paper's Q = 400·I, still 120-600 V/deg with
the first ``sim`` preset (the paper's with Q = I). Both chatter at saturation on the arm, and
ρ̂ then climbs to u_max/(K1 + K2), making ρ̂·K1·kd a further velocity feedback of ~20 V per
deg/s. With the tuned values that loop gain, k·λ1·|φ|²·(kd² + p22)/(1 + k·kp) (the kp·ė
term divides it by 1 + k·kp ≈ 2.2), is a rough crossover of 2.6-13 rad/s.

Procedure (``benchmarks/tune_presets.py`` docstring): only the tuning experiments
``scenarios/tuning_step.toml`` and ``tuning_sine.toml`` (not the paper's); cost per run
RMS(e) [deg] + 1 deg/V·SDDCV [V] + 10 deg·(fraction saturated), summed over both. Stage 1
chose kp, ki, Q, λ1 — shared with ``fat_zirkohi`` (k1 = kp/kd, k0 = ki/kd) — from 36
candidates by the sum of both methods' costs, robust terms off; stage 2 chose ρ_max, λ2, K2
from 16 candidates (``fat_zirkohi``: ρ0 from 16). First run on the arm of 67d928b: cost
0.659, the cost rising with ρ_max (0.66, 0.72, 2.4, 19 for ρ_max = 0.03, 0.1, 0.3, 1): on
this plant the robust term adds chattering and no accuracy, so the grid's smallest ρ_max was
chosen. Re-run on the arm with the wide neck turret (e16ffa5), the same values win: cost
0.587 = tuning_step RMS 0.14°, SDDCV 0.09 V + tuning_sine RMS 0.081°, SDDCV 0.28 V, nothing
saturated; the ``paper`` preset diverges on tuning_sine and the first ``sim`` preset
(Q = I) costs 71.0.

On the unit-gain 1-DOF model η̈ = U − H(t) at Ts = 10 ms it still tracks and estimates H
(max |e| 0.028° and max |H − Ĥ| 0.099 over 300-400 s, std ΔU 1.8e-3 V, V of eq. 21 never
rising after 1 s), but P̂ is still far from P after 400 s (``tests/control/test_controllers.py``).
"""


@njit(cache=True)
def _reach_all(
    s: np.ndarray, K1: np.ndarray, K2: np.ndarray, alpha: float, use_sign: bool, slope: float
) -> np.ndarray:
    out = np.empty_like(s)
    for j in range(s.size):
        out.flat[j] = reach(s.flat[j], K1.flat[j], K2.flat[j], alpha, use_sign, slope)
    return out


def reaching_function(
    s: np.ndarray | float, K1: float, K2: float, alpha: float, sig: str, slope: float
) -> np.ndarray:
    """r(s) = K1·s + K2·|s|^α·sig(s), elementwise (the reaching law of eqs. 18a, 20).

    The controller's kernel (:func:`uvms_control.laws.law_step`) evaluates the same
    :func:`uvms_control.laws.reach`.

    Args:
        s: Sliding variable, a number or an array of any shape.
        K1: Linear gain (>= 0).
        K2: Power-rate gain (>= 0).
        alpha: Exponent in [0, 1].
        sig: ``"sigmoid"`` (tanh(slope·s/2) = 2/(1 + e^(−slope·s)) − 1) or ``"sign"``.
        slope: Sigmoid slope a (> 0).

    Returns:
        r(s), an array of the shape of ``s``. Odd in s; continuous when alpha > 0
        or with the sigmoid.
    """
    s = np.asarray(s, dtype=float)
    K1a, K2a = np.broadcast_to(float(K1), s.shape), np.broadcast_to(float(K2), s.shape)
    return _reach_all(
        s,
        np.ascontiguousarray(K1a),
        np.ascontiguousarray(K2a),
        float(alpha),
        sig == "sign",
        float(slope),
    )


def error_dynamics_matrix(kp: float, ki: float, kd: float, reading: str) -> np.ndarray:
    """The matrix A of Ė = A·E + B·w for one joint, by the ``a_matrix`` reading.

    Args:
        kp: Surface gain on e.
        ki: Surface gain on ∫e.
        kd: Surface gain on ė.
        reading: ``"from_gains"`` (eq. 16's companion form), ``"paper_order"``
            or ``"paper_literal"`` (the listed [0 1; 0.5 0.1]).

    Returns:
        A, shape (2, 2).
    """
    if reading == "from_gains":
        return np.array([[0.0, 1.0], [-ki / kd, -kp / kd]])
    if reading == "paper_order":
        return np.array([[0.0, 1.0], [-kp / kd, -ki / kd]])
    return np.array(_PAPER_LITERAL_A)


class AsmcPidFat(CompiledLawController):
    """The proposed controller of Yang et al. 2020 (see the module docstring).

    Its law is ``laws.ASMC_PID_FAT``; the states :attr:`z`, :attr:`P_hat` and
    :attr:`rho_hat` are views into the law's state array.

    Args:
        params: :class:`AsmcPidFatParams`.
        n: Joint count.
        Ts: Sample period [s].

    Attributes:
        P0: Lyapunov matrix per joint, shape (n, 2, 2).

    Raises:
        ControllerError: Invalid parameters, e.g. a non-Hurwitz A (no positive
            definite P0), ``rho_initial`` above ρ_max, or K1 = K2 = 0 without ρ_max.
    """

    name: ClassVar[str] = "asmc_pid_fat"
    Params: ClassVar[type[ControllerParams]] = AsmcPidFatParams
    diagnostic_fields: ClassVar[frozenset[str]] = frozenset({"s", "H_hat", "rho_hat", "P_hat"})

    def __init__(self, params: AsmcPidFatParams, n: int, Ts: float):
        super().__init__(params, n, Ts)
        p = params
        self.kp, self.ki, self.kd, self.h = (p.joint_values(k, n) for k in ("kp", "ki", "kd", "h"))
        self.K1, self.K2 = p.joint_values("K1", n), p.joint_values("K2", n)
        lambda1, lambda2 = p.joint_values("lambda1", n), p.joint_values("lambda2", n)
        sigma = p.joint_values("sigma", n)
        if p.rho_max is None:
            if np.any(self.K1 + self.K2 <= 0.0):
                raise ControllerError(
                    f"{self.name}: K1 + K2 must be > 0 to derive rho_max = u_max/(K1 + K2)"
                )
            self.rho_max = self.u_max / (self.K1 + self.K2)
        else:
            self.rho_max = p.joint_values("rho_max", n)
        self.rho_initial = p.joint_values("rho_initial", n)
        if np.any(self.rho_initial > self.rho_max):
            raise ControllerError(
                f"{self.name}: rho_initial = {self.rho_initial.tolist()} exceeds "
                f"rho_max = {self.rho_max.tolist()}"
            )
        A = np.stack(
            [
                error_dynamics_matrix(self.kp[i], self.ki[i], self.kd[i], p.a_matrix)
                for i in range(n)
            ]
        )
        self.P0 = stacked_p0(A, np.array(p.Q), self.name)
        constants = {
            "m": p.m,
            "omega": p.omega,
            "Ts": self.Ts,
            "alpha": p.alpha,
            "sign": p.sig == "sign",
            "sigmoid_slope": p.sigmoid_slope,
            "u_c": U_C_CODES[p.u_c],
            "backward": p.adaptation_step == "backward",
            "anti_windup": p.anti_windup == "conditional",
            "kp": self.kp,
            "ki": self.ki,
            "kd": self.kd,
            "h": self.h,
            "K1": self.K1,
            "K2": self.K2,
            "p12": self.P0[:, 0, 1],
            "p22": self.P0[:, 1, 1],
            "step_P": self.Ts * lambda1,
            "step_rho": self.Ts * lambda2,
            "leak_P": 1.0 / (1.0 + self.Ts * lambda1 * sigma),
            "leak_rho": 1.0 / (1.0 + self.Ts * lambda2 * sigma),
            "rho_max": self.rho_max,
        }
        state = ASMC_STATE.pack(n, p.m, {"z": 0.0, "rho_hat": 0.0, "P_hat": 0.0})
        self._law = CompiledLaw(ASMC_PID_FAT, ASMC_PARAMS.pack(n, p.m, constants), state)
        self._z = ASMC_STATE.view(state, "z", n, p.m)
        self._rho_hat = ASMC_STATE.view(state, "rho_hat", n, p.m)
        self._P_hat = ASMC_STATE.view(state, "P_hat", n, p.m)
        self.reset()

    @property
    def z(self) -> np.ndarray:
        """Integral of e [deg s], shape (n,): a view into the law's state."""
        return self._z

    @property
    def P_hat(self) -> np.ndarray:
        """Legendre coefficients P̂, shape (m+1, n), column i for joint i: a view."""
        return self._P_hat

    @property
    def rho_hat(self) -> np.ndarray:
        """Error-bound estimates ρ̂, shape (n,): a view into the law's state."""
        return self._rho_hat

    def _reset_states(self) -> None:
        self._law.state[:] = 0.0
        self._rho_hat[:] = self.rho_initial


_CODE_PRESETS = {"paper": PAPER, "sim": SIM}
register(
    AsmcPidFat,
    {**_CODE_PRESETS, **data_presets("asmc_pid_fat", _CODE_PRESETS)},
    default_preset="paper",
)
