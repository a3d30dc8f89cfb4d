"""``fat_zirkohi``: the paper's comparison method [17] (Zirkohi 2018), as a RECONSTRUCTION.

**This is not Zirkohi's published controller.** The full text of [17] was not
available (only its title and abstract were found; no public code exists), so
the control law below is reconstructed from what the paper says about
[17]: an online Legendre-polynomial approximation of the uncertainty (the same
eqs. 6-10, fed with x = sin(ωt)), coefficient laws "derived from the stability
analysis", a **fixed** error bound that is hard to choose (too large causes
chattering), no PID surface and no treatment of joint lag. The paper's EᵀP0E
Lyapunov term and sign(EᵀP0B) suggest a Wang-type direct-adaptive structure,
which is what is built here (``docs/controllers.md``, fat_zirkohi).

R-A, the default (``reconstruction = "R-A"``), per joint i in degrees and volts,
with the same nominal model U = η̈ + H(η, t):

    E = [e, ė]ᵀ,  A_c = [[0, 1], [−k0, −k1]],  A_cᵀP + P·A_c = −Q,  γ = BᵀP·E = p12·e + p22·ė
    U = η̈_d + k1·ė + k0·e + p̂ᵀφ(sin ωt) + ρ0·sign(γ)
    dp̂/dt = λ1·φ·γ

Closed loop ë + k1·ė + k0·e = p̃ᵀφ + ε − ρ0·sign(γ); with V = ½EᵀPE + ‖p̃‖²/(2λ1),
V̇ ≤ −½EᵀQE + |γ|(|ε| − ρ0) ≤ 0 once ρ0 ≥ sup|ε|: correct by construction, and
exactly the fixed-bound property the paper criticises. With the defaults k1 =
kp/kd = 0.5, k0 = ki/kd = 0.1 and the same Q, A_c and P equal the proposed
controller's A and P0, so R-A differs from ``asmc_pid_fat`` only by: no PID
surface, no kd·s term in the adaptation, a fixed ρ0, and sign instead of r(s).

R-B (``reconstruction = "R-B"``, lower confidence, an ablation): the literal
"direct" reading U = p̂ᵀφ + ρ0·sign(γ), the FAT approximating the whole ideal
control η̈_d + k1·ė + k0·e + H; error feedback then enters only through the
adaptation (with a purely time-based basis).

Options: ``switching = "saturation"`` replaces sign(γ) by sat(γ/(p22·Φ)), a
boundary layer of width Φ [deg/s] on γ/p22 = (p12/p22)·e + ė (labelled
variant); σ-modification, anti-windup and the adaptation step as in
``asmc_pid_fat``. Diagnostics: ``s`` reports the switching variable γ, and
``rho_hat`` the fixed bound ρ0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .base import CompiledLawController
from .fat import stacked_p0
from .laws import FAT_PARAMS, FAT_STATE, FAT_ZIRKOHI, CompiledLaw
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


@dataclass(frozen=True)
class FatZirkohiParams(ControllerParams):
    """Parameters of ``fat_zirkohi``; the defaults are the ``paper`` preset.

    The values of [17] are unknown; the defaults share the paper's Section 4 values
    where the two methods have the same symbol.

    Attributes:
        omega: ω of the basis input x = sin(ωt) [rad/s] (0.2).
        m: Legendre order (4).
        k0: Error-dynamics gain on e [1/s²] (0.1 = ki/kd of the paper).
        k1: Error-dynamics gain on ė [1/s] (0.5 = kp/kd of the paper).
        lambda1: Adaptation gain (10), per joint, >= 0.
        Q: Lyapunov weight, 2×2 symmetric positive definite (diag(400, 400)).
        rho0: Fixed error bound ρ0 [V] (1, the middle of the sweep 0.5, 1, 2, 5), per joint, >= 0.
        switching: ``"sign"`` (sign(γ)) or ``"saturation"`` (sat(γ/(p22·Φ))).
        boundary_layer: Φ [deg/s] of the saturation variant (1), per joint, > 0.
        reconstruction: ``"R-A"`` (default) or ``"R-B"`` (see the module docstring).
        sigma: σ-modification leakage, per joint, >= 0 (0 = off).
        anti_windup: ``"conditional"`` (hold p̂ while saturated) or ``"none"``.
        adaptation_step: ``"backward"`` (update p̂, then U) or ``"forward"``.
        u_max: Voltage limit [V] (40).
    """

    controller: ClassVar[str] = "fat_zirkohi"

    omega: float = scalar(0.2, "positive")
    m: int = integer(4, minimum=0)
    k0: PerJoint = per_joint(0.1, "positive")
    k1: PerJoint = per_joint(0.5, "positive")
    lambda1: PerJoint = per_joint(10.0, "nonnegative")
    Q: Matrix2 = weight_matrix((400.0, 400.0))
    rho0: PerJoint = per_joint(1.0, "nonnegative")
    switching: str = option("sign", ("sign", "saturation"))
    boundary_layer: PerJoint = per_joint(1.0, "positive")
    reconstruction: str = option("R-A", ("R-A", "R-B"))
    sigma: PerJoint = per_joint(0.0, "nonnegative")
    anti_windup: str = option("conditional", ("conditional", "none"))
    adaptation_step: str = option("backward", ("backward", "forward"))


PAPER = FatZirkohiParams()
"""Q = 400·I and the paper's λ1, ω, gains (as ``asmc_pid_fat``'s ``paper``)."""

SIM = FatZirkohiParams(k1=3.0, k0=3.6, Q=(10.0, 10.0), lambda1=4.7, rho0=0.05)
"""Tuned for the shipped arm together with ``asmc_pid_fat``'s ``sim`` (benchmarks/tune_presets.py).

Shared with ``asmc_pid_fat``'s ``sim`` (chosen once for both, by the sum of both methods'
costs on the tuning experiments, robust terms off): k1 = kp/kd = 3, k0 = ki/kd = 3.6,
Q = 10·I, λ1 = 4.7 (so P and γ equal the proposed method's); ω and m as ``PAPER``. Own
bound, chosen like the proposed method's bound parameters (16 candidates, same cost):
ρ0 = 0.05 V, the smallest of the log-spaced grid 0.05-10 V; the cost rises monotonically
with ρ0 (0.86 at 0.05 V, 2.6 at 1.2 V, 25 at 10 V), as the fixed sign(γ) term only adds
chattering on this plant. First run (arm of 67d928b): cost 0.855. Re-run on the arm with
the wide neck turret (e16ffa5), the same value wins: cost 0.743 = tuning_step RMS 0.20°,
SDDCV 0.036 V + tuning_sine RMS 0.45°, SDDCV 0.057 V (``paper`` preset 80.6, first ``sim``
preset, Q = I, 41.5). See ``asmc_pid_fat.SIM`` for the reasons and the procedure.
"""


class FatZirkohi(CompiledLawController):
    """The reconstructed comparison method [17] (see the module docstring).

    Its law is ``laws.FAT_ZIRKOHI``; :attr:`P_hat` is a view into the law's state array.

    Args:
        params: :class:`FatZirkohiParams`.
        n: Joint count.
        Ts: Sample period [s].

    Attributes:
        P0: Lyapunov matrix P per joint, shape (n, 2, 2).

    Raises:
        ControllerError: Invalid parameters.
    """

    name: ClassVar[str] = "fat_zirkohi"
    Params: ClassVar[type[ControllerParams]] = FatZirkohiParams
    diagnostic_fields: ClassVar[frozenset[str]] = frozenset({"s", "H_hat", "rho_hat", "P_hat"})

    def __init__(self, params: FatZirkohiParams, n: int, Ts: float):
        super().__init__(params, n, Ts)
        p = params
        self.k0, self.k1 = p.joint_values("k0", n), p.joint_values("k1", n)
        self.rho0 = p.joint_values("rho0", n)
        self.boundary_layer = p.joint_values("boundary_layer", n)
        lambda1, sigma = p.joint_values("lambda1", n), p.joint_values("sigma", n)
        A = np.stack([np.array([[0.0, 1.0], [-self.k0[i], -self.k1[i]]]) for i in range(n)])
        self.P0 = stacked_p0(A, np.array(p.Q), self.name)
        constants = {
            "m": p.m,
            "omega": p.omega,
            "sign": p.switching == "sign",
            "full_feedback": p.reconstruction == "R-A",
            "backward": p.adaptation_step == "backward",
            "anti_windup": p.anti_windup == "conditional",
            "k0": self.k0,
            "k1": self.k1,
            "p12": self.P0[:, 0, 1],
            "p22": self.P0[:, 1, 1],
            "rho0": self.rho0,
            "boundary_layer": self.boundary_layer,
            "step_P": self.Ts * lambda1,
            "leak_P": 1.0 / (1.0 + self.Ts * lambda1 * sigma),
        }
        state = FAT_STATE.pack(n, p.m, {"P_hat": 0.0})
        self._law = CompiledLaw(FAT_ZIRKOHI, FAT_PARAMS.pack(n, p.m, constants), state)
        self._P_hat = FAT_STATE.view(state, "P_hat", n, p.m)
        self.reset()

    @property
    def P_hat(self) -> np.ndarray:
        """Legendre coefficients p̂, shape (m+1, n), column i for joint i: a view."""
        return self._P_hat

    def _reset_states(self) -> None:
        self._law.state[:] = 0.0


_CODE_PRESETS = {"paper": PAPER, "sim": SIM}
register(
    FatZirkohi,
    {**_CODE_PRESETS, **data_presets("fat_zirkohi", _CODE_PRESETS)},
    default_preset="paper",
)
