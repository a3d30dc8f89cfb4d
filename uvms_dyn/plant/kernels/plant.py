"""The whole plant compiled: rigid body, hydrodynamics and actuators in one kinematic pass.

No Pinocchio call: M_RB and C q̇ + g come from :mod:`uvms_dyn.plant.kernels.rigid`.
Per evaluation, one call of
:func:`~uvms_dyn.plant.kernels.kinematics.chain_kinematics` feeds both the rigid
terms and the hydrodynamic link wrenches, and the two are assembled together:
each joint's rigid inertia plus the added mass of the links it carries enters one
congruence J_jᵀ(I_j + Σ M_A,i)J_j, and each joint's rigid wrench plus its links'
hydrodynamic wrenches one projection J_jᵀ(f_j + Σ (w_A − w_D − w_B)). The sums are
those of :func:`uvms_dyn.plant.kernels.dynamics.state_derivative` (same layouts,
same ẏ), in a different order of the floating-point additions.

Layouts: :mod:`uvms_dyn.plant.kernels` (``chain``, ``tree``, ``link_ints``,
``link_values``, ``strips``, ``actuators``) and :mod:`uvms_dyn.plant.kernels.rigid`
(``inertia``, ``armature``, ``gravity``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from uvms_dyn.plant.hydro import LINK_ADDED
from uvms_dyn.plant.kernels.actuator import actuator_into
from uvms_dyn.plant.kernels.hydro import _link_wrenches
from uvms_dyn.plant.kernels.kinematics import chain_kinematics
from uvms_dyn.plant.kernels.linalg import solve_spd
from uvms_dyn.plant.kernels.rigid import (
    body_wrenches_into,
    congruence_into,
    project_into,
    subtract_gravity_into,
    supports,
)


@njit(cache=True)
def workspace(tree, inertia, link_ints, link_values, nv):
    """Scratch arrays of one evaluation, allocated once and reused by :func:`derivative_into`.

    Returns a tuple: each joint's support and its count
    (:func:`~uvms_dyn.plant.kernels.rigid.supports`); the joint inertias I_j + Σ M_A,i
    of the rigid body and the links it carries, (n, 36) (a constant of the arm); per
    link ν_r, w_A, w_D, w_B, (nl, 6); per joint the total wrench, (n, 6); M, (nv, nv);
    the right-hand side and the actuator torque, (nv,); the congruence product,
    (6, nv); a 6-vector; and a copy of M before its factorisation, (nv, nv) (index 13,
    read by the Rosenbrock step).
    """
    n = tree.shape[0]
    nl = link_ints.shape[0]
    support, count = supports(tree, nv)
    joint_inertia = inertia.copy()
    for i in range(nl):
        for r in range(36):
            joint_inertia[link_ints[i, 0], r] += link_values[i, LINK_ADDED + r]
    return (
        support,
        count,
        joint_inertia,
        np.empty((nl, 6)),
        np.empty((nl, 6)),
        np.empty((nl, 6)),
        np.empty((nl, 6)),
        np.empty((n, 6)),
        np.empty((nv, nv)),
        np.empty(nv),
        np.empty(nv),
        np.empty((6, nv)),
        np.empty(6),
        np.empty((nv, nv)),
    )


@njit(cache=True)
def acceleration_into(
    chain,
    tree,
    inertia,
    armature,
    gravity,
    link_ints,
    link_values,
    strips,
    work,
    q,
    v,
    current,
    tau,
    out,
):
    """Write q̈ = (M_RB + M_A)⁻¹ (τ − b) into ``out``, shape (nv,); NaN if M is not SPD.

    Args:
        chain: Joint placements and axes, shape (n, 16).
        tree: Parent and velocity index per joint, shape (n, 2).
        inertia: Rigid spatial inertia per joint body, shape (n, 36).
        armature: Rotor inertia per joint, shape (nv,).
        gravity: World gravity vector [m/s²], shape (3,).
        link_ints: Joint, first strip and strip count per link, shape (nl, 3).
        link_values: Link parameters in the joint frames, shape (nl, LINK_WIDTH).
        strips: Strip offsets and cross-flow coefficients, shape (ns, 2).
        work: :func:`workspace` of the same tables.
        q: Joint positions [rad | m], shape (nv,).
        v: Joint velocities [rad/s | m/s], shape (nv,).
        current: World current velocity [m/s], shape (3,).
        tau: Joint torques [N m | N], shape (nv,).
        out: Joint accelerations [rad/s² | m/s²], shape (nv,), written.
    """
    support, count, joint_inertia, nu_r, w_added, w_drag, w_buoyancy = work[:7]
    wrench, mass, rhs, _, product, momentum, mass_copy = work[7:]
    nv = q.shape[0]
    rotation, _, twist, bias, jacobian = chain_kinematics(chain, tree, q, v, nv)
    _link_wrenches(
        link_ints,
        link_values,
        strips,
        rotation,
        twist,
        bias,
        current,
        nu_r,
        w_added,
        w_drag,
        w_buoyancy,
    )
    subtract_gravity_into(rotation, gravity, bias)
    body_wrenches_into(inertia, bias, twist, momentum, wrench)
    for i in range(link_ints.shape[0]):
        j = link_ints[i, 0]
        for r in range(6):
            wrench[j, r] += w_added[i, r] - w_drag[i, r] - w_buoyancy[i, r]
    mass[:, :] = 0.0
    congruence_into(support, count, jacobian, joint_inertia, product, mass)
    rhs[:] = 0.0
    project_into(support, count, jacobian, wrench, rhs)
    for a in range(nv):
        mass[a, a] += armature[a]
        rhs[a] = tau[a] - rhs[a]
    mass_copy[:, :] = mass
    solve_spd(mass, rhs, out)


@njit(cache=True)
def derivative_into(
    chain,
    tree,
    inertia,
    armature,
    gravity,
    link_ints,
    link_values,
    strips,
    actuators,
    work,
    y,
    command,
    current,
    out,
):
    """Write ẏ = [q̇, q̈, ẋ_act] for y = [q, q̇, x_act] into ``out``, shape (3 nv,).

    ``command`` is the delayed command U(t − T_d) [V], shape (nv,); ``current`` the
    world current velocity [m/s], shape (3,); ``actuators`` (nv, ACTUATOR_WIDTH); the
    other arguments as :func:`acceleration_into`. The actuator torque [N m] is left in
    ``work[10]``.
    """
    nv = command.shape[0]
    v = y[nv : 2 * nv]
    torque = work[10]
    actuator_into(actuators, y[2 * nv :], command, v, torque, out[2 * nv :])
    acceleration_into(
        chain,
        tree,
        inertia,
        armature,
        gravity,
        link_ints,
        link_values,
        strips,
        work,
        y[:nv],
        v,
        current,
        torque,
        out[nv : 2 * nv],
    )
    for a in range(nv):
        out[a] = v[a]


@njit(cache=True)
def acceleration(
    chain, tree, inertia, armature, gravity, link_ints, link_values, strips, q, v, current, tau
):
    """q̈ [rad/s² | m/s²], shape (nv,) (a new array); arguments as :func:`acceleration_into`."""
    out = np.empty(q.shape[0])
    work = workspace(tree, inertia, link_ints, link_values, q.shape[0])
    acceleration_into(
        chain,
        tree,
        inertia,
        armature,
        gravity,
        link_ints,
        link_values,
        strips,
        work,
        q,
        v,
        current,
        tau,
        out,
    )
    return out


@njit(cache=True)
def state_derivative(
    chain,
    tree,
    inertia,
    armature,
    gravity,
    link_ints,
    link_values,
    strips,
    actuators,
    y,
    command,
    current,
):
    """ẏ for y = [q, q̇, x_act], shape (3 nv,), a new array; arguments as :func:`derivative_into`."""
    nv = command.shape[0]
    out = np.empty(3 * nv)
    work = workspace(tree, inertia, link_ints, link_values, nv)
    derivative_into(
        chain,
        tree,
        inertia,
        armature,
        gravity,
        link_ints,
        link_values,
        strips,
        actuators,
        work,
        y,
        command,
        current,
        out,
    )
    return out
