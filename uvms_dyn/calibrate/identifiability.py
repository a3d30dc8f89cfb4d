"""Which parameters the paper's tables determine: restart spread, profiles, correlations.

* **Spread**: each parameter's value at the best run of every restart (physical units), with
  the restart's objective; a parameter the tables determine lands at the same value from
  every start that reaches the same objective.
* **Profiles**: the objective along each parameter, the others at the best run: for a
  per-joint parameter, one run per grid point sets that parameter of *every* joint to the
  grid point's unit coordinate at once (the joints nearly decouple, so joint j's objective
  along the profile is read from the same runs); a shared parameter is profiled alone
  against the total objective. A profile that stays within :data:`FLAT_LIMIT` of its
  minimum over the whole box is flat: the tables do not determine that parameter.
* **Correlations**: from the final σ²C of the restart that found the best run, per block
  (unit coordinates), the strongest off-diagonal entries.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from uvms_dyn.calibrate.family import SHARED, Family
from uvms_dyn.calibrate.fit import Evaluated, FitResult, evaluate_settings
from uvms_dyn.calibrate.objective import Target
from uvms_dyn.calibrate.runner import Runner
from uvms_dyn.calibrate.search import correlations

FLAT_LIMIT = 1.0
"""A profile whose objective rises less than this (Σ r², i.e. one residual of ln e) over the
whole box leaves the parameter undetermined."""
DETERMINED_WIDTH = 0.25
"""A parameter counts as determined when the unit interval where its profile stays within
0.5 of the minimum (a 1-σ-like band of Σ r²) is narrower than this."""


def spread(fit: FitResult, family: Family) -> dict[str, Any]:
    """Each parameter's value at every restart's best run, and its relative spread."""
    out: dict[str, Any] = {"objective": [r.best.objective for r in fit.restarts]}
    labels = [r.label for r in fit.restarts]
    out["labels"] = labels
    for p in family.config.joint_parameters:
        for joint in family.joints:
            values = [r.best.setting.joints[joint][p.name] for r in fit.restarts]
            out[f"{p.name}.{joint}"] = _summary(values)
    for p in family.shared_parameters:
        source = "scales" if p.name.endswith("_scale") else "shared"
        values = [getattr(r.best.setting, source)[p.name] for r in fit.restarts]
        out[p.name] = _summary(values)
    return out


def _summary(values: Sequence[float]) -> dict[str, Any]:
    array = np.asarray(values, dtype=float)
    median = float(np.median(array))
    return {
        "values": array.tolist(),
        "median": median,
        "relative_spread": float((array.max() - array.min()) / abs(median)) if median else None,
    }


def profiles(
    best: Evaluated, family: Family, runner: Runner, targets: Sequence[Target], points: int
) -> dict[str, Any]:
    """The objective along each parameter's box, the others at ``best`` (module docstring)."""
    grid = np.linspace(0.0, 1.0, points)
    base = family.units(best.setting)
    out: dict[str, Any] = {"grid_unit": grid.tolist()}
    for k, p in enumerate(family.config.joint_parameters):
        settings = []
        for u in grid:
            units = {name: vector.copy() for name, vector in base.items()}
            for joint in family.joints:
                units[joint][k] = u
            settings.append(family.setting(units, best.setting.reading))
        evaluated = evaluate_settings(settings, family, runner, targets, f"profile-{p.name}")
        for i, joint in enumerate(family.joints):
            objective = [float(e.objectives[i]) for e in evaluated]
            values = [s.joints[joint][p.name] for s in settings]
            out[f"{p.name}.{joint}"] = _profile(values, objective, grid)
    for k, p in enumerate(family.shared_parameters):
        settings = []
        for u in grid:
            units = {name: vector.copy() for name, vector in base.items()}
            units[SHARED][k] = u
            settings.append(family.setting(units, best.setting.reading))
        evaluated = evaluate_settings(settings, family, runner, targets, f"profile-{p.name}")
        values = [p.value(u) for u in grid]
        out[p.name] = _profile(values, [e.objective for e in evaluated], grid)
    return out


def _profile(values: Sequence[float], objective: Sequence[float], grid: np.ndarray) -> dict:
    f = np.asarray(objective, dtype=float)
    low = float(np.min(f))
    inside = grid[f <= low + 0.5]
    width = float(inside.max() - inside.min()) if inside.size else 0.0
    rise = float(np.max(f) - low)
    return {
        "values": [float(v) for v in values],
        "objective": f.tolist(),
        "rise": rise,
        "width_unit": width,
        "verdict": "undetermined (flat)"
        if rise < FLAT_LIMIT
        else ("determined" if width < DETERMINED_WIDTH else "weakly determined"),
    }


def strongest_correlations(
    fit: FitResult, family: Family, count: int = 6
) -> list[dict[str, Any]]:
    """The largest |correlation| pairs of the best restart's final σ²C, per block."""
    best = min(fit.restarts, key=lambda r: r.best.objective)
    names = {
        **{joint: [p.name for p in family.config.joint_parameters] for joint in family.joints},
        SHARED: [p.name for p in family.shared_parameters],
    }
    pairs = []
    for block, covariance in best.covariance.items():
        matrix = correlations(np.array(covariance))
        labels = names[block]
        for a in range(len(labels)):
            for b in range(a + 1, len(labels)):
                pairs.append(
                    {"block": block, "pair": [labels[a], labels[b]],
                     "correlation": float(matrix[a, b])}
                )  # fmt: skip
    pairs.sort(key=lambda item: -abs(item["correlation"]))
    return pairs[:count]

