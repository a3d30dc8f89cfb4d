"""Hydraulic actuators (ideal gain, lag, valve), per joint: torque, state rate, damping.

The valve's joint friction (:func:`friction`) is viscous plus a smoothed Coulomb term whose
level rises from c_c to the breakaway c_c + c_s at rest (stiction, a Stribeck peak of width
v_s): f(q̇) = c_v q̇ + (c_c + c_s e^(−(q̇/v_s)²)) tanh(q̇/q̇_s); c_s = 0 is plain Coulomb.

Layouts and conventions: :mod:`uvms_dyn.plant.kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# actuator columns
A_MODEL = 0  # 0 ideal, 1 lag, 2 valve
A_GAIN = 1  # λ [N m/V]
A_TIME_CONSTANT = 2  # T_s [s]
A_VOLTAGE_MAX = 3  # U_max [V]
A_DEADBAND = 4  # U₀ [V]
A_NO_LOAD_SPEED = 5  # K_v [rad/s]
A_PRESSURE_GAIN = 6  # B_h [N m s/rad]
A_TORQUE_MAX = 7  # τ_max [N m]
A_VISCOUS = 8  # [N m s/rad]
A_COULOMB = 9  # [N m]
A_VELOCITY_SCALE = 10  # [rad/s]
A_STICTION = 11  # breakaway above Coulomb c_s [N m]
A_STRIBECK_SPEED = 12  # v_s [rad/s]
ACTUATOR_WIDTH = 13


@njit(cache=True)
def friction(actuators, j, qd):
    """Joint j's friction torque f(q̇) [N m] at speed q̇ [rad/s] (module docstring)."""
    level = actuators[j, A_COULOMB]
    stiction = actuators[j, A_STICTION]
    if stiction > 0.0:
        ratio = qd / actuators[j, A_STRIBECK_SPEED]
        level += stiction * np.exp(-ratio * ratio)
    return actuators[j, A_VISCOUS] * qd + level * np.tanh(qd / actuators[j, A_VELOCITY_SCALE])


@njit(cache=True)
def friction_damping(actuators, j, qd):
    """The non-negative part of joint j's friction slope ∂f/∂q̇ [N m s/rad] at q̇ [rad/s].

    c_v + (c_c + c_s e^(−(q̇/v_s)²)) sech²(q̇/q̇_s)/q̇_s: every term of ∂f/∂q̇ but the falling
    Stribeck slope −2 c_s (q̇/v_s²) e^(−(q̇/v_s)²) tanh(q̇/q̇_s) ≤ 0, which is left out so that
    the damping stays ≥ 0 (see :func:`damping_into`).
    """
    level = actuators[j, A_COULOMB]
    stiction = actuators[j, A_STICTION]
    if stiction > 0.0:
        ratio = qd / actuators[j, A_STRIBECK_SPEED]
        level += stiction * np.exp(-ratio * ratio)
    scale = actuators[j, A_VELOCITY_SCALE]
    sech = 1.0 / np.cosh(qd / scale)
    return actuators[j, A_VISCOUS] + level * sech * sech / scale


@njit(cache=True, error_model="numpy", _nrt=False)
def actuator_into(actuators, state, command, velocity, torque, rate):
    """Write each joint's torque τ [N m] and state rate ẋ into ``torque`` and ``rate``, (nv,)."""
    nv = state.shape[0]
    for j in range(nv):
        model = actuators[j, A_MODEL]
        u = command[j]
        if model == 0.0:
            torque[j] = actuators[j, A_GAIN] * u
            rate[j] = 0.0
            continue
        if model == 2.0:
            umax = actuators[j, A_VOLTAGE_MAX]
            u0 = actuators[j, A_DEADBAND]
            us = min(max(u, -umax), umax)
            if abs(us) <= u0:
                target = 0.0
            else:
                target = (us - u0 * np.sign(us)) / (umax - u0)
        else:
            target = u
        time_constant = actuators[j, A_TIME_CONSTANT]
        if time_constant > 0.0:
            x = state[j]
            rate[j] = (target - x) / time_constant
        else:
            x = target
            rate[j] = 0.0
        if model == 1.0:
            torque[j] = actuators[j, A_GAIN] * x
        else:
            qd = velocity[j]
            tmax = actuators[j, A_TORQUE_MAX]
            hydraulic = actuators[j, A_PRESSURE_GAIN] * (actuators[j, A_NO_LOAD_SPEED] * x - qd)
            torque[j] = min(max(hydraulic, -tmax), tmax) - friction(actuators, j, qd)


@njit(cache=True, error_model="numpy", _nrt=False)
def damping_into(actuators, state, command, velocity, out):
    """Write each joint's actuator damping D_j = −∂τ_j/∂q̇_j [N m s/rad] into ``out``, (nv,).

    For the valve: the hydraulic damping B_h while the torque clip does not bind, plus the
    non-negative part of the friction slope (:func:`friction_damping`): the viscous c_v and
    the slope at rest of the smoothed Coulomb and stiction level,
    (c_c + c_s e^(−(q̇/v_s)²)) sech²(q̇/q̇_s)/q̇_s. The ``ideal`` and ``lag`` models have
    none (0). This is the stiff part of the plant's Jacobian that the Rosenbrock step treats
    implicitly. The falling Stribeck slope of stiction (negative damping, ≤ 0) is left out: a
    W-method keeps its order for any W, and with D ≥ 0 the matrix M + hγD it factors stays
    positive definite; the left-out part is not stiff for v_s ≳ q̇_s (it is handled
    explicitly, as every other force).

    Args:
        actuators: Parameters, shape (nv, ACTUATOR_WIDTH).
        state: Continuous actuator state x, shape (nv,).
        command: Delayed command U(t − T_d) [V], shape (nv,).
        velocity: Joint velocities q̇ [rad/s], shape (nv,).
        out: Damping per joint, shape (nv,), written.
    """
    for j in range(state.shape[0]):
        if actuators[j, A_MODEL] != 2.0:
            out[j] = 0.0
            continue
        umax = actuators[j, A_VOLTAGE_MAX]
        u0 = actuators[j, A_DEADBAND]
        if actuators[j, A_TIME_CONSTANT] > 0.0:
            x = state[j]
        else:
            us = min(max(command[j], -umax), umax)
            x = 0.0 if abs(us) <= u0 else (us - u0 * np.sign(us)) / (umax - u0)
        qd = velocity[j]
        gain = actuators[j, A_PRESSURE_GAIN]
        hydraulic = gain * (actuators[j, A_NO_LOAD_SPEED] * x - qd)
        out[j] = (gain if abs(hydraulic) < actuators[j, A_TORQUE_MAX] else 0.0) + (
            friction_damping(actuators, j, qd)
        )


@njit(cache=True)
def actuator_output(actuators, state, command, velocity):
    """Actuator torque τ [N m] and state rate ẋ, both shape (nv,), for delayed commands [V]."""
    nv = state.shape[0]
    torque = np.empty(nv)
    rate = np.empty(nv)
    actuator_into(actuators, state, command, velocity, torque, rate)
    return torque, rate
