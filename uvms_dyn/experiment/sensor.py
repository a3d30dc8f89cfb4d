"""The sensor: what the controller measures of the true paper angles and rates.

Measured angle = quantise(η + noise·z₁), measured rate = η̇ + rate_noise·z₂ per controlled
joint, with z₁, z₂ standard normals of the sensor's own seeded stream; the arithmetic runs
compiled in :func:`uvms_dyn.experiment.kernel.measure`. The normals are drawn here in blocks,
sample after sample in the same order whatever the block size, so a run gives the same noise
whether its samples are measured one at a time or in chunks. A noise is on when any joint's
standard deviation is above 0; then every joint draws its normal (a joint at 0 ignores it), so
the stream does not depend on which joints are noisy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvms_dyn.experiment.scenario import Scenario


@dataclass
class Sensor:
    """Noise and quantisation of the measured angles and rates of n controlled joints.

    Attributes:
        noise: Angle noise standard deviation per controlled joint [deg], shape (n,) (0: none).
        rate_noise: Rate noise standard deviation per controlled joint [deg/s], shape (n,)
            (0: none).
        quantisation: Angle quantisation step [deg] (0: none); angles are rounded to it.
        n: Number of controlled joints.
        rng: The seeded generator of the noise.
    """

    noise: np.ndarray
    rate_noise: np.ndarray
    quantisation: float
    n: int
    rng: np.random.Generator

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> Sensor:
        """The scenario's sensor; its own random stream (seed, 1), apart from the current's."""
        return cls(
            scenario.sensor.noise,
            scenario.sensor.rate_noise,
            scenario.sensor.quantisation,
            scenario.n,
            np.random.default_rng([scenario.simulation.seed, 1]),
        )

    @property
    def rows(self) -> int:
        """Standard normals per joint and sample: one per noise that is on (0, 1 or 2).

        A noise is on when any joint's standard deviation is above 0.
        """
        return int(np.any(self.noise > 0.0)) + int(np.any(self.rate_noise > 0.0))

    def normals(self, samples: int) -> np.ndarray:
        """The next ``samples`` samples' standard normals, shape (samples, rows, n).

        Row 0 is the angle noise when it is on, the next row the rate noise when it is on.
        """
        return self.rng.standard_normal((samples, self.rows, self.n))
