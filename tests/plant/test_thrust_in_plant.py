"""The thrusters in the plant: their state integrated with it, their thrust the root's wrench."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from uvms_dyn import load_arm
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.thrusters import ThrusterBank


def thrusting(vehicle: str = "uvic1", h: float = 0.0025) -> ActuatedPlant:
    """The shipped arm on ``vehicle`` with its thrusters at work."""
    arm = load_arm(vehicle=vehicle)
    return ActuatedPlant(Plant(arm), ActuatorBank(arm, h), ThrusterBank(arm.vehicle.thrusters))


def state(plant: ActuatedPlant, rng: np.random.Generator) -> np.ndarray:
    q = pin.neutral(plant.plant.model)
    q[7:] = plant.plant.arm.to_joint(np.array([90.0, 90.0, 120.0, 150.0, 90.0]))
    y = plant.state(q, 0.1 * rng.standard_normal(plant.plant.model.nv))
    y[-plant.thrusters.size :] = rng.uniform(-50.0, 50.0, plant.thrusters.size)
    return y


def test_the_thrust_in_the_state_is_the_body_wrench_t_f_on_the_vehicle():
    plant = thrusting()
    rng = np.random.default_rng(5)
    y = state(plant, rng)
    nq, nv, na, nt = (int(n) for n in plant.sizes)
    command = np.zeros(na)
    pushed = plant.derivative(0.0, y, command)
    idle = y.copy()
    idle[-nt:] = 0.0  # first-order thrusters: x is the thrust
    still = plant.derivative(0.0, idle, command)
    low = np.array([t.f_min for t in plant.thrusters.thrusters])
    high = np.array([t.f_max for t in plant.thrusters.thrusters])
    wrench = plant.plant.vehicle.configuration_matrix @ np.clip(y[-nt:], low, high)
    mass = plant.plant.mass_matrix(y[:nq])
    np.testing.assert_allclose(
        mass @ (pushed[nq : nq + nv] - still[nq : nq + nv]),
        np.concatenate([wrench, np.zeros(na)]), rtol=1e-9, atol=1e-9,
    )  # fmt: skip


def test_the_command_drives_each_thruster_by_its_model_and_the_compiled_plant_agrees():
    plant = thrusting()
    rng = np.random.default_rng(6)
    y = state(plant, rng)
    nt = plant.thrusters.size
    plant.thrust_command[:] = rng.uniform(-120.0, 120.0, nt)  # beyond the limits too
    rate = plant.derivative(0.3, y, np.zeros(plant.nv))
    low = np.array([t.f_min for t in plant.thrusters.thrusters])
    high = np.array([t.f_max for t in plant.thrusters.thrusters])
    tau = np.array([t.time_constant for t in plant.thrusters.thrusters])
    target = np.clip(plant.thrust_command, low, high)
    np.testing.assert_allclose(rate[-nt:], (target - y[-nt:]) / tau, rtol=1e-12)
    compiled = CompiledPlant(plant)
    np.testing.assert_allclose(compiled.derivative(0.3, y, np.zeros(plant.nv)), rate,
                               rtol=1e-12, atol=1e-12)  # fmt: skip


def test_a_held_command_is_reached_by_the_integrated_lag():
    plant = thrusting()
    compiled = CompiledPlant(plant, "rk4")
    rng = np.random.default_rng(7)
    y = state(plant, rng)
    nt = plant.thrusters.size
    start = y[-nt:].copy()
    plant.thrust_command[:] = 30.0  # CompiledPlant.advance holds the plant's command
    fifo = plant.actuators.delay_line()
    seconds, substeps = 0.4, 8
    for k in range(round(seconds / (substeps * plant.actuators.step))):
        compiled.advance(y, np.zeros(plant.nv), fifo, compiled.current_table(k * 0.02, 8), 8)
    tau = plant.thrusters.thrusters[0].time_constant
    expected = 30.0 + (start - 30.0) * np.exp(-seconds / tau)
    np.testing.assert_allclose(y[-nt:], expected, rtol=1e-6)
