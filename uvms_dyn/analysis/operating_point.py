"""The point of a scenario's reference about which its loop is linearized, at one time.

At time t* the controlled joints are on their reference (η = η_d(t*), η̇ = η̇_d(t*)), the held
joints at their hold angle at rest, and every joint accelerates as the reference does
(η̈ = η̈_d, 0 for the held ones). The torque this takes is the plant's inverse dynamics,
τ* = M(q*) q̈* + b(q*, q̇*, t*) (added mass in M, the current at t*). Each joint's actuator
delivers τ* at q̇* under a constant command U* with its state settled
(:meth:`~uvms_dyn.plant.actuator.ActuatorBank.settled_state`): U* is found by bisection on
[−U_max, U_max], where the settled torque is non-decreasing in U. The point is a point of a
trajectory, not an equilibrium (ẏ* = [q̇*, q̈*, 0]); its linearization is the frozen-time
model of the loop along the reference.

Units: q [rad | m], q̇ [rad/s | m/s] in the plant's velocity order; U* the plant's (delayed)
command [V], which the loop sends as sign·U of the controller's voltage.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from uvms_dyn.errors import InputError
from uvms_dyn.experiment.scenario import Scenario
from uvms_dyn.plant.actuated import ActuatedPlant

BISECTIONS = 80
"""Halvings of [−U_max, U_max] in the search for U* (resolution 2·U_max/2⁸⁰)."""


class OperatingPoint(NamedTuple):
    """A frozen point of the loop along the reference (module docstring).

    Attributes:
        time: t* [s].
        state: y* = [q*, q̇*, x*], shape (3 na,).
        command: The plant's command U* [V], shape (na,), velocity order.
        torque: τ* [N m | N], shape (na,).
        reachable: Per joint, whether the actuator delivers τ* with |U*| < U_max, shape (na,)
            (False: U* is clipped to ±U_max and the loop is saturated there).
        deadband: Per joint, whether |U*| ≤ U₀ of a valve (the command's slope is 0 there and
            the joint's loop is open in the linear model), shape (na,).
    """

    time: float
    state: np.ndarray
    command: np.ndarray
    torque: np.ndarray
    reachable: np.ndarray
    deadband: np.ndarray


def _settled_torque(plant: ActuatedPlant, command: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    bank = plant.actuators
    return bank.torque(bank.settled_state(command), command, velocity)


def operating_point(scenario: Scenario, plant: ActuatedPlant, t: float) -> OperatingPoint:
    """The point of ``scenario``'s reference at time t on ``plant`` (module docstring).

    Args:
        scenario: A fixed-base scenario (its reference, controlled and held joints).
        plant: Its plant (:func:`~uvms_dyn.experiment.build.build_plant`).
        t: t* [s].

    Raises:
        InputError: a floating base (only a fixed base is linearized).
    """
    if plant.plant.floating:
        raise InputError("operating_point: a floating base is not linearized; use a fixed base")
    arm = scenario.arm.model
    eta, eta_dot, eta_ddot = scenario.reference.at(t)
    q, v, a = np.zeros(arm.nv), np.zeros(arm.nv), np.zeros(arm.nv)
    for i, name in enumerate(scenario.arm.controlled):
        joint = arm.joint_index(name)
        angles = arm.angle_map([joint])
        q[joint] = angles.to_joint(eta[i])[0]
        v[joint] = angles.rate_to_joint(eta_dot[i])[0]
        a[joint] = angles.rate_to_joint(eta_ddot[i])[0]
    for name, angle in scenario.hold.angles.items():
        joint = arm.joint_index(name)
        q[joint] = arm.angle_map([joint]).to_joint(angle)[0]
    torque = plant.plant.inverse_dynamics(q, v, a, t)
    limit = np.array([p.voltage_max for p in plant.actuators.params])
    low, high = -limit.copy(), limit.copy()
    reachable = (_settled_torque(plant, low, v) <= torque) & (
        torque <= _settled_torque(plant, high, v)
    )
    for _ in range(BISECTIONS):
        middle = 0.5 * (low + high)
        below = _settled_torque(plant, middle, v) < torque
        low, high = np.where(below, middle, low), np.where(below, high, middle)
    command = 0.5 * (low + high)
    deadband = np.array(
        [p.model == "valve" and abs(u) <= p.deadband for p, u in zip(
            plant.actuators.params, command, strict=True)]
    )  # fmt: skip
    state = np.concatenate([q, v, plant.actuators.settled_state(command)])
    return OperatingPoint(float(t), state, command, torque, reachable, deadband)
