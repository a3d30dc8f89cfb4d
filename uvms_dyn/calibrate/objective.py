"""The objective: log-ratio residuals of our metrics against the paper's published numbers.

A fitted number is a metric of one joint in one of the paper's tables, read from the run of
the scenario that reproduces the table: Tables 4 and 5 from the fitted (sinusoid) scenario,
Tables 2 and 3 from the step scenarios of :data:`STEP_TARGETS`. One evaluation of a setting
runs each of these scenarios once; :func:`merge_rows` joins their rows into one, the fitted
scenario's columns as they are and another scenario's under ``<scenario>/``.

Per fitted number, r = ln(ours/paper). A number the run cannot give
(a diverged or failed run, a NaN metric such as a dwell without reversals) and a
non-positive one count as a factor :data:`PENALTY_RATIO` off, so |r| <= ln 100. The
objective of a joint is Σ r² over its fitted metrics, the run's objective the sum over
the joints. Only the tables named as targets enter it; the held-out tables never do.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvms_dyn.campaign.evaluation import metric_name
from uvms_dyn.errors import CalibrationError
from uvms_dyn.paper import paper_data

PENALTY_RATIO = 100.0
"""A missing, NaN or non-positive number counts as this factor off (|r| = ln 100)."""


@dataclass(frozen=True)
class Target:
    """One published metric, per joint.

    Attributes:
        table: Its table in ``paper.toml`` (``table4`` …).
        metric: Its key there (``mate`` …).
        column: Our row column stem (``mate``; the columns are ``<column>_<joint>``).
        title: For tables.
        unit: Its unit.
        scenario: The scenario whose run gives it: "" for the fitted scenario, else a
            shipped step scenario (its columns are ``<scenario>/<column>_<joint>`` of a merged
            row).
    """

    table: str
    metric: str
    column: str
    title: str
    unit: str
    scenario: str = ""

    def paper(self, joints: Sequence[str], side: str = "proposed") -> np.ndarray:
        """The paper's values of ``joints`` (``proposed`` or ``comparison``), shape (n,).

        Raises:
            CalibrationError: a joint the paper's tables do not have.
        """
        data = paper_data()
        names = list(data["joints"])
        published = data["tables"][self.table][self.metric][side]
        missing = [joint for joint in joints if joint not in names]
        if missing:
            raise CalibrationError(f"joints {missing}: not in the paper's tables {names}")
        return np.array([published[names.index(joint)] for joint in joints], dtype=float)


STEP_TARGETS = {
    "table2": "paper_step1",
    "table3": "paper_step2",
}
"""The step tables and the scenarios that reproduce them."""
SINE_TABLES = ("table4", "table5")
"""The tables of the fitted (sinusoid) scenario."""
TABLES = ("table2", "table3", *SINE_TABLES)
"""Every table of the proposed method a calibration may fit."""


def sine_targets(lag_metric: str) -> tuple[Target, ...]:
    """Table 4 (MATE, SDE, lag read by ``lag_metric``) and Table 5 (SD, SDDCV)."""
    return (
        Target("table4", "mate", "mate", "MATE", "deg"),
        Target("table4", "sde", "sde", "SDE", "deg"),
        Target("table4", "lag_time", metric_name(lag_metric), "lag", "s"),
        Target("table5", "sd", "voltage_sd", "SD", "V"),
        Target("table5", "sddcv", "sddcv", "SDDCV", "V"),
    )


def step_targets(table: str, steady_metric: str = "steady_state_error_deg") -> tuple[Target, ...]:
    """Overshoot and steady-state error of a step table, from its scenario's run.

    Args:
        table: ``table2`` or ``table3``.
        steady_metric: The run-metrics key that reads the paper's "steady state error"
            (``steady_state_error_deg``, the mean |η_f − η| over the window, or
            ``steady_state_offset_deg``, |η_f − mean η|).
    """
    scenario = STEP_TARGETS[table]
    return (
        Target(table, "overshoot", "overshoot", "overshoot", "deg", scenario),
        Target(table, "steady_state_error", metric_name(steady_metric), "steady-state error",
               "deg", scenario),
    )  # fmt: skip


def fitted_targets(
    lag_metric: str,
    tables: Sequence[str] = SINE_TABLES,
    steady_metric: str = "steady_state_error_deg",
) -> tuple[Target, ...]:
    """The targets of ``tables`` (in :data:`TABLES` order), each read from its scenario."""
    out: list[Target] = []
    for table in TABLES:
        if table in tables and table in STEP_TARGETS:
            out += step_targets(table, steady_metric)
    out += [t for t in sine_targets(lag_metric) if t.table in tables]
    return tuple(out)


def scenarios_of(targets: Sequence[Target]) -> tuple[str, ...]:
    """The scenarios the targets read, the fitted one ("") first, each once."""
    return tuple(dict.fromkeys(["", *(t.scenario for t in targets)]))


def merge_rows(rows: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """One row from each scenario's (scenario → row; "" the fitted one, kept unprefixed)."""
    merged: dict[str, Any] = {}
    for scenario, row in rows.items():
        prefix = f"{scenario}/" if scenario else ""
        merged.update({f"{prefix}{key}": value for key, value in row.items()})
    return merged


def values(row: Mapping[str, Any] | None, target: Target, joints: Sequence[str]) -> np.ndarray:
    """Our values of a target per joint from a (merged) row (NaN where missing), shape (n,)."""
    out = np.full(len(joints), np.nan)
    prefix = f"{target.scenario}/" if target.scenario else ""
    if row is None or row.get(f"{prefix}status") != "ok":
        return out
    for i, joint in enumerate(joints):
        value = row.get(f"{prefix}{target.column}_{joint}")
        out[i] = np.nan if value is None else float(value)
    return out


def log_ratio(ours: np.ndarray, paper: np.ndarray) -> np.ndarray:
    """R = ln(ours/paper), with missing, NaN or non-positive values a factor 100 off."""
    ours = np.asarray(ours, dtype=float)
    penalty = math.log(PENALTY_RATIO)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.log(np.where(ours > 0.0, ours, np.nan) / paper)
    r = np.where(np.isfinite(r), r, np.where(ours <= 0.0, -penalty, penalty))
    return np.clip(r, -penalty, penalty)


def residuals(
    row: Mapping[str, Any] | None, targets: Sequence[Target], joints: Sequence[str]
) -> np.ndarray:
    """Log-ratio residuals of a row, shape (len(targets), n)."""
    return np.array([log_ratio(values(row, t, joints), t.paper(joints)) for t in targets])


def joint_objectives(
    row: Mapping[str, Any] | None, targets: Sequence[Target], joints: Sequence[str]
) -> np.ndarray:
    """Σ r² per joint over the targets, shape (n,)."""
    return np.sum(residuals(row, targets, joints) ** 2, axis=0)
