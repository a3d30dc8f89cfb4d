"""Forward dynamics of the underwater plant and the state derivative with its actuators.

Layouts and conventions: :mod:`uvms_dyn.plant.kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from uvms_dyn.plant.kernels.actuator import actuator_into
from uvms_dyn.plant.kernels.hydro import hydro_terms
from uvms_dyn.plant.kernels.linalg import solve_spd


@njit(cache=True)
def acceleration_into(
    chain, tree, link_ints, link_values, strips, q, v, current, mass_rigid, nonlinear, tau, out
):
    """Write q̈ = (M_RB + M_A)⁻¹ (τ − b) into ``out``, shape (nv,); NaN if M is not SPD."""
    nv = q.shape[0]
    added_mass, b_added, b_drag, b_buoyancy, _, _, _, _ = hydro_terms(
        chain, tree, link_ints, link_values, strips, q, v, current
    )
    rhs = np.empty(nv)
    for a in range(nv):
        rhs[a] = tau[a] - nonlinear[a] - b_added[a] - b_drag[a] - b_buoyancy[a]
        for c in range(nv):
            # Pinocchio's crba fills the upper triangle; read it only
            added_mass[a, c] += mass_rigid[min(a, c), max(a, c)]
    solve_spd(added_mass, rhs, out)


@njit(cache=True)
def forward_dynamics(
    chain, tree, link_ints, link_values, strips, q, v, current, mass_rigid, nonlinear, tau
):
    """q̈ = (M_RB + M_A)⁻¹ (τ − C q̇ − g − b_A − b_D − b_B), shape (nv,); NaN if M is not SPD.

    ``mass_rigid`` is Pinocchio's ``data.M`` after ``crba`` (upper triangle read),
    ``nonlinear`` its ``data.nle`` after ``nonLinearEffects``.
    """
    out = np.empty(q.shape[0])
    acceleration_into(
        chain, tree, link_ints, link_values, strips, q, v, current, mass_rigid, nonlinear, tau, out
    )
    return out


@njit(cache=True)
def state_derivative(
    chain,
    tree,
    link_ints,
    link_values,
    strips,
    actuators,
    y,
    command,
    current,
    mass_rigid,
    nonlinear,
):
    """ẏ for y = [q, q̇, x_act], shape (3 nv,), with the actuator torque applied to the plant."""
    nv = command.shape[0]
    q = y[:nv]
    v = y[nv : 2 * nv]
    out = np.empty(3 * nv)
    torque = np.empty(nv)
    rate = np.empty(nv)
    actuator_into(actuators, y[2 * nv :], command, v, torque, rate)
    acc = np.empty(nv)
    acceleration_into(
        chain,
        tree,
        link_ints,
        link_values,
        strips,
        q,
        v,
        current,
        mass_rigid,
        nonlinear,
        torque,
        acc,
    )
    for a in range(nv):
        out[a] = v[a]
        out[nv + a] = acc[a]
        out[2 * nv + a] = rate[a]
    return out
