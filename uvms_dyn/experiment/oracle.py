"""The computed-torque oracle's model: the true plant seen in paper units of the controlled joints.

``computed_torque`` is the one controller handed a model of the plant. It gets the
plant itself through :class:`PaperUnitsPlant`: the controlled rows of the joint-space
dynamics in paper degrees, with the held joints at their hold angle and at rest. On a
floating base the oracle measures the joints only: its model holds the vehicle at its
set-point and at rest (the rows of a still base). :meth:`PaperUnitsPlant.compiled` gives its
compiled twin, :class:`~uvms_dyn.experiment.oracle_kernel.OracleModel`, with which the
compiled loop runs the oracle.
"""

from __future__ import annotations

import math

import numpy as np

from uvms_dyn.experiment.oracle_kernel import OracleModel
from uvms_dyn.experiment.scenario import Scenario
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.kernels.plant import workspace


class PaperUnitsPlant:
    """The true plant seen in paper coordinates of the controlled joints (the oracle's model).

    With η_c = S·degrees(q_c) + offset (S the diagonal of angle-map signs) and the
    torque τ_η = S·τ_q conjugate to the paper direction, M q̈ + b = τ restricted to
    the controlled rows, with the held joints at their hold angle and at rest, is

        mass_matrix(η) = (π/180)·S M_cc S  [N m per deg/s²]
        bias(η, η̇) = S·(b_c + B_h q̇_c + f(q̇_c))  [N m]

    where B_h q̇ is the valve's hydraulic damping (the part of the valve a static gain
    τ = λU misses) and f its joint friction (viscous, Coulomb and stiction,
    :meth:`~uvms_dyn.plant.actuator.ActuatorParams.friction`; all 0 for the ``ideal`` and
    ``lag`` actuators). Dead time, deadband, saturation and spool lag are not in the model
    (the oracle compensates the deadband itself).

    Args:
        plant: The plant.
        scenario: Its scenario (controlled joints and hold angles).
    """

    def __init__(self, plant: ActuatedPlant, scenario: Scenario):
        arm = scenario.arm.model
        self._actuated = plant
        self._plant = plant.plant
        self._columns = np.array([arm.joint_index(name) for name in scenario.arm.controlled])
        self._map = arm.angle_map(self._columns)
        self._signs = self._map.sign
        held = {arm.joint_index(name): angle for name, angle in scenario.hold.angles.items()}
        model = self._plant.model
        base_q, base_v = model.nq - arm.nv, model.nv - arm.nv  # the vehicle's entries, if any
        self._rows = self._columns + base_v
        self._system_q = np.zeros(model.nq)
        self._system_v = np.zeros(model.nv)
        if base_q:
            self._system_q[:base_q] = scenario.base.setpoint
        # views of the joints' entries: _state writes the joints, the vehicle stays put
        self._q = self._system_q[base_q:]
        self._v = self._system_v[base_v:]
        for index, angle in held.items():
            self._q[index] = float(arm.joints[index].angle_map.to_joint(angle))
        valve = [p if p.model == "valve" else None for p in plant.actuators.params]
        self._valves = [valve[j] for j in self._columns]
        self._damping = np.array([p.pressure_gain if p else 0.0 for p in self._valves])
        self._base_q = base_q

    def compiled(self, mass: np.ndarray, bias: np.ndarray) -> OracleModel:
        """This model as the compiled loop evaluates it, writing its terms into mass and bias.

        Args:
            mass: Where :func:`~uvms_dyn.experiment.oracle_kernel.model_terms_into` writes
                M(η) [N m per deg/s²], float64, C-contiguous, shape (n, n) (the oracle's
                :attr:`~uvms_control.computed_torque.ComputedTorque.model_terms`).
            bias: Where it writes b(η, η̇) [N m], float64, shape (n,).

        Returns:
            The active :class:`~uvms_dyn.experiment.oracle_kernel.OracleModel`, on tables of
            its own of this model's plant, the water current of t = 0.
        """
        tables = CompiledPlant(self._actuated).tables
        current = self._plant.water.current.velocity(0.0)  # bias()'s default t = 0
        return OracleModel(
            active=True,
            tables=tables,
            work=workspace(tables),
            q=self._system_q.copy(),
            v=np.zeros_like(self._system_v),
            q_index=(self._columns + self._base_q).astype(np.int64),
            v_index=self._rows.astype(np.int64),
            joint=self._columns.astype(np.int64),
            signs=np.array(self._signs, dtype=float),
            offsets=np.array(self._map.offset, dtype=float),
            damping=np.array(self._damping, dtype=float),
            valve=np.array([0.0 if p is None else 1.0 for p in self._valves]),
            current=np.array(current, dtype=float),
            mass=mass,
            bias=bias,
        )

    def _state(self, eta: np.ndarray, eta_dot: np.ndarray | None) -> None:
        self._q[self._columns] = self._map.to_joint(eta)
        self._v[:] = 0.0
        if eta_dot is not None:
            self._v[self._columns] = self._map.rate_to_joint(eta_dot)

    def mass_matrix(self, eta: np.ndarray) -> np.ndarray:
        """M(η) [N m per deg/s²], shape (n, n), for η [deg] shape (n,)."""
        self._state(eta, None)
        mass = self._plant.mass_matrix(self._system_q)[np.ix_(self._rows, self._rows)]
        return math.radians(1.0) * (self._signs[:, None] * mass * self._signs[None, :])

    def bias(self, eta: np.ndarray, eta_dot: np.ndarray) -> np.ndarray:
        """b(η, η̇) [N m], shape (n,), for η [deg] and η̇ [deg/s], each shape (n,)."""
        self._state(eta, eta_dot)
        bias = self._plant.bias(self._system_q, self._system_v)[self._rows]
        rate = self._v[self._columns]
        friction = np.array(
            [0.0 if p is None else float(p.friction(v))
             for p, v in zip(self._valves, rate, strict=True)]
        )  # fmt: skip
        return self._signs * (bias + self._damping * rate + friction)
