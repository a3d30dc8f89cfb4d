"""Hydraulic joint actuators: dead time, saturation, deadband, spool lag, valve law."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.support.reference_plant import arm_by_name, random_state
from uvms_dyn.errors import InputError
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ACTUATOR_MODELS, ActuatorBank, ActuatorParams
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.integrate import rk4_step

STEP = 1e-3


def _step_response(bank: ActuatorBank, volts: float, start: int, steps: int) -> np.ndarray:
    """Torque per plant step at q̇ = 0, the command stepping from 0 to ``volts`` at ``start``."""
    delay = bank.delay_line()
    state = np.zeros(bank.nv)
    still = np.zeros(bank.nv)
    torques = np.empty((steps, bank.nv))

    def rate(t, x, command):
        return bank.output(x, command, still)[1]

    for n in range(steps):
        command = delay.push(np.full(bank.nv, volts if n >= start else 0.0))
        torques[n] = bank.torque(state, command, still)
        state = rk4_step(rate, n * STEP, state, STEP, command)
    return torques


@pytest.mark.parametrize("dead_time", [0.0, 0.02, 0.05, 0.137])
def test_dead_time_measured_from_a_step_equals_the_parameter(dead_time):
    arm = arm_by_name("uvms_arm")
    start = 100
    valve = ActuatorBank(
        arm, STEP, overrides={j: {"dead_time": dead_time} for j in arm.joint_names}
    )
    torques = _step_response(valve, 20.0, start, 400)
    # the spool integrates from the delayed onset: the last sample still at rest is the onset
    last_at_rest = np.array(
        [np.flatnonzero(torques[:, j] == torques[0, j]).max() for j in range(arm.nv)]
    )
    np.testing.assert_allclose((last_at_rest - start) * STEP, dead_time, atol=1e-12)
    bypassed = ActuatorBank(
        arm,
        STEP,
        model="lag",
        overrides={
            j: {"dead_time": dead_time, "spool_time_constant": 0.0} for j in arm.joint_names
        },
    )
    torques = _step_response(bypassed, 20.0, start, 400)
    first_moved = np.array([np.flatnonzero(torques[:, j] != 0.0).min() for j in range(arm.nv)])
    np.testing.assert_allclose((first_moved - start) * STEP, dead_time, atol=1e-12)


def test_dead_time_not_a_multiple_of_the_step_is_kept_exact():
    arm = arm_by_name("uvms_arm")
    bank = ActuatorBank(arm, STEP, overrides={"elbow": {"dead_time": 0.0526}})
    assert bank.delays[arm.joint_index("elbow")] == 0.0526 / STEP
    assert bank.delays[arm.joint_index("elbow")] % 1.0 > 0.1
    assert ActuatorBank(arm, STEP, model="ideal").delays.tolist() == [0.0] * arm.nv


def test_lag_follows_a_first_order_response_after_the_dead_time():
    arm = arm_by_name("uvms_arm")
    bank = ActuatorBank(arm, STEP, model="lag")
    torques = _step_response(bank, 10.0, 0, 300)
    p = bank.params[1]
    times = (np.arange(300) - round(p.dead_time / STEP)) * STEP
    expected = np.where(
        times > 0, p.gain * 10.0 * (1.0 - np.exp(-times / p.spool_time_constant)), 0.0
    )
    # RK4 with h/T_s = 1/30: global error ~1e-8 of the final torque
    np.testing.assert_allclose(torques[:, 1], expected, rtol=0, atol=1e-7 * p.gain * 10.0)


def test_saturation_and_torque_clip_hold():
    arm = arm_by_name("uvms_arm")
    bank = ActuatorBank(arm, STEP)
    umax = np.array([p.voltage_max for p in bank.params])
    np.testing.assert_allclose(bank.settled_state(5 * umax), bank.settled_state(umax), atol=0)
    np.testing.assert_allclose(bank.settled_state(-5 * umax), -1.0, atol=0)
    still = np.zeros(arm.nv)
    full = bank.settled_state(5 * umax)
    np.testing.assert_allclose(
        bank.torque(full, 5 * umax, still), [p.torque_max for p in bank.params], rtol=1e-12
    )
    # driven backwards hard: the hydraulic torque clips at τ_max, friction acts on top
    fast = np.full(arm.nv, -10.0)
    friction = np.array(
        [p.viscous * 10.0 + p.coulomb * math.tanh(10.0 / p.velocity_scale) for p in bank.params]
    )
    expected = np.array([p.torque_max for p in bank.params]) + friction
    np.testing.assert_allclose(bank.torque(full, 5 * umax, fast), expected, rtol=1e-12)


def test_deadband_holds():
    arm = arm_by_name("uvms_arm")
    bank = ActuatorBank(arm, STEP)
    deadband = np.array([p.deadband for p in bank.params])
    still = np.zeros(arm.nv)
    for volts in (0.999 * deadband, -deadband, 0.3 * deadband):
        state = bank.settled_state(volts)
        np.testing.assert_array_equal(state, 0.0)
        np.testing.assert_array_equal(
            bank.output(state, volts, still)[1], 0.0
        )  # the spool stays put
        np.testing.assert_array_equal(bank.torque(state, volts, still), 0.0)
    outside = bank.settled_state(1.01 * deadband)
    assert np.all(outside > 0.0)


def test_valve_reduces_to_the_ideal_gain_for_small_speeds():
    """Spec §4: ∂τ/∂U = λ = B_h K_v/(U_max − U₀) at q̇ → 0; with U₀ = 0 exactly τ = λ U."""
    arm = arm_by_name("uvms_arm")
    valve = ActuatorBank(arm, STEP)
    ideal = ActuatorBank(arm, STEP, model="ideal")
    np.testing.assert_allclose(valve.gains, ideal.gains, rtol=0)
    volts = np.full(arm.nv, 12.0)
    dv = 1e-3
    still = np.zeros(arm.nv)
    slope = (
        valve.torque(valve.settled_state(volts + dv), volts + dv, still)
        - valve.torque(valve.settled_state(volts - dv), volts - dv, still)
    ) / (2 * dv)
    np.testing.assert_allclose(slope, valve.gains, rtol=1e-9)
    zero_deadband = {j: {"deadband": 0.0} for j in arm.joint_names}
    no_deadband = ActuatorBank(arm, STEP, overrides=zero_deadband)
    ideal = ActuatorBank(arm, STEP, model="ideal", overrides=zero_deadband)
    np.testing.assert_allclose(
        no_deadband.torque(no_deadband.settled_state(volts), volts, still),
        ideal.torque(np.zeros(arm.nv), volts, still),
        rtol=1e-12,
    )
    # the difference to the ideal torque vanishes with the speed (hydraulic damping and friction)
    gaps = []
    for speed in (1e-2, 1e-4, 1e-6):
        velocity = np.full(arm.nv, speed)
        gap = no_deadband.torque(no_deadband.settled_state(volts), volts, velocity) - ideal.torque(
            np.zeros(arm.nv), volts, velocity
        )
        gaps.append(np.abs(gap).max())
    assert gaps[0] > gaps[1] > gaps[2] and gaps[2] < 1e-3 * gaps[0]


def test_actuated_plant_derivative_composes_actuator_and_plant():
    arm = arm_by_name("uvms_arm")
    plant = Plant(arm)
    bank = ActuatorBank(arm, STEP)
    system = ActuatedPlant(plant, bank)
    rng = np.random.default_rng(30)
    q, v = random_state(arm, rng, speed=0.2)
    x = rng.uniform(-0.5, 0.5, arm.nv)
    command = rng.uniform(-30.0, 30.0, arm.nv)
    y = system.state(q, v, x)
    torque, rate = bank.output(x, command, v)
    expected = np.concatenate([v, plant.forward_dynamics(q, v, torque, t=0.3), rate])
    np.testing.assert_allclose(system.derivative(0.3, y, command), expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(system.torque(y, command), torque, rtol=0, atol=0)
    for part, value in zip(system.split(y), (q, v, x), strict=True):
        np.testing.assert_array_equal(part, value)


def test_delay_line_state_is_explicit_and_copyable():
    arm = arm_by_name("uvms_arm")
    bank = ActuatorBank(arm, STEP, overrides={j: {"dead_time": 0.003} for j in arm.joint_names})
    line = bank.delay_line(initial=np.full(arm.nv, -1.0))
    outputs = [line.push(np.full(arm.nv, float(k))) for k in range(3)]
    np.testing.assert_array_equal(np.array(outputs)[:, 0], [-1.0, -1.0, -1.0])
    twin = line.copy()
    np.testing.assert_array_equal(line.push(np.full(arm.nv, 3.0)), 0.0)
    np.testing.assert_array_equal(twin.push(np.full(arm.nv, 7.0)), 0.0)
    np.testing.assert_array_equal(line.push(np.full(arm.nv, 4.0)), 1.0)
    np.testing.assert_array_equal(twin.buffer[twin.head - 1], 7.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"model": "servo"},
            r"actuator model 'servo' does not exist; valid models: \['valve', 'lag', 'ideal'\]",
        ),
        (
            {"overrides": {"knee": {"dead_time": 0.1}}},
            r"unknown joint\(s\) \['knee'\]; joints: \['neck'",
        ),
        (
            {"overrides": {"elbow": {"delay": 0.1}}},
            r"joint 'elbow': unknown actuator parameter\(s\) \['delay'\]",
        ),
        (
            {"overrides": {"elbow": {"dead_time": -0.1}}},
            r"joint 'elbow': actuator dead_time=-0.1, expected >= 0",
        ),
        (
            {"overrides": {"wrist": {"torque_max": math.nan}}},
            r"joint 'wrist': actuator torque_max=nan",
        ),
        (
            {"overrides": {"neck": {"deadband": 50.0}}},
            r"joint 'neck': actuator deadband=50.0 V must be below",
        ),
        (
            {"overrides": {"claw": {"model": "magic"}}},
            r"joint 'claw': actuator model 'magic'; valid",
        ),
    ],
)
def test_bad_actuator_configuration_is_named(kwargs, message):
    with pytest.raises(InputError, match=message):
        ActuatorBank(arm_by_name("uvms_arm"), STEP, **kwargs)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"model": "servo"}, r"^actuator model 'servo'; valid: \['valve', 'lag', 'ideal'\]"),
        ({"voltage_max": 0.0}, r"^actuator voltage_max=0\.0, expected > 0"),
        ({"deadband": -1.0}, r"^actuator deadband=-1\.0, expected >= 0"),
        ({"deadband": 40.0}, r"^actuator deadband=40\.0 V must be below voltage_max=40\.0 V"),
        ({"spool_time_constant": math.inf}, r"^actuator spool_time_constant=inf, expected a"),
        ({"no_load_speed": 0.0}, r"^actuator no_load_speed=0\.0, expected > 0"),
        ({"pressure_gain": -5.0}, r"^actuator pressure_gain=-5\.0, expected >= 0"),
        ({"viscous": True}, r"^actuator viscous=True, expected a finite number"),
        ({"coulomb": "1"}, r"^actuator coulomb='1', expected a finite number"),
        ({"velocity_scale": 0.0}, r"^actuator velocity_scale=0\.0, expected > 0"),
    ],
    ids=lambda value: "-".join(value) if isinstance(value, dict) else None,
)
def test_actuator_parameters_check_themselves(changes, message):
    with pytest.raises(InputError, match=message):
        ActuatorParams(**changes)


def test_default_actuator_parameters_and_gain():
    params = ActuatorParams()
    assert params.model == ACTUATOR_MODELS[0] == "valve"
    assert params.names()[0] == "model" and len(params.names()) == 13
    np.testing.assert_allclose(params.gain, 100.0 * 0.25 / (40.0 - 3.0), rtol=1e-15)
    for model in ACTUATOR_MODELS:
        assert ActuatorParams(model=model, deadband=0.0).model == model


def test_bad_actuator_inputs_are_named():
    arm = arm_by_name("uvms_arm")
    bank = ActuatorBank(arm, STEP)
    zeros = np.zeros(arm.nv)
    with pytest.raises(InputError, match=r"^command: entry 2 is nan"):
        bank.torque(zeros, [0, 0, np.nan, 0, 0], zeros)
    with pytest.raises(InputError, match=r"^velocity: expected shape \(5,\), got shape \(3,\)"):
        bank.output(zeros, zeros, np.zeros(3))
    with pytest.raises(InputError, match=r"^step: expected a finite number > 0"):
        ActuatorBank(arm, 0.0)
