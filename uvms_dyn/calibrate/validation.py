"""The fit and held-out tables: ours beside the paper's, as ratios, at the fitted setting.

* **Fit**: the fitted numbers of the proposed method (the file's ``fit.tables``: Table 4
  MATE, SDE, lag and Table 5 SD, SDDCV, and Tables 2 and 3, overshoot and steady-state
  error, when fitted) of the best evaluation; "within" when ours/paper ∈ [0.7, 1.3].
* **Held out** (never in the objective), "within" when the ratio ∈ [0.5, 2]: the step
  tables of ``fit.held_out`` that are not fitted, of the proposed method; and the comparison
  method (the reconstructed [17] with the same reading) on every table beside the paper's
  [17] column.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from uvms_dyn.calibrate.family import Family, Setting
from uvms_dyn.calibrate.objective import (
    STEP_TARGETS,
    Target,
    sine_targets,
    step_targets,
    values,
)
from uvms_dyn.calibrate.runner import Runner

FIT_BAND = (0.7, 1.3)
"""A fitted number is within ±30 % of the paper's."""
HELD_OUT_BAND = (0.5, 2.0)
"""A held-out number is within a factor of 2 of the paper's."""


def table(
    targets: Sequence[Target],
    row: dict[str, Any] | None,
    joints: Sequence[str],
    band: tuple[float, float],
    side: str = "proposed",
) -> dict[str, Any]:
    """Per target and joint: ours, the paper's, the ratio, and whether it lies in ``band``."""
    entries = []
    for target in targets:
        ours = values(row, target, joints)
        paper = target.paper(joints, side)
        ratio = ours / paper
        for joint, o, p, q in zip(joints, ours, paper, ratio, strict=True):
            entries.append(
                {"table": target.table, "metric": target.metric, "title": target.title,
                 "unit": target.unit, "joint": joint,
                 "ours": None if not np.isfinite(o) else float(o), "paper": float(p),
                 "ratio": None if not np.isfinite(q) else float(q),
                 "within": bool(np.isfinite(q) and band[0] <= q <= band[1])}
            )  # fmt: skip
    return {
        "band": list(band),
        "entries": entries,
        "within": sum(e["within"] for e in entries),
        "count": len(entries),
        "status": None if row is None else row.get("status"),
    }


def validate(
    setting: Setting,
    best_row: dict[str, Any],
    family: Family,
    runner: Runner,
    fitted: Sequence[Target],
) -> dict[str, Any]:
    """The fit table of the best evaluation, and the held-out runs and tables at its setting.

    Args:
        setting: The fitted setting.
        best_row: Its (merged) row.
        family: The fitted family.
        runner: The runner.
        fitted: The fitted targets.
    """
    config = family.config
    joints = family.joints
    sine = sine_targets(config.lag_metric)
    runs = []
    for table_key, scenario in STEP_TARGETS.items():
        if scenario in config.held_out and table_key not in config.tables:
            runs.append((table_key, scenario, config.controller, "proposed"))
    comparison_scenarios = [(None, config.scenario)] + [
        (k, s) for k, s in STEP_TARGETS.items() if s in config.held_out or k in config.tables
    ]
    if config.comparison:
        runs += [(k, s, config.comparison, "comparison") for k, s in comparison_scenarios]
    candidates = [family.candidate(setting, scenario=s, controller=c) for _, s, c, _ in runs]
    rows = runner.rows(candidates, "held-out")
    out: dict[str, Any] = {"fit": table(fitted, best_row, joints, FIT_BAND)}
    held: dict[str, Any] = {}
    for (table_key, scenario, controller, side), row, candidate in zip(
        runs, rows, candidates, strict=True
    ):
        targets = (
            sine if table_key is None
            else [replace(t, scenario="") for t in step_targets(table_key, config.steady_metric)]
        )  # fmt: skip
        label = f"{table_key or 'tables 4-5'} ({scenario}, {controller})"
        held[label] = {
            **table(targets, row, joints, HELD_OUT_BAND, side),
            "side": side,
            "scenario": scenario,
            "controller": controller,
            "key": candidate.key(),
        }
    out["held_out"] = held
    proposed_steps = [v for v in held.values() if v["side"] == "proposed"]
    out["held_out_steps_within"] = sum(v["within"] for v in proposed_steps)
    out["held_out_steps_count"] = sum(v["count"] for v in proposed_steps)
    comparison = [v for v in held.values() if v["side"] == "comparison"]
    out["comparison_within"] = sum(v["within"] for v in comparison)
    out["comparison_count"] = sum(v["count"] for v in comparison)
    return out
