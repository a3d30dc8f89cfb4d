"""The computed-torque oracle's model compiled: M(η) and b(η, η̇) in paper units, per sample.

The compiled twin of :class:`~uvms_dyn.experiment.oracle.PaperUnitsPlant` (which builds it,
:meth:`~uvms_dyn.experiment.oracle.PaperUnitsPlant.compiled`): the same terms from the
compiled plant's own kernels instead of Pinocchio. :func:`model_terms_into` sets the
controlled joints of the model's system state from the measured paper angles and rates
(q = radians(S·(η − offset)), q̇ = radians(S·η̇)), the held joints staying at their hold
angle and the vehicle at its set-point, all at rest, and writes

    M_η = (π/180)·S M_cc S                  [N m per deg/s²], shape (n, n)
    b_η = S·(b_c + B_h q̇_c + f(q̇_c))        [N m], shape (n,)

with M and b of the whole system from :func:`~uvms_dyn.plant.kernels.plant.assemble_into`
(the water current of t = 0, as the Python model's), B_h the valve's hydraulic damping and
f its joint friction (:func:`~uvms_dyn.plant.kernels.actuator.friction`; both 0 for the
``ideal`` and ``lag`` actuators). The outputs are the ``computed_torque`` law's state
(:attr:`uvms_control.computed_torque.ComputedTorque.model_terms`), which
:func:`uvms_control.laws.law_step` then reads: :func:`uvms_dyn.experiment.kernel.run_samples`
calls the two in turn. A run without the oracle passes an inactive :class:`OracleModel`
(:func:`inactive_model`), so that the loop compiles once.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from uvms_dyn.plant.kernels.actuator import friction
from uvms_dyn.plant.kernels.plant import PlantTables, Workspace, assemble_into, workspace

_DEGREE = math.pi / 180.0
"""One degree [rad]."""


class OracleModel(NamedTuple):
    """The oracle's model for the compiled loop (n controlled joints; nq, nv of the system).

    Attributes:
        active: Whether the run's controller is the oracle (False: every other field unused).
        tables: The model plant's :class:`~uvms_dyn.plant.kernels.plant.PlantTables`.
        work: A :class:`~uvms_dyn.plant.kernels.plant.Workspace` of those tables.
        q: The model's system configuration [rad | m, quaternion], shape (nq,): the vehicle
            at its set-point, the held joints at their hold angles, the controlled joints
            written per sample.
        v: The model's system velocity [rad/s | m/s], shape (nv,): zero but the controlled
            joints' entries, written per sample.
        q_index: Index in q of each controlled joint, int64, shape (n,).
        v_index: Index in v (and in the rows of M and b) of each controlled joint, int64,
            shape (n,).
        joint: Each controlled joint's row in ``tables.actuators``, int64, shape (n,).
        signs: Angle-map sign of each controlled joint, shape (n,).
        offsets: Angle-map offset of each controlled joint [deg], shape (n,).
        damping: The valve's hydraulic damping B_h of each controlled joint [N m s/rad]
            (0 for another actuator), shape (n,).
        valve: 1.0 where the controlled joint's actuator is a valve (it has friction), else
            0.0, shape (n,).
        current: The world current the model assumes [m/s], shape (3,).
        mass: Output: M_η [N m per deg/s²], shape (n, n).
        bias: Output: b_η [N m], shape (n,).
    """

    active: bool
    tables: PlantTables
    work: Workspace
    q: np.ndarray
    v: np.ndarray
    q_index: np.ndarray
    v_index: np.ndarray
    joint: np.ndarray
    signs: np.ndarray
    offsets: np.ndarray
    damping: np.ndarray
    valve: np.ndarray
    current: np.ndarray
    mass: np.ndarray
    bias: np.ndarray


def inactive_model(tables: PlantTables) -> OracleModel:
    """An :class:`OracleModel` that is not used (zero-size joint arrays), on ``tables``.

    ``tables`` is any plant's (the run's own): only their types matter.
    """
    nq, nv = int(tables.sizes[0]), int(tables.sizes[1])
    none = np.zeros(0, dtype=np.int64)
    return OracleModel(
        active=False,
        tables=tables,
        work=workspace(tables),
        q=np.zeros(nq),
        v=np.zeros(nv),
        q_index=none,
        v_index=none.copy(),
        joint=none.copy(),
        signs=np.zeros(0),
        offsets=np.zeros(0),
        damping=np.zeros(0),
        valve=np.zeros(0),
        current=np.zeros(3),
        mass=np.zeros((0, 0)),
        bias=np.zeros(0),
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def model_terms_into(model, eta, eta_dot):
    """Write M_η into ``model.mass`` and b_η into ``model.bias`` at one measured state.

    Args:
        model: An active :class:`OracleModel`.
        eta: Measured paper angles of the controlled joints [deg], shape (n,).
        eta_dot: Measured paper rates [deg/s], shape (n,).
    """
    n = model.signs.shape[0]
    q, v = model.q, model.v
    for i in range(n):
        sign = model.signs[i]
        q[model.q_index[i]] = np.radians(sign * (eta[i] - model.offsets[i]))
        v[model.v_index[i]] = np.radians(sign * eta_dot[i])
    work = model.work
    assemble_into(model.tables, work, q, v, model.current)
    for a in range(n):
        row = model.v_index[a]
        sign = model.signs[a]
        for c in range(n):
            model.mass[a, c] = _DEGREE * (sign * work.mass[row, model.v_index[c]] * model.signs[c])
        rate = v[row]
        torque = work.rhs[row] + model.damping[a] * rate
        if model.valve[a] != 0.0:
            torque += friction(model.tables.actuators, model.joint[a], rate)
        model.bias[a] = sign * torque
