"""Ground truth of H (eqs. 4-5): the split closes, vanishes where it must, and matches Pinocchio."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from uvms_dyn.analysis.uncertainty import (
    GROUPS,
    TERM_NAMES,
    TERMS,
    decompose,
    delayed_command,
)
from uvms_dyn.assets import SCENARIO_DIR
from uvms_dyn.errors import RunRecordError
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario, with_duration
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.water import ConstantCurrent, Water

SHIPPED = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
ACTUATOR_TERMS = [term.name for term in TERMS if term.group == "actuator"]
WATER_TERMS = ["inertia_added", "added_mass_coriolis", "buoyancy", "drag", "current"]


def short(name, seconds, overrides=()):
    return with_duration(load_scenario(name, list(overrides)), seconds)


def run_with_plant(scenario, controller, plant):
    """Simulate ``scenario`` on a plant the scenario format cannot describe."""
    return simulate(scenario, controller, progress=False, plant=plant)


def assert_closes(decomposition, rtol=1e-9):
    total = decomposition.total
    scale = max(1.0, float(np.abs(decomposition.H_true).max()))
    np.testing.assert_allclose(total, decomposition.H_true, rtol=rtol, atol=rtol * scale)
    assert np.all(decomposition.closure_error() <= rtol)


@pytest.mark.parametrize("name", SHIPPED)
def test_split_closes_on_every_shipped_scenario(name):
    scenario = short(name, 1.5)
    record = simulate(scenario, scenario.controllers.names[0], progress=False)
    split = decompose(record)
    assert tuple(split.terms) == TERM_NAMES
    assert split.joints == tuple(scenario.arm.controlled)
    assert split.held_joints == scenario.arm.held
    assert_closes(split)
    # The split is not a trivial one: gravity and the valve's damping are at work.
    assert np.abs(split.terms["gravity"][:, 1]).max() > 1.0  # shoulder carries the arm
    assert np.abs(split.terms["hydraulic_damping"]).max() > 1.0
    current = np.abs(split.terms["current"]).max()
    if not np.any(scenario.water.current.build().velocities(record.t)):
        assert current == 0.0  # still water over the run (also a current step still to come)
    else:
        assert current > 1e-3
    groups = split.groups()
    assert tuple(groups) == GROUPS
    np.testing.assert_allclose(sum(groups.values()), split.total, rtol=1e-12, atol=1e-9)


def test_lag_actuator_split_closes_and_has_only_dead_time_and_lag():
    scenario = short("paper_sine", 1.5)
    arm = scenario.arm.model
    step = scenario.simulation.plant_step
    # The claw keeps its valve: its voltage hold needs the valve's damping.
    overrides = {j: {"model": "lag", "dead_time": 0.03} for j in scenario.arm.controlled}
    plant = ActuatedPlant(Plant(arm), ActuatorBank(arm, step, None, overrides))
    split = decompose(run_with_plant(scenario, "pid", plant), plant)
    assert_closes(split)
    assert split.actuator_models == ("lag",) * 4
    assert np.abs(split.terms["dead_time"]).max() > 0.01
    assert np.abs(split.terms["lag"]).max() > 0.01
    for name in ("saturation", "deadband", "hydraulic_damping", "friction"):
        assert np.all(split.terms[name] == 0.0), name


def test_ideal_actuator_leaves_no_actuator_remainder():
    scenario = short("paper_step1", 1.5, ['actuator.model="ideal"'])
    record = simulate(scenario, "asmc_pid_fat", progress=False)
    split = decompose(record)
    assert_closes(split)
    scale = float(np.abs(record.U).max())
    for name in ACTUATOR_TERMS:
        np.testing.assert_allclose(split.terms[name], 0.0, rtol=0, atol=1e-12 * scale, err_msg=name)


def test_no_water_no_gravity_ideal_actuator_reduces_to_rigid_inertia_and_coriolis():
    """H = (λ⁻¹S M_RB S·π/180 − I)η̈ + λ⁻¹S C q̇ + λ⁻¹S M_ch q̈_h, each term against Pinocchio."""
    scenario = short("paper_sine", 1.5, ['actuator.model="ideal"', "water.gravity=0.0"])
    arm = scenario.arm.model
    bank = ActuatorBank(arm, scenario.simulation.plant_step, "ideal")
    plant = ActuatedPlant(Plant(arm, Water(0.0, 0.0, ConstantCurrent())), bank)
    record = run_with_plant(scenario, "pid", plant)
    split = decompose(record, plant)
    for name in [*WATER_TERMS, "gravity", *ACTUATOR_TERMS]:
        assert np.abs(split.terms[name]).max() <= 1e-12 * np.abs(record.U).max(), name

    # Independent evaluation: crba (symmetrised) and the Coriolis matrix C(q, q̇).
    model = pin.Model(arm.model)
    model.gravity = pin.Motion.Zero()
    data = model.createData()
    columns = [arm.joint_index(j) for j in scenario.arm.controlled]
    held = [arm.joint_index("claw")]
    signs = np.array([arm.joints[j].angle_map.sign for j in columns])
    gains = bank.gains[columns]
    inertia, coriolis, coupling = (np.empty_like(record.U) for _ in range(3))
    for k in range(record.samples):
        q, v = record.q[k], record.q_dot[k]
        M = pin.crba(model, data, q).copy()
        M = np.triu(M) + np.triu(M, 1).T
        C = pin.computeCoriolisMatrix(model, data, q, v)
        qdd_c = math.radians(1.0) * signs * record.eta_ddot[k]
        inertia[k] = signs * (M[np.ix_(columns, columns)] @ qdd_c) / gains - record.eta_ddot[k]
        coriolis[k] = signs * (C @ v)[columns] / gains
        coupling[k] = signs * (M[np.ix_(columns, held)] @ record.q_ddot[k, held]) / gains
    scale = float(np.abs(record.H_true).max())
    np.testing.assert_allclose(split.terms["inertia_rigid"], inertia, rtol=1e-9, atol=1e-11 * scale)
    np.testing.assert_allclose(
        split.terms["coriolis_rigid"], coriolis, rtol=1e-9, atol=1e-11 * scale
    )
    np.testing.assert_allclose(
        split.terms["held_coupling"], coupling, rtol=1e-9, atol=1e-11 * scale
    )
    np.testing.assert_allclose(
        inertia + coriolis + coupling, record.H_true, rtol=1e-9, atol=1e-11 * scale
    )
    assert np.abs(coriolis).max() > 1e-4  # the joints move: the Coriolis term is not empty


def test_dead_time_is_rebuilt_exactly_from_the_recorded_commands():
    """With no spool lag the valve follows its static map of U(t − T_d) at once, so the lag term
    vanishes wherever the torque limit does not bind — only if U_d is the right sample."""
    scenario = short("paper_step1", 2.0)
    arm = scenario.arm.model
    overrides = {j: {"spool_time_constant": 0.0, "dead_time": 0.055} for j in arm.joint_names}
    bank = ActuatorBank(arm, scenario.simulation.plant_step, "valve", overrides)
    plant = ActuatedPlant(Plant(arm), bank)
    record = run_with_plant(scenario, "pid", plant)
    split = decompose(record, plant)
    assert_closes(split)
    assert np.abs(split.terms["dead_time"]).max() > 1.0
    columns = [arm.joint_index(j) for j in scenario.arm.controlled]
    params = [bank.params[j] for j in columns]
    rates = record.q_dot[:, columns] * [arm.joints[j].angle_map.sign for j in columns]
    friction = np.stack(
        [p.viscous * rates[:, i] + p.coulomb * np.tanh(rates[:, i] / p.velocity_scale)
         for i, p in enumerate(params)], axis=1,
    )  # fmt: skip
    hydraulic = record.tau + friction  # the clipped valve torque, before friction
    free = np.abs(hydraulic) < 0.999 * np.array([p.torque_max for p in params])
    assert free.mean() > 0.5
    np.testing.assert_allclose(split.terms["lag"][free], 0.0, atol=1e-9)


def test_delayed_command_known_answer():
    U = np.arange(1.0, 11.0)[:, None] * np.array([1.0, 10.0, 100.0])
    out = delayed_command(U, np.array([0, 10, 15]), 10)
    np.testing.assert_array_equal(out[:, 0], U[:, 0])
    np.testing.assert_array_equal(out[:, 1], np.r_[0.0, U[:-1, 1]])
    np.testing.assert_array_equal(out[:, 2], np.r_[0.0, 0.0, U[:-2, 2]])
    np.testing.assert_array_equal(delayed_command(U, np.array([0, 0, 200]), 10)[:, 2], 0.0)


def test_select_keeps_the_window():
    split = decompose(simulate(short("paper_step2", 0.5), "pid", progress=False))
    part = split.select(0.1, 0.3)
    assert part.t[0] == pytest.approx(0.1) and part.t[-1] == pytest.approx(0.3)
    np.testing.assert_array_equal(part.terms["gravity"], split.terms["gravity"][10:31])


@pytest.fixture(scope="module")
def small_record():
    return simulate(short("paper_step1", 0.3), "pid", progress=False)


@pytest.mark.parametrize("field", ["q_ddot", "tau", "scenario"])
def test_record_missing_a_field_is_rejected(small_record, field):
    broken = dataclasses.replace(small_record, **{field: None})
    with pytest.raises(RunRecordError, match=f"lacks the field.*{field}"):
        decompose(broken)


def test_record_with_a_wrong_shape_is_rejected(small_record):
    broken = dataclasses.replace(small_record, tau=small_record.tau[:, :3])
    with pytest.raises(
        RunRecordError, match=r"field 'tau' has shape \(31, 3\), expected \(31, 4\)"
    ):
        decompose(broken)


def test_record_with_an_invalid_scenario_is_rejected(small_record):
    scenario = dict(small_record.scenario)
    scenario["kind"] = "spiral"
    with pytest.raises(RunRecordError, match=r"its scenario is not valid.*spiral"):
        decompose(dataclasses.replace(small_record, scenario=scenario))
