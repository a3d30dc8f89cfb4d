"""``pid``: independent-joint PID with conditional-integration anti-windup (baseline).

Per joint i, in degrees and volts:

    U = kp·e + ki·z + kd·ė,    z = ∫ e dt

e = η_d − η and ė = η̇_d − η̇ (derivative of the error, no set-point weighting).
The integral advances as z_k = z_{k−1} + Ts·e_k before U is computed (z = 0 on
the first sample) and is held (conditional integration) while the previous
sample was saturated in the direction e would push it (``anti_windup``).

Default gains (the ``default`` preset), tuned for the shipped arm by
``benchmarks/tune_presets.py`` with the same cost and tuning experiments as the FAT
controllers' ``sim`` presets (24-candidate grid kp ∈ {5, 10, 20, 40} × ki/kp ∈ {0.5, 1, 2} ×
kd ∈ {0, 1}): kp = 20 V/deg, ki = 20 V/(deg s), kd = 1 V s/deg. The arm's valves make each
joint a velocity source, η̇ ≈ k·U with k ≈ 0.39 deg/s per V, so the loop crosses over near
k·kp/(1 + k·kd) ≈ 5.6 rad/s, within the FAT presets' rough 2-13 rad/s; the integral also
removes the offset of the 3 V deadband. Measured cost 0.163 (arm of 67d928b); re-run on
the arm with the wide neck turret (e16ffa5): 0.137 (tuning_step RMS 0.001°, tuning_sine RMS
0.11°, SDDCV ≤ 0.03 V); the grid's best there, kp = ki = 40, costs 0.093, not below half,
so the default stays. The earlier default, a triple pole at −1 rad/s on the unit-gain model
U = η̈ (kp = 3, ki = 1, kd = 3), costs 5.3 on the arm. On U = η̈ the
new gains are only marginally stable, s³ + s² + 20s + 20 = (s + 1)(s² + 20): give the
unit-gain gains explicitly there.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .base import CompiledLawController
from .laws import PID, PID_PARAMS, PID_STATE, CompiledLaw
from .params import ControllerParams, PerJoint, option, per_joint
from .registry import register


@dataclass(frozen=True)
class PidParams(ControllerParams):
    """Parameters of ``pid``.

    Attributes:
        kp: Proportional gain [V/deg], per joint, >= 0.
        ki: Integral gain [V/(deg s)], per joint, >= 0.
        kd: Derivative gain [V s/deg], per joint, >= 0.
        anti_windup: ``"conditional"`` (hold z while saturated) or ``"none"``.
        u_max: Voltage limit [V] (40).
    """

    controller: ClassVar[str] = "pid"

    kp: PerJoint = per_joint(20.0, "nonnegative")
    ki: PerJoint = per_joint(20.0, "nonnegative")
    kd: PerJoint = per_joint(1.0, "nonnegative")
    anti_windup: str = option("conditional", ("conditional", "none"))


class Pid(CompiledLawController):
    """Independent-joint PID (see the module docstring); its law is ``laws.PID``.

    Args:
        params: :class:`PidParams`.
        n: Joint count.
        Ts: Sample period [s].
    """

    name: ClassVar[str] = "pid"
    Params: ClassVar[type[ControllerParams]] = PidParams
    diagnostic_fields: ClassVar[frozenset[str]] = frozenset()

    def __init__(self, params: PidParams, n: int, Ts: float):
        super().__init__(params, n, Ts)
        self.kp, self.ki, self.kd = (params.joint_values(k, n) for k in ("kp", "ki", "kd"))
        constants = {
            "Ts": self.Ts,
            "anti_windup": params.anti_windup == "conditional",
            "kp": self.kp,
            "ki": self.ki,
            "kd": self.kd,
        }
        state = PID_STATE.pack(n, 0, {"z": 0.0})
        self._law = CompiledLaw(PID, PID_PARAMS.pack(n, 0, constants), state)
        self._z = PID_STATE.view(state, "z", n)
        self.reset()

    @property
    def z(self) -> np.ndarray:
        """Integral of e [deg s], shape (n,): a view into the law's state."""
        return self._z

    def _reset_states(self) -> None:
        self._law.state[:] = 0.0


register(Pid, {"default": PidParams()}, default_preset="default")
