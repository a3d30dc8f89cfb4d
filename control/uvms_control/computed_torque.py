"""``computed_torque``: the oracle baseline, the only controller that knows the plant.

It is handed a model object (the true plant or a perturbed copy, adapted to
paper units by the simulator) and the actuator gains λ, and computes

    U = λ⁻¹·( M(η)·(η̈_d + Kd·ė + Kp·e) + b(η, η̇) ),    Kp = ω_n²,  Kd = 2·ζ·ω_n

per joint, in paper units: with an exact model and the static actuator τ = λ·U
the closed loop is ë + Kd·ė + Kp·e = 0 on every joint (until U saturates).
Any disturbance the model's bias includes is cancelled with it.

Deadband compensation. A valve with deadband U₀ (a plant property handed over
like λ, as the ``actuator_deadband`` context argument; none given = 0) delivers
τ = λ·(U − U₀·sgn U) (plus the hydraulic damping, which the model's bias
carries) once |U| > U₀. The oracle therefore adds U₀ in the direction of the
voltage it wants, u_lin = λ⁻¹·(M·(η̈_d + Kd·ė + Kp·e) + b), before saturation:

    U = u_lin + U₀·sgn(u_lin)        (``deadband_compensation = "sign"``, the default)
    U = u_lin + U₀·tanh(u_lin/δ)     (``"smooth"``, δ = ``deadband_smoothing``)
    U = u_lin                        (``"none"``)

The sign form is the exact inverse of the static deadband: the valve's spool
target (U − U₀·sgn U)/(U_max − U₀) = u_lin/(U_max − U₀) stays continuous, but
the logged command U jumps by 2·U₀ whenever u_lin changes sign (so its SDDCV
is no chattering measure). The smooth form keeps U continuous at the price of
partial compensation where |u_lin| ≲ δ, i.e. near joints with no static load.

The model is an argument, never imported: ``uvms_control`` holds no plant.

The law is compiled (``laws.COMPUTED_TORQUE``, :func:`uvms_control.laws.law_step`): per
sample the controller writes its model's M and b into the law's state (:attr:`ComputedTorque.
model_terms`) and runs it; a compiled closed loop writes them there from its compiled twin
of the model (:mod:`uvms_dyn.experiment.oracle_kernel`) and runs the same law.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from uvms_dyn.errors import ControllerError
from uvms_dyn.validate import vector

from .base import CompiledLawController
from .laws import COMPENSATION_CODES, COMPUTED_TORQUE, CT_PARAMS, CT_STATE, CompiledLaw
from .params import ControllerParams, PerJoint, option, per_joint
from .registry import register


@runtime_checkable
class PaperUnitsModel(Protocol):
    """What the oracle needs of a plant, in paper coordinates (η in deg).

    The torques are the generalised forces conjugate to η: τ = λ·U [N m].
    """

    def mass_matrix(self, eta: np.ndarray) -> np.ndarray:
        """Mass matrix M(η) [N m per deg/s²], shape (n, n), for η [deg] shape (n,)."""
        ...

    def bias(self, eta: np.ndarray, eta_dot: np.ndarray) -> np.ndarray:
        """Bias b(η, η̇) [N m], shape (n,): M·η̈ + b = τ, for η [deg], η̇ [deg/s]."""
        ...


@dataclass(frozen=True)
class ComputedTorqueParams(ControllerParams):
    """Parameters of ``computed_torque``.

    Attributes:
        omega_n: Closed-loop natural frequency ω_n [rad/s] (10), per joint, > 0. On the
            shipped arm the valve makes a volt worth only ~0.005–0.03 V per degree of
            M·Kp/λ at ω_n = 2, so unmodelled lag leaves degrees of error; measured on
            ``paper_sine`` (``uvms run paper_sine -c computed_torque``, exact model with
            friction): MATE 0.05/0.55/2.3/2.6° at ω_n = 2 and 0.002/0.017/0.070/0.079° at
            ω_n = 10, an upper bound below every other controller.
        zeta: Closed-loop damping ratio ζ (1, critical), per joint, > 0.
        deadband_compensation: ``"sign"`` (default), ``"smooth"`` or ``"none"``: how
            the actuator deadband U₀ (context argument) is added (module docstring).
        deadband_smoothing: δ of the smooth compensation U₀·tanh(u_lin/δ) [V]
            (0.1), per joint, > 0.
        u_max: Voltage limit [V] (40).
    """

    controller: ClassVar[str] = "computed_torque"

    omega_n: PerJoint = per_joint(10.0, "positive")
    zeta: PerJoint = per_joint(1.0, "positive")
    deadband_compensation: str = option("sign", ("sign", "smooth", "none"))
    deadband_smoothing: PerJoint = per_joint(0.1, "positive")


class ComputedTorque(CompiledLawController):
    """The computed-torque oracle (see the module docstring); its law is ``laws.COMPUTED_TORQUE``.

    Args:
        params: :class:`ComputedTorqueParams`.
        n: Joint count.
        Ts: Sample period [s].
        model: A :class:`PaperUnitsModel` (true or perturbed plant, paper units).
        actuator_gain: λ per joint [N m/V], shape (n,), > 0.
        actuator_deadband: U₀ per joint [V], shape (n,), >= 0, or None (no deadband).

    Raises:
        ControllerError: No model, a model without ``mass_matrix``/``bias``, or
            a bad ``actuator_gain`` or ``actuator_deadband``.
    """

    name: ClassVar[str] = "computed_torque"
    Params: ClassVar[type[ControllerParams]] = ComputedTorqueParams
    diagnostic_fields: ClassVar[frozenset[str]] = frozenset()

    def __init__(
        self,
        params: ComputedTorqueParams,
        n: int,
        Ts: float,
        *,
        model: Any = None,
        actuator_gain: Any = None,
        actuator_deadband: Any = None,
    ):
        super().__init__(params, n, Ts)
        if not isinstance(model, PaperUnitsModel):
            raise ControllerError(
                f"{self.name}: model must have mass_matrix(eta) -> (n, n) [N m per deg/s²] and "
                f"bias(eta, eta_dot) -> (n,) [N m], got {model!r}"
            )
        gain = self._context_vector("actuator_gain [N m/V]", actuator_gain)
        if np.any(gain <= 0.0):
            raise ControllerError(
                f"{self.name}: actuator_gain = {gain.tolist()} [N m/V], expected every entry > 0"
            )
        deadband = (
            np.zeros(n)
            if actuator_deadband is None
            else self._context_vector("actuator_deadband [V]", actuator_deadband)
        )
        if np.any(deadband < 0.0):
            raise ControllerError(
                f"{self.name}: actuator_deadband = {deadband.tolist()} [V], "
                f"expected every entry >= 0"
            )
        self.model = model
        self.actuator_gain = gain
        self.actuator_deadband = deadband
        omega_n, zeta = params.joint_values("omega_n", n), params.joint_values("zeta", n)
        self.Kp, self.Kd = omega_n**2, 2.0 * zeta * omega_n
        constants = {
            "compensation": COMPENSATION_CODES[params.deadband_compensation],
            "kp": self.Kp,
            "kd": self.Kd,
            "gain": gain,
            "deadband": deadband,
            "smoothing": params.joint_values("deadband_smoothing", n),
        }
        state = CT_STATE.pack(n, n - 1, {"bias": 0.0, "mass": 0.0})
        self._law = CompiledLaw(COMPUTED_TORQUE, CT_PARAMS.pack(n, 0, constants), state)
        self._mass = CT_STATE.view(state, "mass", n, n - 1)
        self._bias = CT_STATE.view(state, "bias", n, n - 1)

    @property
    def model_terms(self) -> tuple[np.ndarray, np.ndarray]:
        """(M [N m per deg/s²] shape (n, n), b [N m] shape (n,)): views into the law's state.

        The model's terms the next :func:`~uvms_control.laws.law_step` reads: a caller that
        runs :attr:`compiled_law` itself writes them there before each sample.
        """
        return self._mass, self._bias

    def _reset_states(self) -> None:
        self._law.state[:] = 0.0

    def _context_vector(self, label: str, value: Any) -> np.ndarray:
        try:
            return vector(f"{self.name}: {label}", value, self.n)
        except Exception as exc:  # InputError, or a TypeError from an odd object
            raise ControllerError(str(exc)) from None

    def _control(self, t, e, e_dot, eta_d_ddot, eta, eta_dot):
        M = np.asarray(self.model.mass_matrix(eta), dtype=float)
        b = np.asarray(self.model.bias(eta, eta_dot), dtype=float)
        if M.shape != (self.n, self.n) or b.shape != (self.n,):
            raise ControllerError(
                f"{self.name}: model.mass_matrix gave shape {M.shape} (expected "
                f"{(self.n, self.n)}) and model.bias shape {b.shape} (expected {(self.n,)})"
            )
        self._mass[:] = M
        self._bias[:] = b
        return super()._control(t, e, e_dot, eta_d_ddot, eta, eta_dot)


register(
    ComputedTorque,
    {"default": ComputedTorqueParams()},
    default_preset="default",
    context_arguments=("model", "actuator_gain", "actuator_deadband"),
)
