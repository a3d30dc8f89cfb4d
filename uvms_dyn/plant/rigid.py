"""The rigid-body data of a Pinocchio model packed once for the compiled rigid-body kernels.

Pinocchio stays the source of the model: :func:`rigid_tables` reads each joint
body's spatial inertia (``model.inertias``), the rotor armature and the gravity
vector; the kinematic tree (placements, axes, parents) comes from
:func:`uvms_dyn.plant.dynamics.chain_layout`. The arithmetic per evaluation runs
in :mod:`uvms_dyn.plant.kernels.rigid`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin


class RigidTables(NamedTuple):
    """Mass data of a tree of n joints (nv velocities) for the compiled kernels.

    Attributes:
        inertia: Spatial inertia of each joint's body about the joint origin, in the
            joint frame, [v; ω] order, row-major, shape (n, 36):
            [[m 1, −m S(c)], [m S(c), I_c − m S(c)²]] with mass m [kg], centre of
            mass c [m] and rotational inertia I_c about it [kg m²].
        armature: Rotor inertia added to each joint's diagonal of M [kg m² | kg], shape (nv,).
        gravity: Gravity vector in the world frame [m/s²], shape (3,).
    """

    inertia: np.ndarray
    armature: np.ndarray
    gravity: np.ndarray


def rigid_tables(model: pin.Model) -> RigidTables:
    """Pack the spatial inertias, armature and gravity of ``model`` (joint bodies 1…n)."""
    inertia = np.array(
        [model.inertias[j].matrix().ravel() for j in range(1, model.njoints)]
    ).reshape(model.njoints - 1, 36)
    return RigidTables(
        np.ascontiguousarray(inertia),
        np.array(model.armature, dtype=float),
        np.array(model.gravity.linear, dtype=float),
    )
