"""Speed of the compiled plant core against the Python plant, and where its time goes.

Run, ideally on one core, e.g.::

    taskset -c 0 python benchmarks/bench_kernels.py [--repeats 20000]

Prints, for the shipped arm with valve actuators and a constant current at the default
plant step (ROS34PW2, 2.5 ms), the best CPU time per call [µs] of repeated timing runs:

* called from Python: ``pin.crba`` + ``pin.nonLinearEffects`` against the compiled rigid
  terms, :meth:`ActuatedPlant.derivative` against :meth:`CompiledPlant.derivative`, and
  one plant step (Python ``rosenbrock_step`` and ``rk4_step`` with the FIFO push against
  :meth:`CompiledPlant.advance` of one step and of a whole controller sample);
* inside compiled loops (no call overhead): one ẏ
  (:func:`~uvms_dyn.plant.kernels.plant.derivative_into`), one Rosenbrock step
  (:func:`~uvms_dyn.plant.kernels.rosenbrock.rosenbrock_step_into`) and one RK4 step
  (:func:`~uvms_dyn.plant.kernels.rk4.rk4_step_into`), and the real-time factor of the
  plant alone;
* a profile of one ẏ by parts, each timed in its own compiled loop: kinematics, the
  hydrodynamic link wrenches without and with the cross-flow strips, the rigid terms with
  the assembly, the Cholesky factorisation and solve, the actuators;
* the stiffest eigenvalue of the actuated dynamics at rest.

CPU time of this process, the best of the runs, so that time spent descheduled on a shared
machine does not count; the load average is printed first. Compare ratios.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin
from numba import njit

from uvms_dyn import load_arm
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.integrate import rk4_step, rosenbrock_step
from uvms_dyn.plant.kernels import rigid
from uvms_dyn.plant.kernels.actuator import actuator_into
from uvms_dyn.plant.kernels.hydro import link_wrenches_into
from uvms_dyn.plant.kernels.kinematics import kinematics_into
from uvms_dyn.plant.kernels.linalg import solve_spd
from uvms_dyn.plant.kernels.plant import derivative_into
from uvms_dyn.plant.kernels.rigid import (
    body_wrenches_into,
    congruence_into,
    project_into,
    subtract_gravity_into,
)
from uvms_dyn.plant.kernels.rk4 import rk4_step_into
from uvms_dyn.plant.kernels.rosenbrock import rosenbrock_step_into
from uvms_dyn.plant.water import ConstantCurrent

STEP = 2.5e-3  # plant step [s], the default
PERIOD = 10e-3  # controller sample [s]


def best_us(call: Callable[[], object], repeats: int, runs: int = 9) -> float:
    """The least CPU time per call [µs] over ``runs`` timing runs of ``repeats`` calls."""
    call()
    times = []
    for _ in range(runs):
        start = time.process_time()
        for _ in range(repeats):
            call()
        times.append((time.process_time() - start) / repeats)
    return min(times) * 1e6


def best_loop_us(loop: Callable[[int], object], repeats: int, runs: int = 9) -> float:
    """The least per-iteration CPU time [µs] of a compiled loop ``loop(repeats)``."""
    loop(10)
    times = []
    for _ in range(runs):
        start = time.process_time()
        loop(repeats)
        times.append((time.process_time() - start) / repeats)
    return min(times) * 1e6


@njit(cache=True)
def _derivative_loop(count, tables, work, y, command, current, out):
    """``count`` evaluations of ẏ with one workspace."""
    total = 0.0
    for _ in range(count):
        derivative_into(tables, work, y, command, current, out)
        total += out[command.shape[0]]
    return total


@njit(cache=True)
def _rosenbrock_loop(count, tables, scratch, y, command, currents, h):
    """``count`` Rosenbrock steps from the same state (a copy of ``y`` each time)."""
    s = scratch
    state = y.copy()
    total = 0.0
    for _ in range(count):
        state[:] = y
        rosenbrock_step_into(
            tables, s.work, state, command, currents, h, s.stages, s.stage, s.force, s.damping,
            s.mass, s.matrix, s.rhs, s.rate, s.torque,
        )  # fmt: skip
        total += state[0]
    return total


@njit(cache=True)
def _rk4_loop(count, tables, scratch, y, command, currents, h):
    """``count`` RK4 steps from the same state (a copy of ``y`` each time)."""
    s = scratch
    state = y.copy()
    total = 0.0
    for _ in range(count):
        state[:] = y
        rk4_step_into(
            tables, s.work, state, command, currents, h, s.stages, s.stage, s.rate, s.torque,
        )  # fmt: skip
        total += state[0]
    return total


@njit(cache=True)
def _kinematics_loop(count, tables, work, q, v):
    w = work
    total = 0.0
    for _ in range(count):
        kinematics_into(
            tables.chain, tables.tree, w.support, w.count, q, v, w.rotation, w.position, w.twist,
            w.bias, w.jacobian,
        )  # fmt: skip
        total += w.twist[-1, 3]
    return total


@njit(cache=True)
def _hydro_loop(count, link_ints, link_values, strips, work, current):
    w = work
    total = 0.0
    for _ in range(count):
        link_wrenches_into(
            link_ints, link_values, strips, w.rotation, w.twist, w.bias, current, w.nu_r,
            w.w_added, w.w_drag, w.w_buoyancy, w.momentum,
        )  # fmt: skip
        total += w.w_drag[-1, 0]
    return total


@njit(cache=True)
def _rigid_loop(count, tables, work, accel):
    """The rigid terms and the assembly of :func:`acceleration_into` after the link wrenches."""
    inertia, armature, gravity, link_ints = (
        tables.inertia, tables.armature, tables.gravity, tables.link_ints
    )
    w = work
    nv = armature.shape[0]
    total = 0.0
    for _ in range(count):
        w.bias[:, :] = accel
        subtract_gravity_into(w.rotation, gravity, w.bias)
        body_wrenches_into(inertia, w.bias, w.twist, w.momentum, w.wrench)
        for i in range(link_ints.shape[0]):
            j = link_ints[i, 0]
            for r in range(6):
                w.wrench[j, r] += w.w_added[i, r] - w.w_drag[i, r] - w.w_buoyancy[i, r]
        w.mass[:, :] = 0.0
        w.rhs[:] = 0.0
        congruence_into(w.support, w.count, w.jacobian, w.joint_inertia, w.product, w.mass)
        project_into(w.support, w.count, w.jacobian, w.wrench, w.rhs)
        for a in range(nv):
            w.mass[a, a] += armature[a]
        total += w.mass[0, 0] + w.rhs[0]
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


@njit(cache=True)
def _actuator_loop(count, actuators, state, command, velocity):
    torque = np.empty(state.shape[0])
    rate = np.empty(state.shape[0])
    total = 0.0
    for _ in range(count):
        actuator_into(actuators, state, command, velocity, torque, rate)
        total += torque[0] + rate[0]
    return total


def setup(
    method: str = "rosenbrock",
) -> tuple[ActuatedPlant, CompiledPlant, np.ndarray, np.ndarray]:
    """The shipped arm, valve actuators, a constant current; a moving state and a command."""
    arm = load_arm()
    water = arm.water.replace(current=ConstantCurrent([0.2, -0.1, 0.0]))
    plant = ActuatedPlant(Plant(arm, water), ActuatorBank(arm, STEP, "valve"))
    compiled = CompiledPlant(plant, method)
    rng = np.random.default_rng(0)
    q = arm.to_joint(np.array([90.0, 120.0, 150.0, 150.0, 90.0]))
    y = plant.state(q, rng.uniform(-0.3, 0.3, arm.nv), rng.uniform(-0.5, 0.5, arm.nv))
    command = rng.uniform(-20.0, 20.0, arm.nv)
    return plant, compiled, y, command


def calls(repeats: int) -> None:
    """Print the timings of calls from Python."""
    plant, compiled, y, command = setup()
    rk4 = CompiledPlant(plant, "rk4")
    nv = plant.nv
    model, data = plant.plant.model, plant.plant.data
    chain, tree, inertia, armature, gravity = (
        compiled.tables.chain, compiled.tables.tree, compiled.tables.inertia,
        compiled.tables.armature, compiled.tables.gravity,
    )  # fmt: skip
    q, v = y[:nv].copy(), y[nv : 2 * nv].copy()
    substeps = round(PERIOD / STEP)

    def pinocchio_rigid() -> None:
        pin.crba(model, data, q)
        pin.nonLinearEffects(model, data, q, v)

    def compiled_rigid() -> None:
        rigid.mass_matrix(chain, tree, inertia, armature, q)
        rigid.nonlinear_effects(chain, tree, inertia, gravity, q, v)

    fifo = plant.actuators.delay_line()

    def python_rosenbrock() -> None:
        rosenbrock_step(plant.derivative, plant.stiff_part, 0.0, y, STEP, fifo.push(command))

    def python_rk4() -> None:
        rk4_step(plant.derivative, 0.0, y, STEP, fifo.push(command))

    def advance(which: CompiledPlant, steps: int) -> Callable[[], None]:
        table = which.current_table(0.0, steps)
        line = plant.actuators.delay_line()
        return lambda: which.advance(y.copy(), command, line, table, steps)

    def python_derivative() -> None:
        plant.derivative(0.0, y, command)

    def compiled_derivative() -> None:
        compiled.derivative(0.0, y, command)

    sample = advance(compiled, substeps)

    cases = [
        ("pin.crba + pin.nonLinearEffects", pinocchio_rigid, repeats, 1),
        ("compiled mass_matrix + nonlinear_effects", compiled_rigid, repeats, 1),
        ("ActuatedPlant.derivative (Pinocchio rigid terms)", python_derivative, repeats, 1),
        ("CompiledPlant.derivative", compiled_derivative, repeats, 1),
        ("Rosenbrock step, Python (rosenbrock_step + FIFO)", python_rosenbrock, repeats // 8, 1),
        ("Rosenbrock step, CompiledPlant.advance of 1 step", advance(compiled, 1), repeats, 1),
        (f"  per step of a sample of {substeps} (one call)", sample, repeats // substeps, substeps),
        ("RK4 step, Python (rk4_step + FIFO)", python_rk4, repeats // 4, 1),
        ("RK4 step, CompiledPlant.advance of 1 step", advance(rk4, 1), repeats, 1),
    ]
    print(f"shipped arm, {nv} joints, valve actuators, constant current, h = {STEP * 1e3:g} ms")
    print("called from Python, best µs per call:")
    for label, call, count, steps in cases:
        print(f"  {label:52s} {best_us(call, count) / steps:8.2f}")


def inner(repeats: int) -> tuple[float, float]:
    """Print the costs inside compiled loops; return (ẏ, Rosenbrock step) [µs]."""
    _, compiled, y, command = setup()
    current = np.array([0.2, -0.1, 0.0])
    currents = np.tile(current, (4, 1))
    work = compiled.scratch.work
    out = np.empty(y.shape[0])
    tables, scratch = compiled.tables, compiled.scratch
    derivative = best_loop_us(
        lambda n: _derivative_loop(n, tables, work, y, command, current, out), repeats
    )
    step = best_loop_us(
        lambda n: _rosenbrock_loop(n, tables, scratch, y, command, currents, STEP), repeats // 4
    )
    rk4 = best_loop_us(
        lambda n: _rk4_loop(n, tables, scratch, y, command, currents, STEP), repeats // 4
    )
    substeps = round(PERIOD / STEP)
    print("inside compiled loops, best µs per call:")
    print(f"  {'one ẏ (derivative_into)':52s} {derivative:8.2f}")
    print(f"  {'one Rosenbrock step (rosenbrock_step_into)':52s} {step:8.2f}"
          f"   {step / derivative:4.2f} ẏ")  # fmt: skip
    print(f"  {'one RK4 step (rk4_step_into)':52s} {rk4:8.2f}   {rk4 / derivative:4.2f} ẏ")
    print(f"real-time factor of the plant alone at h = {STEP * 1e3:g} ms: "
          f"{PERIOD * 1e6 / (substeps * step):6.1f} (Rosenbrock), at 1.25 ms RK4: "
          f"{PERIOD * 1e6 / (8 * rk4):6.1f}")  # fmt: skip
    return derivative, step


def profile(repeats: int, full: float) -> None:
    """Print the profile of one ẏ by parts against its whole cost ``full`` [µs]."""
    plant, compiled, y, command = setup()
    nv = plant.nv
    tables = compiled.tables
    ints, values, strips, actuators = (
        tables.link_ints, tables.link_values, tables.strips, tables.actuators
    )
    work = compiled.scratch.work
    current = np.array([0.2, -0.1, 0.0])
    q, v, x = y[:nv].copy(), y[nv : 2 * nv].copy(), y[2 * nv :].copy()
    _derivative_loop(1, tables, work, y, command, current, np.empty(y.shape[0]))
    _kinematics_loop(1, tables, work, q, v)
    accel = work.bias.copy()
    no_strips = ints.copy()
    no_strips[:, 2] = 0

    def hydro(link_ints: np.ndarray) -> float:
        return best_loop_us(
            lambda n: _hydro_loop(n, link_ints, values, strips, work, current), repeats
        )

    with_strips, without_strips = hydro(ints), hydro(no_strips)
    mass = plant.plant.mass_matrix(q)
    parts = [
        ("kinematics (kinematics_into)",
         best_loop_us(lambda n: _kinematics_loop(n, tables, work, q, v), repeats)),
        ("hydro link wrenches without strips", without_strips),
        (f"cross-flow strips ({int(ints[:, 2].sum())} on {len(ints)} links)",
         with_strips - without_strips),
        ("rigid terms, assembly and congruences",
         best_loop_us(lambda n: _rigid_loop(n, tables, work, accel), repeats)),
        ("Cholesky factorisation and solve",
         best_loop_us(lambda n: _cholesky_loop(n, mass, np.ones(nv)), repeats)),
        ("actuators", best_loop_us(lambda n: _actuator_loop(n, actuators, x, command, v), repeats)),
    ]  # fmt: skip
    print("\none ẏ by parts, each in its own compiled loop (best µs):")
    print(f"  {'full ẏ (derivative_into)':52s} {full:6.2f}   100.0 %")
    for label, value in parts:
        print(f"  {'  ' + label:52s} {value:6.2f}   {100 * value / full:5.1f} %")
    total = sum(value for _, value in parts)
    print(f"  {'  sum of the parts':52s} {total:6.2f}   {100 * total / full:5.1f} %")


def stiffness() -> None:
    """Print the stiffest eigenvalues at rest, with and without the actuator damping."""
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
    # −M⁻¹ D q̇ with D the actuator damping: the part the Rosenbrock step takes implicitly
    mass, damping = plant.stiff_part(y, command)
    rest = jacobian.copy()
    nv = arm.nv
    rest[nv : 2 * nv, nv : 2 * nv] += np.linalg.solve(mass, np.diag(damping))
    print("\nstiffest eigenvalue |λ| of the actuated dynamics at rest:")
    for label, matrix in (("whole ẏ", jacobian), ("without −M⁻¹ D q̇ (the implicit part)", rest)):
        print(f"  {label:52s} {np.max(np.abs(np.linalg.eigvals(matrix))):8.1f} 1/s")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20000, help="calls per timing run")
    args = parser.parse_args(argv)
    print(f"load average (1, 5, 15 min): {os.getloadavg()}; cores: {os.cpu_count()}")
    calls(args.repeats)
    derivative, _ = inner(args.repeats * 5)
    profile(args.repeats * 5, derivative)
    stiffness()
    print(f"load average at the end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
