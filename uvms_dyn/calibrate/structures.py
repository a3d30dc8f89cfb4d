"""The structural screening: which change of the family can fit every table at once?

Before the fit, each structural candidate of the file (``[structures.<name>]``: more fixed
actuator values, more fitted parameters such as the step reference's smoothing, another
reading of the steady-state error), and the file's family itself (``base``), is evaluated
on the same budget: the file's ``[start]`` point and ``structures.samples`` Latin-hypercube
points of its family (:func:`~uvms_dyn.calibrate.screening.draw_settings`, stream 3), each
an evaluation of every fitted table, at the start reading and with the departure scales as
the first screening decided. The candidate whose best evaluation has the lowest objective
is fitted; every evaluation is kept in the result.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uvms_dyn.calibrate.config import CalibrationConfig
from uvms_dyn.calibrate.family import Family
from uvms_dyn.calibrate.fit import Evaluated, evaluate_settings
from uvms_dyn.calibrate.objective import fitted_targets
from uvms_dyn.calibrate.runner import Runner
from uvms_dyn.calibrate.screening import draw_settings

STREAM = 3
"""The seed stream of the structural screening's Latin hypercube."""


@dataclass(frozen=True)
class StructureScreening:
    """The structural candidates' evaluations.

    Attributes:
        evaluated: Candidate name → its evaluations (the start point first).
        chosen: The candidate fitted: the lowest best objective.
    """

    evaluated: dict[str, list[Evaluated]]
    chosen: str

    def summary(self, config: CalibrationConfig) -> dict[str, Any]:
        """Plain JSON-ready numbers: per candidate its change, objectives and best setting."""
        out: dict[str, Any] = {"chosen": self.chosen, "candidates": {}}
        for structure in config.candidates():
            runs = self.evaluated[structure.name]
            objectives = [e.objective for e in runs]
            best = min(runs, key=lambda e: e.objective)
            out["candidates"][structure.name] = {
                "description": structure.description,
                "fixed": dict(structure.fixed),
                "joint_parameters": [p.name for p in structure.joint_parameters],
                "shared_parameters": [p.name for p in structure.shared_parameters],
                "steady_metric": structure.steady_metric,
                "start_objective": objectives[0],
                "best_objective": best.objective,
                "median_objective": float(np.median(objectives)),
                "objectives": objectives,
                "keys": [e.key for e in runs],
                "best_setting": best.setting.as_dict(),
            }
        return out


def screen_structures(
    config: CalibrationConfig,
    departure: bool,
    runner: Runner,
    urdf: Path,
    vehicle: Path | None = None,
) -> StructureScreening:
    """Evaluate ``base`` and every structural candidate (module docstring)."""
    evaluated: dict[str, list[Evaluated]] = {}
    reading = config.start_reading()
    for structure in config.candidates():
        applied = config.with_structure(structure.name)
        family = Family(applied, departure=departure, urdf=urdf, vehicle=vehicle)
        targets = fitted_targets(applied.lag_metric, applied.tables, applied.steady_metric)
        start = family.start_units(
            {name: np.full(size, 0.5) for name, size in family.blocks.items()}, applied.start
        )
        drawn = draw_settings(applied, family, config.structure_samples, STREAM, reading)
        settings = [family.setting(start, reading), *drawn]
        runner.status(f"structure {structure.name}")
        evaluated[structure.name] = evaluate_settings(
            settings, family, runner, targets, f"structure-{structure.name}"
        )
    chosen = min(evaluated, key=lambda name: min(e.objective for e in evaluated[name]))
    return StructureScreening(evaluated, chosen)

