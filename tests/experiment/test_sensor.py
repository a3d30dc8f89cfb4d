"""The sensor: seeded noise and quantisation of the measured angles and rates."""

from __future__ import annotations

import json

import numpy as np
import pytest

from uvms_dyn.errors import ScenarioError
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.record import jsonable
from uvms_dyn.experiment.scenario import Scenario, load_scenario, with_duration


def run(*overrides, seconds=2.0):
    scenario = with_duration(load_scenario("paper_sine", list(overrides)), seconds)
    return simulate(scenario, "pid", progress=False)


def test_quantisation_rounds_the_measured_angles_only():
    record = run("sensor.quantisation=0.5")
    np.testing.assert_array_equal(record.eta_measured, np.round(record.eta / 0.5) * 0.5)
    np.testing.assert_array_equal(record.eta_dot_measured, record.eta_dot)


def test_noise_is_seeded_with_the_given_spread():
    record = run("sensor.noise=0.2", "sensor.rate_noise=1.0", seconds=20.0)
    angle = record.eta_measured - record.eta
    rate = record.eta_dot_measured - record.eta_dot
    np.testing.assert_allclose(angle.std(), 0.2, rtol=0.05)
    np.testing.assert_allclose(rate.std(), 1.0, rtol=0.05)
    assert abs(np.corrcoef(angle.ravel(), rate.ravel())[0, 1]) < 0.05
    again = run("sensor.noise=0.2", "sensor.rate_noise=1.0", seconds=20.0)
    np.testing.assert_array_equal(again.eta_measured, record.eta_measured)


def test_without_a_sensor_model_the_measurements_are_the_true_angles():
    record = run()
    np.testing.assert_array_equal(record.eta_measured, record.eta)
    assert "true_angles" not in record.metrics
    assert "true_angles" in run("sensor.noise=0.05").metrics


# --------------------------------------------------------------------------- per-joint noise

SCALAR = ("sensor.noise=0.05", "sensor.rate_noise=0.3")
"""One noise for every controlled joint."""


def test_a_list_of_equal_noises_runs_bit_identically_to_one_number():
    scalar = run(*SCALAR)
    listed = run("sensor.noise=[0.05, 0.05, 0.05, 0.05]", "sensor.rate_noise=[0.3, 0.3, 0.3, 0.3]")
    for name, array in scalar.arrays().items():
        np.testing.assert_array_equal(listed.arrays()[name], array, err_msg=name)
    assert json.dumps(jsonable(listed.metrics)) == json.dumps(jsonable(scalar.metrics))


def test_a_joint_without_noise_measures_its_exact_angle_beside_a_noisy_one():
    record = run("sensor.noise=[0.0, 0.1, 0.0, 0.05]", "sensor.rate_noise=[0.5, 0.0, 0.0, 0.0]")
    exact, noisy = [0, 2], [1, 3]
    np.testing.assert_array_equal(record.eta_measured[:, exact], record.eta[:, exact])
    assert np.all(record.eta_measured[:, noisy] != record.eta[:, noisy])
    np.testing.assert_array_equal(record.eta_dot_measured[:, 1:], record.eta_dot[:, 1:])
    assert np.all(record.eta_dot_measured[:, 0] != record.eta_dot[:, 0])
    assert "true_angles" in record.metrics


def test_the_noise_of_every_joint_is_an_array_written_back_as_given():
    scenario = load_scenario("paper_sine", ["sensor.noise=[0.01, 0.02, 0.01, 0.005]"])
    np.testing.assert_array_equal(scenario.sensor.noise, [0.01, 0.02, 0.01, 0.005])
    np.testing.assert_array_equal(scenario.sensor.rate_noise, np.zeros(4))
    written = scenario.to_mapping()["sensor"]
    assert written["noise"] == [0.01, 0.02, 0.01, 0.005] and written["rate_noise"] == 0.0
    assert Scenario.from_mapping(scenario.to_mapping()) == scenario
    same = load_scenario("paper_sine", ["sensor.noise=[0.01, 0.01, 0.01, 0.01]"])
    assert same.to_mapping()["sensor"]["noise"] == 0.01  # one number, as a scalar gives
    assert same == load_scenario("paper_sine", ["sensor.noise=0.01"])


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("sensor.noise=[0.01, 0.02]",
         "key 'sensor.noise' = [0.01, 0.02]: expected one number or 4 numbers, got 2"),
        ("sensor.rate_noise=[0.1, 0.2, 0.3, 0.4, 0.5]",
         "key 'sensor.rate_noise' = [0.1, 0.2, 0.3, 0.4, 0.5]: expected one number or 4"),
        ("sensor.noise=[0.01, -0.02, 0.01, 0.005]",
         "key 'sensor.noise' = [0.01, -0.02, 0.01, 0.005]: every number must be >= 0"),
        ("sensor.rate_noise=-1", "key 'sensor.rate_noise' = -1: must be >= 0"),
        ('sensor.noise="high"', "expected a finite number or a list of finite numbers"),
        ("sensor.noise=[0.0, 0.0, 1e308, 0.0]", "range of joint 'elbow'"),
    ],
)  # fmt: skip
def test_a_bad_noise_is_one_line_naming_the_key_and_value(override, expected):
    with pytest.raises(ScenarioError) as caught:
        load_scenario("paper_sine", [override])
    message = str(caught.value)
    assert "\n" not in message and f"--set {override}" in message
    assert expected in message
