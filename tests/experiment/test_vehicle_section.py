"""``[vehicle]`` and ``[thruster]``: the vehicle changed from its file reaches the plant, the
metrics and (through ``oracle_plant``) not the DP's nominal model; bad input is one line."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_dyn.errors import ScenarioError
from uvms_dyn.experiment.build import build_plant
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import Scenario, load_scenario, with_duration
from uvms_dyn.experiment.schema import describe, keys
from uvms_dyn.experiment.vehicle_section import OneThrusterSection, VehicleSection
from uvms_dyn.plant.vehicle import THRUSTER_CHANGES, VEHICLE_CHANGES

CHANGES = [
    "vehicle.mass_scale=1.02", "vehicle.added_mass_scale=0.8",
    "vehicle.damping_linear_scale=1.5", "vehicle.damping_quadratic_scale=0.5",
    "vehicle.center_of_gravity=[0.0, 0.001, -0.05]", "vehicle.center_of_buoyancy=[0.0, 0.0, 0.01]",
    "thruster.f_max=90.0", "thruster.surge_port.f_max=80.0", "thruster.time_constant=0.3",
    "thruster.deadband=0.5",
]  # fmt: skip


def test_the_changes_reach_the_plants_vehicle_and_thrusters():
    scenario = load_scenario("dp_station", CHANGES)
    file = scenario.base.model
    plant = build_plant(scenario)
    vehicle = plant.plant.vehicle
    assert vehicle.mass == 1.02 * file.mass
    np.testing.assert_array_equal(vehicle.inertia, 1.02 * np.asarray(file.inertia))
    np.testing.assert_array_equal(vehicle.added_mass, 0.8 * np.asarray(file.added_mass))
    np.testing.assert_array_equal(vehicle.center_of_gravity, [0.0, 0.001, -0.05])
    np.testing.assert_array_equal(vehicle.center_of_buoyancy, [0.0, 0.0, 0.01])
    body = plant.plant.arm.model.inertias[1]
    rider = scenario.system.model.inertias[1].mass - file.mass  # the arm's base on the hull
    assert body.mass == pytest.approx(1.02 * file.mass + rider, rel=1e-14)
    limits = {t.name: t.f_max for t in plant.thrusters.thrusters}
    assert limits["surge_port"] == 80.0  # its own table wins
    assert {v for k, v in limits.items() if k != "surge_port"} == {90.0}
    assert {t.time_constant for t in plant.thrusters.thrusters} == {0.3}
    np.testing.assert_array_equal(scenario.run_definition().thruster_limits[1],
                                  [80.0] + [90.0] * 7)  # fmt: skip
    assert scenario.system.vehicle is file  # the kinematics keep the file's vehicle


def test_the_changes_write_back_and_read_back_equal():
    scenario = load_scenario("dp_station", CHANGES)
    written = scenario.to_mapping()
    assert written["vehicle"]["center_of_gravity"] == [0.0, 0.001, -0.05]
    assert written["thruster"] == {"f_max": 90.0, "time_constant": 0.3, "deadband": 0.5,
                                   "surge_port": {"f_max": 80.0}}  # fmt: skip
    assert Scenario.from_mapping(written, scenario.path) == scenario
    assert load_scenario("dp_station").to_mapping()["vehicle"] == {}


def test_on_a_fixed_base_the_vehicle_keys_are_accepted_and_change_nothing():
    fixed = ['base.vehicle="uvic1"', 'base.kind="fixed"']
    plain = with_duration(load_scenario("paper_step1", fixed), 0.5)
    changed = with_duration(load_scenario("paper_step1", [*fixed, *CHANGES]), 0.5)
    assert not build_plant(changed).plant.floating
    a, b = simulate(plain, "pid", progress=False), simulate(changed, "pid", progress=False)
    np.testing.assert_array_equal(a.U, b.U)
    np.testing.assert_array_equal(a.q, b.q)


def test_the_dp_knows_the_oracle_plant_not_the_drawn_vehicle():
    """At t = 0 the vehicle rests at its set-point: the DP's wrench is its restoring model's.

    With the drawn plant as its model the heave demand rises by (s − 1)·m·g (the heavier hull's
    weight) and the pitch demand by (s − 1)·m·g·x_G; handed the nominal plant it is the
    nominal scenario's, to the bit.
    """
    nominal = with_duration(load_scenario("dp_station"), 0.05)
    drawn = with_duration(load_scenario("dp_station", ["vehicle.mass_scale=1.02"]), 0.05)
    knows_nominal = simulate(drawn, "pid", progress=False, oracle_plant=build_plant(nominal))
    knows_drawn = simulate(drawn, "pid", progress=False)
    reference = simulate(nominal, "pid", progress=False)
    np.testing.assert_array_equal(knows_nominal.dp_wrench[0], reference.dp_wrench[0])
    vehicle = nominal.base.model
    weight = 0.02 * vehicle.mass * 9.81
    change = knows_drawn.dp_wrench[0] - reference.dp_wrench[0]
    expected = [0.0, 0.0, weight, 0.0, -weight * vehicle.center_of_gravity[0], 0.0]
    np.testing.assert_allclose(change, expected, rtol=0, atol=1e-9)
    assert not np.array_equal(knows_nominal.q, knows_drawn.q)


@pytest.mark.parametrize(
    ("scenario", "override", "message"),
    [
        ("dp_station", "vehicle.mass_scale=0", r"'vehicle.mass_scale' = 0: must be > 0"),
        ("dp_station", "vehicle.center_of_gravity=[0.0, 0.0]",
         r"'vehicle.center_of_gravity' = \[0.0, 0.0\]: expected 3 numbers, got 2"),
        ("dp_station", "thruster.time_constant=0", r"'thruster.time_constant' = 0: must be > 0"),
        ("dp_station", "thruster.sway_aft.f_min=2.0",
         r"'thruster.sway_aft.f_min' = 2.0: thruster 'sway_aft': f_min=2 N, expected <= 0"),
        ("dp_station", "thruster.f_max=0.0",  # with f_min = 0 below: no thrust either way
         r"'thruster.f_min' = 0.0: thruster 'surge_port': f_min=0 N >= f_max=0 N, "
         r"expected f_min < f_max"),
        ("dp_station", "thruster.beta=1.0",
         r"'thruster.beta' = 1.0: thruster 'surge_port': beta=1.0 belongs to another model"),
        ("dp_station", "thruster.bow.f_max=1.0", r"unknown key 'thruster.bow'"),
        ("paper_step1", "vehicle.mass_scale=1.1",
         r"'vehicle.mass_scale' = 1.1: changes the vehicle, but the scenario has none"),
        ("paper_step1", "thruster.f_max=50.0", r"'thruster.f_max' = 50.0: changes the vehicle"),
    ],
)  # fmt: skip
def test_a_bad_vehicle_or_thruster_key_is_one_line(scenario, override, message):
    overrides = [override, "thruster.f_min=0.0"] if "f_max=0.0" in override else [override]
    with pytest.raises(ScenarioError, match=message) as error:
        load_scenario(scenario, overrides)
    assert "\n" not in str(error.value)
    assert str(error.value).startswith(str(load_scenario(scenario).path))


def test_every_vehicle_and_thruster_change_is_a_key_and_documented():
    """A new change of override_vehicle or override_thruster needs its key (this test says so)."""
    assert [name for name, _ in keys(VehicleSection)] == list(VEHICLE_CHANGES)
    assert [name for name, _ in keys(OneThrusterSection)] == list(THRUSTER_CHANGES)
    documented = {row.key for row in describe(Scenario)}
    assert {f"vehicle.{name}" for name in VEHICLE_CHANGES} <= documented
    assert {f"thruster.{name}" for name in THRUSTER_CHANGES} | {"thruster.*"} <= documented
