"""The compiled plant against Pinocchio and the Python plant: rigid terms, ẏ, one sample."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from tests.support.reference_plant import ARM_NAMES, arm_by_name, random_state
from tests.support.tables import assert_close, assert_rigid_terms_match, dry_tables
from uvms_dyn.experiment.build import build_plant
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario, with_duration
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank, DelayLine
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.dynamics import Plant, chain_layout
from uvms_dyn.plant.integrate import rk4_step, rosenbrock_step
from uvms_dyn.plant.kernels import plant as plant_kernels
from uvms_dyn.plant.kernels import rigid
from uvms_dyn.plant.kernels.advance import STATUS_NON_FINITE, STATUS_OK
from uvms_dyn.plant.kernels.kinematics import chain_kinematics
from uvms_dyn.plant.rigid import rigid_tables

STATES = 50
CURRENT = np.array([0.25, -0.15, 0.1])


def with_armature(model, seed):
    """A copy of ``model`` whose joints carry a rotor inertia (armature) of 0.01–0.1."""
    copy = pin.Model(model)
    copy.armature = np.random.default_rng(seed).uniform(0.01, 0.1, model.nv)
    return copy


@pytest.mark.parametrize("armature", [False, True], ids=["plain", "armature"])
@pytest.mark.parametrize("name", ARM_NAMES)
def test_rigid_terms_match_pinocchio(name, armature):
    arm = arm_by_name(name)
    model = with_armature(arm.model, 3) if armature else pin.Model(arm.model)
    data = model.createData()
    rng = np.random.default_rng(11)
    for _ in range(STATES):
        q, v = random_state(arm, rng)
        qdd = rng.standard_normal(arm.nv)
        assert_rigid_terms_match(model, data, q, v, qdd)


@pytest.mark.parametrize("name", ARM_NAMES)
def test_rigid_tables_follow_the_model_gravity(name):
    """A model with another gravity vector: the tables carry it, g(q) follows it."""
    arm = arm_by_name(name)
    model = pin.Model(arm.model)
    model.gravity = pin.Motion(np.array([1.5, -2.0, -3.0, 0.0, 0.0, 0.0]))
    data = model.createData()
    chain, tree = chain_layout(model)
    tables = rigid_tables(model)
    np.testing.assert_array_equal(tables.gravity, [1.5, -2.0, -3.0])
    rng = np.random.default_rng(12)
    for _ in range(STATES):
        q, _ = random_state(arm, rng)
        assert_close(
            rigid.generalized_gravity(chain, tree, tables.inertia, tables.gravity, q),
            pin.computeGeneralizedGravity(model, data, q),
            "g",
        )


@pytest.mark.parametrize("name", ARM_NAMES)
def test_kinematics_match_pinocchio_jacobians_and_their_time_variation(name):
    """LOCAL twists, Jacobians and J̇q̇ (the zero-acceleration spatial acceleration)."""
    arm = arm_by_name(name)
    model = pin.Model(arm.model)
    data = model.createData()
    chain, tree = chain_layout(model)
    rng = np.random.default_rng(13)
    for _ in range(STATES):
        q, v = random_state(arm, rng)
        _, _, twist, bias, jacobian = chain_kinematics(chain, tree, q, v, arm.nv)
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        pin.computeJointJacobians(model, data, q)
        pin.forwardKinematics(model, data, q, v, np.zeros(arm.nv))
        for j in range(1, model.njoints):
            local = pin.getJointJacobian(model, data, j, pin.LOCAL)
            assert_close(jacobian[j - 1], local, f"J_{j}")
            assert_close(twist[j - 1], local @ v, f"ν_{j}")
            rate = pin.getJointJacobianTimeVariation(model, data, j, pin.LOCAL)
            assert_close(bias[j - 1], rate @ v, f"J̇q̇_{j}")
            assert_close(bias[j - 1], data.a[j].vector, f"a_{j}(q̈ = 0)")


@pytest.mark.parametrize("name", ARM_NAMES)
def test_dry_arm_acceleration_matches_aba(name):
    """Without hydrodynamic links the compiled forward dynamics is Pinocchio's aba."""
    arm = arm_by_name(name)
    model = pin.Model(arm.model)
    data = model.createData()
    tables = dry_tables(model)
    rng = np.random.default_rng(14)
    for _ in range(STATES):
        q, v = random_state(arm, rng)
        tau = 5.0 * rng.standard_normal(arm.nv)
        acceleration = plant_kernels.acceleration(tables, q, v, np.zeros(3), tau)
        assert_close(acceleration, pin.aba(model, data, q, v, tau), "q̈")


@pytest.mark.parametrize("model", ["valve", "lag", "ideal"])
@pytest.mark.parametrize("name", ARM_NAMES)
def test_compiled_derivative_matches_actuated_plant(name, model):
    arm = arm_by_name(name)
    plant = ActuatedPlant(
        Plant(arm, arm.water.replace(current=CURRENT)), ActuatorBank(arm, 1e-3, model)
    )
    compiled = CompiledPlant(plant)
    rng = np.random.default_rng(15)
    for _ in range(STATES):
        q, v = random_state(arm, rng)
        y = plant.state(q, v, rng.uniform(-1.0, 1.0, arm.nv))
        command = rng.uniform(-25.0, 25.0, arm.nv)
        t = rng.uniform(0.0, 10.0)
        assert_close(compiled.derivative(t, y, command), plant.derivative(t, y, command), "ẏ")


def test_compiled_acceleration_matches_plant_with_current():
    arm = arm_by_name("uvms_arm")
    plant = Plant(arm, arm.water.replace(current=CURRENT))
    compiled = CompiledPlant(ActuatedPlant(plant, ActuatorBank(arm, 1e-3)))
    rng = np.random.default_rng(16)
    for _ in range(STATES):
        q, v = random_state(arm, rng)
        tau = 5.0 * rng.standard_normal(arm.nv)
        assert_close(
            plant_kernels.acceleration(compiled.tables, q, v, CURRENT, tau),
            plant.acceleration(q, v, tau, CURRENT),
            "q̈",
        )


# --------------------------------------------------------------------------- dead time


def command_sequence(rng, steps, nv):
    """Piecewise-constant commands (held over 8 steps, as a controller sample) [V]."""
    return np.repeat(rng.uniform(-20.0, 20.0, (steps // 8 + 1, nv)), 8, axis=0)[:steps]


def delayed_by_steps(commands, steps, initial):
    """An independent FIFO: the command of plant step n − d (``initial`` before the start)."""
    history = np.vstack([np.tile(initial, (int(steps.max()) + 1, 1)), commands])
    offset = int(steps.max()) + 1
    rows = np.arange(commands.shape[0])[:, None] + offset - steps[None, :]
    return np.take_along_axis(history, rows, axis=0)


def test_whole_step_delays_give_the_delayed_commands_bit_for_bit():
    rng = np.random.default_rng(17)
    steps = np.array([0, 1, 3, 7, 40])
    initial = np.full(5, 2.0)
    fifo = DelayLine(steps, initial)
    commands = command_sequence(rng, 300, 5)
    expected = delayed_by_steps(commands, steps, initial)
    for command, wanted in zip(commands, expected, strict=True):
        np.testing.assert_array_equal(fifo.push(command), wanted)


def test_fractional_delays_interpolate_the_neighbouring_commands():
    rng = np.random.default_rng(18)
    delay = np.array([0.25, 1.5, 3.75, 6.1, 39.9])
    whole = np.floor(delay).astype(np.int64)
    fraction = delay - whole
    initial = rng.uniform(-1.0, 1.0, 5)
    commands = command_sequence(rng, 300, 5)
    before = delayed_by_steps(commands, whole, initial)
    after = delayed_by_steps(commands, whole + 1, initial)
    fifo = DelayLine(delay, initial)
    for k, command in enumerate(commands):
        expected = (1.0 - fraction) * before[k] + fraction * after[k]
        np.testing.assert_allclose(fifo.push(command), expected, rtol=0.0, atol=1e-14)


def test_delays_are_whole_for_multiples_of_the_step_and_fractional_otherwise():
    arm = arm_by_name("uvms_arm")
    overrides = {name: {"dead_time": 0.05} for name in arm.joint_names}
    whole = ActuatorBank(arm, 0.00125, "valve", overrides)
    np.testing.assert_array_equal(whole.delays, 40.0)
    fractional = ActuatorBank(arm, 0.0015, "valve", overrides)
    np.testing.assert_allclose(fractional.delays, 0.05 / 0.0015, rtol=1e-15)
    np.testing.assert_array_equal(ActuatorBank(arm, 0.0015, "ideal").delays, 0.0)


# --------------------------------------------------------------------------- one sample


CURRENTS = {
    "gauss_markov": ("sine_current", []),
    "sinusoidal": (
        "paper_sine",
        [
            'water.current.model="sinusoidal"',
            "water.current.mean=[0.2, 0.0, 0.05]",
            "water.current.amplitude=[0.15, 0.1, 0.0]",
            "water.current.period=1.5",
        ],
    ),
}


def initial_state(scenario, plant):
    """At rest at the reference's start, held joints at their hold angle, shape (3 nv,)."""
    arm = scenario.arm.model
    eta = np.empty(arm.nv)
    eta[[arm.joint_index(name) for name in scenario.arm.controlled]] = scenario.reference.initial
    for name, angle in scenario.hold.angles.items():
        eta[arm.joint_index(name)] = angle
    return plant.state(arm.to_joint(eta), np.zeros(arm.nv))


def recorded_commands(scenario):
    """The signed joint commands of a closed-loop run of the scenario, shape (N, nv) [V]."""
    record = simulate(scenario, "pid", progress=False)
    arm = scenario.arm.model
    columns = [arm.joint_index(name) for name in scenario.arm.controlled]
    signs = np.array([joint.angle_map.sign for joint in arm.joints])
    full = np.zeros((record.samples, arm.nv))
    full[:, columns] = record.U
    return full * signs


def python_step(method, plant):
    """The validated Python step of ``method``: ``step(t, y, h, delayed) -> y(t + h)``."""
    if method == "rk4":
        return lambda t, y, h, delayed: rk4_step(plant.derivative, t, y, h, delayed)
    return lambda t, y, h, delayed: rosenbrock_step(
        plant.derivative, plant.stiff_part, t, y, h, delayed
    )


@pytest.mark.parametrize(("method", "plant_step"), [("rk4", None), ("rosenbrock", 0.005)])
@pytest.mark.parametrize("current", sorted(CURRENTS))
def test_compiled_sample_matches_the_python_substeps(current, method, plant_step):
    """Valve actuators with dead time, a real command sequence: y after every sample."""
    name, overrides = CURRENTS[current]
    if plant_step is not None:
        overrides = [*overrides, f"simulation.plant_step={plant_step}"]
    scenario = with_duration(load_scenario(name, overrides), 3.0)
    plant = build_plant(scenario)
    compiled = CompiledPlant(plant, method)
    step_of = python_step(method, plant)
    assert set(plant.actuators.models) == {"valve"} and plant.actuators.delays.min() > 0
    h, substeps = scenario.simulation.plant_step, scenario.simulation.substeps
    commands = recorded_commands(scenario)
    assert len(commands) >= 300
    y = initial_state(scenario, plant)
    y_compiled = y.copy()
    fifo, fifo_compiled = plant.actuators.delay_line(), plant.actuators.delay_line()
    for k, command in enumerate(commands):
        t = k * scenario.simulation.control_period
        result = compiled.advance(
            y_compiled, command, fifo_compiled, compiled.current_table(t, substeps), substeps
        )
        for step in range(substeps):
            delayed = fifo.push(command)
            if step == 0:
                assert_close(result.delayed, delayed, "delayed command")
                assert_close(result.rate, plant.derivative(t, y, delayed), "ẏ at the sample")
                assert_close(
                    result.torque, plant.torque(y, delayed), "actuator torque at the sample"
                )
            y = step_of(t + step * h, y, h, delayed)
        assert (result.status, result.steps) == (STATUS_OK, substeps)
        assert_close(y_compiled, y, f"y after sample {k}")


def test_compiled_sample_with_a_fractional_dead_time_matches_the_python_substeps():
    """A plant step that does not divide the dead time: the exact FIFO inside the kernel."""
    arm = arm_by_name("uvms_arm")
    overrides = {name: {"dead_time": 0.05} for name in arm.joint_names}
    plant = ActuatedPlant(Plant(arm), ActuatorBank(arm, 0.0015, "valve", overrides))
    compiled = CompiledPlant(plant)
    assert np.all(plant.actuators.delays % 1.0 > 0.3)
    substeps = 7
    rng = np.random.default_rng(19)
    y = plant.state(arm.to_joint(np.array([90.0, 100.0, 120.0, 150.0, 90.0])), np.zeros(arm.nv))
    y_compiled = y.copy()
    fifo, fifo_compiled = plant.actuators.delay_line(), plant.actuators.delay_line()
    currents = np.zeros((substeps, 4, 3))
    commands = np.repeat(rng.uniform(-15.0, 15.0, (20, arm.nv)), 10, axis=0)
    for k, command in enumerate(commands):
        compiled.advance(y_compiled, command, fifo_compiled, currents, substeps)
        for _ in range(substeps):
            y = rk4_step(plant.derivative, 0.0, y, plant.actuators.step, fifo.push(command))
        assert_close(y_compiled, y, f"y after sample {k}")


def test_a_state_that_becomes_non_finite_stops_the_sample_at_that_step():
    """RK4 far beyond its stability limit: the kernel reports the step the Python loop finds."""
    arm = arm_by_name("uvms_arm")
    step = 0.1
    plant = ActuatedPlant(Plant(arm), ActuatorBank(arm, step, "valve"))
    compiled = CompiledPlant(plant)
    y = plant.state(arm.to_joint(np.array([90.0, 100.0, 120.0, 150.0, 90.0])), np.zeros(arm.nv))
    command = np.full(arm.nv, 10.0)
    fifo = plant.actuators.delay_line()
    python_steps = None
    y_python = y.copy()
    for n in range(1, 1001):
        y_python = rk4_step(plant.derivative, 0.0, y_python, step, fifo.push(command))
        if not np.all(np.isfinite(y_python)):
            python_steps = n
            break
    assert python_steps is not None and python_steps > 1
    fifo = plant.actuators.delay_line()
    result = compiled.advance(y, command, fifo, np.zeros((1000, 4, 3)), 1000)
    assert (result.status, result.steps) == (STATUS_NON_FINITE, python_steps)
    assert not np.all(np.isfinite(y))
    assert math.isfinite(result.rate[0])
