"""The states the identities are evaluated at, and the free motions they integrate.

:func:`random_states` draws an arm's joint states, :func:`system_states` a system's (on a
floating base also the vehicle's pose and twist); :func:`free_motion` integrates the plant
without actuators, optionally under given joint torques, by DOP853 on the embedding of the
configuration (a vehicle's position and quaternion, renormalised where the plant reads them),
and :func:`without_dissipation` removes what dissipates (the links' drag, the vehicle's
damping) for the conservation laws.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.plant.dynamics import Plant

#: Most derivative evaluations a free motion may take.
MAX_EVALUATIONS = 400_000
#: Half the side of the cube the vehicle's random positions are drawn in [m].
POSITION_RANGE = 1.0


class TooManyEvaluations(Exception):
    """A free motion needed more than :data:`MAX_EVALUATIONS` derivative evaluations."""


def random_states(
    arm: ArmModel, rng: np.random.Generator, count: int, speed: float = 1.0
) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` joint states (q, q̇), each shape (nv,): q uniform within the limits, q̇ normal.

    An unbounded joint's position is uniform in [−π, π]; q̇ has standard deviation
    ``speed`` [rad/s | m/s].
    """
    low = np.array([j.lower if np.isfinite(j.lower) else -math.pi for j in arm.joints])
    high = np.array([j.upper if np.isfinite(j.upper) else math.pi for j in arm.joints])
    return [(rng.uniform(low, high), speed * rng.standard_normal(arm.nv)) for _ in range(count)]


def system_states(
    arm: ArmModel, rng: np.random.Generator, count: int, speed: float = 1.0
) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` states (q, v) of the system, shapes (model.nq,) and (model.nv,).

    On a fixed base, :func:`random_states`. On a floating base q = [p_W, quaternion, joints]:
    the position uniform in a cube of side 2 :data:`POSITION_RANGE` about the origin, a
    uniformly random unit quaternion (x, y, z, w), the joints as :func:`random_states`; v =
    [ν, q̇] normal with standard deviation ``speed`` [m/s | rad/s].
    """
    if arm.vehicle is None:
        return random_states(arm, rng, count, speed)
    states = []
    for q_joints, _ in random_states(arm, rng, count, speed):
        quaternion = rng.standard_normal(4)
        position = rng.uniform(-POSITION_RANGE, POSITION_RANGE, 3)
        q = np.concatenate([position, quaternion / np.linalg.norm(quaternion), q_joints])
        states.append((q, speed * rng.standard_normal(arm.model.nv)))
    return states


def without_dissipation(arm: ArmModel) -> ArmModel:
    """The system in ideal fluid: no link drag (cross-flow, axial, linear), no vehicle damping.

    Added mass and buoyancy stay; the vehicle's rigid body is its file's, unchanged.
    """
    links = tuple(
        dataclasses.replace(link, cd_normal=0.0, cd_axial=0.0, linear_damping=np.zeros(6))
        for link in arm.links
    )
    vehicle = arm.vehicle
    if vehicle is not None:
        vehicle = dataclasses.replace(
            vehicle, damping_linear=np.zeros((6, 6)), damping_quadratic=np.zeros(6)
        )
    return dataclasses.replace(arm, links=links, vehicle=vehicle)


class FreeMotion(NamedTuple):
    """Samples of a free motion.

    Attributes:
        times: Sample times [s], shape (N,).
        q: Configurations [rad | m], shape (N, model.nq) (unit quaternions on a floating base).
        v: Velocities [rad/s | m/s], shape (N, model.nv).
    """

    times: np.ndarray
    q: np.ndarray
    v: np.ndarray


def free_motion(
    plant: Plant,
    q0: np.ndarray,
    v0: np.ndarray,
    seconds: float,
    torque: Callable[[float], np.ndarray] | None = None,
    rtol: float = 1e-10,
    samples: int = 41,
) -> FreeMotion:
    """Integrate the plant from (q0, v0) over ``seconds`` by DOP853, with no actuator.

    The state is the embedding y = [q, v] (a vehicle's position and quaternion; q̇ =
    [R v_b, ½ q ⊗ (ω_b, 0), joint rates], :meth:`ActuatedPlant.derivative` with ideal
    actuators under the command τ/λ, so that the joints feel exactly the torque asked for).

    Args:
        plant: The plant (its water as given).
        q0: Initial configuration, shape (model.nq,).
        v0: Initial velocity, shape (model.nv,).
        seconds: Duration [s].
        torque: The joint torques τ(t) [N m | N], shape (nv,), or None (no torque).
        rtol: Relative (and absolute) tolerance of DOP853.
        samples: Number of equally spaced samples, the start and the end included.

    Raises:
        TooManyEvaluations: more than :data:`MAX_EVALUATIONS` evaluations.
        ArithmeticError: the integrator failed (its message) or the state became non-finite.
    """
    from scipy.integrate import solve_ivp  # only the free motions need it

    bank = ActuatorBank(plant.arm, 1.0, "ideal")
    actuated = ActuatedPlant(plant, bank)
    gains = bank.gains
    nq, nv = (int(n) for n in plant.sizes[:2])
    idle = np.zeros(plant.nv)
    evaluations = [0]

    def derivative(t: float, y: np.ndarray) -> np.ndarray:
        evaluations[0] += 1
        if evaluations[0] > MAX_EVALUATIONS:
            raise TooManyEvaluations
        command = idle if torque is None else np.asarray(torque(t)) / gains
        return actuated.derivative(t, np.concatenate([y, idle]), command)[: nq + nv]

    times = np.linspace(0.0, seconds, samples)
    solution = solve_ivp(
        derivative, (0.0, seconds), np.concatenate([q0, v0]), method="DOP853",
        t_eval=times, rtol=rtol, atol=rtol,
    )  # fmt: skip
    if not solution.success or not np.all(np.isfinite(solution.y)):
        raise ArithmeticError(f"free motion failed: {solution.message}")
    q = solution.y[:nq].T.copy()
    if plant.floating:
        q[:, 3:7] /= np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
    return FreeMotion(solution.t, q, solution.y[nq:].T.copy())
