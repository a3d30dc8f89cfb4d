"""A user's controller: function-approximation control on a Fourier basis (``fourier_fat``).

Run it from the repository's folder (the working directory is on the import path)::

    uvms run any_sine -c examples.fourier_fat:fourier_fat
    uvms run any_sine --arm path/to/arm.urdf -c examples.fourier_fat:fourier_fat@slow
    uvms bounds any_sine -c examples.fourier_fat:fourier_fat

The law is the shipped ``fat_zirkohi`` reconstruction (R-A) with the Legendre basis of
sin ωt replaced by a truncated Fourier series in time, the natural basis of a periodic
lumped uncertainty H(t) (a sine reference makes H periodic). Per joint, in degrees and
volts, with the nominal model U = η̈ + H(η, t)::

    E = [e, ė]ᵀ,  A = [[0, 1], [−k0, −k1]],  AᵀP + P·A = −Q,  γ = p12·e + p22·ė
    φ(t) = [1, cos ωt, sin ωt, …, cos hωt, sin hωt]ᵀ           (2h + 1 functions)
    U = η̈_d + k1·ė + k0·e + p̂ᵀφ(t) + ρ0·sat(γ/(p22·Φ))
    dp̂/dt = λ1·(φ·γ − σ·p̂)

With V = ½EᵀPE + ‖p̃‖²/(2λ1) (σ = 0), V̇ ≤ −½EᵀQE + |γ|·|ε| away from the boundary layer:
the tracking error is bounded by the approximation error ε of H on the basis. The
estimate p̂ is advanced once per sample, implicitly in the leakage
(p̂ ← (p̂ + Ts·λ1·φ·γ)/(1 + Ts·λ1·σ)), and held on the joints whose voltage saturated at
the previous sample. It uses only what every controller gets from the registry: time,
measured angles and rates, the reference; it has no compiled law, so the loop calls it
once per sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from uvms_control import ControllerBase, register
from uvms_control.fat import stacked_p0
from uvms_control.params import (
    ControllerParams,
    Matrix2,
    PerJoint,
    integer,
    per_joint,
    scalar,
    weight_matrix,
)


@dataclass(frozen=True)
class FourierFatParams(ControllerParams):
    """Parameters of ``fourier_fat``; the defaults are the ``default`` preset.

    Attributes:
        omega: Fundamental frequency ω of the basis [rad/s] (2π/10 s: ``any_sine``'s period).
        harmonics: Number h of harmonics (3): 2h + 1 basis functions.
        k0: Error-dynamics gain on e [1/s²], per joint, > 0.
        k1: Error-dynamics gain on ė [1/s], per joint, > 0.
        lambda1: Adaptation gain, per joint, >= 0 (0: a fixed p̂ = 0).
        Q: Lyapunov weight, a symmetric positive definite 2×2 matrix.
        rho0: Robust term ρ0 [V], per joint, >= 0.
        boundary_layer: Φ [deg/s] of the robust term's saturation, per joint, > 0.
        sigma: Leakage σ of the adaptation, per joint, >= 0.
        u_max: Voltage limit [V] (40).
    """

    controller: ClassVar[str] = "fourier_fat"

    omega: float = scalar(2.0 * math.pi / 10.0, "positive")
    harmonics: int = integer(3, minimum=0)
    k0: PerJoint = per_joint(3.6, "positive")
    k1: PerJoint = per_joint(3.0, "positive")
    lambda1: PerJoint = per_joint(4.7, "nonnegative")
    Q: Matrix2 = weight_matrix((10.0, 10.0))
    rho0: PerJoint = per_joint(0.05, "nonnegative")
    boundary_layer: PerJoint = per_joint(1.0, "positive")
    sigma: PerJoint = per_joint(0.0, "nonnegative")


DEFAULT = FourierFatParams()
"""Gains of ``fat_zirkohi``'s ``sim`` preset (k0 = 3.6, k1 = 3, Q = 10·I, λ1 = 4.7,
ρ0 = 0.05 V), ω for a 10 s period (``scenarios/any_sine.toml``), 3 harmonics."""

SLOW = FourierFatParams(omega=2.0 * math.pi / 100.0, harmonics=5)
"""The same for the 100 s period of the paper's sinusoid (``scenarios/paper_sine.toml``)."""


class FourierFat(ControllerBase):
    """FAT on a Fourier basis (see the module docstring).

    Args:
        params: :class:`FourierFatParams`.
        n: Joint count.
        Ts: Sample period [s].

    Attributes:
        P_hat: Fourier coefficients p̂ [V], shape (2h + 1, n), column i for joint i.
    """

    name: ClassVar[str] = "fourier_fat"
    Params: ClassVar[type[ControllerParams]] = FourierFatParams
    diagnostic_fields: ClassVar[frozenset[str]] = frozenset({"s", "H_hat", "P_hat"})

    def __init__(self, params: FourierFatParams, n: int, Ts: float):
        super().__init__(params, n, Ts)
        p = params
        self.k0, self.k1 = p.joint_values("k0", n), p.joint_values("k1", n)
        self.lambda1, self.sigma = p.joint_values("lambda1", n), p.joint_values("sigma", n)
        self.rho0 = p.joint_values("rho0", n)
        self.boundary_layer = p.joint_values("boundary_layer", n)
        A = np.stack([np.array([[0.0, 1.0], [-self.k0[i], -self.k1[i]]]) for i in range(n)])
        P0 = stacked_p0(A, np.array(p.Q), self.name)
        self.p12, self.p22 = P0[:, 0, 1], P0[:, 1, 1]
        self.harmonics = np.arange(1, p.harmonics + 1)
        self.P_hat = np.zeros((2 * p.harmonics + 1, n))
        self.reset()

    def basis(self, t: float) -> np.ndarray:
        """φ(t) = [1, cos ωt, sin ωt, …, cos hωt, sin hωt], shape (2h + 1,)."""
        phase = self.params.omega * t * self.harmonics
        return np.concatenate([[1.0], np.column_stack([np.cos(phase), np.sin(phase)]).ravel()])

    def _reset_states(self) -> None:
        self.P_hat[:] = 0.0

    def _control(self, t, e, e_dot, eta_d_ddot, eta, eta_dot):
        phi = self.basis(t)
        gamma = self.p12 * e + self.p22 * e_dot
        if not self._first_sample:
            free = self._saturation == 0.0  # hold p̂ where the last voltage saturated
            step = self.Ts * self.lambda1
            updated = (self.P_hat + np.outer(phi, step * gamma)) / (1.0 + step * self.sigma)
            self.P_hat[:, free] = updated[:, free]
        H_hat = phi @ self.P_hat
        robust = self.rho0 * np.clip(gamma / (self.p22 * self.boundary_layer), -1.0, 1.0)
        u = eta_d_ddot + self.k1 * e_dot + self.k0 * e + H_hat + robust
        return u, self._estimates(gamma, H_hat, None)


register(FourierFat, {"default": DEFAULT, "slow": SLOW}, default_preset="default")
