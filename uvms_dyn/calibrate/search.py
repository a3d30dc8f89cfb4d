"""The search: one CMA-ES per block, the joint blocks asked together, the shared one apart.

The joints nearly decouple (each joint's actuator mostly moves its own metrics), so in a
*joint generation* one population of P runs combines member i of every joint's CMA-ES in
run i, each strategy told its own joint's objective (Σ r² over that joint's metrics): P runs
serve every joint at once. The shared block (the sensor, the departure scales) moves all the
joints, so it varies in its own *shared generations*, told the runs' total, while every joint
sits at its strategy's mean; in a joint generation the shared block sits at its mean. Each
strategy is thus told objectives that vary only with its own parameters. The strategies are
pycma's ``CMAEvolutionStrategy`` in the unit cube (its bound handling), each seeded, so a
search is deterministic given the objectives it is told.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import cma
import numpy as np

Point = dict[str, np.ndarray]
"""Unit coordinates per block."""


class BlockSearch:
    """CMA-ES strategies, one per block, sharing each generation's runs.

    Args:
        start: Initial mean per block (unit coordinates), block → vector; the blocks in
            this order, the shared block (if any) under ``shared``.
        sigma0: Initial step size (unit coordinates).
        population: Runs per generation (>= 2).
        seed: Seeds the strategies (block k gets seed·1000 + k + 1).
    """

    def __init__(
        self, start: Mapping[str, Sequence[float]], sigma0: float, population: int, seed: int
    ):
        self.strategies = {}
        for k, (name, mean) in enumerate(start.items()):
            options = {
                "seed": seed * 1000 + k + 1,
                "popsize": population,
                "bounds": [0.0, 1.0],
                "verbose": -9,
                "tolx": 1e-4,
            }
            if len(mean) == 1:  # pycma 4.x fails capping a 1-D strategy's std at 1/3 of the
                options["maxstd"] = math.inf  # bound range (maxstd_boundrange): no cap there
            self.strategies[name] = cma.CMAEvolutionStrategy(
                np.clip(np.asarray(mean, dtype=float), 0.0, 1.0).tolist(), sigma0, options
            )
        self.population = population

    def ask(self, blocks: Sequence[str]) -> list[Point]:
        """This generation's runs: member i of every block in ``blocks``, the others' means."""
        asked = {name: self.strategies[name].ask() for name in blocks}
        means = self.mean()
        return [
            {
                name: np.asarray(asked[name][i], dtype=float) if name in asked else means[name]
                for name in self.strategies
            }
            for i in range(self.population)
        ]

    def tell(self, points: Sequence[Point], objectives: Mapping[str, Sequence[float]]) -> None:
        """Tell each block of ``objectives`` (those asked) its runs' objectives, in ask order."""
        for name, values in objectives.items():
            self.strategies[name].tell(
                [point[name] for point in points], [float(f) for f in values]
            )

    def mean(self) -> Point:
        """Each block's current mean (unit coordinates)."""
        return {name: np.clip(np.array(es.mean), 0.0, 1.0) for name, es in self.strategies.items()}

    def covariance(self, name: str) -> np.ndarray:
        """σ²C of a block in unit coordinates, shape (d, d): the search's local spread."""
        es = self.strategies[name]
        return float(es.sigma) ** 2 * np.array(es.sm.covariance_matrix, dtype=float)

    def converged(self) -> bool:
        """Every block's step size has fallen below 1e-3 of the unit box."""
        return all(float(es.sigma) < 1e-3 for es in self.strategies.values())


def correlations(covariance: np.ndarray) -> np.ndarray:
    """The correlation matrix of a covariance, shape (d, d) (0 where a variance is 0)."""
    sd = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    scale = np.outer(sd, sd)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(scale > 0.0, covariance / scale, 0.0)
    np.fill_diagonal(out, 1.0)
    return out
