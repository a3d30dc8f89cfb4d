"""Speed of the compiled plant core against the Python plant, and where its time goes.

Run, ideally on one core, e.g.::

    taskset -c 0 python benchmarks/bench_kernels.py

Prints, for the shipped arm with valve actuators and a constant current, the
median CPU time per call [µs] of repeated timing runs of:

* ``pin.crba`` + ``pin.nonLinearEffects`` called from Python vs the compiled rigid
  terms (:mod:`uvms_dyn.plant.kernels.rigid`) called from Python;
* :meth:`CompiledPlant.derivative` vs :meth:`ActuatedPlant.derivative`;
* one RK4 plant step: Python (``rk4_step`` + ``DelayLine.push``) vs compiled
  (:func:`~uvms_dyn.plant.kernels.advance.advance_sample` with one substep, and per
  step inside one call of a whole controller sample);
* the implied real-time factor of the plant alone at the plant step and sample period;

then a profile of one compiled evaluation by parts, each timed inside its own
compiled loop (no call overhead): kinematics, hydrodynamic link wrenches without and
with the cross-flow strips, rigid terms with the assembly, actuators and the
Cholesky solve, and the stiffest eigenvalue of the
actuated dynamics against RK4's stability limit. The machine's load average is
printed first: the absolute figures hold for this machine under that load; compare
the ratios.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin
from numba import njit

from uvms_dyn import load_arm
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.dynamics import ActuatedPlant, Plant
from uvms_dyn.plant.integrate import rk4_step
from uvms_dyn.plant.kernels import advance, rigid
from uvms_dyn.plant.kernels.actuator import actuator_into
from uvms_dyn.plant.kernels.hydro import _link_wrenches
from uvms_dyn.plant.kernels.kinematics import chain_kinematics
from uvms_dyn.plant.kernels.linalg import solve_spd
from uvms_dyn.plant.kernels.plant import derivative_into, workspace
from uvms_dyn.plant.kernels.rigid import (
    body_wrenches_into,
    congruence_into,
    project_into,
    subtract_gravity_into,
)
from uvms_dyn.plant.water import ConstantCurrent

STEP = 1.25e-3  # plant step [s]
PERIOD = 10e-3  # controller sample [s]
RK4_REAL_AXIS_LIMIT = 2.785  # |λ h| on the negative real axis where RK4 stops being stable


def median_us(call: Callable[[], object], repeats: int, runs: int = 9) -> float:
    """Median over ``runs`` timing runs of the CPU time per call [µs] of ``repeats`` calls.

    CPU time of this process rather than wall time, so that the time it spends
    descheduled on a shared machine does not count.
    """
    call()
    times = []
    for _ in range(runs):
        start = time.process_time()
        for _ in range(repeats):
            call()
        times.append((time.process_time() - start) / repeats)
    return statistics.median(times) * 1e6


def median_loop_us(loop: Callable[[int], object], repeats: int, runs: int = 9) -> float:
    """Median per-iteration CPU time [µs] of a compiled loop ``loop(repeats)``."""
    loop(10)
    times = []
    for _ in range(runs):
        start = time.process_time()
        loop(repeats)
        times.append((time.process_time() - start) / repeats)
    return statistics.median(times) * 1e6


@njit(cache=True)
def _derivative_loop(count, tables, y, command, current):
    """``count`` compiled evaluations of ẏ with one workspace (the advance kernel's pattern)."""
    chain, tree, inertia, armature, gravity, link_ints, link_values, strips, actuators = tables
    work = workspace(tree, inertia, link_ints, link_values, command.shape[0])
    out = np.empty(y.shape[0])
    total = 0.0
    for _ in range(count):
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
        total += out[command.shape[0]]
    return total


@njit(cache=True)
def _rigid_terms_loop(count, chain, tree, inertia, armature, gravity, q, v):
    total = 0.0
    for _ in range(count):
        mass = rigid.mass_matrix(chain, tree, inertia, armature, q)
        total += mass[0, 0] + rigid.nonlinear_effects(chain, tree, inertia, gravity, q, v)[0]
    return total


@njit(cache=True)
def _kinematics_loop(count, chain, tree, q, v):
    total = 0.0
    for _ in range(count):
        _, _, twist, bias, jacobian = chain_kinematics(chain, tree, q, v, q.shape[0])
        total += twist[-1, 3] + bias[-1, 0] + jacobian[-1, 0, 0]
    return total


@njit(cache=True)
def _hydro_loop(count, link_ints, link_values, strips, rotation, twist, bias, current):
    nl = link_ints.shape[0]
    nu_r = np.empty((nl, 6))
    w_added = np.empty((nl, 6))
    w_drag = np.empty((nl, 6))
    w_buoyancy = np.empty((nl, 6))
    total = 0.0
    for _ in range(count):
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
        total += w_added[-1, 0] + w_drag[-1, 0] + w_buoyancy[-1, 0]
    return total


@njit(cache=True)
def _rigid_loop(count, tables, rotation, twist, bias, jacobian):
    """The rest of :func:`acceleration_into` after the link wrenches, from given kinematics."""
    _, tree, inertia, armature, gravity, link_ints, link_values, _, _ = tables
    nv = armature.shape[0]
    work = workspace(tree, inertia, link_ints, link_values, nv)
    support, count_, joint_inertia, _, w_added, w_drag, w_buoyancy = work[:7]
    wrench, mass, rhs, _, product, momentum = work[7:]
    w_added[:, :] = 0.0
    w_drag[:, :] = 0.0
    w_buoyancy[:, :] = 0.0
    accel = np.empty_like(bias)
    total = 0.0
    for _ in range(count):
        accel[:, :] = bias
        subtract_gravity_into(rotation, gravity, accel)
        body_wrenches_into(inertia, accel, twist, momentum, wrench)
        for i in range(link_ints.shape[0]):
            j = link_ints[i, 0]
            for r in range(6):
                wrench[j, r] += w_added[i, r] - w_drag[i, r] - w_buoyancy[i, r]
        mass[:, :] = 0.0
        congruence_into(support, count_, jacobian, joint_inertia, product, mass)
        rhs[:] = 0.0
        project_into(support, count_, jacobian, wrench, rhs)
        for a in range(nv):
            mass[a, a] += armature[a]
        total += mass[0, 0] + rhs[0]
    return total


@njit(cache=True)
def _actuator_loop(count, actuators, state, command, velocity):
    torque = np.empty(state.shape[0])
    rate = np.empty(state.shape[0])
    total = 0.0
    for _ in range(count):
        actuator_into(actuators, state, command, velocity, torque, rate)
        total += torque[0] + rate[0]
    return total


@njit(cache=True)
def _cholesky_loop(count, matrix, rhs):
    scratch = np.empty_like(matrix)
    out = np.empty(rhs.shape[0])
    total = 0.0
    for _ in range(count):
        scratch[:, :] = matrix
        solve_spd(scratch, rhs, out)
        total += out[0]
    return total


def setup() -> tuple[ActuatedPlant, CompiledPlant, np.ndarray, np.ndarray]:
    arm = load_arm()
    water = arm.water.replace(current=ConstantCurrent([0.2, -0.1, 0.0]))
    plant = ActuatedPlant(Plant(arm, water), ActuatorBank(arm, STEP, "valve"))
    compiled = CompiledPlant(plant)
    rng = np.random.default_rng(0)
    q = arm.to_joint(np.array([90.0, 120.0, 150.0, 150.0, 90.0]))
    y = plant.state(q, rng.uniform(-0.3, 0.3, arm.nv), rng.uniform(-0.5, 0.5, arm.nv))
    command = rng.uniform(-20.0, 20.0, arm.nv)
    return plant, compiled, y, command


def timings(repeats: int) -> tuple[float, float]:
    """Print the call timings; return (compiled, Python) µs per RK4 plant step."""
    plant, compiled, y, command = setup()
    nv = plant.nv
    model, data = plant.plant.model, plant.plant.data
    chain, tree, inertia, armature, gravity, *_ = compiled.tables
    q, v = y[:nv].copy(), y[nv : 2 * nv].copy()
    substeps = round(PERIOD / STEP)

    def pinocchio_rigid() -> None:
        pin.crba(model, data, q)
        pin.nonLinearEffects(model, data, q, v)

    def compiled_rigid() -> None:
        rigid.mass_matrix(chain, tree, inertia, armature, q)
        rigid.nonlinear_effects(chain, tree, inertia, gravity, q, v)

    fifo = plant.actuators.delay_line()

    def python_step() -> None:
        rk4_step(plant.derivative, 0.0, y, STEP, fifo.push(command))

    one = compiled.current_table(0.0, 1)
    many = compiled.current_table(0.0, substeps)
    outputs = (np.empty(nv), np.empty(3 * nv), np.empty(nv))
    line = plant.actuators.delay_line()

    def compiled_steps(table: np.ndarray, count: int) -> Callable[[], None]:
        def run() -> None:
            state = y.copy()
            advance.advance_sample(
                *compiled.tables,
                state,
                command,
                line.buffer,
                0,
                line.delays,
                table,
                advance.RK4,
                STEP,
                count,
                *outputs,
            )

        return run

    rigid_pin = median_us(pinocchio_rigid, repeats)
    rigid_ours = median_us(compiled_rigid, repeats)
    rigid_inside = median_loop_us(
        lambda n: _rigid_terms_loop(n, chain, tree, inertia, armature, gravity, q, v), repeats
    )
    derivative_python = median_us(lambda: plant.derivative(0.0, y, command), repeats)
    derivative_ours = median_us(lambda: compiled.derivative(0.0, y, command), repeats)
    step_python = median_us(python_step, repeats // 4)
    step_one = median_us(compiled_steps(one, 1), repeats)
    sample = median_us(compiled_steps(many, substeps), repeats // substeps)
    table = median_us(lambda: compiled.current_table(0.0, substeps), repeats // substeps)
    print(f"shipped arm, {nv} joints, valve actuators, constant current; median µs per call:")
    print(f"  pin.crba + pin.nonLinearEffects (from Python)   {rigid_pin:8.2f}")
    print(
        f"  compiled mass_matrix + nonlinear_effects        {rigid_ours:8.2f}   "
        f"{rigid_pin / rigid_ours:5.2f}x faster"
    )
    print(
        f"    the same inside a compiled loop (no call)     {rigid_inside:8.2f}   "
        f"{rigid_pin / rigid_inside:5.2f}x faster"
    )
    print(f"  ActuatedPlant.derivative                        {derivative_python:8.2f}")
    print(
        f"  CompiledPlant.derivative                        {derivative_ours:8.2f}   "
        f"{derivative_python / derivative_ours:5.2f}x faster"
    )
    print(f"  RK4 plant step, Python (rk4_step + FIFO push)   {step_python:8.2f}")
    print(
        f"  RK4 plant step, compiled (advance_sample, 1)    {step_one:8.2f}   "
        f"{step_python / step_one:5.2f}x faster"
    )
    per_step = sample / substeps
    print(
        f"  one sample of {substeps} steps, compiled (one call)    {sample:8.2f}   "
        f"{per_step:.2f} per step, {step_python / per_step:5.2f}x faster"
    )
    print(
        f"  current table of the sample in Python (32 rows) {table:8.2f}   "
        "(Gauss-Markov and others: per velocity(t) call)"
    )
    period_us = PERIOD * 1e6
    print(
        f"real-time factor of the plant alone, h = {STEP * 1e3:g} ms, Ts = {PERIOD * 1e3:g} ms: "
        f"Python {period_us / (substeps * step_python):6.1f}, compiled "
        f"{period_us / sample:6.1f} (table precomputed), "
        f"{period_us / (sample + table):6.1f} (table per sample)"
    )
    return per_step, step_python


def profile(repeats: int) -> tuple[float, float]:
    """Print the profile of one compiled ẏ by parts; return its cost and the strips' [µs]."""
    plant, compiled, y, command = setup()
    nv = plant.nv
    tables = compiled.tables
    chain, tree, *_, ints, values, strips, actuators = tables
    current = plant.plant.water.current.velocity(0.0)
    q, v, x = y[:nv].copy(), y[nv : 2 * nv].copy(), y[2 * nv :].copy()
    rotation, _, twist, bias, jacobian = chain_kinematics(chain, tree, q, v, nv)
    no_strips = ints.copy()
    no_strips[:, 2] = 0

    def hydro(link_ints: np.ndarray) -> float:
        return median_loop_us(
            lambda n: _hydro_loop(n, link_ints, values, strips, rotation, twist, bias, current),
            repeats,
        )

    full = median_loop_us(lambda n: _derivative_loop(n, tables, y, command, current), repeats)
    with_strips, without_strips = hydro(ints), hydro(no_strips)
    mass = plant.plant.mass_matrix(q)
    rows = [
        ("kinematics (chain_kinematics)", _kinematics_loop, (chain, tree, q, v)),
        (
            "rigid terms, assembly and added-mass congruence",
            _rigid_loop,
            (tables, rotation, twist, bias, jacobian),
        ),
        ("actuators", _actuator_loop, (actuators, x, command, v)),
        ("Cholesky solve", _cholesky_loop, (mass, np.ones(nv))),
    ]
    parts = [(label, median_loop_us(lambda n, f=f, a=a: f(n, *a), repeats)) for label, f, a in rows]
    parts[1:1] = [
        ("hydro link wrenches without strips", without_strips),
        (
            f"cross-flow strips ({int(ints[:, 2].sum())} on {len(ints)} links)",
            with_strips - without_strips,
        ),
    ]
    print("\none compiled ẏ by parts, each timed in its own compiled loop (median µs):")
    print(f"  {'full ẏ (derivative_into)':50s} {full:6.2f}   100.0 %")
    for label, value in parts:
        print(f"  {'  ' + label:50s} {value:6.2f}   {100 * value / full:5.1f} %")
    total = sum(value for _, value in parts)
    print(f"  {'  sum of the parts':50s} {total:6.2f}   {100 * total / full:5.1f} %")
    return full, with_strips - without_strips


def stiffness() -> None:
    """Print the stiffest eigenvalues at rest, with and without the joints' linear damping."""
    plant, compiled, _, _ = setup()
    arm = plant.plant.arm
    q = arm.to_joint(np.array([90.0, 120.0, 150.0, 150.0, 90.0]))
    command = np.zeros(arm.nv)
    y = plant.state(q, np.zeros(arm.nv), plant.actuators.settled_state(command))
    f0 = compiled.derivative(0.0, y, command)
    jacobian = np.empty((y.size, y.size))
    for k in range(y.size):
        dy = np.zeros(y.size)
        dy[k] = 1e-7
        jacobian[:, k] = (compiled.derivative(0.0, y + dy, command) - f0) / 1e-7
    # −M⁻¹ D q̇ with D = B_h + c_v + c_c/q̇_s: the valve's pressure feedback and the
    # friction's slope at q̇ = 0, the part an implicit treatment of the damping would take
    params = plant.actuators.params
    damping = np.diag([p.pressure_gain + p.viscous + p.coulomb / p.velocity_scale for p in params])
    rest = jacobian.copy()
    nv = arm.nv
    rest[nv : 2 * nv, nv : 2 * nv] += np.linalg.solve(plant.plant.mass_matrix(q), damping)
    print("\nstiffest eigenvalue |λ| of the actuated dynamics at rest, RK4's limit 2.785/|λ|:")
    for label, matrix in (("whole ẏ", jacobian), ("without −M⁻¹(B_h + c_v + c_c/q̇_s) q̇", rest)):
        stiffest = np.max(np.abs(np.linalg.eigvals(matrix)))
        print(
            f"  {label:40s} {stiffest:8.1f} 1/s   "
            f"h < {RK4_REAL_AXIS_LIMIT / stiffest * 1e3:6.2f} ms"
        )


def levers(per_step: float, full: float, strips: float) -> None:
    """Print the real-time factor the plant alone would reach with each lever."""
    substeps = round(PERIOD / STEP)
    sample = substeps * per_step
    print(f"\nplant-only real-time factor at Ts = {PERIOD * 1e3:g} ms (from the figures above):")
    rows = [
        (f"today's kernels, h = {STEP * 1e3:g} ms", sample),
        ("cross-flow strips free (bound for a closed form)", sample * (1.0 - strips / full)),
    ]
    rows += [
        (f"RK4 at h = {f * STEP * 1e3:g} ms (if it were stable)", sample / f) for f in (2, 4, 8)
    ]
    for label, cost in rows:
        print(f"  {label:50s} {PERIOD * 1e6 / cost:6.1f}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20000, help="calls per timing run")
    args = parser.parse_args(argv)
    print(f"load average (1, 5, 15 min): {os.getloadavg()}; cores: {os.cpu_count()}")
    per_step, _ = timings(args.repeats)
    full, strips = profile(args.repeats * 5)
    stiffness()
    levers(per_step, full, strips)
    print(f"load average at the end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
