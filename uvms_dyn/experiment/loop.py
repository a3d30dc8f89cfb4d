"""The closed loop: plant integrated at a fixed step, controller sampled with zero-order hold.

One run of a :class:`~uvms_dyn.experiment.scenario.Scenario` with one controller::

    for every controller sample k (t_k = k·T_s):
        measure (η, η̇) of the controlled joints: true state → sensor (noise, quantisation)
        U_k = controller(t_k, η, η̇, reference(t_k))       paper units [deg, V]
        held joints: U = gain·(η_hold − η) [V], clipped to ±U_max (a proportional voltage hold)
        for each of the T_s/Δt plant steps:                   zero-order hold of U_k
            u_delayed = dead-time FIFO.push(sign·U)           advanced once per plant step
            y = RK4 step of ẏ(t, y, u_delayed),  y = [q, q̇, x_act]

The actuator's continuous state x_act (spool position or lagged voltage) is part
of the integrated state; its dead time is a FIFO of past commands (see
:mod:`uvms_dyn.plant.actuator`). The command sent to joint j is sign_j·U_j, so that a
positive paper voltage drives the paper angle η_j = sign_j·q_j + offset_j up.

Logged at every controller sample (see :mod:`uvms_dyn.experiment.record`): the true
state, the exact plant acceleration η̈ (ẏ at the sample under the command held
over the following step, not a difference quotient), the command and the
actuator torque, H_true = U − η̈ (eq. 4) and the controller's Ĥ, ρ̂, s.

A run stops with :class:`~uvms_dyn.errors.SimulationDiverged` when the state
becomes non-finite, a joint leaves its limits by more than
``simulation.divergence_margin`` degrees, or a controlled joint's command stays
saturated for longer than ``simulation.saturation_time`` seconds; the exception
carries the partial record (marked diverged). Ctrl-C stops it with
:class:`~uvms_dyn.errors.SimulationInterrupted`, also carrying the partial record.
The plant, the sensor and the controller come from :mod:`uvms_dyn.experiment.build`
and :mod:`uvms_dyn.experiment.sensor`; a progress bar (``tqdm``) shows on a terminal.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from typing import Any

import numpy as np
from tqdm import tqdm
from uvms_control import Reference

from uvms_dyn.errors import SimulationDiverged, SimulationInterrupted
from uvms_dyn.experiment.build import build_plant, make_controller_for, preset_name
from uvms_dyn.experiment.provenance import provenance
from uvms_dyn.experiment.record import RunRecord
from uvms_dyn.experiment.scenario import Scenario
from uvms_dyn.experiment.sensor import Sensor
from uvms_dyn.metrics import run_metrics
from uvms_dyn.plant.dynamics import ActuatedPlant
from uvms_dyn.plant.integrate import rk4_step

Observer = Callable[[float, np.ndarray, np.ndarray], None]
"""``observer(t [s], q (nv,) [rad], q_des (nv,) [rad])``, called at every controller sample."""

PROGRESS_MIN_DURATION = 5.0
"""Runs shorter than this (simulated seconds) show no progress bar unless asked."""


# --------------------------------------------------------------------------- the loop


class _Log:
    """Preallocated arrays of one run, filled sample by sample."""

    def __init__(self, samples: int, nv: int, n: int):
        self.count = 0
        self.t = np.empty(samples)
        for name in ("q", "q_dot", "q_ddot", "q_des"):
            setattr(self, name, np.empty((samples, nv)))
        for name in (
            "eta", "eta_dot", "eta_ddot", "eta_des", "eta_des_dot", "eta_des_ddot",
            "U", "tau", "H_hat", "rho_hat", "s",
        ):  # fmt: skip
            setattr(self, name, np.full((samples, n), np.nan))

    def arrays(self) -> dict[str, np.ndarray]:
        names = (
            "t", "q", "q_dot", "q_ddot", "q_des", "eta", "eta_dot", "eta_ddot", "eta_des",
            "eta_des_dot", "eta_des_ddot", "U", "tau", "H_hat", "rho_hat", "s",
        )  # fmt: skip
        return {name: getattr(self, name)[: self.count].copy() for name in names}


def simulate(
    scenario: Scenario,
    controller: str,
    *,
    preset: str | None = None,
    observer: Observer | None = None,
    progress: bool | None = None,
    command: list[str] | None = None,
    plant: ActuatedPlant | None = None,
    oracle_plant: ActuatedPlant | None = None,
) -> RunRecord:
    """Run one controller on one scenario.

    Args:
        scenario: The experiment (duration, steps, seed, ... all from here).
        controller: Controller name (``uvms_control.controller_names()``).
        preset: Overrides the scenario's preset for this controller.
        observer: Called at every controller sample with (t [s], q [rad] shape (nv,),
            q_des [rad] shape (nv,)) (live views).
        progress: Show a progress bar on stderr; default: when stderr is a terminal
            and the run lasts at least :data:`PROGRESS_MIN_DURATION`.
        command: Command line for the provenance (default ``sys.argv``).
        plant: The plant to run on, for a plant the scenario cannot describe (default:
            :func:`~uvms_dyn.experiment.build.build_plant` of the scenario).
        oracle_plant: The plant a model-based controller (the ``computed_torque`` oracle)
            is handed as its model, e.g. the nominal plant of a perturbed one (default:
            the plant it runs on).

    Returns:
        The run record, with its metrics.

    Raises:
        SimulationInterrupted: Ctrl-C; ``.record`` holds the partial record.
        SimulationDiverged: the run left the meaningful region; ``.record`` holds the
            partial record (``diverged`` true).
        ControllerError: unknown controller, preset or parameter.
        ScenarioError: the plant rejects the scenario's actuator or current parameters.
    """
    arm = scenario.arm.model
    simulation = scenario.simulation
    plant = build_plant(scenario) if plant is None else plant
    ctrl = make_controller_for(
        scenario, controller, plant if oracle_plant is None else oracle_plant, preset
    )
    sensor = Sensor.from_scenario(scenario)
    nv, n = arm.nv, scenario.n
    h, period = simulation.plant_step, simulation.control_period
    substeps = simulation.substeps
    samples = round(simulation.duration / period) + 1
    columns = np.array([arm.joint_index(name) for name in scenario.arm.controlled])
    held = np.array([arm.joint_index(name) for name in scenario.hold.angles], dtype=int)
    signs = np.array([joint.angle_map.sign for joint in arm.joints])
    u_max = np.array([p.voltage_max for p in plant.actuators.params])
    limits = np.array([[joint.lower, joint.upper] for joint in arm.joints])
    margin = math.radians(simulation.divergence_margin)

    eta_hold = np.array([scenario.hold.angles[arm.joint_names[j]] for j in held])
    eta0 = np.empty(nv)
    eta0[columns] = scenario.reference.initial
    eta0[held] = eta_hold
    y = plant.state(arm.to_joint(eta0), np.zeros(nv))
    delay = plant.actuators.delay_line()
    derivative = plant.derivative
    q_des = arm.to_joint(eta0)
    paper_q_des = eta0.copy()

    log = _Log(samples, nv, n)
    saturated_since = np.full(n, np.nan)
    if progress is None:
        progress = sys.stderr.isatty() and simulation.duration >= PROGRESS_MIN_DURATION
    bar = tqdm(
        desc=f"{scenario.name} / {controller}",
        total=simulation.duration,
        unit="s",
        bar_format="{desc}: {percentage:5.1f} % |{bar}| t = {n:.2f} s of {total:g} s",
        file=sys.stderr,
        mininterval=0.2,
        leave=False,
        disable=not progress,
    )
    failure: str | None = None
    interrupted = False
    full_command = np.zeros(nv)
    t = 0.0
    try:
        for k in range(samples):
            t = k * period
            q, q_dot = y[:nv], y[nv : 2 * nv]
            failure = _check_state(t, y, nv, arm.joint_names, limits, margin)
            if failure is not None:
                break
            eta_true = arm.to_paper(q)
            eta_dot_true = arm.rate_to_paper(q_dot)
            eta_m, eta_dot_m = sensor.measure(eta_true[columns], eta_dot_true[columns])
            ref = scenario.reference.at(t)
            u = ctrl(t, eta_m, eta_dot_m, Reference(*ref))
            full_command[columns] = u
            full_command[held] = np.clip(
                scenario.hold.gain * (eta_hold - eta_true[held]), -u_max[held], u_max[held]
            )
            signed = signs * full_command
            delayed = delay.push(signed)
            y_dot = derivative(t, y, delayed)
            paper_q_des[columns] = ref[0]
            q_des = arm.to_joint(paper_q_des)
            q_ddot = y_dot[nv : 2 * nv]
            paper_state = (eta_true, eta_dot_true, arm.rate_to_paper(q_ddot))
            torque = plant.actuators.torque(y[2 * nv :], delayed, q_dot)
            _record(log, k, t, y, q_ddot, paper_state, signs * torque, columns, ref, u, q_des, ctrl)
            if observer is not None:
                observer(t, y[:nv].copy(), q_des)
            failure = _check_saturation(
                t, ctrl, u, saturated_since, scenario, columns, arm.joint_names
            )
            if failure is not None or k == samples - 1:
                break
            for step in range(substeps):
                if step:
                    delayed = delay.push(signed)
                y = rk4_step(derivative, t + step * h, y, h, delayed)
            bar.update(period)
    except KeyboardInterrupt:
        interrupted = True
        failure = f"stopped by Ctrl-C at t = {t:.3f} s; {log.count} samples kept"
    finally:
        bar.close()
    record = _finish(scenario, controller, ctrl, log, failure, command, interrupted)
    if interrupted:
        raise SimulationInterrupted(f"{scenario.name} / {controller}: {failure}", record)
    if failure is not None:
        raise SimulationDiverged(f"{scenario.name} / {controller}: {failure}", record)
    return record


def _check_state(
    t: float,
    y: np.ndarray,
    nv: int,
    names: tuple[str, ...],
    limits: np.ndarray,
    margin: float,
) -> str | None:
    """A divergence message for a non-finite state or a joint far beyond its limits, else None."""
    q = y[:nv]
    finite = bool(np.isfinite(y).all())
    outside = np.flatnonzero((q < limits[:, 0] - margin) | (q > limits[:, 1] + margin))
    if finite and not outside.size:
        return None
    state = (
        f"q = {np.array2string(q, precision=4)} rad, "
        f"q_dot = {np.array2string(y[nv : 2 * nv], precision=4)} rad/s"
    )
    if not finite:
        index = int(np.flatnonzero(~np.isfinite(y))[0]) % nv
        return f"diverged at t = {t:.4f} s: non-finite state at joint {names[index]!r}; {state}"
    j = int(outside[0])
    return (
        f"diverged at t = {t:.4f} s: joint {names[j]!r} at q = {q[j]:.4f} rad is more than "
        f"{math.degrees(margin):g} deg beyond its limits "
        f"[{limits[j, 0]:.4f}, {limits[j, 1]:.4f}] rad; {state}"
    )


def _check_saturation(
    t: float,
    ctrl: Any,
    u: np.ndarray,
    saturated_since: np.ndarray,
    scenario: Scenario,
    columns: np.ndarray,
    names: tuple[str, ...],
) -> str | None:
    """Track how long each controlled joint has been saturated; a message once too long."""
    diagnostics = ctrl.diagnostics
    saturated = (
        diagnostics.saturation != 0.0
        if diagnostics is not None
        else np.abs(u) >= ctrl.u_max * (1.0 - 1e-12)
    )
    saturated_since[~saturated] = np.nan
    start = saturated & np.isnan(saturated_since)
    saturated_since[start] = t
    lasting = t - saturated_since
    limit = scenario.simulation.saturation_time
    worst = np.flatnonzero(lasting > limit)
    if worst.size:
        j = int(worst[0])
        return (
            f"diverged at t = {t:.4f} s: joint {names[columns[j]]!r} saturated at "
            f"U = {u[j]:+.3f} V since t = {saturated_since[j]:.4f} s "
            f"(limit {limit:g} s)"
        )
    return None


def _record(
    log: _Log,
    k: int,
    t: float,
    y: np.ndarray,
    q_ddot: np.ndarray,
    paper_state: tuple[np.ndarray, np.ndarray, np.ndarray],
    paper_torque: np.ndarray,
    columns: np.ndarray,
    ref: tuple[np.ndarray, np.ndarray, np.ndarray],
    u: np.ndarray,
    q_des: np.ndarray,
    ctrl: Any,
) -> None:
    """Store sample k: state y, q̈, paper (η, η̇, η̈) and torque of all joints, reference, U."""
    nv = q_des.shape[0]
    eta, eta_dot, eta_ddot = paper_state
    log.t[k] = t
    log.q[k], log.q_dot[k], log.q_des[k] = y[:nv], y[nv : 2 * nv], q_des
    log.q_ddot[k] = q_ddot
    log.eta[k], log.eta_dot[k], log.eta_ddot[k] = eta[columns], eta_dot[columns], eta_ddot[columns]
    log.eta_des[k], log.eta_des_dot[k], log.eta_des_ddot[k] = ref
    log.U[k] = u
    log.tau[k] = paper_torque[columns]
    diagnostics = ctrl.diagnostics
    if diagnostics is not None:
        for name in ("H_hat", "rho_hat", "s"):
            value = getattr(diagnostics, name)
            if value is not None:
                getattr(log, name)[k] = value
    log.count = k + 1


def _finish(
    scenario: Scenario,
    controller: str,
    ctrl: Any,
    log: _Log,
    failure: str | None,
    command: list[str] | None,
    interrupted: bool = False,
) -> RunRecord:
    arrays = log.arrays()
    metrics: dict[str, Any] = {}
    if failure is None:
        metrics = run_metrics(scenario, arrays)
    return RunRecord(
        joint_names=np.array(scenario.arm.model.joint_names),
        controlled_joints=np.array(scenario.arm.controlled),
        H_true=arrays["U"] - arrays["eta_ddot"],
        diverged=failure is not None and not interrupted,
        status="completed"
        if failure is None
        else f"{'interrupted' if interrupted else 'diverged'}: {failure}",
        controller=controller,
        scenario=scenario.to_mapping(),
        provenance={
            **provenance(scenario.simulation.seed, command),
            "controller": controller,
            "preset": preset_name(ctrl),
        },
        metrics=metrics,
        **arrays,
    )
