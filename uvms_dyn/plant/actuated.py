"""The actuated plant: the plant driven by its actuators (and a vehicle's thrusters), one ODE.

:class:`ActuatedPlant` joins a :class:`~uvms_dyn.plant.dynamics.Plant` (rigid body and
hydrodynamics, M v̇ + b = τ), the arm's :class:`~uvms_dyn.plant.actuator.ActuatorBank` and,
on a floating base, the thrusters at work (:class:`~uvms_dyn.plant.thrusters.ThrusterBank`)
into one state y = [q, v, x_act, x_thr] and its derivative ẏ(t, y, U): what the integrators
(:mod:`uvms_dyn.plant.integrate`) advance and the compiled plant (:mod:`uvms_dyn.plant.compiled`)
packs. It also gives the stiff block the Rosenbrock step treats implicitly, the actuator
torque and the linearization about a point (:mod:`uvms_dyn.plant.linearize`). SI units,
commands U in V; q, v and τ in the system's sizes (:class:`~uvms_dyn.plant.dynamics.Plant`).
:meth:`ActuatedPlant.derivative` is the unvalidated hot path; the other methods validate
their arguments (:class:`~uvms_dyn.errors.InputError` naming the argument).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from uvms_dyn import validate
from uvms_dyn.errors import InputError
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.dynamics import Plant, _time
from uvms_dyn.plant.kernels import dynamics as dynamics_kernels
from uvms_dyn.plant.kernels.thrusters import THRUSTER_WIDTH
from uvms_dyn.plant.linearize import Linearization, linearize
from uvms_dyn.plant.thrusters import ThrusterBank


class ActuatedPlant:
    """The plant driven by its actuators (and a vehicle's thrusters), one ODE on y.

    y = [q, v, x_act, x_thr]. Sizes: q (nq), v (nv) of the system (``plant.model``: nq = nv =
    the arm's joints on a fixed base; 7 + joints and 6 + joints on a floating one), x_act
    (na = the arm's joints), the actuators' continuous state (:mod:`uvms_dyn.plant.actuator`),
    and x_thr (nt), the thrusters' (:mod:`uvms_dyn.plant.thrusters`; nt = 0 without thrusters
    at work: a fixed base, or a passive vehicle). The actuators drive the joints, the thrusters
    the vehicle (their thrusts T f are the body wrench on it), following
    :attr:`thrust_command`, held until changed. The dead-time FIFO stays outside y and is
    advanced once per plant step by the caller (``command = delay_line.push(U)``), its
    output held over the step.

    Args:
        plant: The plant.
        actuators: The actuator bank of the same arm.
        thrusters: The vehicle's thrusters at work (a floating base's), or None.

    Attributes:
        plant: The plant.
        actuators: The actuator bank.
        thrusters: The thruster bank, or None.
        nv: Number of arm joints (= na).
        size: Length of y, nq + nv + na + nt.
        sizes: (nq, nv, na, nt) of the system, int64.
        thrust_command: The thrusts f_c [N] the thrusters are commanded (the DP's), shape
            (nt,), zero until set; :meth:`derivative` reads it.
    """

    def __init__(
        self, plant: Plant, actuators: ActuatorBank, thrusters: ThrusterBank | None = None
    ):
        if actuators.nv != plant.nv:
            raise InputError(f"actuators: bank for {actuators.nv} joints, plant has {plant.nv}")
        if thrusters is not None and not plant.floating:
            raise InputError("thrusters: a fixed base has no vehicle to push")
        self.plant = plant
        self.actuators = actuators
        self.thrusters = thrusters
        self.nv = plant.nv
        count = 0 if thrusters is None else thrusters.size
        self.sizes = np.array([*plant.sizes, count], dtype=np.int64)
        self.size = int(self.sizes.sum())
        self.thrust_command = np.zeros(count)
        table = np.zeros((0, THRUSTER_WIDTH)) if thrusters is None else np.array(thrusters.table)
        configuration = (
            np.zeros((6, 0)) if thrusters is None else plant.vehicle.configuration_matrix
        )
        self._constants = (
            *plant._constants, actuators.packed, table, np.ascontiguousarray(configuration),
            self.sizes,
        )  # fmt: skip

    @property
    def velocity_rows(self) -> slice:
        """The rows of v in y."""
        nq, nv = (int(n) for n in self.sizes[:2])
        return slice(nq, nq + nv)

    def state(
        self, q: ArrayLike, v: ArrayLike, actuator_state: ArrayLike | None = None
    ) -> np.ndarray:
        """Pack y = [q [rad | m], v [rad/s | m/s], x_act, x_thr], shape (size,).

        q and v have the system's sizes (``plant.model.nq``, ``plant.model.nv``); x_act
        defaults to 0, x_thr is 0 (the thrusters at rest).
        """
        parts = [self.plant._configuration(q), self.plant._vector("v", v)]
        parts.append(
            np.zeros(self.nv)
            if actuator_state is None
            else self.plant._vector("actuator_state", actuator_state, self.nv)
        )
        parts.append(np.zeros(int(self.sizes[3])))
        return np.concatenate(parts)

    def split(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Views (q, v, x_act) of a state y: shapes (nq,), (nv,), (na,) (x_thr: the rest)."""
        rows = self.velocity_rows
        return y[: rows.start], y[rows], y[rows.stop : rows.stop + self.nv]

    def normalise(self, y: np.ndarray) -> np.ndarray:
        """The state with the vehicle's quaternion divided by its norm (a new array).

        The step that follows each integration step on the embedding (see
        :mod:`uvms_dyn.plant.kernels.rk4`); on a fixed base, y itself.
        """
        if not self.plant.floating:
            return y
        y = y.copy()
        y[3:7] /= np.linalg.norm(y[3:7])
        return y

    def derivative(self, t: float, y: np.ndarray, command: np.ndarray) -> np.ndarray:
        """ẏ = [q̇, v̇, ẋ_act, ẋ_thr], shape (size,), WITHOUT argument validation (hot path).

        q̇ is the rate of the embedding: a 1-DOF joint's v, the vehicle's ṗ = R v_b and
        quaternion rate ½ q ⊗ (ω_b, 0) (Pinocchio is called at the normalised quaternion);
        the thrusters follow :attr:`thrust_command`.

        Args:
            t: Time [s] (for the current).
            y: State, float64 array of shape (size,).
            command: Delayed command U(t − T_d) [V], float64 array of shape (na,).
        """
        plant = self.plant
        rows = self.velocity_rows
        q = y[: rows.start]
        if plant.floating:
            q = q.copy()
            q[3:7] /= np.linalg.norm(q[3:7])
        pin.crba(plant.model, plant.data, q)
        pin.nonLinearEffects(plant.model, plant.data, q, y[rows])
        return dynamics_kernels.state_derivative(
            *self._constants,
            y,
            command,
            self.thrust_command,
            plant.water.current.velocity(t),
            plant._mass_view,
            plant._nle_view,
        )

    def stiff_part(self, y: np.ndarray, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M(q), D): the mass matrix, shape (nv, nv), and the damping of v, shape (nv,).

        The stiff block of the Jacobian ∂v̇/∂v ≈ −M⁻¹ diag(D) that the Rosenbrock step
        (:func:`uvms_dyn.plant.integrate.rosenbrock_step`) treats implicitly: the actuator
        damping on the joints' rows, zero on the vehicle's; y and the delayed command [V]
        as :meth:`derivative` (not validated).
        """
        q, v, x = self.split(y)
        start = int(self.sizes[1] - self.nv)
        mass = self.plant.mass_matrix(self.normalise(y)[: len(q)])
        damping = np.zeros(int(self.sizes[1]))
        damping[start:] = self.actuators.damping(x, command, v[start:])
        return mass, damping

    def torque(self, y: ArrayLike, command: ArrayLike) -> np.ndarray:
        """Actuator torque τ [N m | N], shape (na,), at state y for the delayed command [V]."""
        y = validate.vector("y", y, self.size)
        _, v, x = self.split(y)
        return self.actuators.torque(x, command, v[int(self.sizes[1] - self.nv) :])

    def linearize(self, y: ArrayLike, command: ArrayLike, t: float = 0.0) -> Linearization:
        """ẏ ≈ A (y − y*) + B (U − U*) about (y*, U*) at time t (:mod:`uvms_dyn.plant.linearize`).

        Fixed base only: a floating base is refused (its quaternion has no linear chart here).

        Args:
            y: The state y* = [q, v, x_act], shape (size,) = (3 na,).
            command: The delayed command U* [V], shape (na,).
            t: Time [s] (for the current).

        Returns:
            A and B in continuous time with their error estimates
            (:class:`~uvms_dyn.plant.linearize.Linearization`; ``to_statespace()`` gives
            python-control's ``StateSpace``).

        Raises:
            InputError: a floating base, or a wrong shape or non-finite entry (names it).
        """
        if self.plant.floating:
            raise InputError(
                "linearize: the arm rides a vehicle (a floating base); only a fixed base is "
                "linearized"
            )
        y = self.plant._vector("y", y, self.size)
        command = self.plant._vector("command", command, self.nv)
        plant = self.plant
        return linearize(
            plant.model, plant.data, plant._constants, self.actuators.packed,
            plant._current(t), (y, command, _time(t)), plant.arm.joint_names,
        )  # fmt: skip
