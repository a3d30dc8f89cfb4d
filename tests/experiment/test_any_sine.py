"""scenarios/any_sine.toml: defaults from the arm (controlled joints, offsets, amplitudes)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.support.reference_plant import arm_by_name
from uvms_dyn.assets import arm_path, example_robot_urdf
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.reference import AMPLITUDE_FRACTION, SPEED_FRACTION, UNBOUNDED_AMPLITUDE
from uvms_dyn.experiment.scenario import Scenario, load_scenario, with_duration
from uvms_dyn.experiment.sections import DEFAULT_CONTROLLED

pytestmark = pytest.mark.filterwarnings("ignore::uvms_dyn.errors.UvmsWarning")  # panda's mimic


def any_sine(arm: str) -> Scenario:
    path = example_robot_urdf(arm) if arm in ("ur5", "panda") else arm_path(arm)
    return load_scenario("any_sine", [f'arm.urdf="{path}"'])


def expected_reference(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """(offset, amplitude) [deg] of the rule in docs/scenarios.md, per controlled joint."""
    arm = scenario.arm.model
    period = scenario.reference.period
    offsets, amplitudes = [], []
    for name in scenario.arm.controlled:
        joint = arm.joints[arm.joint_index(name)]
        low, high = joint.paper_limits
        speed = math.degrees(joint.actuator.no_load_speed) * period / (2 * math.pi)
        if joint.bounded:
            offsets.append(0.5 * (low + high))
            amplitudes.append(min(AMPLITUDE_FRACTION * 0.5 * (high - low), SPEED_FRACTION * speed))
        else:
            offsets.append(joint.angle_map.offset)
            amplitudes.append(min(UNBOUNDED_AMPLITUDE, SPEED_FRACTION * speed))
    return np.array(offsets), np.array(amplitudes)


def test_on_the_shipped_arm_the_paper_joints_are_controlled_and_the_claw_held():
    scenario = load_scenario("any_sine")
    assert scenario.arm.controlled == DEFAULT_CONTROLLED
    assert scenario.arm.held == ("claw",)
    offset, amplitude = expected_reference(scenario)
    np.testing.assert_allclose(scenario.reference.offset, offset, rtol=0, atol=1e-12)
    np.testing.assert_allclose(scenario.reference.amplitude, amplitude, rtol=0, atol=1e-12)
    # the shipped valves (0.25 rad/s) bound the amplitude: 11.4 deg at a 10 s period
    assert np.all(scenario.reference.amplitude < AMPLITUDE_FRACTION * 0.5 * 90.0)


@pytest.mark.parametrize("arm", ["ur5", "panda", "mixed_arm"])
def test_on_another_arm_every_joint_follows_a_sine_about_the_middle_of_its_range(arm):
    scenario = any_sine(arm)
    assert scenario.arm.controlled == arm_by_name(arm).joint_names
    assert scenario.arm.held == ()
    offset, amplitude = expected_reference(scenario)
    np.testing.assert_allclose(scenario.reference.offset, offset, rtol=0, atol=1e-12)
    np.testing.assert_allclose(scenario.reference.amplitude, amplitude, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(scenario.reference.initial, scenario.reference.offset)
    again = Scenario.from_mapping(scenario.to_mapping(), scenario.path)
    assert again == scenario  # the resolved defaults are written and read back


def test_a_continuous_joint_gets_the_unbounded_amplitude_about_its_zero():
    scenario = any_sine("mixed_arm")
    turret = scenario.arm.controlled.index("turret")
    assert scenario.reference.offset[turret] == 0.0
    speed_bound = SPEED_FRACTION * math.degrees(0.5) * 10.0 / (2 * math.pi)  # 0.5 rad/s valve
    assert scenario.reference.amplitude[turret] == pytest.approx(min(UNBOUNDED_AMPLITUDE,
                                                                     speed_bound))  # fmt: skip


def test_explicit_keys_and_the_paper_scenarios_are_unchanged():
    scenario = load_scenario("any_sine", ["reference.amplitude=[5, 6, 7, 8]",
                                          'arm.controlled=["neck", "wrist", "elbow", "claw"]'])
    np.testing.assert_array_equal(scenario.reference.amplitude, [5, 6, 7, 8])
    assert scenario.arm.held == ("shoulder",)
    paper = load_scenario("paper_sine")
    np.testing.assert_array_equal(paper.reference.amplitude, [50.0, 30.0, 50.0, 30.0])
    assert paper.arm.controlled == DEFAULT_CONTROLLED


@pytest.mark.parametrize("arm", ["uvms_arm", "ur5", "mixed_arm"])
def test_pid_tracks_any_sine_without_divergence(arm):
    scenario = with_duration(any_sine(arm), 3.0)
    record = simulate(scenario, "pid", progress=False)
    assert record.status == "completed"
    error = record.eta_des[-100:] - record.eta[-100:]
    assert np.all(np.abs(error) < np.abs(scenario.reference.amplitude) + 1.0)
