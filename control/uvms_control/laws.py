"""The built-in control laws as compiled kernels: one implementation of each law.

``pid``, ``smc``, ``asmc_pid_fat``, ``fat_zirkohi`` and ``computed_torque`` compute every
sample with :func:`law_step`, whether they are called per sample from Python or advanced in
chunks by a compiled closed loop. A law is a :class:`CompiledLaw`: its code, its constants
``params`` and its states ``state``, two flat float64 arrays. The controller object
packs both when it is built and exposes its states (``z``, ``P_hat``, ``rho_hat``) as
views into ``state``, so :func:`law_step`'s in-place updates are what the object shows.
The equations are in each controller's module; this module holds their arithmetic.

Packing. A :class:`Layout` names the fields of one flat array in storage order: first
its scalars (one number each, flags stored as 0.0/1.0, option codes as small whole
numbers), then its per-joint vectors (n numbers each), then its blocks ((m+1)·n numbers
each, an (m+1, n) array in row-major order, row k for basis term k). The start of a
field is :func:`field_start` of its position, the layout's counts, n and m; the Python
side packs with it and the kernels read with it, so both agree by construction. A law
with a Legendre basis stores m as its first scalar (position 0), so the kernel reads m
before it needs m. The layouts (n joints; m the Legendre order):

===============  =========================================================================
PID_PARAMS       scalars Ts [s], anti_windup; per joint kp, ki, kd
PID_STATE        per joint z [deg s]
SMC_PARAMS       scalars sign; per joint Lambda, K, k_switch, Phi
SMC_STATE        (empty)
ASMC_PARAMS      scalars m, omega [rad/s], Ts [s], alpha, sign, sigmoid_slope, u_c
                 (0 cancel, 1 none, 2 literal), backward, anti_windup; per joint kp, ki,
                 kd, h, K1, K2, p12, p22, step_P = Ts·λ1, step_rho = Ts·λ2,
                 leak_P = 1/(1 + Ts·λ1·σ), leak_rho = 1/(1 + Ts·λ2·σ), rho_max
ASMC_STATE       per joint z [deg s], rho_hat; block P_hat
FAT_PARAMS       scalars m, omega [rad/s], sign, full_feedback (R-A), backward,
                 anti_windup; per joint k0, k1, p12, p22, rho0, boundary_layer,
                 step_P = Ts·λ1, leak_P = 1/(1 + Ts·λ1·σ)
FAT_STATE        block P_hat
CT_PARAMS        scalars compensation (0 sign, 1 smooth, 2 none); per joint kp = ω_n²,
                 kd = 2ζω_n, gain λ [N m/V], deadband U₀ [V], smoothing δ [V]
CT_STATE         per joint bias b [N m]; block mass M [N m per deg/s²], packed with
                 m = n − 1 (an (n, n) block, row i for joint i)
===============  =========================================================================

The model's terms. ``computed_torque`` has no states of its own: its CT_STATE holds the
model's M(η) and b(η, η̇) at the sample, which whoever holds the model writes before each
:func:`law_step` (the controller from its model object, per sample; a compiled loop from its
compiled twin of the model, :mod:`uvms_dyn.experiment.oracle_kernel`). The law then computes
U = λ⁻¹·(M·(η̈_d + kd·ė + kp·e) + b) plus the deadband compensation
(:mod:`uvms_control.computed_torque`).

One compiled signature: :func:`law_step` is compiled once, for int64 ``code`` and ``n``,
float64 ``t``, bool ``first`` and 1-D C-contiguous float64 arrays, and cached on disk;
later processes load it. Callers pass exactly these types, and a compiled caller passes
variables, not literal constants (numba compiles a further specialisation for another
type or for a literal argument); the controllers' per-sample path does. Numba checks only
this file when it reuses the cache: after editing ``uvms_dyn.legendre.basis_into``, which
the laws call, delete the cached ``laws.*.nbi``/``.nbc`` files in ``__pycache__``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from uvms_dyn.errors import ControllerError
from uvms_dyn.legendre import basis_into

PID, SMC, ASMC_PID_FAT, FAT_ZIRKOHI, COMPUTED_TORQUE = 1, 2, 3, 4, 5
"""The law codes of :class:`CompiledLaw`."""


class CompiledLaw(NamedTuple):
    """A control law in the form :func:`law_step` runs.

    Attributes:
        code: One of PID, SMC, ASMC_PID_FAT, FAT_ZIRKOHI, COMPUTED_TORQUE.
        params: The law's constants, float64, shape (p,), packed by the controller.
        state: The law's states, float64, shape (s,); :func:`law_step` advances it in
            place. The controller's state attributes are views into it.
    """

    code: int
    params: np.ndarray
    state: np.ndarray


# ---------------------------------------------------------------- packing


@njit(cache=True, inline="always")
def field_start(position: int, n_scalars: int, n_vectors: int, n: int, m: int) -> int:
    """Start index of a field in a flat array laid out as described in the module docstring.

    Args:
        position: The field's position in the layout (scalars, then vectors, then blocks).
        n_scalars: The layout's number of scalar fields.
        n_vectors: The layout's number of per-joint vector fields.
        n: Joint count.
        m: Legendre order (the blocks have (m+1)·n entries).

    Returns:
        The index of the field's first entry.
    """
    if position < n_scalars:
        return position
    if position < n_scalars + n_vectors:
        return n_scalars + (position - n_scalars) * n
    return n_scalars + n_vectors * n + (position - n_scalars - n_vectors) * (m + 1) * n


_start = field_start.py_func
"""field_start's own Python code: packing needs no compiled code (nor numba's start-up)."""


class Layout(NamedTuple):
    """The named fields of one flat float64 array, in storage order.

    Attributes:
        scalars: Names of the one-number fields.
        vectors: Names of the per-joint fields (n numbers each).
        blocks: Names of the (m+1)×n fields (row-major, row k for basis term k).
    """

    scalars: tuple[str, ...] = ()
    vectors: tuple[str, ...] = ()
    blocks: tuple[str, ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        """Every field name, in storage order."""
        return self.scalars + self.vectors + self.blocks

    def position(self, name: str) -> int:
        """The position of field ``name`` (the kernels' constant for it)."""
        return self.names.index(name)

    def size(self, n: int, m: int = 0) -> int:
        """Length of the packed array for n joints and Legendre order m."""
        return _start(len(self.names), len(self.scalars), len(self.vectors), n, m)

    def offsets(self, n: int, m: int = 0) -> dict[str, tuple[int, int]]:
        """Field name → (start, stop) in the packed array for n joints and order m."""
        names = self.names
        bounds = [
            _start(i, len(self.scalars), len(self.vectors), n, m) for i in range(len(names) + 1)
        ]
        return {name: (bounds[i], bounds[i + 1]) for i, name in enumerate(names)}

    def pack(self, n: int, m: int, values: Mapping[str, Any]) -> np.ndarray:
        """A new packed array.

        Args:
            n: Joint count.
            m: Legendre order (0 for a layout without blocks).
            values: Every field name → its value: a number for a scalar, a number or
                shape (n,) for a vector, a number or shape (m+1, n) for a block.

        Returns:
            The flat float64 array, shape (size(n, m),).

        Raises:
            ControllerError: A field is missing or unknown, or a value has the wrong shape.
        """
        if set(values) != set(self.names):
            raise ControllerError(
                f"pack: fields {sorted(values)} given, the layout has {list(self.names)}"
            )
        array = np.empty(self.size(n, m))
        for name, (start, stop) in self.offsets(n, m).items():
            value = np.asarray(values[name], dtype=float)
            if name in self.blocks:
                shape: tuple[int, ...] = (m + 1, n)
            else:
                shape = (n,) if name in self.vectors else ()
            try:
                array[start:stop] = np.broadcast_to(value, shape).ravel()
            except ValueError:
                raise ControllerError(
                    f"pack: field {name!r} has shape {value.shape}, expected {shape}"
                ) from None
        return array

    def view(self, array: np.ndarray, name: str, n: int, m: int = 0) -> np.ndarray:
        """Field ``name`` of a packed array as a view.

        Returns:
            Shape (n,) for a vector, (m+1, n) for a block, (1,) for a scalar.
        """
        start, stop = self.offsets(n, m)[name]
        field = array[start:stop]
        return field.reshape(m + 1, n) if name in self.blocks else field


PID_PARAMS = Layout(scalars=("Ts", "anti_windup"), vectors=("kp", "ki", "kd"))
PID_STATE = Layout(vectors=("z",))
SMC_PARAMS = Layout(scalars=("sign",), vectors=("Lambda", "K", "k_switch", "Phi"))
SMC_STATE = Layout()
ASMC_PARAMS = Layout(
    scalars=(
        "m", "omega", "Ts", "alpha", "sign", "sigmoid_slope", "u_c", "backward", "anti_windup",
    ),
    vectors=(
        "kp", "ki", "kd", "h", "K1", "K2", "p12", "p22",
        "step_P", "step_rho", "leak_P", "leak_rho", "rho_max",
    ),
)  # fmt: skip
ASMC_STATE = Layout(vectors=("z", "rho_hat"), blocks=("P_hat",))
FAT_PARAMS = Layout(
    scalars=("m", "omega", "sign", "full_feedback", "backward", "anti_windup"),
    vectors=("k0", "k1", "p12", "p22", "rho0", "boundary_layer", "step_P", "leak_P"),
)
FAT_STATE = Layout(blocks=("P_hat",))
CT_PARAMS = Layout(scalars=("compensation",), vectors=("kp", "kd", "gain", "deadband", "smoothing"))
CT_STATE = Layout(vectors=("bias",), blocks=("mass",))

U_C_CODES = {"cancel": 0, "none": 1, "literal": 2}
"""``asmc_pid_fat``'s ``u_c`` option → its code in ASMC_PARAMS."""
COMPENSATION_CODES = {"sign": 0, "smooth": 1, "none": 2}
"""``computed_torque``'s ``deadband_compensation`` option → its code in CT_PARAMS."""

# Constants the kernels read the layouts with (numba freezes them at compile time).
_PID_P = (len(PID_PARAMS.scalars), len(PID_PARAMS.vectors))
_PID_TS, _PID_ANTI_WINDUP = PID_PARAMS.position("Ts"), PID_PARAMS.position("anti_windup")
_PID_KP, _PID_KI, _PID_KD = (PID_PARAMS.position(k) for k in ("kp", "ki", "kd"))
_PID_S = (len(PID_STATE.scalars), len(PID_STATE.vectors))
_PID_Z = PID_STATE.position("z")

_SMC_P = (len(SMC_PARAMS.scalars), len(SMC_PARAMS.vectors))
_SMC_SIGN = SMC_PARAMS.position("sign")
_SMC_LAMBDA, _SMC_K, _SMC_K_SWITCH, _SMC_PHI = (
    SMC_PARAMS.position(k) for k in ("Lambda", "K", "k_switch", "Phi")
)

_ASMC_P = (len(ASMC_PARAMS.scalars), len(ASMC_PARAMS.vectors))
_ASMC_M, _ASMC_OMEGA, _ASMC_TS, _ASMC_ALPHA, _ASMC_SIGN = (
    ASMC_PARAMS.position(k) for k in ("m", "omega", "Ts", "alpha", "sign")
)
_ASMC_SLOPE, _ASMC_U_C, _ASMC_BACKWARD, _ASMC_ANTI_WINDUP = (
    ASMC_PARAMS.position(k) for k in ("sigmoid_slope", "u_c", "backward", "anti_windup")
)
_ASMC_KP, _ASMC_KI, _ASMC_KD, _ASMC_H, _ASMC_K1, _ASMC_K2, _ASMC_P12, _ASMC_P22 = (
    ASMC_PARAMS.position(k) for k in ("kp", "ki", "kd", "h", "K1", "K2", "p12", "p22")
)
_ASMC_STEP_P, _ASMC_STEP_RHO, _ASMC_LEAK_P, _ASMC_LEAK_RHO, _ASMC_RHO_MAX = (
    ASMC_PARAMS.position(k) for k in ("step_P", "step_rho", "leak_P", "leak_rho", "rho_max")
)
_ASMC_S = (len(ASMC_STATE.scalars), len(ASMC_STATE.vectors))
_ASMC_Z, _ASMC_RHO_HAT, _ASMC_P_HAT = (ASMC_STATE.position(k) for k in ("z", "rho_hat", "P_hat"))

_FAT_P = (len(FAT_PARAMS.scalars), len(FAT_PARAMS.vectors))
_FAT_M, _FAT_OMEGA, _FAT_SIGN, _FAT_FULL_FEEDBACK, _FAT_BACKWARD, _FAT_ANTI_WINDUP = (
    FAT_PARAMS.position(k)
    for k in ("m", "omega", "sign", "full_feedback", "backward", "anti_windup")
)
_FAT_K0, _FAT_K1, _FAT_P12, _FAT_P22, _FAT_RHO0, _FAT_BOUNDARY, _FAT_STEP_P, _FAT_LEAK_P = (
    FAT_PARAMS.position(k)
    for k in ("k0", "k1", "p12", "p22", "rho0", "boundary_layer", "step_P", "leak_P")
)
_FAT_S = (len(FAT_STATE.scalars), len(FAT_STATE.vectors))
_FAT_P_HAT = FAT_STATE.position("P_hat")

_CT_P = (len(CT_PARAMS.scalars), len(CT_PARAMS.vectors))
_CT_COMPENSATION = CT_PARAMS.position("compensation")
_CT_KP, _CT_KD, _CT_GAIN, _CT_DEADBAND, _CT_SMOOTHING = (
    CT_PARAMS.position(k) for k in ("kp", "kd", "gain", "deadband", "smoothing")
)
_CT_S = (len(CT_STATE.scalars), len(CT_STATE.vectors))
_CT_BIAS, _CT_MASS = CT_STATE.position("bias"), CT_STATE.position("mass")


# Inlined (as field_start in them): no specialisation per literal position.
@njit(cache=True, inline="always")
def _vector(array, counts, position, n, m):
    start = field_start(position, counts[0], counts[1], n, m)
    return array[start : start + n]


@njit(cache=True, inline="always")
def _block(array, counts, position, n, m):
    start = field_start(position, counts[0], counts[1], n, m)
    return array[start : start + (m + 1) * n].reshape((m + 1, n))


# ---------------------------------------------------------------- pieces shared by the laws


@njit(cache=True)
def reach(s: float, K1: float, K2: float, alpha: float, use_sign: bool, slope: float) -> float:
    """The reaching function r(s) = K1·s + K2·|s|^α·sig(s) of ``asmc_pid_fat`` (one joint).

    sig(s) is sign(s) when ``use_sign``, else the sigmoid tanh(slope·s/2).
    """
    switch = np.sign(s) if use_sign else np.tanh(0.5 * slope * s)
    return K1 * s + K2 * abs(s) ** alpha * switch


@njit(cache=True)
def held_by_windup(contribution: float, saturation: float) -> bool:
    """Conditional-integration anti-windup test for one joint's integrator.

    Args:
        contribution: A number whose sign is the sign of the change in U that
            integrating this sample would cause.
        saturation: The previous sample's saturation sign of the joint (−1, 0, +1).

    Returns:
        True (hold the integrator) when U was saturated and integrating would
        push it further into the limit.
    """
    return saturation != 0.0 and np.sign(contribution) == saturation


@njit(cache=True)
def adapt_column(P_hat: np.ndarray, i: int, phi: np.ndarray, step: float, leak: float) -> None:
    """In place: p̂_i ← (p̂_i + step·φ)·leak, one step of dp̂_i/dt = λ1·(φ·d_i − σ·p̂_i).

    Args:
        P_hat: Legendre coefficients, shape (m+1, n); column i is updated.
        i: Joint index.
        phi: Basis values φ(x) at this sample, shape (m+1,).
        step: Ts·λ1·d_i, with d_i the joint's drive (e.g. kd·s_i + γ_i), or 0 when held.
        leak: 1/(1 + Ts·λ1·σ) (1.0 without σ-modification).
    """
    for k in range(phi.shape[0]):
        P_hat[k, i] = (P_hat[k, i] + step * phi[k]) * leak


# ---------------------------------------------------------------- the laws


@njit(cache=True)
def _pid(params, state, n, first, e, e_dot, saturation, U):
    Ts, anti_windup = params[_PID_TS], params[_PID_ANTI_WINDUP] != 0.0
    kp = _vector(params, _PID_P, _PID_KP, n, 0)
    ki = _vector(params, _PID_P, _PID_KI, n, 0)
    kd = _vector(params, _PID_P, _PID_KD, n, 0)
    z = _vector(state, _PID_S, _PID_Z, n, 0)
    for i in range(n):
        if not first and not (anti_windup and held_by_windup(e[i], saturation[i])):
            z[i] += Ts * e[i]
        U[i] = kp[i] * e[i] + ki[i] * z[i] + kd[i] * e_dot[i]


@njit(cache=True)
def _smc(params, n, e, e_dot, eta_d_ddot, U, s):
    use_sign = params[_SMC_SIGN] != 0.0
    Lambda = _vector(params, _SMC_P, _SMC_LAMBDA, n, 0)
    K = _vector(params, _SMC_P, _SMC_K, n, 0)
    k_switch = _vector(params, _SMC_P, _SMC_K_SWITCH, n, 0)
    Phi = _vector(params, _SMC_P, _SMC_PHI, n, 0)
    for i in range(n):
        s[i] = e_dot[i] + Lambda[i] * e[i]
        switch = np.sign(s[i]) if use_sign else min(max(s[i] / Phi[i], -1.0), 1.0)
        U[i] = eta_d_ddot[i] + Lambda[i] * e_dot[i] + K[i] * s[i] + k_switch[i] * switch


@njit(cache=True)
def _asmc(params, state, n, t, first, e, e_dot, eta_d_ddot, saturation, U, s, H_hat, rho_used):
    m = int(params[_ASMC_M])
    Ts, alpha, slope = params[_ASMC_TS], params[_ASMC_ALPHA], params[_ASMC_SLOPE]
    use_sign, u_c_code = params[_ASMC_SIGN] != 0.0, int(params[_ASMC_U_C])
    backward, anti_windup = params[_ASMC_BACKWARD] != 0.0, params[_ASMC_ANTI_WINDUP] != 0.0
    kp = _vector(params, _ASMC_P, _ASMC_KP, n, m)
    ki = _vector(params, _ASMC_P, _ASMC_KI, n, m)
    kd = _vector(params, _ASMC_P, _ASMC_KD, n, m)
    h = _vector(params, _ASMC_P, _ASMC_H, n, m)
    K1 = _vector(params, _ASMC_P, _ASMC_K1, n, m)
    K2 = _vector(params, _ASMC_P, _ASMC_K2, n, m)
    p12 = _vector(params, _ASMC_P, _ASMC_P12, n, m)
    p22 = _vector(params, _ASMC_P, _ASMC_P22, n, m)
    step_P = _vector(params, _ASMC_P, _ASMC_STEP_P, n, m)
    step_rho = _vector(params, _ASMC_P, _ASMC_STEP_RHO, n, m)
    leak_P = _vector(params, _ASMC_P, _ASMC_LEAK_P, n, m)
    leak_rho = _vector(params, _ASMC_P, _ASMC_LEAK_RHO, n, m)
    rho_max = _vector(params, _ASMC_P, _ASMC_RHO_MAX, n, m)
    z = _vector(state, _ASMC_S, _ASMC_Z, n, m)
    rho_hat = _vector(state, _ASMC_S, _ASMC_RHO_HAT, n, m)
    P_hat = _block(state, _ASMC_S, _ASMC_P_HAT, n, m)
    phi = np.empty(m + 1)
    basis_into(math.sin(params[_ASMC_OMEGA] * t), m, phi)
    advance_before, advance_after = backward and not first, not backward
    for i in range(n):
        if advance_before and not (anti_windup and held_by_windup(e[i], saturation[i])):
            z[i] += Ts * e[i]
        s[i] = kp[i] * e[i] + ki[i] * z[i] + kd[i] * e_dot[i]
    s_l1 = 0.0
    for i in range(n):
        s_l1 += abs(s[i])
    for i in range(n):
        gamma = p12[i] * e[i] + p22[i] * e_dot[i]
        r = reach(s[i], K1[i], K2[i], alpha, use_sign, slope)
        drive_P = kd[i] * s[i] + gamma
        drive_rho = (s[i] + gamma / kd[i]) * r
        if anti_windup:
            if held_by_windup(drive_P, saturation[i]):
                drive_P = 0.0
            if held_by_windup(drive_rho * r, saturation[i]):
                drive_rho = 0.0
        rho_next = min(max((rho_hat[i] + step_rho[i] * drive_rho) * leak_rho[i], 0.0), rho_max[i])
        if advance_before:
            adapt_column(P_hat, i, phi, step_P[i] * drive_P, leak_P[i])
            rho_hat[i] = rho_next
        H_hat[i] = 0.0
        for k in range(m + 1):
            H_hat[i] += phi[k] * P_hat[k, i]
        rho_used[i] = rho_hat[i]
        if u_c_code == 0:
            u_c = -(h[i] / kd[i]) * s[i]
        elif u_c_code == 2:
            u_c = -(h[i] / kd[i]) * s_l1
        else:
            u_c = 0.0
        U[i] = (
            kp[i] * e_dot[i] + ki[i] * e[i] + kd[i] * eta_d_ddot[i] + kd[i] * H_hat[i]
            + h[i] * s[i] + rho_hat[i] * r
        ) / kd[i] + u_c  # fmt: skip
        if advance_after:
            adapt_column(P_hat, i, phi, step_P[i] * drive_P, leak_P[i])
            rho_hat[i] = rho_next
            if not (anti_windup and held_by_windup(e[i], saturation[i])):
                z[i] += Ts * e[i]


@njit(cache=True)
def _fat(params, state, n, t, first, e, e_dot, eta_d_ddot, saturation, U, gamma, H_hat, rho):
    m = int(params[_FAT_M])
    use_sign, full_feedback = params[_FAT_SIGN] != 0.0, params[_FAT_FULL_FEEDBACK] != 0.0
    backward, anti_windup = params[_FAT_BACKWARD] != 0.0, params[_FAT_ANTI_WINDUP] != 0.0
    k0 = _vector(params, _FAT_P, _FAT_K0, n, m)
    k1 = _vector(params, _FAT_P, _FAT_K1, n, m)
    p12 = _vector(params, _FAT_P, _FAT_P12, n, m)
    p22 = _vector(params, _FAT_P, _FAT_P22, n, m)
    rho0 = _vector(params, _FAT_P, _FAT_RHO0, n, m)
    boundary = _vector(params, _FAT_P, _FAT_BOUNDARY, n, m)
    step_P = _vector(params, _FAT_P, _FAT_STEP_P, n, m)
    leak_P = _vector(params, _FAT_P, _FAT_LEAK_P, n, m)
    P_hat = _block(state, _FAT_S, _FAT_P_HAT, n, m)
    phi = np.empty(m + 1)
    basis_into(math.sin(params[_FAT_OMEGA] * t), m, phi)
    advance_before, advance_after = backward and not first, not backward
    for i in range(n):
        gamma[i] = p12[i] * e[i] + p22[i] * e_dot[i]
        held = anti_windup and held_by_windup(gamma[i], saturation[i])
        step = 0.0 if held else step_P[i] * gamma[i]
        if advance_before:
            adapt_column(P_hat, i, phi, step, leak_P[i])
        H_hat[i] = 0.0
        for k in range(m + 1):
            H_hat[i] += phi[k] * P_hat[k, i]
        if use_sign:
            switch = np.sign(gamma[i])
        else:
            switch = min(max(gamma[i] / (p22[i] * boundary[i]), -1.0), 1.0)
        U[i] = H_hat[i] + rho0[i] * switch
        if full_feedback:
            U[i] += eta_d_ddot[i] + k1[i] * e_dot[i] + k0[i] * e[i]
        if advance_after:
            adapt_column(P_hat, i, phi, step, leak_P[i])
        rho[i] = rho0[i]


@njit(cache=True)
def _computed_torque(params, state, n, e, e_dot, eta_d_ddot, U):
    compensation = int(params[_CT_COMPENSATION])
    kp = _vector(params, _CT_P, _CT_KP, n, 0)
    kd = _vector(params, _CT_P, _CT_KD, n, 0)
    gain = _vector(params, _CT_P, _CT_GAIN, n, 0)
    deadband = _vector(params, _CT_P, _CT_DEADBAND, n, 0)
    smoothing = _vector(params, _CT_P, _CT_SMOOTHING, n, 0)
    bias = _vector(state, _CT_S, _CT_BIAS, n, n - 1)
    mass = _block(state, _CT_S, _CT_MASS, n, n - 1)
    for i in range(n):
        torque = 0.0
        for j in range(n):
            torque += mass[i, j] * (eta_d_ddot[j] + kd[j] * e_dot[j] + kp[j] * e[j])
        u_linear = (torque + bias[i]) / gain[i]
        if compensation == 0:
            u_linear += deadband[i] * np.sign(u_linear)
        elif compensation == 1:
            u_linear += deadband[i] * np.tanh(u_linear / smoothing[i])
        U[i] = u_linear


@njit(cache=True)
def law_step(
    code, params, state, n, t, first, e, e_dot, eta_d_ddot, saturation,
    u_unsaturated, s, H_hat, rho_hat,
):  # fmt: skip
    """One controller sample of the compiled law ``code`` for n joints.

    The arrays are trusted (no checks): the controller that packed ``params`` and
    ``state`` guarantees their layout; every other array has shape (n,).

    Args:
        code: PID, SMC, ASMC_PID_FAT, FAT_ZIRKOHI or COMPUTED_TORQUE (int).
        params: The law's packed constants (:class:`CompiledLaw`).
        state: The law's packed states, advanced in place (COMPUTED_TORQUE: the model's
            terms at this sample, read only; the module docstring).
        n: Joint count (int).
        t: Sample time [s].
        first: True on the first sample after construction or reset (the states are
            used as they are, without an integration step before U).
        e: Tracking error e = η_d − η [deg].
        e_dot: ė = η̇_d − η̇ [deg/s].
        eta_d_ddot: η̈_d [deg/s²].
        saturation: The previous sample's saturation signs (−1, 0, +1), for anti-windup
            (zeros on a first sample).
        u_unsaturated: Output: the control voltage before saturation [V].
        s: Output: the sliding variable (``fat_zirkohi``: γ); NaN for ``pid`` and
            ``computed_torque``.
        H_hat: Output: Ĥ [V]; NaN for ``pid``, ``smc`` and ``computed_torque``.
        rho_hat: Output: ρ̂ as used in U (``fat_zirkohi``: ρ0); NaN for ``pid``, ``smc`` and
            ``computed_torque``.
    """
    if code == PID:
        _pid(params, state, n, first, e, e_dot, saturation, u_unsaturated)
        s[:] = np.nan
        H_hat[:] = np.nan
        rho_hat[:] = np.nan
    elif code == SMC:
        _smc(params, n, e, e_dot, eta_d_ddot, u_unsaturated, s)
        H_hat[:] = np.nan
        rho_hat[:] = np.nan
    elif code == ASMC_PID_FAT:
        _asmc(
            params, state, n, t, first, e, e_dot, eta_d_ddot, saturation,
            u_unsaturated, s, H_hat, rho_hat,
        )  # fmt: skip
    elif code == FAT_ZIRKOHI:
        _fat(
            params, state, n, t, first, e, e_dot, eta_d_ddot, saturation,
            u_unsaturated, s, H_hat, rho_hat,
        )  # fmt: skip
    elif code == COMPUTED_TORQUE:
        _computed_torque(params, state, n, e, e_dot, eta_d_ddot, u_unsaturated)
        s[:] = np.nan
        H_hat[:] = np.nan
        rho_hat[:] = np.nan
    else:
        raise ValueError("law_step: unknown law code")


@njit(cache=True, inline="always")
def saturate_into(unsaturated, u_max, U, saturation):
    """U = clip(unsaturated, ±u_max) and its saturation signs, as ``ControllerBase.__call__``.

    Args:
        unsaturated: The law's voltage before saturation [V], shape (n,).
        u_max: Voltage limit per joint [V], shape (n,).
        U: Output: the saturated voltage [V], shape (n,).
        saturation: Output: sign(unsaturated − U) (−1, 0, +1), shape (n,).
    """
    for i in range(unsaturated.shape[0]):
        value = min(max(unsaturated[i], -u_max[i]), u_max[i])
        U[i] = value
        saturation[i] = np.sign(unsaturated[i] - value)


@njit(cache=True)
def law_along(
    code, params, state, n, t, e, e_dot, eta_d_ddot, u_max, U, s, H_hat, rho_hat, states
):  # fmt: skip
    """:func:`law_step` at every sample of a run, as per-sample calls from a fresh start would.

    Sample 0 is a first sample; each sample's anti-windup reads the previous one's saturation,
    and U is saturated, both as :meth:`uvms_control.base.ControllerBase.__call__` does. The
    arrays are trusted (no checks), as for :func:`law_step`.

    Args:
        code: The law's code, as for :func:`law_step`.
        params: Its packed constants.
        state: Its packed states, advanced in place from the state to replay from.
        n: Joint count (int).
        t: Sample times [s], shape (N,).
        e: Errors e = η_d − η [deg], shape (N, n).
        e_dot: ė [deg/s], shape (N, n).
        eta_d_ddot: η̈_d [deg/s²], shape (N, n).
        u_max: Voltage limit per joint [V], shape (n,).
        U: Output: the saturated voltage [V], shape (N, n).
        s: Output: :func:`law_step`'s ``s`` per sample, shape (N, n).
        H_hat: Output: its ``H_hat``, shape (N, n).
        rho_hat: Output: its ``rho_hat``, shape (N, n).
        states: Output: ``state`` after each sample, shape (N, state size).
    """
    saturation = np.zeros(n)
    unsaturated = np.empty(n)
    for k in range(t.shape[0]):
        law_step(
            code, params, state, n, t[k], k == 0, e[k], e_dot[k], eta_d_ddot[k], saturation,
            unsaturated, s[k], H_hat[k], rho_hat[k],
        )  # fmt: skip
        saturate_into(unsaturated, u_max, U[k], saturation)
        states[k] = state
