"""The plant keys of a scenario: actuator parameters per joint, hydrodynamic coefficients per
link, the payload; read, written back, built into the plant, and one-line errors."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from uvms_dyn.errors import ScenarioError
from uvms_dyn.experiment.build import build_plant
from uvms_dyn.experiment.scenario import Scenario, load_scenario
from uvms_dyn.experiment.schema import describe, keys
from uvms_dyn.experiment.sections import JointActuatorSection, LinkHydroSection
from uvms_dyn.experiment.tomlio import toml_text
from uvms_dyn.plant.actuator import ActuatorParams
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.hydro import HYDRO_PARAMETERS
from uvms_dyn.plant.payload import Payload

PLANT_KEYS = (
    "actuator.deadband=2.5",
    "actuator.shoulder.deadband=4.0",
    "actuator.elbow.no_load_speed=0.3",
    "actuator.wrist.coulomb=1.2",
    "hydro.cd_normal=1.3",
    "hydro.upper_arm.cd_normal=0.8",
    "hydro.forearm.volume=0.002",
    "hydro.neck_link.added_mass_scale=1.5",
    "payload.mass=2.0",
    "payload.volume=0.001",
    "payload.offset=[0.4, 0.0, 0.01]",
)


def test_every_actuator_parameter_is_a_key_for_every_joint_and_per_joint():
    """A new ActuatorParams field needs its key in JointActuatorSection (this test says so)."""
    fields = [name for name, _ in keys(JointActuatorSection)]
    assert set(fields) == set(ActuatorParams.names()) - {"model"}
    assert [name for name, _ in keys(LinkHydroSection)] == list(HYDRO_PARAMETERS)
    documented = {row.key for row in describe(Scenario)}
    assert {f"actuator.{name}" for name in fields} <= documented
    assert {f"hydro.{name}" for name in HYDRO_PARAMETERS} <= documented
    assert {"actuator.*", "hydro.*", "payload.mass", "payload.offset", "payload.link"} <= documented


def test_plant_keys_reach_the_plant():
    scenario = load_scenario("paper_step1", PLANT_KEYS)
    plant = build_plant(scenario)
    params = {p_name: p for p_name, p in zip(scenario.arm.model.joint_names,
                                             plant.actuators.params, strict=True)}  # fmt: skip
    assert [p.deadband for p in params.values()] == [2.5, 4.0, 2.5, 2.5, 2.5]
    assert params["elbow"].no_load_speed == 0.3 and params["neck"].no_load_speed == 0.25
    assert params["wrist"].coulomb == 1.2
    links = {link.link: link for link in plant.plant.links}
    assert links["upper_arm"].cd_normal == 0.8 and links["claw_link"].cd_normal == 1.3
    assert links["forearm"].volume == 0.002
    declared = {link.link: link for link in scenario.arm.model.links}
    np.testing.assert_array_equal(
        links["neck_link"].added_mass, 1.5 * declared["neck_link"].added_mass
    )
    np.testing.assert_array_equal(links["forearm"].added_mass, declared["forearm"].added_mass)
    assert plant.plant.payload.mass == 2.0 and plant.plant.payload.link == "claw_link"
    # the same payload given to the plant directly
    arm = scenario.arm.model
    direct = Plant(arm, payload=Payload(2.0, 0.001, [0.4, 0.0, 0.01]))
    q = np.linspace(-0.5, 0.5, arm.nv)
    np.testing.assert_allclose(
        plant.plant.terms(q, np.zeros(arm.nv)).mass_rigid,
        direct.terms(q, np.zeros(arm.nv)).mass_rigid,
        rtol=1e-14,
    )
    assert scenario.actuator.value(arm, "shoulder", "deadband") == 4.0
    assert scenario.actuator.value(arm, "neck", "pressure_gain") == 120.0  # the URDF's
    assert scenario.hydro.value(arm, "neck_link", "added_mass_scale") == 1.5
    assert scenario.hydro.value(arm, "wrist_link", "added_mass_scale") == 1.0
    assert scenario.hydro.value(arm, "upper_arm", "volume") == declared["upper_arm"].volume


def test_plant_keys_are_written_back_and_read_to_an_equal_scenario():
    scenario = load_scenario("paper_step1", PLANT_KEYS)
    text = toml_text(scenario.to_mapping())
    assert "[actuator.shoulder]" in text and "[hydro.forearm]" in text
    assert "[actuator.neck]" not in text  # only joints with their own values get a table
    again = Scenario.from_mapping(tomllib.loads(text), scenario.path)
    assert again == scenario
    assert load_scenario("paper_step1") != scenario


def test_no_payload_by_default():
    scenario = load_scenario("paper_step1")
    assert scenario.payload.build() is None and build_plant(scenario).plant.payload is None
    assert scenario.payload.link == "claw_link"


BAD = [
    ("actuator.nekc.deadband=3", "unknown key 'actuator.nekc' (did you mean 'actuator.neck'?)"),
    ("actuator.neck.deadbnd=3", "did you mean 'actuator.neck.deadband'?"),
    ("actuator.neck.deadband=45",
     "--set actuator.neck.deadband=45: key 'actuator.neck.deadband' = 45.0: joint 'neck': "
     "actuator deadband=45.0 V must be below voltage_max=40.0 V"),
    ("actuator.voltage_max=2", "key 'actuator.voltage_max' = 2.0: joint 'neck'"),
    ("actuator.elbow.torque_max=0", "key 'actuator.elbow.torque_max' = 0: must be > 0"),
    ("actuator.elbow=3", "key 'actuator.elbow' = 3: must be a table"),
    ("hydro.upper_armm.volume=1", "key 'hydro.upper_armm' (did you mean 'hydro.upper_arm'?)"),
    ("hydro.forearm.volume=-1", "key 'hydro.forearm.volume' = -1: must be >= 0"),
    ("hydro.cd_normall=1", "did you mean 'hydro.cd_normal'?"),
    ('payload.link="claw"', "key 'payload.link' = 'claw': not a moving link of the arm"),
    ("payload.mass=-1", "key 'payload.mass' = -1: must be >= 0"),
    ("payload.offset=[0.1, 0.2]", "key 'payload.offset' = [0.1, 0.2]: expected 3 numbers"),
]  # fmt: skip


@pytest.mark.parametrize(("override", "message"), BAD, ids=[o for o, _ in BAD])
def test_bad_plant_keys_are_one_line_naming_the_key(override, message):
    with pytest.raises(ScenarioError) as caught:
        load_scenario("paper_step1", [override])
    assert message in str(caught.value) and "\n" not in str(caught.value)
