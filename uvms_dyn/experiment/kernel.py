"""The closed loop compiled: measuring, holding, logging and advancing the plant, per sample.

One controller sample k (t_k = k·T_s) is two compiled phases around the control law:

1. :func:`measure`: check the state (non-finite, or a joint beyond its limits by more
   than the margin), the true paper angles and rates η = sign·degrees(q) + offset,
   η̇ = sign·degrees(q̇) of every joint, the sensor (noise from pre-drawn standard
   normals, then quantisation) for the controlled joints, and the reference (η_d, η̇_d,
   η̈_d) at t_k: the step (ideal, or through its critically damped filter) or the sinusoid
   evaluated, or row k of a recorded table's precomputed samples;
2. the law: a compiled law of :mod:`uvms_control.laws` inside :func:`run_samples` (for the
   ``computed_torque`` oracle after its compiled model,
   :func:`~uvms_dyn.experiment.oracle_kernel.model_terms_into`, has written M and b at the
   measured state into the law's state), or a Python controller called between the two
   phases (any controller object);
3. :func:`apply`: the saturation bookkeeping (a controlled joint saturated longer than
   ``saturation_time`` diverges), the proportional voltage hold of the held joints
   U_h = clip(gain·(η_hold − η_h), ±U_max), the signed command of every joint, the log of
   row k, and the plant over the sample (:func:`~uvms_dyn.plant.kernels.advance.advance_sample`:
   the dead-time FIFO and ``substeps`` plant steps, zero-order hold).

Both paths of :func:`uvms_dyn.experiment.loop.simulate` run these same phases, so a
controller gives the same record whether its law runs compiled (chunks of samples in
one call of :func:`run_samples`) or is called from Python once per sample.

Status codes (returned with the joint concerned, −1 for the vehicle): :data:`OK`,
:data:`NON_FINITE`, :data:`BEYOND_LIMITS`, :data:`SATURATED`, :data:`LAW_NON_FINITE`,
:data:`OUTSIDE_POOL`.

The plant's state is y = [q, v, x_act] of the system (:class:`~uvms_dyn.plant.actuated.
ActuatedPlant`): on a fixed base q and v are the arm's; on a floating base they start with
the vehicle's pose (7) and twist (6), and :class:`LoopConstants` says where the arm's
entries start.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from uvms_control.laws import law_step, saturate_into

from uvms_dyn.experiment.dp_kernel import dp_update, thrusts_into
from uvms_dyn.experiment.oracle_kernel import model_terms_into
from uvms_dyn.plant.kernels.advance import advance_sample, sample_scratch

OK = 0
"""The sample went through."""
NON_FINITE = 1
"""The state is not finite (the joint is the first non-finite entry's)."""
BEYOND_LIMITS = 2
"""A joint is further than the divergence margin beyond its limits."""
SATURATED = 3
"""A controlled joint's command has stayed saturated longer than the saturation time."""
LAW_NON_FINITE = 4
"""The compiled control law gave a non-finite voltage."""
OUTSIDE_POOL = 5
"""The vehicle's origin left the pool (a floating base; the joint is −1)."""

STEP = 0
"""Reference code of :class:`~uvms_dyn.experiment.reference.StepReference`."""
SINE = 1
"""Reference code of :class:`~uvms_dyn.experiment.reference.SineReference`."""
TABLE = 2
"""Reference code of :class:`~uvms_dyn.experiment.table_reference.TableReference`."""


class LoopConstants(NamedTuple):
    """What stays fixed over a run (nv plant joints, n controlled, nh held).

    Attributes:
        period: Controller sample period T_s [s].
        substeps: Plant steps per sample.
        method: Integration method code (:data:`uvms_dyn.plant.kernels.advance.RK4`, ...).
        h: Plant step [s].
        signs: Angle-map sign per joint, shape (nv,).
        offsets: Angle-map offset per joint [deg], shape (nv,).
        columns: Velocity indices of the controlled joints, int64, shape (n,).
        held: Velocity indices of the held joints, int64, shape (nh,).
        hold_angles: Hold angles of the held joints [deg], shape (nh,).
        hold_gain: Proportional hold gain [V/deg].
        plant_u_max: Actuator saturation per joint [V], shape (nv,).
        control_u_max: The controller's voltage limit per controlled joint [V], shape (n,).
        lower: Lower joint limits [rad], shape (nv,).
        upper: Upper joint limits [rad], shape (nv,).
        margin: Divergence margin beyond the limits [rad].
        saturation_time: Longest continuous saturation of a controlled joint [s].
        noise: Angle noise standard deviation per controlled joint [deg], shape (n,); on
            when any entry is above 0.
        rate_noise: Rate noise standard deviation per controlled joint [deg/s], shape (n,);
            on when any entry is above 0.
        quantisation: Angle quantisation step [deg] (0: none).
        reference: :data:`STEP`, :data:`SINE` or :data:`TABLE`.
        reference_first: Step: initial angles; sine: amplitude [deg], shape (n,) (table:
            unused, shape (0,)).
        reference_second: Step: target angles; sine: offset [deg], shape (n,) (table:
            unused, shape (0,)).
        reference_time: Step: the step time; sine: the period [s] (table: unused, 0).
        reference_smoothing: Step: the time constant T_f of its critically damped filter per
            controlled joint [s], shape (n,) (0: that joint's step is ideal; sine, table:
            unused, zeros).
        reference_table: Table: (η_d [deg], η̇_d [deg/s], η̈_d [deg/s²]) at every sample
            t_k = k·period, shape (samples, 3, n); shape (0, 3, n) for a step or a sine.
        floating: Whether the arm rides a vehicle.
        q_start: Index in y of the arm's first joint position (0, or 7 on a floating base).
        v_start: Index in y of the arm's first joint rate (nq + 0, or nq + 6).
        tau_start: Index of the arm's first joint in the generalized force (0, or 6).
        twist_start: Index in y of the vehicle's twist (nq; unused on a fixed base).
        pool: The box the vehicle's origin must stay in, world frame [m], shape (2, 3):
            its low and high corners (unused on a fixed base).
    """

    period: float
    substeps: int
    method: int
    h: float
    signs: np.ndarray
    offsets: np.ndarray
    columns: np.ndarray
    held: np.ndarray
    hold_angles: np.ndarray
    hold_gain: float
    plant_u_max: np.ndarray
    control_u_max: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    margin: float
    saturation_time: float
    noise: np.ndarray
    rate_noise: np.ndarray
    quantisation: float
    reference: int
    reference_first: np.ndarray
    reference_second: np.ndarray
    reference_time: float
    reference_smoothing: np.ndarray
    reference_table: np.ndarray
    floating: bool
    q_start: int
    v_start: int
    tau_start: int
    twist_start: int
    pool: np.ndarray


class LoopState(NamedTuple):
    """What the loop carries from sample to sample (updated in place).

    Attributes:
        y: Plant state [q, v, x_act] of the system, shape (nq + nv + na,).
        buffer: Dead-time FIFO ring [V], shape (depth, nv).
        head: The FIFO's next row, int64, shape (1,).
        delays: Dead time per joint in plant steps, shape (nv,).
        saturation: Saturation signs of the previous sample per controlled joint, shape (n,).
        saturated_since: Start of each controlled joint's saturation [s] (NaN: none), (n,).
    """

    y: np.ndarray
    buffer: np.ndarray
    head: np.ndarray
    delays: np.ndarray
    saturation: np.ndarray
    saturated_since: np.ndarray


class Measurement(NamedTuple):
    """Scratch of one sample, written by :func:`measure` and read by :func:`apply`.

    Attributes:
        eta: True paper angles of every joint [deg], shape (nv,).
        eta_dot: True paper rates of every joint [deg/s], shape (nv,).
        measured: Measured angles of the controlled joints [deg], shape (n,).
        measured_dot: Measured rates [deg/s], shape (n,).
        reference: η_d [deg], η̇_d [deg/s], η̈_d [deg/s²] of the controlled joints, (3, n).
        error: e = η_d − η and ė = η̇_d − η̇ of the measured values, shape (2, n).
    """

    eta: np.ndarray
    eta_dot: np.ndarray
    measured: np.ndarray
    measured_dot: np.ndarray
    reference: np.ndarray
    error: np.ndarray


@njit(cache=True)
def joint_of(c, i):
    """The arm joint (velocity index) of entry i of the state y, or −1 for the vehicle's."""
    nv = c.signs.shape[0]
    if i < c.q_start:
        return -1
    if i < c.q_start + nv:
        return i - c.q_start
    if i < c.v_start:
        return -1
    return (i - c.v_start) % nv


@njit(cache=True)
def _any_positive(values):
    """Whether any entry of ``values`` (shape (n,)) is above 0."""
    for value in values:
        if value > 0.0:
            return True
    return False


@njit(cache=True)
def measure(c, state, noise, t, m):
    """Phase 1 of a sample at t [s]: check the state, measure, evaluate the reference.

    Args:
        c: :class:`LoopConstants`.
        state: :class:`LoopState`.
        noise: This sample's standard normals, shape (k, n): row 0 the angle noise when
            any entry of ``c.noise`` > 0, the next row the rate noise when any entry of
            ``c.rate_noise`` > 0 (a joint whose own deviation is 0 ignores its normal).
        t: Sample time t_k = k·period [s] (a table reference reads its row k).
        m: :class:`Measurement`, written.

    Returns:
        (status, joint): :data:`OK`, :data:`NON_FINITE`, :data:`BEYOND_LIMITS` or
        :data:`OUTSIDE_POOL`, and the velocity index of the joint concerned (0 when OK, −1
        for the vehicle).
    """
    y = state.y
    nv = c.signs.shape[0]
    qs, vs = c.q_start, c.v_start
    for i in range(y.shape[0]):
        if not math.isfinite(y[i]):
            return NON_FINITE, joint_of(c, i)
    for j in range(nv):
        if y[qs + j] < c.lower[j] - c.margin or y[qs + j] > c.upper[j] + c.margin:
            return BEYOND_LIMITS, j
    if c.floating:
        for r in range(3):
            if not c.pool[0, r] <= y[r] <= c.pool[1, r]:
                return OUTSIDE_POOL, -1
    for j in range(nv):
        m.eta[j] = c.signs[j] * np.degrees(y[qs + j]) + c.offsets[j]
        m.eta_dot[j] = c.signs[j] * np.degrees(y[vs + j])
    rate_row = 1 if _any_positive(c.noise) else 0
    for i in range(c.columns.shape[0]):
        angle = m.eta[c.columns[i]]
        if c.noise[i] > 0.0:
            angle = angle + c.noise[i] * noise[0, i]
        if c.quantisation > 0.0:
            angle = np.round(angle / c.quantisation) * c.quantisation
        m.measured[i] = angle
        rate = m.eta_dot[c.columns[i]]
        if c.rate_noise[i] > 0.0:
            rate = rate + c.rate_noise[i] * noise[rate_row, i]
        m.measured_dot[i] = rate
    for i in range(c.columns.shape[0]):
        if c.reference == STEP:
            _step(c, t, i, m.reference)
        elif c.reference == SINE:
            omega = 2.0 * math.pi / c.reference_time
            phase = omega * t
            sine, cosine = np.sin(phase), np.cos(phase)
            amplitude = c.reference_first[i]
            m.reference[0, i] = c.reference_second[i] + amplitude * sine
            m.reference[1, i] = amplitude * omega * cosine
            m.reference[2, i] = -amplitude * omega**2 * sine
        else:
            row = int(t / c.period + 0.5)
            for order in range(3):
                m.reference[order, i] = c.reference_table[row, order, i]
        m.error[0, i] = m.reference[0, i] - m.measured[i]
        m.error[1, i] = m.reference[1, i] - m.measured_dot[i]
    return OK, 0


@njit(cache=True)
def _step(c, t, i, reference):
    """Column i of (η_d, η̇_d, η̈_d), shape (3, n), of the step at t [s] (its smoothing filter).

    As :meth:`~uvms_dyn.experiment.reference.StepReference.at`: an ideal step when
    ``c.reference_smoothing[i]`` is 0, else the critically damped response,
    τ = (t − t_step)/T_f.
    """
    first, second = c.reference_first[i], c.reference_second[i]
    time_constant = c.reference_smoothing[i]
    if t < c.reference_time:
        reference[0, i], reference[1, i], reference[2, i] = first, 0.0, 0.0
    elif time_constant == 0.0:
        reference[0, i], reference[1, i], reference[2, i] = second, 0.0, 0.0
    else:
        tau = (t - c.reference_time) / time_constant
        decay = math.exp(-tau)
        delta = second - first
        reference[0, i] = first + delta * (1.0 - (1.0 + tau) * decay)
        reference[1, i] = delta * tau * decay / time_constant
        reference[2, i] = delta * (1.0 - tau) * decay / time_constant**2


@njit(cache=True)
def apply(
    tables, c, state, m, log, k, t, u, saturation, s, H_hat, rho_hat, currents, last, dp,
    dp_noise,
):  # fmt: skip
    """Phase 3 of sample k at t [s], with scratch arrays of its own: :func:`apply_with`.

    The per-sample Python path calls this; :func:`run_samples` allocates its scratch once
    per chunk and calls :func:`apply_with`. Arguments and return as :func:`apply_with`.
    """
    scratch = sample_scratch(tables)
    return apply_with(
        tables, scratch, c, state, m, log, k, t, u, saturation, s, H_hat, rho_hat, currents, last,
        dp, dp_noise,
    )  # fmt: skip


@njit(cache=True, _nrt=False)
def apply_with(
    tables, scratch, c, state, m, log, k, t, u, saturation, s, H_hat, rho_hat, currents, last, dp,
    dp_noise,
):
    """Phase 3 of sample k at t [s]: bookkeeping, hold, log row k, advance the plant.

    Args:
        tables: The plant's :class:`~uvms_dyn.plant.kernels.plant.PlantTables`.
        scratch: :func:`~uvms_dyn.plant.kernels.advance.sample_scratch` of the tables (the
            plant's scratch, the command and the sample's outputs: nothing is allocated).
        c: :class:`LoopConstants`.
        state: :class:`LoopState`, updated.
        m: This sample's :class:`Measurement`.
        log: :class:`~uvms_dyn.experiment.run_arrays.RunLog`, row k written (row k mod
            its length: a ring).
        k: Sample index.
        t: Sample time [s].
        u: The controller's (saturated) voltage per controlled joint [V], shape (n,).
        saturation: Its saturation signs (−1, 0, +1), shape (n,).
        s: Its sliding variable (NaN: none), shape (n,).
        H_hat: Its estimate Ĥ [V] (NaN: none), shape (n,).
        rho_hat: Its bound ρ̂ [V] (NaN: none), shape (n,).
        currents: World current [m/s] at the stage times of the sample's plant steps,
            shape (max(substeps, 1), 4, 3).
        last: Whether this is the run's last sample (the plant is not advanced).
        dp: The run's :class:`~uvms_dyn.experiment.dp_kernel.DpLoop` (inactive without DP).
        dp_noise: Standard normals of the DP samples from the chunk's start, shape
            (count, NOISE_WIDTH), read from row ``dp.cursor``.

    Returns:
        (status, joint): :data:`OK` or :data:`SATURATED` and the controlled joint's index.
    """
    nv = c.signs.shape[0]
    n = c.columns.shape[0]
    y = state.y
    command = scratch.command
    for j in range(nv):
        command[j] = 0.0
    for i in range(n):
        command[c.columns[i]] = u[i]
    for i in range(c.held.shape[0]):
        j = c.held[i]
        value = c.hold_gain * (c.hold_angles[i] - m.eta[j])
        command[j] = min(max(value, -c.plant_u_max[j]), c.plant_u_max[j])
    for j in range(nv):
        command[j] = c.signs[j] * command[j]
    # the log row (a ring when shorter than the run): the state at t_k, the reference, ...
    row = k % log.t.shape[0]
    log.t[row] = t
    for j in range(nv):
        log.q[row, j] = y[c.q_start + j]
        log.q_dot[row, j] = y[c.v_start + j]
    if c.floating:
        for r in range(7):
            log.vehicle_pose[row, r] = y[r]
        for r in range(6):
            log.vehicle_twist[row, r] = y[c.twist_start + r]
    for i in range(c.held.shape[0]):
        j = c.held[i]
        log.q_des[row, j] = np.radians(c.signs[j] * (c.hold_angles[i] - c.offsets[j]))
    for i in range(n):
        j = c.columns[i]
        log.q_des[row, j] = np.radians(c.signs[j] * (m.reference[0, i] - c.offsets[j]))
        log.eta[row, i] = m.eta[j]
        log.eta_dot[row, i] = m.eta_dot[j]
        log.eta_measured[row, i] = m.measured[i]
        log.eta_dot_measured[row, i] = m.measured_dot[i]
        log.eta_des[row, i] = m.reference[0, i]
        log.eta_des_dot[row, i] = m.reference[1, i]
        log.eta_des_ddot[row, i] = m.reference[2, i]
        log.U[row, i] = u[i]
        log.H_hat[row, i] = H_hat[i]
        log.rho_hat[row, i] = rho_hat[i]
        log.s[row, i] = s[i]
    # the plant over the sample; ẏ and the torque of the first plant step complete the row
    delayed, rate, torque = scratch.sample_delayed, scratch.sample_rate, scratch.sample_torque
    if dp.active:
        _holding(tables, scratch, c, state, m, log, dp, dp_noise, currents, k, row, command, last)
    else:
        _, _, head = advance_sample(
            tables, scratch, y, command, state.buffer, state.head[0], state.delays, currents,
            c.method, c.h, 0 if last else c.substeps, delayed, rate, torque,
        )  # fmt: skip
        state.head[0] = head
    for j in range(nv):
        log.q_ddot[row, j] = rate[c.v_start + j]
    for i in range(n):
        j = c.columns[i]
        log.eta_ddot[row, i] = c.signs[j] * np.degrees(rate[c.v_start + j])
        log.tau[row, i] = c.signs[j] * torque[c.tau_start + j]
    if c.floating:
        for r in range(6):
            log.vehicle_acceleration[row, r] = rate[c.twist_start + r]
    # continuous saturation of a controlled joint
    worst = -1
    for i in range(n):
        if saturation[i] == 0.0:
            state.saturated_since[i] = np.nan
        elif math.isnan(state.saturated_since[i]):
            state.saturated_since[i] = t
        if worst < 0 and t - state.saturated_since[i] > c.saturation_time:
            worst = i
        state.saturation[i] = saturation[i]
    if worst >= 0:
        return SATURATED, worst
    return OK, 0


@njit(cache=True, _nrt=False)
def _holding(tables, scratch, c, state, m, log, dp, dp_noise, currents, k, row, command, last):
    """The plant over sample k of a vehicle in DP: plant steps in segments between DP samples.

    At every plant step g = k·substeps + s with g a multiple of the DP period the DP runs
    (:func:`~uvms_dyn.experiment.dp_kernel.dp_update`, with the joints as the sensor measured
    them at t_k: the controlled joints' readings, the held joints' true angles) and the
    thrusters take its command. Row ``row`` of the log gets the thrusts at t_k, the DP's
    wrench in effect and its set-point; ẏ and the torque of the sample's first plant step go
    to the scratch's sample outputs, as without DP.
    """
    y = state.y
    work = scratch.work
    nv = c.signs.shape[0]
    if dp.feedforward:
        for j in range(nv):
            dp.measured[j] = np.radians(c.signs[j] * (m.eta[j] - c.offsets[j]))
            dp.rates[j] = np.radians(c.signs[j] * m.eta_dot[j])
        for i in range(c.columns.shape[0]):
            j = c.columns[i]
            dp.measured[j] = np.radians(c.signs[j] * (m.measured[i] - c.offsets[j]))
            dp.rates[j] = np.radians(c.signs[j] * m.measured_dot[i])
    substeps = 0 if last else c.substeps
    steps = 0
    while True:
        phase = (k * c.substeps + steps) % dp.period_steps
        if steps < substeps and phase == 0:
            dp_update(dp, y, c.twist_start, dp_noise[dp.cursor[0]])
            dp.cursor[0] += 1
        for i in range(dp.thrust_command.shape[0]):
            work.thrust_command[i] = dp.thrust_command[i]
        length = min(dp.period_steps - phase, substeps - steps)
        if steps == 0:
            thrusts_into(tables, y, work.thrust_command, dp)
            for i in range(dp.thrust.shape[0]):
                log.thrust[row, i] = dp.thrust[i]
            for r in range(6):
                log.dp_wrench[row, r] = dp.wrench[r]
            for r in range(7):
                log.dp_setpoint[row, r] = dp.setpoint[r]
            status, _, head = advance_sample(
                tables, scratch, y, command, state.buffer, state.head[0], state.delays,
                currents[0 : max(length, 1)], c.method, c.h, length, scratch.sample_delayed,
                scratch.sample_rate, scratch.sample_torque,
            )  # fmt: skip
        else:
            status, _, head = advance_sample(
                tables, scratch, y, command, state.buffer, state.head[0], state.delays,
                currents[steps : steps + length], c.method, c.h, length, dp.spare_delayed,
                dp.spare_rate, dp.spare_torque,
            )  # fmt: skip
        state.head[0] = head
        steps += length
        if status != 0 or steps >= substeps:
            return


@njit(cache=True, nogil=True)
def run_samples(tables, c, state, m, log, law, oracle, k0, k1, last, noise, currents, dp, dp_noise):
    """Samples k0 … k1 − 1 with a compiled law of :mod:`uvms_control.laws`, in one call.

    Compiled with ``nogil=True``: the chunk releases the GIL, so a thread beside it (a Dask
    worker's event loop, a live view) does not stall it (in a Dask worker the runs took 23 %
    longer than in a plain process with the GIL held, 5 % without).

    Args:
        tables: The plant's :class:`~uvms_dyn.plant.kernels.plant.PlantTables`.
        c: :class:`LoopConstants`.
        state: :class:`LoopState`, updated.
        m: :class:`Measurement` scratch.
        log: :class:`~uvms_dyn.experiment.run_arrays.RunLog`, rows k0 … written (mod its
            length).
        law: The controller's (code, params, state) (:class:`uvms_control.laws.CompiledLaw`);
            its state is advanced in place.
        oracle: The oracle's compiled model (:class:`~uvms_dyn.experiment.oracle_kernel.
            OracleModel`, writing into the law's state; inactive for every other law).
        k0: First sample.
        k1: One past the last sample of the chunk.
        last: The run's last sample index (no plant step after it).
        noise: Standard normals of the chunk's samples, shape (k1 − k0, rows, n).
        currents: World current [m/s] at the stage times of the chunk's plant steps, shape
            ((k1 − k0)·max(substeps, 1), 4, 3), sample by sample.
        dp: The run's DP (:class:`~uvms_dyn.experiment.dp_kernel.DpLoop`; inactive without).
        dp_noise: Standard normals of the chunk's DP samples, shape (count, NOISE_WIDTH).

    Returns:
        (status, k, joint): :data:`OK` and k1, or the status of the sample k that stopped the
        run and the joint concerned (a velocity index for the state checks, a controlled
        joint's index for :data:`SATURATED` and :data:`LAW_NON_FINITE`).
    """
    code, params, law_state = law
    n = c.columns.shape[0]
    unsaturated = np.empty(n)
    u = np.empty(n)
    saturation = np.empty(n)
    s = np.empty(n)
    H_hat = np.empty(n)
    rho_hat = np.empty(n)
    rows = max(c.substeps, 1)
    scratch = sample_scratch(tables)
    for k in range(k0, k1):
        i = k - k0
        t = k * c.period
        status, joint = measure(c, state, noise[i], t, m)
        if status != OK:
            return status, k, joint
        if oracle.active:
            model_terms_into(oracle, m.measured, m.measured_dot)
        law_step(
            code, params, law_state, n, t, k == 0, m.error[0], m.error[1], m.reference[2],
            state.saturation, unsaturated, s, H_hat, rho_hat,
        )  # fmt: skip
        for j in range(n):
            if not math.isfinite(unsaturated[j]):
                return LAW_NON_FINITE, k, j
        saturate_into(unsaturated, c.control_u_max, u, saturation)
        status, joint = apply_with(
            tables, scratch, c, state, m, log, k, t, u, saturation, s, H_hat, rho_hat,
            currents[i * rows : (i + 1) * rows], k == last, dp, dp_noise,
        )  # fmt: skip
        if status != OK:
            return status, k, joint
    return OK, k1, 0
