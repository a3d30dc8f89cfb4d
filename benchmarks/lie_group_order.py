"""The measured order of the plant integrators on a floating base (the arm on a vehicle).

On the Lie group of the free flyer the order of a scheme is not the order of its tableau: an
RK4 whose stages are built with ``pin.integrate`` and whose stage velocities are simply
averaged is second order. The plant integrates the embedding (position and quaternion, with
q̇ = [R v_b; ½ q ⊗ (ω_b, 0)], the quaternion renormalised after each step:
:mod:`uvms_dyn.plant.kernels.rk4`). This study measures, on each system, the global error
after ``--seconds`` of motion (the vehicle started with a twist, the joints driven by a
command held over 20 ms controller samples that would accelerate each joint alone at 1 rad/s²,
first-order ``lag`` actuators without dead time)
at plant steps h = 5, 2.5, 1.25, 0.625 ms against the same method at h = 20/256 ms; the
error is |log(q_ref⁻¹ q)| ⊕ |v − v_ref| (``pin.difference``), and the order is
log₂ e(h)/e(h/2). Methods: the compiled RK4 and ROS34PW2 (``uvms_dyn.plant.compiled``), and
for contrast the naive stage-wise RK4 on the group (Python, ``pin.integrate`` per stage).

Usage (about a minute):

    python benchmarks/lie_group_order.py [--seconds 1.0]
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

from uvms_dyn import load_arm
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.dynamics import Plant

PERIOD = 0.02
STEPS = (0.005, 0.0025, 0.00125, 0.000625)
REFERENCE = PERIOD / 256
SYSTEMS = {
    "uvic1 + uvms_arm": (None, "uvic1"),
    "bluerov2_heavy + reach_alpha5": ("urdf/reach_alpha5.urdf", "bluerov2_heavy"),
}


def actuated(arm, h):
    bank = ActuatorBank(arm, h, "lag", {joint: {"dead_time": 0.0} for joint in arm.joint_names})
    return ActuatedPlant(Plant(arm), bank)


def start(plant):
    model = plant.plant.model
    q = pin.neutral(model)
    arm = plant.plant.arm
    q[7:] = [0.5 * (j.lower + j.upper) if j.bounded else 0.3 for j in arm.joints]
    v = np.zeros(model.nv)
    v[:6] = (0.2, -0.1, 0.05, 0.1, -0.15, 0.3)
    return plant.state(q, v)


def command(plant, t):
    """The command held over the controller sample from t [s] [V], shape (nv,).

    Each joint's amplitude would accelerate it alone at 1 rad/s² (m/s²) at the start: the
    Reach Alpha's wrist (5.6e-5 kg m²) would spin up to 10⁴ rad/s under the 8 V that suit the
    hydraulic arm.
    """
    mass = plant.plant.mass_matrix(start(plant)[: plant.velocity_rows.start])
    inertia = np.diag(mass)[plant.velocity_rows.stop - plant.velocity_rows.start - plant.nv :]
    return inertia / plant.actuators.gains * np.sin(2.0 * t + np.arange(plant.nv))


def compiled_run(arm, method, h, seconds):
    plant = actuated(arm, h)
    compiled = CompiledPlant(plant, method)
    y = start(plant)
    fifo = plant.actuators.delay_line()
    substeps = round(PERIOD / h)
    for k in range(round(seconds / PERIOD)):
        t = k * PERIOD
        compiled.advance(y, command(plant, t), fifo, compiled.current_table(t, substeps), substeps)
    return plant, y


def naive_run(arm, h, seconds):
    """RK4 with stages q ⊕ c h v by ``pin.integrate`` and the stage velocities averaged."""
    plant = actuated(arm, h)
    model = plant.plant.model
    rows = plant.velocity_rows
    y = start(plant)
    substeps = round(PERIOD / h)
    for k in range(round(seconds / PERIOD)):
        held = command(plant, k * PERIOD)
        for n in range(substeps):
            t = k * PERIOD + n * h
            q, rest = y[: rows.start], y[rows.start :]  # rest = [v, x_act]
            slopes = []
            for c in (0.0, 0.5, 0.5, 1.0):
                if slopes:
                    last = slopes[-1]
                    moved = pin.integrate(model, q, c * h * last[: model.nv])
                    state = np.concatenate([moved, rest + c * h * last[model.nv :]])
                else:
                    state = y
                rate = plant.derivative(t + c * h, state, held)
                slopes.append(np.concatenate([state[rows], rate[rows.start :]]))
            mean = (slopes[0] + 2.0 * (slopes[1] + slopes[2]) + slopes[3]) / 6.0
            moved = pin.integrate(model, q, h * mean[: model.nv])
            y = np.concatenate([moved, rest + h * mean[model.nv :]])
    return plant, y


def error(plant, y, reference):
    model = plant.plant.model
    nq = model.nq
    dq = pin.difference(model, reference[:nq], y[:nq])
    return float(np.linalg.norm(np.concatenate([dq, y[nq:] - reference[nq:]])))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=1.0)
    args = parser.parse_args(argv)
    print(
        f"global error after {args.seconds:g} s against the same method at h = "
        f"{REFERENCE * 1e3:.4g} ms; order = log2 e(h)/e(h/2)"
    )
    for label, (urdf, vehicle) in SYSTEMS.items():
        arm = load_arm(urdf, vehicle=vehicle)
        print(f"\n{label}")
        print(f"{'method':<34}" + "".join(f"{h * 1e3:>11.4g} ms" for h in STEPS) + "   orders")
        for method in ("rk4", "rosenbrock", "naive"):
            if method == "naive":

                def run(h, arm=arm):
                    return naive_run(arm, h, args.seconds)
            else:

                def run(h, arm=arm, method=method):
                    return compiled_run(arm, method, h, args.seconds)

            _, reference = run(REFERENCE)
            errors = np.array([error(*run(h), reference) for h in STEPS])
            orders = np.log2(errors[:-1] / errors[1:])
            name = {
                "rk4": "RK4 on the embedding (compiled)",
                "rosenbrock": "ROS34PW2 on the embedding (compiled)",
                "naive": "RK4, stages by pin.integrate",
            }[method]
            cells = "".join(f"{e:>14.3e}" for e in errors)
            print(f"{name:<34}{cells}   " + " ".join(f"{o:.2f}" for o in orders))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
