"""``smc``: conventional sliding-mode control with a fixed switching gain (baseline).

Per joint i, in degrees and volts, on the nominal model U = η̈ + H:

    s = ė + Λ·e                                         [deg/s]
    U = η̈_d + Λ·ė + K·s + k·sat(s/Φ)    (switching = "boundary_layer", default)
    U = η̈_d + Λ·ė + K·s + k·sign(s)     (switching = "sign", shows the chattering)

so that ṡ = −K·s − k·sat(s/Φ) + H: no estimate of H, a fixed bound k, and
sat(y) = min(max(y, −1), 1). No integrator, hence no anti-windup.

Default gains (the ``default`` preset): Λ = 1 1/s, K = 2 1/s, k = 5 V, Φ = 1 deg/s.
Kept after the tuning of ``benchmarks/tune_presets.py`` (same cost and experiments as the
other controllers; 16-candidate grid Λ ∈ {1, 2, 3, 4} × K ∈ {0.25, 1} × Φ ∈ {5, 20}): its
best (Λ = 3, K = 1, Φ = 5, cost 5.70) is only 14 % below the default's 6.62 and nearer to
chattering (SDDCV 1.6 V on tuning_sine), so the rule "replace when far off" (< half the
cost) kept these. On the arm's velocity-source joints the equivalent control Λ·ė and K·s
act as velocity feedback (D gain Λ + K + k/Φ), which caps the usable proportional gain
Λ·(K + k/Φ), and without an integral the 3 V deadband leaves a steady offset of ≈ 0.4-0.7°.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from .base import CompiledLawController
from .laws import SMC, SMC_PARAMS, SMC_STATE, CompiledLaw
from .params import ControllerParams, PerJoint, option, per_joint
from .registry import register


@dataclass(frozen=True)
class SmcParams(ControllerParams):
    """Parameters of ``smc``.

    Attributes:
        Lambda: Surface slope Λ [1/s], per joint, > 0.
        K: Linear reaching gain [1/s], per joint, >= 0.
        k_switch: Switching gain k [V], per joint, >= 0.
        Phi: Boundary-layer width Φ [deg/s], per joint, > 0 (boundary_layer only).
        switching: ``"boundary_layer"`` or ``"sign"``.
        u_max: Voltage limit [V] (40).
    """

    controller: ClassVar[str] = "smc"

    Lambda: PerJoint = per_joint(1.0, "positive")
    K: PerJoint = per_joint(2.0, "nonnegative")
    k_switch: PerJoint = per_joint(5.0, "nonnegative")
    Phi: PerJoint = per_joint(1.0, "positive")
    switching: str = option("boundary_layer", ("boundary_layer", "sign"))


class Smc(CompiledLawController):
    """Conventional sliding-mode control (see the module docstring); its law is ``laws.SMC``.

    Args:
        params: :class:`SmcParams`.
        n: Joint count.
        Ts: Sample period [s].
    """

    name: ClassVar[str] = "smc"
    Params: ClassVar[type[ControllerParams]] = SmcParams
    diagnostic_fields: ClassVar[frozenset[str]] = frozenset({"s"})

    def __init__(self, params: SmcParams, n: int, Ts: float):
        super().__init__(params, n, Ts)
        self.Lambda, self.K = params.joint_values("Lambda", n), params.joint_values("K", n)
        self.k_switch, self.Phi = params.joint_values("k_switch", n), params.joint_values("Phi", n)
        constants = {
            "sign": params.switching == "sign",
            "Lambda": self.Lambda,
            "K": self.K,
            "k_switch": self.k_switch,
            "Phi": self.Phi,
        }
        self._law = CompiledLaw(SMC, SMC_PARAMS.pack(n, 0, constants), SMC_STATE.pack(n, 0, {}))


register(Smc, {"default": SmcParams()}, default_preset="default")
