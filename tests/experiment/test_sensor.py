"""The sensor: seeded noise and quantisation of the measured angles and rates."""

from __future__ import annotations

import numpy as np

from uvms_dyn.experiment.sensor import Sensor


def test_sensor_quantises_and_adds_seeded_noise():
    sensor = Sensor(0.0, 0.0, 0.5, np.random.default_rng(0))
    eta, eta_dot = sensor.measure(np.array([1.26, -0.74]), np.array([3.0, 4.0]))
    np.testing.assert_array_equal(eta, [1.5, -0.5])
    np.testing.assert_array_equal(eta_dot, [3.0, 4.0])
    noisy = Sensor(0.2, 1.0, 0.0, np.random.default_rng(4))
    samples = np.array([noisy.measure(np.zeros(4), np.zeros(4)) for _ in range(4000)])
    np.testing.assert_allclose(samples[:, 0].std(), 0.2, rtol=0.05)
    np.testing.assert_allclose(samples[:, 1].std(), 1.0, rtol=0.05)
