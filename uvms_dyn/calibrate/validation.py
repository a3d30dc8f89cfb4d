"""The fit and held-out tables: ours beside the paper's, as ratios, at the fitted setting.

* **Fit**: the fitted numbers (Table 4 MATE, SDE, lag; Table 5 SD, SDDCV of the proposed
  method) of the best run; a number is "within" when ours/paper ∈ [0.7, 1.3].
* **Held out** (never in the objective): Tables 2 and 3 (overshoot, steady-state error of
  both step sets) of the proposed method, "within" when the ratio ∈ [0.5, 2]; and the
  comparison method (the reconstructed [17] with the same reading) on every table beside
  the paper's [17] column.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from uvms_dyn.calibrate.family import Family, Setting
from uvms_dyn.calibrate.objective import (
    STEP_TARGETS,
    Target,
    fitted_targets,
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
    setting: Setting, best_row: dict[str, Any], family: Family, runner: Runner
) -> dict[str, Any]:
    """The fit table of the best run, and the held-out runs and tables at its setting."""
    config = family.config
    joints = family.joints
    fitted = fitted_targets(config.lag_metric)
    runs = []
    for table_key, scenario in STEP_TARGETS.items():
        if scenario in config.held_out:
            runs.append((table_key, scenario, config.controller, "proposed"))
    comparison_scenarios = [(None, config.scenario)] + [
        (k, s) for k, s in STEP_TARGETS.items() if s in config.held_out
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
        targets = fitted if table_key is None else step_targets(table_key)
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
    return out
