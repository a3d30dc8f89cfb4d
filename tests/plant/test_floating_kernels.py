"""The compiled kernels on a floating base, held to Pinocchio and to the Python plant.

Three systems (:data:`tests.support.vehicles.SYSTEMS`): the shipped arm on the UVIC-I AUV, the
Reach Alpha 5 on the BlueROV2 Heavy, and the shipped arm on a bare free base
(``tests/data/bare_base.urdf``: a neutral body off-centre, no added mass, no damping, the
arm's mount turned). 50 seeded states each: a position in a 2 m cube, a uniformly random unit
quaternion, joint angles within the limits, a normal twist and joint rates
(:func:`uvms_dyn.testing.system_states`). Every comparison is ‖Δ‖ ≤ 1e-12·max(‖ref‖, 1).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from tests.support.tables import assert_close, assert_rigid_terms_match, dry_tables
from tests.support.vehicles import SYSTEMS, run_compiled, system_by_name
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.dynamics import Plant, chain_layout
from uvms_dyn.plant.integrate import rk4_step, rosenbrock_step
from uvms_dyn.plant.kernels import plant as plant_kernels
from uvms_dyn.plant.kernels.kinematics import chain_kinematics
from uvms_dyn.plant.system import lone_vehicle
from uvms_dyn.testing import system_states, without_dissipation

STATES = 50
CURRENT = np.array([0.25, -0.15, 0.1])
NAMES = sorted(SYSTEMS)


def states_of(arm, seed):
    return system_states(arm, np.random.default_rng(seed), STATES)


def test_the_systems_are_floating_with_the_free_flyer_first():
    for name in NAMES:
        model = system_by_name(name).model
        assert (model.nq, model.nv) == (12, 11), name
        assert model.joints[1].shortname() == "JointModelFreeFlyer"
        assert (model.joints[1].idx_q, model.joints[1].idx_v) == (0, 0)


@pytest.mark.parametrize("name", NAMES)
def test_rigid_terms_match_pinocchio_on_a_floating_base(name):
    """M_RB (crba), C v + g (nonLinearEffects), g and rnea at random accelerations."""
    arm = system_by_name(name)
    model = pin.Model(arm.model)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0]))
    data = model.createData()
    rng = np.random.default_rng(21)
    for q, v in states_of(arm, 20):
        qdd = rng.standard_normal(model.nv)
        assert_rigid_terms_match(model, data, q, v, qdd)


@pytest.mark.parametrize("name", NAMES)
def test_kinematics_match_pinocchio_on_a_floating_base(name):
    """Poses, LOCAL twists, Jacobians and J̇v of every joint (the hydrodynamics' inputs)."""
    arm = system_by_name(name)
    model = pin.Model(arm.model)
    data = model.createData()
    chain, tree = chain_layout(model)
    for q, v in states_of(arm, 22):
        rotation, position, twist, bias, jacobian = chain_kinematics(chain, tree, q, v, model.nv)
        pin.computeJointJacobians(model, data, q)
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        for j in range(1, model.njoints):
            assert_close(rotation[j - 1], data.oMi[j].rotation, f"R_{j}")
            assert_close(position[j - 1], data.oMi[j].translation, f"p_{j}")
            local = pin.getJointJacobian(model, data, j, pin.LOCAL)
            assert_close(jacobian[j - 1], local, f"J_{j}")
            assert_close(twist[j - 1], local @ v, f"ν_{j}")
            rate = pin.getJointJacobianTimeVariation(model, data, j, pin.LOCAL)
            assert_close(bias[j - 1], rate @ v, f"J̇v_{j}")


@pytest.mark.parametrize("name", NAMES)
def test_dry_acceleration_matches_aba_on_a_floating_base(name):
    """Without the water, the compiled forward dynamics is Pinocchio's aba (a body wrench on the
    vehicle [N, N m] and joint torques)."""
    arm = system_by_name(name)
    model = pin.Model(arm.model)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0]))
    data = model.createData()
    tables = dry_tables(model)
    rng = np.random.default_rng(23)
    for q, v in states_of(arm, 24):
        tau = 5.0 * rng.standard_normal(model.nv)
        acceleration = plant_kernels.acceleration(tables, q, v, np.zeros(3), tau)
        assert_close(acceleration, pin.aba(model, data, q, v, tau), "v̇")


@pytest.mark.parametrize("name", NAMES)
def test_compiled_derivative_matches_the_actuated_plant_on_a_floating_base(name):
    """ẏ of the compiled plant against ActuatedPlant.derivative (Pinocchio's crba and
    nonLinearEffects, the compiled hydrodynamics), in a current, with the arm's own
    actuators at random actuator states and commands."""
    arm = system_by_name(name)
    plant = ActuatedPlant(Plant(arm, arm.water.replace(current=CURRENT)), ActuatorBank(arm, 1e-3))
    compiled = CompiledPlant(plant)
    rng = np.random.default_rng(25)
    for q, v in states_of(arm, 26):
        y = plant.state(q, v, rng.uniform(-1.0, 1.0, arm.nv))
        command = rng.uniform(-25.0, 25.0, arm.nv)
        t = rng.uniform(0.0, 10.0)
        assert_close(compiled.derivative(t, y, command), plant.derivative(t, y, command), "ẏ")


def integrate_derivative(model, q, v):
    """d/dt pin.integrate(q, t v) at t = 0, by the five-point central difference (error ~h⁴)."""
    h = 1e-3
    at = [pin.integrate(model, q, k * h * v) for k in (-2, -1, 1, 2)]
    return (at[0] - 8.0 * at[1] + 8.0 * at[2] - at[3]) / (12.0 * h)


@pytest.mark.parametrize("name", NAMES)
def test_the_embedding_rate_is_the_derivative_of_pin_integrate(name):
    """q̇ of ẏ: ṗ = R v_b, the quaternion rate ½ q ⊗ (ω_b, 0), the joints' rates; against the
    derivative of Pinocchio's exponential map along v (1e-10: the difference's error)."""
    arm = system_by_name(name)
    plant = ActuatedPlant(Plant(arm), ActuatorBank(arm, 1e-3, "ideal"))
    compiled = CompiledPlant(plant)
    nq = plant.plant.model.nq
    command = np.zeros(arm.nv)
    for q, v in states_of(arm, 27):
        rate = compiled.derivative(0.0, plant.state(q, v), command)[:nq]
        expected = integrate_derivative(arm.model, q, v)
        error = np.linalg.norm(rate - expected)
        assert error <= 1e-10 * max(np.linalg.norm(expected), 1.0), f"q̇: ‖Δ‖ = {error:.3e}"
        rotation = pin.XYZQUATToSE3(q[:7]).rotation
        np.testing.assert_allclose(rate[:3], rotation @ v[:3], rtol=0, atol=1e-14)
        assert abs(q[3:7] @ rate[3:7]) <= 1e-15  # the quaternion's norm does not change


def test_the_compiled_rk4_is_fourth_order_on_the_embedding():
    """A lone BlueROV2 tumbling in ideal fluid (g = 0), 2 s: the error of the compiled RK4 at
    h = 0.04, 0.02, 0.01 s against h = 0.00125 s falls by 2⁴ per halving (within 20 %)."""
    vehicle = system_by_name("bluerov2_heavy").vehicle
    lone = without_dissipation(lone_vehicle(vehicle))
    plant = Plant(lone, lone.water.replace(gravity=0.0))
    q0 = np.array([0.0, 0.0, 0.0, 0.3, -0.2, 0.1, 0.9])
    q0[3:7] /= np.linalg.norm(q0[3:7])
    v0 = np.array([0.4, -0.2, 0.3, 1.5, -1.0, 0.8])
    final = {h: run_compiled(plant, q0, v0, h, 2.0, substeps=10)[1][-1] for h in
             (0.04, 0.02, 0.01, 0.00125)}  # fmt: skip
    errors = [np.linalg.norm(final[h] - final[0.00125]) for h in (0.04, 0.02, 0.01)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(12.8 <= ratio <= 19.2 for ratio in ratios), f"error ratios {ratios}"


@pytest.mark.parametrize("method", ["rk4", "rosenbrock"])
@pytest.mark.parametrize("name", NAMES)
def test_compiled_steps_match_the_python_steps_on_a_floating_base(name, method):
    """20 samples of 5 plant steps (h = 1 ms) of the compiled RK4 and ROS34PW2 against
    integrate.rk4_step / rosenbrock_step with the system's velocity rows and the quaternion's
    renormalisation, the arm's own actuators (valves with dead time on the shipped arm), a
    current, seeded commands."""
    arm = system_by_name(name)
    plant = ActuatedPlant(Plant(arm, arm.water.replace(current=CURRENT)), ActuatorBank(arm, 1e-3))
    compiled = CompiledPlant(plant, method)
    h, substeps = plant.actuators.step, 5
    (q, v), = system_states(arm, np.random.default_rng(28), 1, speed=0.5)  # fmt: skip
    y = plant.state(q, v)
    y_compiled = y.copy()
    fifo, fifo_compiled = plant.actuators.delay_line(), plant.actuators.delay_line()
    rng = np.random.default_rng(29)
    for k in range(20):
        command = rng.uniform(-10.0, 10.0, arm.nv)
        t = k * h * substeps
        compiled.advance(y_compiled, command, fifo_compiled, compiled.current_table(t, substeps),
                         substeps)  # fmt: skip
        for step in range(substeps):
            delayed = fifo.push(command)
            if method == "rk4":
                y = rk4_step(plant.derivative, t + step * h, y, h, delayed,
                             normalise=plant.normalise)  # fmt: skip
            else:
                y = rosenbrock_step(plant.derivative, plant.stiff_part, t + step * h, y, h,
                                    delayed, velocity_rows=plant.velocity_rows,
                                    normalise=plant.normalise)  # fmt: skip
        assert_close(y_compiled, y, f"y after sample {k}")
