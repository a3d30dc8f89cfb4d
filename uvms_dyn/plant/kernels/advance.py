"""One controller sample of the plant in one compiled call: RK4 substeps, dead time, checks.

Over a sample the controller's command U is held (zero-order hold). Each of the
``substeps`` plant steps n = 0 … substeps − 1 of size h, from t_n = t₀ + n h:

1. the dead-time FIFO takes U and gives the delayed command, held over the step
   (:func:`~uvms_dyn.plant.kernels.delay.delay_push_into`);
2. one classical RK4 step of ẏ(t, y, U_delayed)
   (:func:`~uvms_dyn.plant.kernels.plant.derivative_into`), with the stage
   arithmetic of :mod:`uvms_dyn.plant.integrate`;
3. the new state is checked: a non-finite entry stops the sample.

The current velocity enters as a table precomputed by the caller: row r holds v_c at
t₀ + r h/2, shape (2·substeps + 1, 3), so that the stages of step n read rows 2n,
2n + 1, 2n + 1 and 2n + 2 (a constant current is a table of equal rows). A table
keeps every current model (Gauss–Markov, piecewise, sinusoidal) outside the kernel
and the kernel free of Python calls.

Layouts: :mod:`uvms_dyn.plant.kernels` and :mod:`uvms_dyn.plant.kernels.rigid`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uvms_dyn.plant.kernels.delay import delay_push_into
from uvms_dyn.plant.kernels.plant import derivative_into, workspace

STATUS_OK = 0
"""Every plant step of the sample was taken and the state is finite."""
STATUS_NON_FINITE = 1
"""A plant step produced a non-finite state; the sample stopped after it."""


@njit(cache=True)
def advance_sample(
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
    buffer,
    head,
    delay,
    currents,
    h,
    substeps,
    sample_delayed,
    sample_rate,
    sample_torque,
):
    """Advance the state ``y`` in place over one controller sample of ``substeps`` plant steps.

    Args:
        chain: Joint placements and axes, shape (n, 16).
        tree: Parent and velocity index per joint, shape (n, 2).
        inertia: Rigid spatial inertia per joint body, shape (n, 36).
        armature: Rotor inertia per joint, shape (nv,).
        gravity: World gravity vector [m/s²], shape (3,).
        link_ints: Joint, first strip and strip count per link, shape (nl, 3).
        link_values: Link parameters in the joint frames, shape (nl, LINK_WIDTH).
        strips: Strip offsets and cross-flow coefficients, shape (ns, 2).
        actuators: Actuator parameters, shape (nv, ACTUATOR_WIDTH).
        y: State [q, q̇, x_act], shape (3 nv,), advanced in place.
        command: The held command U [V] (signed, joint order), shape (nv,).
        buffer: Dead-time FIFO, ring of past commands [V], shape (depth, nv), updated.
        head: The ring row the next command goes to.
        delay: Dead time per joint in plant steps T_d/h, float, shape (nv,).
        currents: World current velocity [m/s] at t₀ + r h/2, shape (2·substeps + 1, 3).
        h: Plant step [s].
        substeps: Plant steps in the sample, >= 0.
        sample_delayed: Written: the delayed command of the first plant step [V], (nv,).
        sample_rate: Written: ẏ at the start of the sample under that command, (3 nv,).
        sample_torque: Written: the actuator torque there [N m | N], (nv,).

    Returns:
        (status, steps, head): :data:`STATUS_OK` or :data:`STATUS_NON_FINITE`; the number of
        plant steps taken (the last one produced the non-finite state if status is not
        OK); the ring row for the next command. With ``substeps`` = 0 nothing is written.
    """
    nv = command.shape[0]
    size = y.shape[0]
    depth = buffer.shape[0]
    work = workspace(tree, inertia, link_ints, link_values, nv)
    k1 = np.empty(size)
    k2 = np.empty(size)
    k3 = np.empty(size)
    k4 = np.empty(size)
    stage = np.empty(size)
    delayed = np.empty(nv)
    half = 0.5 * h
    weight = h / 6.0
    for step in range(substeps):
        delay_push_into(buffer, head, delay, command, delayed)
        head = (head + 1) % depth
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
            delayed,
            currents[2 * step],
            k1,
        )
        if step == 0:
            sample_delayed[:] = delayed
            sample_rate[:] = k1
            sample_torque[:] = work[10]
        for i in range(size):
            stage[i] = y[i] + half * k1[i]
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
            stage,
            delayed,
            currents[2 * step + 1],
            k2,
        )
        for i in range(size):
            stage[i] = y[i] + half * k2[i]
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
            stage,
            delayed,
            currents[2 * step + 1],
            k3,
        )
        for i in range(size):
            stage[i] = y[i] + h * k3[i]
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
            stage,
            delayed,
            currents[2 * step + 2],
            k4,
        )
        finite = True
        for i in range(size):
            y[i] = y[i] + weight * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
            finite = finite and math.isfinite(y[i])
        if not finite:
            return STATUS_NON_FINITE, step + 1, head
    return STATUS_OK, substeps, head
