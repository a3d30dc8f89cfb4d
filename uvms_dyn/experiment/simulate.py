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
``scenario.divergence_margin`` degrees, or a controlled joint's command stays
saturated for longer than ``scenario.saturation_time`` seconds; the exception
carries the partial record (marked diverged). Ctrl-C stops it with
:class:`~uvms_dyn.errors.SimulationInterrupted`, also carrying the partial record.

The ``computed_torque`` oracle gets the plant itself, through
:class:`PaperUnitsPlant` (paper units, held joints at their hold angle).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TextIO

import numpy as np
from uvms_control import Reference, make_controller, registered

from uvms_dyn.errors import (
    ControllerError,
    InputError,
    ScenarioError,
    SimulationDiverged,
    SimulationInterrupted,
)
from uvms_dyn.experiment.record import RunRecord, provenance
from uvms_dyn.experiment.scenario import Scenario
from uvms_dyn.metrics import run_metrics
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.dynamics import ActuatedPlant, Plant
from uvms_dyn.plant.integrate import rk4_step
from uvms_dyn.plant.water import make_current

Observer = Callable[[float, np.ndarray, np.ndarray], None]
"""``observer(t [s], q (nv,) [rad], q_des (nv,) [rad])``, called at every controller sample."""

_PROGRESS_MIN_DURATION = 5.0
"""Runs shorter than this (simulated seconds) show no progress line."""


# --------------------------------------------------------------------------- building blocks


def build_plant(scenario: Scenario) -> ActuatedPlant:
    """The scenario's plant: arm, water, current and actuators (with their overrides).

    Raises:
        ScenarioError: the actuator or current parameters are rejected by the plant.
    """
    arm = scenario.arm
    params = dict(scenario.current_params)
    try:
        current = make_current(scenario.current_model, params)
        water = arm.water.replace(
            density=scenario.density, gravity=scenario.gravity, current=current
        )
        overrides = {joint: dict(scenario.actuator_overrides) for joint in arm.joint_names}
        bank = ActuatorBank(arm, scenario.plant_step, scenario.actuator_model, overrides)
    except InputError as exc:
        raise ScenarioError(f"{scenario.path}: {exc}") from None
    return ActuatedPlant(Plant(arm, water), bank)


@dataclass
class Sensor:
    """What the controller measures: the true paper angles and rates, plus noise and quantisation.

    Attributes:
        noise: Angle noise standard deviation [deg] (0: none).
        rate_noise: Rate noise standard deviation [deg/s] (0: none).
        quantisation: Angle quantisation step [deg] (0: none); angles are rounded to it.
        rng: The seeded generator of the noise.
    """

    noise: float
    rate_noise: float
    quantisation: float
    rng: np.random.Generator

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> Sensor:
        """The scenario's sensor; its own random stream (seed, 1), apart from the current's."""
        return cls(
            scenario.sensor_noise,
            scenario.sensor_rate_noise,
            scenario.sensor_quantisation,
            np.random.default_rng([scenario.seed, 1]),
        )

    def measure(self, eta: np.ndarray, eta_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured (η [deg], η̇ [deg/s]) from the true values, each shape (n,)."""
        if self.noise > 0.0:
            eta = eta + self.rng.normal(0.0, self.noise, eta.shape)
        if self.quantisation > 0.0:
            eta = np.round(eta / self.quantisation) * self.quantisation
        if self.rate_noise > 0.0:
            eta_dot = eta_dot + self.rng.normal(0.0, self.rate_noise, eta_dot.shape)
        return eta, eta_dot


class PaperUnitsPlant:
    """The true plant seen in paper coordinates of the controlled joints (the oracle's model).

    With η_c = S·degrees(q_c) + offset (S the diagonal of angle-map signs) and the
    torque τ_η = S·τ_q conjugate to the paper direction, M q̈ + b = τ restricted to
    the controlled rows, with the held joints at their hold angle and at rest, is

        mass_matrix(η) = (π/180)·S M_cc S  [N m per deg/s²]
        bias(η, η̇) = S·(b_c + (B_h + c_v) q̇_c + c_c tanh(q̇_c/q̇_s))  [N m]

    where B_h q̇ is the valve's hydraulic damping (the part of the valve a static gain
    τ = λU misses) and c_v, c_c its joint friction (all 0 for the ``ideal`` and ``lag``
    actuators). Dead time, deadband, saturation and spool lag are not in the model
    (the oracle compensates the deadband itself).

    Args:
        plant: The plant.
        scenario: Its scenario (controlled joints and hold angles).
    """

    def __init__(self, plant: ActuatedPlant, scenario: Scenario):
        arm = scenario.arm
        self._plant = plant.plant
        self._columns = np.array([arm.joint_index(name) for name in scenario.controlled])
        self._map = arm.angle_map(self._columns)
        self._signs = self._map.sign
        held = {arm.joint_index(name): angle for name, angle in scenario.hold_angles.items()}
        self._q = np.zeros(arm.nv)
        for index, angle in held.items():
            self._q[index] = float(arm.joints[index].angle_map.to_joint(angle))
        self._v = np.zeros(arm.nv)
        valve = [p if p.model == "valve" else None for p in plant.actuators.params]
        linear = [p.pressure_gain + p.viscous if p else 0.0 for p in valve]
        self._damping = np.array(linear)[self._columns]
        self._coulomb = np.array([p.coulomb if p else 0.0 for p in valve])[self._columns]
        self._coulomb_scale = np.array([p.velocity_scale if p else 1.0 for p in valve])[
            self._columns
        ]

    def _state(self, eta: np.ndarray, eta_dot: np.ndarray | None) -> None:
        self._q[self._columns] = self._map.to_joint(eta)
        self._v[:] = 0.0
        if eta_dot is not None:
            self._v[self._columns] = self._map.rate_to_joint(eta_dot)

    def mass_matrix(self, eta: np.ndarray) -> np.ndarray:
        """M(η) [N m per deg/s²], shape (n, n), for η [deg] shape (n,)."""
        self._state(eta, None)
        mass = self._plant.mass_matrix(self._q)[np.ix_(self._columns, self._columns)]
        return math.radians(1.0) * (self._signs[:, None] * mass * self._signs[None, :])

    def bias(self, eta: np.ndarray, eta_dot: np.ndarray) -> np.ndarray:
        """b(η, η̇) [N m], shape (n,), for η [deg] and η̇ [deg/s], each shape (n,)."""
        self._state(eta, eta_dot)
        bias = self._plant.bias(self._q, self._v)[self._columns]
        rate = self._v[self._columns]
        friction = self._coulomb * np.tanh(rate / self._coulomb_scale)
        return self._signs * (bias + self._damping * rate + friction)


def make_controller_for(
    scenario: Scenario, name: str, plant: ActuatedPlant, preset: str | None = None
) -> Any:
    """Build controller ``name`` with the scenario's preset and parameters.

    ``computed_torque`` is handed :class:`PaperUnitsPlant`, the actuator gains λ and the valve
    deadbands U₀ of the controlled joints.

    Args:
        scenario: The scenario.
        name: Controller name.
        plant: The scenario's plant.
        preset: Overrides the scenario's preset for this controller.

    Raises:
        ControllerError: unknown controller, preset or parameter.
    """
    choice = scenario.controller(name)
    entry = registered(name)
    context: dict[str, Any] = {}
    if "model" in entry.context_arguments:
        context["model"] = PaperUnitsPlant(plant, scenario)
    columns = [scenario.arm.joint_index(joint) for joint in scenario.controlled]
    if "actuator_gain" in entry.context_arguments:
        context["actuator_gain"] = plant.actuators.gains[columns]
    if "actuator_deadband" in entry.context_arguments:
        # The deadband acts only in the valve model.
        deadbands = [p.deadband if p.model == "valve" else 0.0 for p in plant.actuators.params]
        context["actuator_deadband"] = np.array(deadbands)[columns]
    return make_controller(
        name,
        scenario.n,
        scenario.control_period,
        preset if preset is not None else choice.preset,
        **dict(choice.params),
        **context,
    )


class _Progress:
    """A one-line progress report on a terminal, at most five updates per second."""

    def __init__(self, label: str, duration: float, stream: TextIO | None):
        self.label = label
        self.duration = duration
        self.stream = stream
        self.next_update = 0.0

    def update(self, t: float) -> None:
        if self.stream is None:
            return
        now = time.monotonic()
        if now < self.next_update:
            return
        self.next_update = now + 0.2
        fraction = t / self.duration
        self.stream.write(f"\r{self.label}: {100 * fraction:5.1f} %  t = {t:8.2f} s")
        self.stream.flush()

    def close(self) -> None:
        if self.stream is not None:
            self.stream.write("\r" + " " * (len(self.label) + 32) + "\r")
            self.stream.flush()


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
) -> RunRecord:
    """Run one controller on one scenario.

    Args:
        scenario: The experiment (duration, steps, seed, ... all from here).
        controller: Controller name (``uvms_control.controller_names()``).
        preset: Overrides the scenario's preset for this controller.
        observer: Called at every controller sample with (t [s], q [rad] shape (nv,),
            q_des [rad] shape (nv,)) (live views).
        progress: Show a progress line on stderr; default: when stderr is a terminal
            and the run is longer than a few seconds.
        command: Command line for the provenance (default ``sys.argv``).

    Returns:
        The run record, with its metrics.

    Raises:
        SimulationInterrupted: Ctrl-C; ``.record`` holds the partial record.
        SimulationDiverged: the run left the meaningful region; ``.record`` holds the
            partial record (``diverged`` true).
        ControllerError: unknown controller, preset or parameter.
        ScenarioError: the plant rejects the scenario's actuator or current parameters.
    """
    arm = scenario.arm
    plant = build_plant(scenario)
    ctrl = make_controller_for(scenario, controller, plant, preset)
    sensor = Sensor.from_scenario(scenario)
    nv, n = arm.nv, scenario.n
    h, period = scenario.plant_step, scenario.control_period
    substeps = round(period / h)
    samples = round(scenario.duration / period) + 1
    columns = np.array([arm.joint_index(name) for name in scenario.controlled])
    held = np.array([arm.joint_index(name) for name in scenario.hold_angles], dtype=int)
    signs = arm.angle_map().sign
    u_max = np.array([p.voltage_max for p in plant.actuators.params])
    limits = np.array([[joint.lower, joint.upper] for joint in arm.joints])
    margin = math.radians(scenario.divergence_margin)

    eta_hold = np.array([scenario.hold_angles[arm.joint_names[j]] for j in held])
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
    stream = sys.stderr if progress or (progress is None and sys.stderr.isatty()) else None
    if scenario.duration < _PROGRESS_MIN_DURATION and progress is None:
        stream = None
    bar = _Progress(f"{scenario.name} / {controller}", scenario.duration, stream)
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
                scenario.hold_gain * (eta_hold - eta_true[held]), -u_max[held], u_max[held]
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
            bar.update(t + period)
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
    worst = np.flatnonzero(lasting > scenario.saturation_time)
    if worst.size:
        j = int(worst[0])
        return (
            f"diverged at t = {t:.4f} s: joint {names[columns[j]]!r} saturated at "
            f"U = {u[j]:+.3f} V since t = {saturated_since[j]:.4f} s "
            f"(limit {scenario.saturation_time:g} s)"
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
        joint_names=np.array(scenario.arm.joint_names),
        controlled_joints=np.array(scenario.controlled),
        H_true=arrays["U"] - arrays["eta_ddot"],
        diverged=failure is not None and not interrupted,
        status="completed"
        if failure is None
        else f"{'interrupted' if interrupted else 'diverged'}: {failure}",
        controller=controller,
        scenario=scenario.to_mapping(),
        provenance={
            **provenance(scenario.seed, command),
            "controller": controller,
            "preset": _preset_name(ctrl),
        },
        metrics=metrics,
        **arrays,
    )


def _preset_name(ctrl: Any) -> str:
    """The controller's parameters as the name of the preset they equal, else "custom"."""
    try:
        entry = registered(ctrl.name)
    except ControllerError:
        return "custom"
    for name, params in entry.presets.items():
        if params == ctrl.params:
            return name
    return "custom"
