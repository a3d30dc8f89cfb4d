"""The sensor: what the controller measures of the true paper angles and rates."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvms_dyn.experiment.scenario import Scenario


@dataclass
class Sensor:
    """The true paper angles and rates, plus noise and quantisation.

    Attributes:
        noise: Angle noise standard deviation [deg] (0: none).
        rate_noise: Rate noise standard deviation [deg/s] (0: none).
        quantisation: Angle quantisation step [deg] (0: none); angles are rounded to it.
        rng: The seeded generator of the noise.
    """

    noise: float
    rate_noise: float
    quantisation: float
    rng: np.random.Generator

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> Sensor:
        """The scenario's sensor; its own random stream (seed, 1), apart from the current's."""
        return cls(
            scenario.sensor.noise,
            scenario.sensor.rate_noise,
            scenario.sensor.quantisation,
            np.random.default_rng([scenario.simulation.seed, 1]),
        )

    def measure(self, eta: np.ndarray, eta_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured (η [deg], η̇ [deg/s]) from the true values, each shape (n,)."""
        if self.noise > 0.0:
            eta = eta + self.rng.normal(0.0, self.noise, eta.shape)
        if self.quantisation > 0.0:
            eta = np.round(eta / self.quantisation) * self.quantisation
        if self.rate_noise > 0.0:
            eta_dot = eta_dot + self.rng.normal(0.0, self.rate_noise, eta_dot.shape)
        return eta, eta_dot
