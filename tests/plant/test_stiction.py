"""The valve's stiction option: breakaway, the friction law, its damping in the W-method."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from tests.support.reference_plant import arm_by_name
from tests.support.urdf_variants import variant
from uvms_dyn.errors import InputError
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank, ActuatorParams
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.integrate import rosenbrock_step
from uvms_dyn.plant.urdf import load_arm

STICKY = ActuatorParams(
    deadband=0.0, dead_time=0.0, spool_time_constant=0.0, no_load_speed=0.2,
    pressure_gain=200.0, torque_max=80.0, viscous=1.0, coulomb=2.0, velocity_scale=1e-4,
    stiction=8.0, stribeck_speed=0.01,
)  # fmt: skip
"""A valve joint whose breakaway (10 N m) is a quarter of its stall torque B_h K_v = 40 N m."""
INERTIA = 2.0  # [kg m²] of the one-joint test plant


class OneJoint(NamedTuple):
    name: str
    actuator: ActuatorParams


class OneJointArm(NamedTuple):
    joints: tuple[OneJoint, ...]


def bank_of(params: ActuatorParams, step: float = 1e-3) -> ActuatorBank:
    return ActuatorBank(OneJointArm((OneJoint("j", params),)), step)


def command_for(params: ActuatorParams, torque: float) -> float:
    """The voltage whose settled spool gives the hydraulic torque ``torque`` at rest [V]."""
    opening = torque / (params.pressure_gain * params.no_load_speed)
    return params.deadband + opening * (params.voltage_max - params.deadband)


def settled_speed(bank: ActuatorBank, volts: float, high: float) -> float:
    """The lowest speed in [0, high] [rad/s] at which the actuator torque vanishes.

    With stiction there can be two stable equilibria under one command: stuck (creeping
    within the tanh smoothing) and sliding (past the Stribeck peak), so the bracket matters.
    """
    x = bank.settled_state(np.array([volts]))

    def torque(qd):
        return float(bank.torque(x, np.array([volts]), np.array([qd]))[0])

    return brentq(torque, 0.0, high, xtol=1e-15)


def test_friction_is_the_kernel_friction_and_reduces_to_coulomb_without_stiction():
    rng = np.random.default_rng(5)
    speeds = np.concatenate([rng.normal(0.0, 0.02, 200), rng.normal(0.0, 1.0, 50), [0.0]])
    bank = bank_of(STICKY)
    x = np.zeros(1)  # spool shut: τ = clip(−B_h q̇, ±τ_max) − f(q̇)
    hydraulic = np.clip(-STICKY.pressure_gain * speeds, -STICKY.torque_max, STICKY.torque_max)
    kernel = hydraulic - [bank.torque(x, np.zeros(1), np.array([v]))[0] for v in speeds]
    np.testing.assert_allclose(kernel, STICKY.friction(speeds), rtol=1e-13, atol=1e-12)
    plain = ActuatorParams(viscous=1.0, coulomb=2.0, velocity_scale=0.01)
    np.testing.assert_allclose(
        plain.friction(speeds), 1.0 * speeds + 2.0 * np.tanh(speeds / 0.01), rtol=1e-15
    )


def test_the_breakaway_is_coulomb_plus_stiction_and_falls_to_coulomb():
    speeds = np.linspace(0.0, 0.2, 200_001)
    static = STICKY.friction(speeds) - STICKY.viscous * speeds
    breakaway = STICKY.coulomb + STICKY.stiction
    # the peak sits where tanh has saturated (a few q̇_s), where e^(−(q̇/v_s)²) is still ~1
    assert abs(static.max() - breakaway) < 5e-3 * breakaway
    assert abs(static[-1] - STICKY.coulomb) < 1e-9
    assert np.all(STICKY.friction(-speeds) == -STICKY.friction(speeds))


@pytest.mark.parametrize("fraction", [0.5, 0.8, 0.95])
def test_a_stiction_joint_stays_put_below_breakaway(fraction):
    bank = bank_of(STICKY)
    volts = command_for(STICKY, fraction * (STICKY.coulomb + STICKY.stiction))
    creep = settled_speed(bank, volts, 20.0 * STICKY.velocity_scale)
    # only the tanh smoothing lets it creep: q̇ = q̇_s·atanh(fraction) (B_h q̇ is negligible)
    assert 0.0 < creep <= STICKY.velocity_scale * math.atanh(fraction) * 1.001


@pytest.mark.parametrize("fraction", [1.05, 1.5])
def test_a_stiction_joint_starts_above_breakaway(fraction):
    bank = bank_of(STICKY)
    volts = command_for(STICKY, fraction * (STICKY.coulomb + STICKY.stiction))
    speed = settled_speed(bank, volts, 1.0)  # the one equilibrium: it slides
    x = bank.settled_state(np.array([volts]))[0]
    free = (STICKY.pressure_gain * STICKY.no_load_speed * x - STICKY.coulomb) / (
        STICKY.pressure_gain + STICKY.viscous
    )
    assert speed > 100.0 * STICKY.velocity_scale
    np.testing.assert_allclose(speed, free, rtol=1e-6)  # past the Stribeck peak: Coulomb only


@pytest.mark.parametrize(("fraction", "moves"), [(0.9, False), (1.1, True)])
def test_released_from_rest_it_sticks_or_slips(fraction, moves):
    """The one-joint plant J q̈ = τ(q̇) from rest (a stiff ODE: Radau), over 2 s."""
    bank = bank_of(STICKY)
    volts = np.array([command_for(STICKY, fraction * (STICKY.coulomb + STICKY.stiction))])
    x = bank.settled_state(volts)

    def rate(t, y):
        return [y[1], bank.torque(x, volts, np.array([y[1]]))[0] / INERTIA]

    solution = solve_ivp(rate, (0.0, 2.0), [0.0, 0.0], method="Radau", rtol=1e-9, atol=1e-12)
    travelled = solution.y[0, -1]
    if moves:  # it slips and runs at its free speed (J/B_h = 0.01 s to get there)
        free = (STICKY.pressure_gain * STICKY.no_load_speed * x[0] - STICKY.coulomb) / (
            STICKY.pressure_gain + STICKY.viscous
        )
        assert travelled > 0.95 * free * 2.0
    else:
        assert 0.0 < travelled < 2.0 * 2.0 * STICKY.velocity_scale  # creep within q̇_s bounds


def test_the_damping_is_the_non_negative_part_of_the_speed_slope():
    """D = −∂τ/∂q̇ plus the left-out Stribeck slope, and D >= 0 (a valid W: M + hγD SPD)."""
    bank = bank_of(STICKY)
    rng = np.random.default_rng(9)
    p = STICKY
    x, u = np.array([0.1]), np.array([0.0])

    def torque(v):
        return bank.torque(x, u, np.array([v]))[0]

    for qd in np.concatenate([rng.normal(0.0, 0.02, 100), [0.0, 0.01, -0.007]]):
        damping = bank.damping(x, u, np.array([qd]))[0]
        h = 1e-7

        slope = -(torque(qd + h) - torque(qd - h)) / (2.0 * h)
        falling = (
            2.0 * p.stiction * qd / p.stribeck_speed**2
            * math.exp(-((qd / p.stribeck_speed) ** 2)) * math.tanh(qd / p.velocity_scale)
        )  # fmt: skip
        assert damping >= 0.0
        np.testing.assert_allclose(damping, slope + falling, rtol=1e-5, atol=1e-6 * damping)


def test_stiction_parameters_are_checked():
    with pytest.raises(InputError, match=r"^actuator stribeck_speed=0\.0, expected > 0"):
        ActuatorParams(stribeck_speed=0.0)
    with pytest.raises(InputError, match=r"^actuator stiction=-1\.0, expected >= 0"):
        ActuatorParams(stiction=-1.0)


def test_the_urdf_declares_stiction_on_the_friction_element(tmp_path):
    old = '<friction viscous="1.0" coulomb="1.0" velocity_scale="0.05"/>'
    new = '<friction viscous="1.0" coulomb="1.0" velocity_scale="0.002" stiction="4.5" ' \
          'stribeck_speed="0.02"/>'  # fmt: skip
    arm = load_arm(variant(tmp_path, old, new))
    neck = arm.joints[arm.joint_index("neck")].actuator
    assert (neck.stiction, neck.stribeck_speed, neck.velocity_scale) == (4.5, 0.02, 0.002)
    assert arm_by_name("uvms_arm").joints[0].actuator.stiction == 0.0


def test_compiled_sample_with_stiction_matches_the_python_rosenbrock_substeps():
    """Sticky valves on the shipped arm, reversing commands: one sample of both paths.

    Each sample starts both paths from the same state: a sticky plant amplifies rounding
    differences (its friction slope at rest is 10⁴ N m s/rad), so whole trajectories part at
    1e-9 within a few hundred samples, and even one sample of 4 steps can turn the last bits
    into 1e-12: the tolerance is 1e-10 (1e-12 on the smooth plant,
    tests/plant/test_rigid_kernels.py).
    """
    arm = arm_by_name("uvms_arm")
    torque_max = {j.name: j.actuator.torque_max for j in arm.joints}
    overrides = {
        name: {"stiction": 0.2 * torque_max[name], "velocity_scale": 0.002,
               "stribeck_speed": 0.01, "deadband": 2.0}
        for name in arm.joint_names
    }  # fmt: skip
    plant = ActuatedPlant(Plant(arm), ActuatorBank(arm, 0.0025, "valve", overrides))
    compiled = CompiledPlant(plant, "rosenbrock")
    substeps = 4
    rng = np.random.default_rng(23)
    y = plant.state(arm.to_joint(np.array([90.0, 100.0, 120.0, 150.0, 90.0])), np.zeros(arm.nv))
    y_compiled = y.copy()
    fifo = plant.actuators.delay_line()
    currents = np.zeros((substeps, 4, 3))
    commands = np.repeat(rng.uniform(-12.0, 12.0, (30, arm.nv)), 10, axis=0)
    h = plant.actuators.step
    stuck = 0
    for k, command in enumerate(commands):
        y_compiled[:] = y
        fifo_compiled = fifo.copy()
        result = compiled.advance(y_compiled, command, fifo_compiled, currents, substeps)
        # the torque inside the compiled plant is the actuator's own (a stale compiled cache
        # of the kernels that call the actuator kernel would miss the stiction here)
        np.testing.assert_allclose(result.torque, plant.torque(y, result.delayed), rtol=1e-12)
        for _ in range(substeps):
            y = rosenbrock_step(
                plant.derivative, plant.stiff_part, 0.0, y, h, fifo.push(command)
            )
        error = np.linalg.norm(y_compiled - y)
        assert error <= 1e-10 * max(np.linalg.norm(y), 1.0), f"sample {k}: ‖Δ‖ = {error:.3e}"
        stuck += int(np.any(np.abs(y[arm.nv : 2 * arm.nv]) < 0.002))
    assert np.all(np.isfinite(y)) and stuck > 10  # the run went through sticking phases
