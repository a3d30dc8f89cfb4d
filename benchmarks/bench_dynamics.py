"""Speed of the plant and the magnitudes of its hydrodynamic terms.

Run on one core, e.g.::

    taskset -c 0 python benchmarks/bench_dynamics.py

Prints µs per call of ``pin.aba`` (rigid body, the reference), the full
forward dynamics with hydrodynamics (validated and hot path), one RK4 plant
step with the actuators (4 derivative evaluations + the dead-time FIFO), the
ratio to ``pin.aba`` and the real-time factor at a 1 kHz plant step. Then, for
the shipped arm at a typical pose: added mass vs. rigid mass per joint,
buoyancy vs. weight, drag torque at typical speeds, and the stiffest
eigenvalue of the actuated joint dynamics against RK4's stability limit at
the plant step.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import scipy.linalg

from uvms_dyn import load_arm
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.integrate import rk4_step

STEP = 1e-3  # plant step [s]
RK4_REAL_AXIS_LIMIT = 2.785  # |λ h| on the negative real axis where RK4 stops being stable


def microseconds(call: Callable[[], object], repeats: int) -> float:
    """CPU time of this process per call [µs], best of 5 runs of ``repeats`` calls.

    CPU time rather than wall time, so that other load on a shared machine
    (time spent descheduled) does not count; pin the process to one core.
    """
    call()
    best = np.inf
    for _ in range(5):
        start = time.process_time()
        for _ in range(repeats):
            call()
        best = min(best, (time.process_time() - start) / repeats)
    return best * 1e6


def timings(repeats: int) -> None:
    arm = load_arm()
    plant = Plant(arm)
    system = ActuatedPlant(plant, ActuatorBank(arm, STEP))
    rng = np.random.default_rng(0)
    q = rng.uniform(-1.0, 1.0, arm.nv)
    v = rng.uniform(-0.3, 0.3, arm.nv)
    tau = rng.uniform(-5.0, 5.0, arm.nv)
    current = np.zeros(3)
    model, data = arm.model, arm.create_data()
    delay = system.actuators.delay_line()
    y = system.state(q, v)
    command = rng.uniform(-20.0, 20.0, arm.nv)

    def plant_step() -> None:
        rk4_step(system.derivative, 0.0, y, STEP, delay.push(command))

    aba = microseconds(lambda: pin.aba(model, data, q, v, tau), repeats)
    hot = microseconds(lambda: plant.acceleration(q, v, tau, current), repeats)
    validated = microseconds(lambda: plant.forward_dynamics(q, v, tau, 0.0), repeats)
    derivative = microseconds(lambda: system.derivative(0.0, y, command), repeats)
    step = microseconds(plant_step, repeats)
    print(f"shipped arm ({arm.nv} DOF, {len(arm.links)} hydrodynamic links), CPU µs per call:")
    print(f"  pin.aba (rigid, reference)           {aba:8.2f}")
    print(f"  Plant.acceleration (hot path)        {hot:8.2f}   {hot / aba:5.1f} x pin.aba")
    print(
        f"  Plant.forward_dynamics (validated)   {validated:8.2f}   "
        f"{validated / aba:5.1f} x pin.aba"
    )
    print(f"  ActuatedPlant.derivative             {derivative:8.2f}")
    print(
        f"  RK4 plant step + actuator FIFO       {step:8.2f}   "
        f"real-time factor at 1 kHz: {1e3 / step:5.1f}"
    )


def magnitudes() -> None:
    arm = load_arm()
    plant = Plant(arm)
    names = arm.joint_names
    # typical pose: paper angles neck 90, shoulder 120, elbow 150, wrist 150, claw 90 [deg]
    q = arm.to_joint(np.array([90.0, 120.0, 150.0, 150.0, 90.0]))
    terms = plant.terms(q, np.zeros(arm.nv))
    rigid, added = terms.mass_rigid, terms.mass_added
    print("\nshipped arm at paper angles (90, 120, 150, 150, 90) deg:")
    print("  joint      M_RB,jj   M_A,jj   ratio   [kg m^2]")
    for j, name in enumerate(names):
        print(f"  {name:9s} {rigid[j, j]:8.4f} {added[j, j]:8.4f} {added[j, j] / rigid[j, j]:7.2f}")
    eigenvalues = np.sort(scipy.linalg.eigh(added, rigid, eigvals_only=True))
    print("  generalized eigenvalues of (M_A, M_RB):", np.array2string(eigenvalues, precision=2))
    mass = sum(link.link_mass for link in arm.links)
    displaced = plant.water.density * sum(link.volume for link in arm.links)
    print(
        f"  buoyancy vs weight of the moving links: rho*V = {displaced:.2f} kg "
        f"vs m = {mass:.2f} kg "
        f"({displaced / mass:.2f})"
    )
    static = terms.gravity + terms.buoyancy
    print(
        "  static torque g + b_B [N m]:",
        np.array2string(static, precision=2),
        " gravity alone:",
        np.array2string(terms.gravity, precision=2),
    )
    for speed in (0.05, 0.1, 0.25, 0.5):
        for j in (1, 2):
            v = np.zeros(arm.nv)
            v[j] = speed
            drag = -plant.terms(q, v).drag
            print(
                f"  drag torque, {names[j]} at {speed:4.2f} rad/s alone: "
                f"{np.array2string(drag, precision=3)} N m"
            )
    # stiffness of the actuated closed joint dynamics, RK4 at the plant step
    system = ActuatedPlant(plant, ActuatorBank(arm, STEP))
    y = system.state(q, np.zeros(arm.nv), system.actuators.settled_state(np.zeros(arm.nv)))
    command = np.zeros(arm.nv)
    f0 = system.derivative(0.0, y, command)
    jacobian = np.empty((y.size, y.size))
    for k in range(y.size):
        dy = np.zeros(y.size)
        dy[k] = 1e-7
        jacobian[:, k] = (system.derivative(0.0, y + dy, command) - f0) / 1e-7
    spectrum = np.linalg.eigvals(jacobian)
    stiffest = spectrum[np.argmax(np.abs(spectrum))]
    print("\nactuated joint dynamics at rest (valve actuators, friction slope at q̇ = 0):")
    for j, (name, p) in enumerate(zip(names, system.actuators.params, strict=True)):
        total = rigid[j, j] + added[j, j]
        slope = p.pressure_gain + p.viscous + p.coulomb / p.velocity_scale
        print(
            f"  {name:9s} B_h/M_jj = {p.pressure_gain / total:8.1f} 1/s, "
            f"(B_h + c_v + c_c/q̇_s)/M_jj = {slope / total:8.1f} 1/s"
        )
    print(
        f"  stiffest eigenvalue of the state Jacobian: {stiffest:.1f} 1/s; "
        f"|λ h| at h = {STEP:g} s: "
        f"{abs(stiffest) * STEP:.3f} (RK4 stable on the real axis up to {RK4_REAL_AXIS_LIMIT})"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20000, help="calls per timing run")
    args = parser.parse_args(argv)
    timings(args.repeats)
    magnitudes()


if __name__ == "__main__":
    main()
