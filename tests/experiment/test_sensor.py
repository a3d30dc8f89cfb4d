"""The sensor: seeded noise and quantisation of the measured angles and rates."""

from __future__ import annotations

import numpy as np

from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario, with_duration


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
