"""The actuated plant as compiled kernels: no Pinocchio call per evaluation.

:class:`CompiledPlant` packs an :class:`~uvms_dyn.plant.actuated.ActuatedPlant` once
(its kinematic tree, hydrodynamic links and actuators, plus the rigid-body tables of
:func:`uvms_dyn.plant.rigid.rigid_tables`) and calls
:mod:`uvms_dyn.plant.kernels.plant` (ẏ) and :mod:`uvms_dyn.plant.kernels.advance`
(one controller sample of plant steps with the dead-time FIFO inside, in scratch arrays
allocated once). It computes
the same ẏ as :meth:`ActuatedPlant.derivative`, which stays the validated reference
(Pinocchio's ``crba`` and ``nonLinearEffects``), up to the order of floating-point
additions.

The dead time is the plant's :class:`~uvms_dyn.plant.actuator.DelayLine` (exact for any
plant step), pushed once per plant step inside the kernel.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from uvms_dyn.errors import InputError
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import DelayLine
from uvms_dyn.plant.kernels import advance as advance_kernels
from uvms_dyn.plant.kernels import plant as plant_kernels
from uvms_dyn.plant.rigid import rigid_tables

METHODS = {"rk4": advance_kernels.RK4, "rosenbrock": advance_kernels.ROSENBROCK}
"""Integration methods by name: the classical RK4 and the ROS34PW2 Rosenbrock-W step with the
actuator damping implicit (:mod:`uvms_dyn.plant.kernels.rosenbrock`)."""


class SampleResult(NamedTuple):
    """What :meth:`CompiledPlant.advance` reports about one controller sample.

    Attributes:
        status: :data:`~uvms_dyn.plant.kernels.advance.STATUS_OK` or
            :data:`~uvms_dyn.plant.kernels.advance.STATUS_NON_FINITE`.
        steps: Plant steps taken (the last one made the state non-finite unless OK).
        delayed: Delayed command of the first plant step [V], shape (na,).
        rate: ẏ at the start of the sample under that command, shape (size,).
        torque: Generalized force there [N m | N], shape (model.nv,) (the actuator
            torques in the joints' entries).
    """

    status: int
    steps: int
    delayed: np.ndarray
    rate: np.ndarray
    torque: np.ndarray


class CompiledPlant:
    """An actuated plant packed for the compiled kernels.

    Args:
        plant: The actuated plant (its plant step is ``plant.actuators.step``).
        method: The integration method, one of :data:`METHODS`.

    Attributes:
        plant: The actuated plant.
        nv: Number of joints.
        step: Plant step h [s].
        method: The integration method.
        method_code: Its code for :func:`~uvms_dyn.plant.kernels.advance.advance_sample`.
        tables: The plant's :class:`~uvms_dyn.plant.kernels.plant.PlantTables`, as every
            kernel of :mod:`uvms_dyn.plant.kernels.plant` and
            :mod:`uvms_dyn.plant.kernels.advance` takes it.
        scratch: The scratch arrays of :meth:`advance`
            (:func:`~uvms_dyn.plant.kernels.advance.sample_scratch`), allocated once.
    """

    def __init__(self, plant: ActuatedPlant, method: str = "rk4"):
        if method not in METHODS:
            raise InputError(f"method: {method!r}; valid: {list(METHODS)}")
        self.plant = plant
        self.method = method
        self.method_code = METHODS[method]
        self.nv = plant.nv
        self.step = plant.actuators.step
        chain, tree, link_ints, link_values, strips, actuators, thrusters, configuration, sizes = (
            plant._constants
        )
        rigid = rigid_tables(plant.plant.model)
        self.tables = plant_kernels.PlantTables(
            chain,
            tree,
            rigid.inertia,
            rigid.armature,
            rigid.gravity,
            link_ints,
            link_values,
            strips,
            actuators,
            thrusters,
            configuration,
            sizes,
        )
        self.scratch = advance_kernels.sample_scratch(self.tables)

    def derivative(self, t: float, y: np.ndarray, command: np.ndarray) -> np.ndarray:
        """ẏ, shape (size,), as :meth:`ActuatedPlant.derivative` (not validated).

        The thrusters follow the actuated plant's ``thrust_command``.

        Args:
            t: Time [s] (for the current).
            y: State, float64 array of shape (size,).
            command: Delayed command U(t − T_d) [V], float64 array of shape (na,).
        """
        current = self.plant.plant.water.current.velocity(t)
        return plant_kernels.state_derivative(
            self.tables, y, command, current, self.plant.thrust_command
        )

    def current_table(self, t0: float, substeps: int) -> np.ndarray:
        """World current velocity [m/s] at the stage times of the sample from t0 [s].

        Entry [n, i] is v_c(t0 + (n + c_i) h) for stage i of plant step n, with the
        method's stage times c (:data:`~uvms_dyn.plant.kernels.advance.STAGE_TIMES`);
        shape (max(substeps, 1), 4, 3) (the last sample of a run, with no substep, reads
        row 0).
        """
        steps = max(substeps, 1)
        fractions = advance_kernels.STAGE_TIMES[self.method_code]
        times = t0 + self.step * (np.arange(steps)[:, None] + fractions[None, :])
        velocities = self.plant.plant.water.current.velocities(times.ravel())
        return velocities.reshape(steps, 4, 3)

    def advance(
        self,
        y: np.ndarray,
        command: np.ndarray,
        delay_line: DelayLine,
        currents: np.ndarray,
        substeps: int,
    ) -> SampleResult:
        """Advance ``y`` in place over one controller sample (not validated: the loop's hot path).

        The thrusters hold the actuated plant's ``thrust_command`` over the sample.

        Args:
            y: State [q, v, x_act, x_thr], float64 array of shape (size,), advanced in place.
            command: Held command U [V] (signed, joint order), float64 array of shape (na,).
            delay_line: The dead-time FIFO, pushed once per plant step.
            currents: :meth:`current_table` of the sample's start time.
            substeps: Plant steps in the sample.
        """
        self.scratch.work.thrust_command[:] = self.plant.thrust_command
        delayed = np.empty(self.nv)
        rate = np.empty(self.plant.size)
        torque = np.empty(int(self.plant.sizes[1]))
        status, steps, delay_line.head = advance_kernels.advance_sample(
            self.tables,
            self.scratch,
            y,
            command,
            delay_line.buffer,
            delay_line.head,
            delay_line.delays,
            currents,
            self.method_code,
            self.step,
            substeps,
            delayed,
            rate,
            torque,
        )
        return SampleResult(status, steps, delayed, rate, torque)
