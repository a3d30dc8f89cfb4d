"""The closed loop: plant integrated at a fixed step, controller sampled with zero-order hold.

One run of a :class:`~uvms_dyn.experiment.scenario.Scenario` with one controller::

    for every controller sample k (t_k = k·T_s):
        measure (η, η̇) of the controlled joints: true state → sensor (noise, quantisation)
        U_k = controller(t_k, η, η̇, reference(t_k))       paper units [deg, V]
        held joints: U = gain·(η_hold − η) [V], clipped to ±U_max (a proportional voltage hold)
        for each of the T_s/Δt plant steps:                   zero-order hold of U_k
            u_delayed = dead-time FIFO.push(sign·U)           advanced once per plant step
            y = one step (RK4 or ROS34PW2) of ẏ(t, y, u_delayed),  y = [q, q̇, x_act]

Everything but the controller runs compiled (:mod:`uvms_dyn.experiment.kernel`, on the
plant of :class:`~uvms_dyn.plant.compiled.CompiledPlant`). A controller with a compiled
law (``ctrl.compiled_law``: the built-in ``pid``, ``smc``, ``asmc_pid_fat``,
``fat_zirkohi``, ``computed_torque``) runs inside the kernel too, in chunks of at most
:data:`CHUNK_STEPS` plant steps (tens of milliseconds; control comes back between chunks for
Ctrl-C, the progress bar and a live view); the chunks do not depend on the wall time, so that
a seed gives the same record on a busy machine. Any other controller (a user's) is called from
Python once per sample between the kernel's two phases. Both paths run the same compiled
phases, so they give the same record, except for the oracle: its model is Pinocchio's
(:class:`~uvms_dyn.experiment.oracle.PaperUnitsPlant`) on the Python path and the compiled
plant's (:mod:`uvms_dyn.experiment.oracle_kernel`) on the compiled one. The two give the same
voltage per sample to round-off, and the sign switches of the oracle's deadband compensation
let whole runs drift apart from there.

The actuator's continuous state x_act (spool position or lagged voltage) is part of the
integrated state; its dead time is a FIFO of past commands
(:class:`~uvms_dyn.plant.actuator.DelayLine`). The command sent to joint j is sign_j·U_j,
so that a positive paper voltage drives the paper angle η_j = sign_j·q_j + offset_j up.

Logged at every controller sample (:mod:`uvms_dyn.experiment.run_arrays`): the true
state, the exact plant acceleration η̈ (ẏ at the sample under the command held over the
following step, not a difference quotient), the command and the actuator torque,
H_true = U − η̈ (eq. 4) and the controller's Ĥ, ρ̂, s. The record is the log itself, or
every K-th sample of it with the metrics still from every sample (``record_every``;
:mod:`uvms_dyn.experiment.recorder`).

A run stops with :class:`~uvms_dyn.errors.SimulationDiverged` when the state becomes
non-finite, a joint leaves its limits by more than ``simulation.divergence_margin``
degrees, or a controlled joint's command stays saturated for longer than
``simulation.saturation_time`` seconds; the exception carries the partial record
(marked diverged). Ctrl-C stops it with :class:`~uvms_dyn.errors.SimulationInterrupted`,
also carrying the partial record. A progress bar (``tqdm``) shows on a terminal.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from typing import Any

import numpy as np
from tqdm import tqdm
from uvms_control import Reference
from uvms_control.computed_torque import ComputedTorque

from uvms_dyn.errors import (
    ControllerError,
    InputError,
    ScenarioError,
    SimulationDiverged,
    SimulationInterrupted,
)
from uvms_dyn.experiment import kernel
from uvms_dyn.experiment.build import build_plant, make_controller_for, preset_name
from uvms_dyn.experiment.dp_kernel import NOISE_WIDTH
from uvms_dyn.experiment.dp_loop import VehicleSensorNoise, dp_loop, dp_samples
from uvms_dyn.experiment.limits import estimate, size_text
from uvms_dyn.experiment.oracle import PaperUnitsPlant
from uvms_dyn.experiment.oracle_kernel import inactive_model
from uvms_dyn.experiment.provenance import provenance
from uvms_dyn.experiment.record import RunRecord
from uvms_dyn.experiment.recorder import Recorder
from uvms_dyn.experiment.reference import SineReference, StepReference
from uvms_dyn.experiment.run_arrays import derived_arrays
from uvms_dyn.experiment.scenario import Scenario
from uvms_dyn.experiment.sensor import Sensor
from uvms_dyn.metrics import run_metrics
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.system import tool_positions

Observer = Callable[..., None]
"""``observer(t [s], q (nv,) [rad], q_des (nv,) [rad])``, called at every controller sample.

On a floating base it is called with the vehicle's pose as well, as a keyword:
``observer(t, q, q_des, vehicle_pose=...)``, the vehicle's body frame in the world
[x y z [m], quaternion (x, y, z, w)], shape (7,) (the record's ``vehicle_pose`` row); a
vehicle in dynamic positioning adds each thruster's thrust, ``thrust=`` [N], shape (nt,),
in the vehicle file's order (the record's ``thrust`` row). A fixed base's call is unchanged
and a passive vehicle's has no ``thrust``: an observer takes only the keywords of the bases it
watches.
"""

PROGRESS_MIN_DURATION = 5.0
"""Runs shorter than this (simulated seconds) show no progress bar unless asked."""
CHUNK_STEPS = 2**13
"""Plant steps per chunk of compiled samples (a current table of 96 bytes a step)."""
OBSERVED_CHUNK_SECONDS = 0.1
"""Simulated time [s] per chunk while an observer (a live view) watches."""


class _Run:
    """One run being simulated: its constants, state, log and the controller (internal)."""

    def __init__(
        self,
        scenario: Scenario,
        plant: ActuatedPlant,
        ctrl: Any,
        record_every: int,
        model: ActuatedPlant | None = None,
    ):
        arm = scenario.arm.model
        simulation = scenario.simulation
        self.scenario = scenario
        self.ctrl = ctrl
        self.compiled = CompiledPlant(plant, simulation.integrator)
        self.samples = simulation.samples
        self.sensor = Sensor.from_scenario(scenario)
        nv, n = arm.nv, scenario.n
        columns = np.array([arm.joint_index(name) for name in scenario.arm.controlled])
        held = np.array([arm.joint_index(name) for name in scenario.hold.angles], dtype=np.int64)
        hold_angles = np.array([scenario.hold.angles[arm.joint_names[j]] for j in held])
        angle_map = arm.angle_map()
        reference = scenario.reference
        table = np.empty((0, 3, n))
        smoothing = np.zeros(n)
        if isinstance(reference, StepReference):
            code, first, second, when = (
                kernel.STEP, reference.initial, reference.target, reference.step_time
            )
            smoothing = reference.smoothing
        elif isinstance(reference, SineReference):
            code, first, second, when = (
                kernel.SINE, reference.amplitude, reference.offset, reference.period
            )
        else:
            code, first, second, when = kernel.TABLE, np.empty(0), np.empty(0), 0.0
            table = reference.sampled(self.samples, simulation.control_period)
        self.constants = kernel.LoopConstants(
            period=float(simulation.control_period),
            substeps=int(simulation.substeps),
            method=self.compiled.method_code,
            h=float(simulation.plant_step),
            signs=np.ascontiguousarray(angle_map.sign, dtype=float),
            offsets=np.ascontiguousarray(angle_map.offset, dtype=float),
            columns=columns.astype(np.int64),
            held=held,
            hold_angles=hold_angles.astype(float),
            hold_gain=float(scenario.hold.gain),
            plant_u_max=np.array([p.voltage_max for p in plant.actuators.params]),
            control_u_max=np.asarray(ctrl.u_max, dtype=float).copy(),
            lower=np.array([joint.lower for joint in arm.joints]),
            upper=np.array([joint.upper for joint in arm.joints]),
            margin=math.radians(simulation.divergence_margin),
            saturation_time=float(simulation.saturation_time),
            noise=np.array(self.sensor.noise, dtype=float),
            rate_noise=np.array(self.sensor.rate_noise, dtype=float),
            quantisation=float(self.sensor.quantisation),
            reference=code,
            reference_first=np.array(first, dtype=float),
            reference_second=np.array(second, dtype=float),
            reference_time=float(when),
            reference_smoothing=np.asarray(smoothing, dtype=float),
            reference_table=np.ascontiguousarray(table, dtype=float),
            **_base_layout(plant, scenario),
        )
        eta0 = np.empty(nv)
        eta0[columns] = reference.initial
        eta0[held] = hold_angles
        q0, v0 = arm.to_joint(eta0), np.zeros(nv)
        if plant.plant.floating:
            initial = scenario.base.initial
            q0 = np.concatenate([initial.configuration, q0])
            v0 = np.concatenate([initial.twist, v0])
        y = plant.state(q0, v0)
        fifo = plant.actuators.delay_line()
        self.state = kernel.LoopState(
            y=y,
            buffer=fifo.buffer,
            head=np.zeros(1, dtype=np.int64),
            delays=fifo.delays,
            saturation=np.zeros(n),
            saturated_since=np.full(n, np.nan),
        )
        self.measurement = kernel.Measurement(
            eta=np.empty(nv),
            eta_dot=np.empty(nv),
            measured=np.empty(n),
            measured_dot=np.empty(n),
            reference=np.empty((3, n)),
            error=np.empty((2, n)),
        )
        known = None
        if model is not None and scenario.base.holding:
            known = CompiledPlant(model, simulation.integrator)
        self.dp = dp_loop(scenario, self.compiled, y[self.constants.q_start :][:nv], known)
        # the oracle's law runs compiled with its model compiled (another model: per sample)
        oracle = isinstance(ctrl, ComputedTorque)
        model_compiled = oracle and isinstance(ctrl.model, PaperUnitsPlant)
        self.oracle = (
            ctrl.model.compiled(*ctrl.model_terms)
            if model_compiled
            else inactive_model(self.compiled.tables)
        )
        law = getattr(ctrl, "compiled_law", None)
        self.law_compiled = law is not None and (model_compiled or not oracle)
        self.dp_noise = VehicleSensorNoise.from_scenario(scenario)
        self.recorder = Recorder(
            self.samples, nv, n, record_every, plant.plant.floating, int(plant.sizes[3])
        )
        self.log = self.recorder.log
        self.count = 0
        self.nan = np.full(n, np.nan)

    def currents(self, k0: int, k1: int) -> np.ndarray:
        """World current at the stage times of samples k0 … k1 − 1, ((k1 − k0)·rows, 4, 3)."""
        c = self.constants
        rows = max(c.substeps, 1)
        try:
            table = self.compiled.current_table(k0 * c.period, (k1 - k0) * rows)
        except MemoryError:
            raise ScenarioError(
                f"{self.scenario.path}: the current at {(k1 - k0) * rows} plant steps of one "
                "chunk does not fit in memory (simulation.plant_step too small?)"
            ) from None
        return np.ascontiguousarray(table)

    def dp_normals(self, k0: int, k1: int) -> np.ndarray:
        """The vehicle sensors' normals of the DP samples in samples k0 … k1 − 1.

        The DP's cursor is set to the first row; one row of zeros without DP.
        """
        c = self.constants
        count = 0
        if self.dp.active:
            count = dp_samples(self.dp.period_steps, c.substeps, k0, min(k1, self.samples - 1))
        self.dp.cursor[0] = 0
        return self.dp_noise.normals(count) if count else np.zeros((1, NOISE_WIDTH))

    def run_compiled(self, k0: int, k1: int) -> tuple[int, int, int]:
        """Samples k0 … k1 − 1 with the controller's compiled law; (status, k, joint)."""
        status, k, joint = kernel.run_samples(
            self.compiled.tables, self.constants, self.state, self.measurement, self.log,
            tuple(self.ctrl.compiled_law), self.oracle, k0, k1, self.samples - 1,
            self.sensor.normals(k1 - k0), self.currents(k0, k1), self.dp, self.dp_normals(k0, k1),
        )  # fmt: skip
        self.count = k + 1 if status == kernel.SATURATED else k
        if self.count:
            self._synchronise(self.count - 1)
        return status, k, joint

    def run_python(self, k: int) -> tuple[int, int, int]:
        """Sample k with the controller called from Python; (status, k, joint)."""
        c, m = self.constants, self.measurement
        t = k * c.period
        status, joint = kernel.measure(c, self.state, self.sensor.normals(1)[0], t, m)
        if status != kernel.OK:
            return status, k, joint
        ref = Reference(m.reference[0].copy(), m.reference[1].copy(), m.reference[2].copy())
        u = self.ctrl(t, m.measured.copy(), m.measured_dot.copy(), ref)
        diagnostics = self.ctrl.diagnostics
        if diagnostics is None:
            saturation = np.where(np.abs(u) >= c.control_u_max * (1.0 - 1e-12), np.sign(u), 0.0)
            estimates = (self.nan, self.nan, self.nan)
        else:
            saturation = np.asarray(diagnostics.saturation, dtype=float)
            estimates = tuple(
                self.nan if value is None else np.asarray(value, dtype=float)
                for value in (diagnostics.s, diagnostics.H_hat, diagnostics.rho_hat)
            )
        status, joint = kernel.apply(
            self.compiled.tables, c, self.state, m, self.log, k, t, np.asarray(u, dtype=float),
            saturation, *estimates, self.currents(k, k + 1), k == self.samples - 1, self.dp,
            self.dp_normals(k, k + 1),
        )  # fmt: skip
        self.count = k + 1
        return status, (k if status != kernel.OK else k + 1), joint

    def _synchronise(self, k: int) -> None:
        """Tell a compiled-law controller it has run up to sample k (its Python state)."""
        log, c, row = self.log, self.constants, self.recorder.row(k)
        self.ctrl.synchronise(
            k * c.period, self.state.saturation.copy(), log.U[row].copy(),
            log.s[row].copy(), log.H_hat[row].copy(), log.rho_hat[row].copy(),
        )  # fmt: skip

    def failure(self, status: int, k: int, joint: int) -> str:
        """The divergence message of a stop (status, sample, joint; −1: the vehicle)."""
        arm = self.scenario.arm.model
        names = arm.joint_names
        c = self.constants
        t = k * c.period
        nv = arm.nv
        y = self.state.y
        q = y[c.q_start : c.q_start + nv]
        state = (
            f"q = {np.array2string(q, precision=4)} rad, "
            f"q_dot = {np.array2string(y[c.v_start : c.v_start + nv], precision=4)} rad/s"
        )
        if c.floating:
            state += (
                f", vehicle at {np.array2string(y[:3], precision=3)} m, "
                f"twist {np.array2string(y[c.twist_start : c.twist_start + 6], precision=3)}"
            )
        if status == kernel.NON_FINITE:
            where = "the vehicle" if joint < 0 else f"joint {names[joint]!r}"
            return f"diverged at t = {t:.4f} s: non-finite state of {where}; {state}"
        if status == kernel.OUTSIDE_POOL:
            low, high = c.pool
            return (
                f"diverged at t = {t:.4f} s: the vehicle's origin left the pool "
                f"[{np.array2string(low, precision=3)}, {np.array2string(high, precision=3)}] m; "
                f"{state}"
            )
        if status == kernel.BEYOND_LIMITS:
            return (
                f"diverged at t = {t:.4f} s: joint {names[joint]!r} at q = {q[joint]:.4f} rad is "
                f"more than {math.degrees(c.margin):g} deg beyond its limits "
                f"[{c.lower[joint]:.4f}, {c.upper[joint]:.4f}] rad; {state}"
            )
        column = self.constants.columns[joint]
        return (
            f"diverged at t = {t:.4f} s: joint {names[column]!r} saturated at "
            f"U = {self.log.U[self.recorder.row(k), joint]:+.3f} V since t = "
            f"{self.state.saturated_since[joint]:.4f} s "
            f"(limit {self.constants.saturation_time:g} s)"
        )



def _base_layout(plant: ActuatedPlant, scenario: Scenario) -> dict[str, Any]:
    """The base's fields of :class:`~uvms_dyn.experiment.kernel.LoopConstants`.

    Where in y the arm's and the vehicle's entries sit, and the pool.
    """
    nq, nv_system, nv = (int(n) for n in plant.sizes[:3])
    tau_start = nv_system - nv
    return {
        "floating": plant.plant.floating,
        "q_start": nq - nv,
        "v_start": nq + tau_start,
        "tau_start": tau_start,
        "twist_start": nq,
        "pool": np.ascontiguousarray(scenario.base.pool, dtype=float),
    }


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
    compiled: bool = True,
    record_every: int = 1,
) -> RunRecord:
    """Run one controller on one scenario.

    Args:
        scenario: The experiment (duration, steps, seed, ... all from here).
        controller: Controller name (``uvms_control.controller_names()``), ``NAME@PRESET``
            or a user's ``package.module:NAME[@PRESET]``
            (:mod:`uvms_dyn.experiment.controller_spec`).
        preset: Overrides the scenario's preset for this controller.
        observer: Called at every controller sample with (t [s], q [rad] shape (nv,),
            q_des [rad] shape (nv,)), on a floating base also ``vehicle_pose=`` [m, quaternion
            (x, y, z, w)] shape (7,), in dynamic positioning also ``thrust=`` [N] shape (nt,)
            (:data:`Observer`; live views).
        progress: Show a progress bar on stderr; default: when stderr is a terminal
            and the run lasts at least :data:`PROGRESS_MIN_DURATION`.
        command: Command line for the provenance (default ``sys.argv``).
        plant: The plant to run on, for a plant the scenario cannot describe (default:
            :func:`~uvms_dyn.experiment.build.build_plant` of the scenario).
        oracle_plant: The plant a model-based controller (the ``computed_torque`` oracle)
            is handed as its model, and the DP of a vehicle in ``dp`` knows (its restoring
            rows, arm-reaction feedforward and allocation: :func:`~uvms_dyn.experiment.
            dp_loop.dp_loop`), e.g. the nominal plant of a perturbed one (default: the plant
            it runs on).
        compiled: Run a compiled law inside the kernel when the controller has one;
            False calls every controller from Python once per sample (the reference path
            of the tests; the same record).
        record_every: Store every ``record_every``-th sample in the record (the paper
            metrics are still those of every sample; :mod:`uvms_dyn.experiment.recorder`).

    Returns:
        The run record, with its metrics.

    Raises:
        SimulationInterrupted: Ctrl-C; ``.record`` holds the partial record.
        SimulationDiverged: the run left the meaningful region; ``.record`` holds the
            partial record (``diverged`` true).
        ControllerError: unknown controller, preset or parameter; or the control law gave
            a non-finite voltage.
        ScenarioError: the plant rejects the scenario's actuator or current parameters, or
            the run does not fit in memory (the limits of :mod:`uvms_dyn.experiment.limits`
            are the callers' to check, before they start).
        InputError: ``record_every`` is not an integer >= 1.
    """
    if isinstance(record_every, bool) or not isinstance(record_every, int) or record_every < 1:
        raise InputError(f"record_every: expected an integer >= 1, got {record_every!r}")
    plant = build_plant(scenario) if plant is None else plant
    ctrl = make_controller_for(
        scenario, controller, plant if oracle_plant is None else oracle_plant, preset
    )
    try:
        run = _Run(scenario, plant, ctrl, record_every, oracle_plant)
    except MemoryError:
        needed = size_text(estimate(scenario, record_every).memory)
        raise ScenarioError(
            f"{scenario.path}: key 'simulation.duration' = {scenario.simulation.duration!r}: "
            f"the run does not fit in memory (it needs about {needed})"
        ) from None
    simulation = scenario.simulation
    origin = {
        **provenance(simulation.seed, command),
        "controller": controller,  # as requested: [package.module:]NAME[@PRESET]
        "preset": preset_name(ctrl),
        "arm": str(scenario.arm.urdf),
        "vehicle": "" if scenario.base.vehicle is None else str(scenario.base.vehicle),
        "base": scenario.base.kind,
    }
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
    use_law = compiled and run.law_compiled
    period = simulation.control_period
    recorder = run.recorder
    chunk = max(1, min(recorder.pending_limit, CHUNK_STEPS // max(simulation.substeps, 1)))
    if observer is not None:
        chunk = max(1, min(round(OBSERVED_CHUNK_SECONDS / period), chunk))
    floating = run.constants.floating
    holding = scenario.base.holding
    failure: str | None = None
    interrupted = False
    k = 0
    try:
        while k < run.samples:
            if use_law:
                status, stop, joint = run.run_compiled(k, min(k + chunk, run.samples))
            else:
                status, stop, joint = run.run_python(k)
            if status == kernel.LAW_NON_FINITE:
                raise ControllerError(
                    f"{ctrl.name}: the control law gave a non-finite voltage at "
                    f"t = {stop * period!r} s; its states diverged (call reset())"
                )
            if observer is not None:
                log = run.log
                for row in map(recorder.row, range(k, run.count)):
                    vehicle = {"vehicle_pose": log.vehicle_pose[row].copy()} if floating else {}
                    if holding:
                        vehicle["thrust"] = log.thrust[row].copy()
                    observer(log.t[row], log.q[row].copy(), log.q_des[row].copy(), **vehicle)
            if run.count - recorder.collected >= recorder.pending_limit:
                recorder.collect(run.count)
            bar.update((run.count - k) * period)
            if status != kernel.OK:
                failure = run.failure(status, stop, joint)
                break
            k = stop
    except KeyboardInterrupt:
        interrupted = True
        kept = max(run.count - 1, 0) * period
        failure = f"stopped by Ctrl-C at t = {kept:.3f} s; {run.count} samples kept"
    finally:
        bar.close()
    registry_name = getattr(ctrl, "name", controller)  # NAME of [package.module:]NAME[@PRESET]
    record = _finish(scenario, registry_name, run, failure, origin, interrupted)
    if record.status.startswith("interrupted"):
        interrupted, failure = True, record.status.removeprefix("interrupted: ")
    if interrupted:
        raise SimulationInterrupted(f"{scenario.name} / {controller}: {failure}", record)
    if failure is not None:
        raise SimulationDiverged(f"{scenario.name} / {controller}: {failure}", record)
    return record


def _metric_arrays(scenario: Scenario, run: _Run) -> dict[str, np.ndarray]:
    """The arrays the metrics read; on a floating base with the tool's position error [m]."""
    arrays = run.recorder.metric_arrays(run.count)
    if not scenario.base.floating:
        return arrays
    system, setpoint = scenario.system, scenario.run_definition().setpoint
    joints, poses = arrays["q"], arrays["vehicle_pose"]
    moved = tool_positions(system, joints, poses) - tool_positions(system, joints, setpoint)
    return {**arrays, "tool_error": np.linalg.norm(moved, axis=1)}


def _finish(
    scenario: Scenario,
    controller: str,
    run: _Run,
    failure: str | None,
    origin: dict[str, Any],
    interrupted: bool = False,
) -> RunRecord:
    """The record of a run; its metrics if it completed (Ctrl-C then keeps it, interrupted)."""
    metrics: dict[str, Any] = {}
    if failure is None:
        try:
            metrics = run_metrics(scenario.run_definition(), _metric_arrays(scenario, run))
        except KeyboardInterrupt:
            interrupted = True
            failure = f"stopped by Ctrl-C while computing the metrics; all {run.count} samples kept"
    arrays = run.recorder.record_arrays(run.count)
    arrays |= derived_arrays(arrays)
    return RunRecord(
        joint_names=np.array(scenario.arm.model.joint_names),
        controlled_joints=np.array(scenario.arm.controlled),
        diverged=failure is not None and not interrupted,
        status="completed"
        if failure is None
        else f"{'interrupted' if interrupted else 'diverged'}: {failure}",
        controller=controller,
        scenario=scenario.to_mapping(),
        provenance=origin,
        metrics=metrics,
        record_every=run.recorder.record_every,
        **arrays,
    )
