"""The paper's result tables, ours beside the paper's, and where the signs of the claims agree.

One :class:`TableSpec` per table of Section 4 (:data:`TABLES`): :func:`table_markdown`
writes the paper's rows (``uvms_dyn/paper.toml``) beside ours and the "reduced by"
percentages, 100·(comparison − proposed)/comparison; :func:`comparison_notes` says, per
metric and preset, whether ours agree in sign with the paper's joint by joint.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvms_dyn.metrics import reduced_by
from uvms_dyn.paper import paper_data
from uvms_dyn.reproduce.experiments import COMPARISON, PROPOSED, Method, RunOutcome


@dataclass(frozen=True)
class TableSpec:
    """One of the paper's result tables.

    Attributes:
        key: Its key in ``paper.toml`` (``table2`` …).
        title: Caption.
        scenario: The scenario that reproduces it.
        metrics: (paper metric key, our metrics.json key, column title, unit) per column.
    """

    key: str
    title: str
    scenario: str
    metrics: tuple[tuple[str, str, str, str], ...]


STEP_METRICS = (
    ("overshoot", "overshoot_deg", "Overshoot", "deg"),
    ("steady_state_error", "steady_state_error_deg", "Steady-state error", "deg"),
)
"""Columns of Tables 2 and 3: (paper key, our metric, title, unit)."""

TABLES = (
    TableSpec(
        "table2",
        "Table 2: step response, 1st set (Fig. 3a)",
        "paper_step1",
        STEP_METRICS,
    ),
    TableSpec(
        "table3",
        "Table 3: step response, 2nd set (Fig. 3b)",
        "paper_step2",
        STEP_METRICS,
    ),
    TableSpec(
        "table4",
        "Table 4: sinusoidal trajectory tracking, eq. 32 (Fig. 4)",
        "paper_sine",
        (
            ("mate", "mate_deg", "MATE", "deg"),
            ("sde", "sde_deg", "SDE", "deg"),
            ("lag_time", "lag_time_s", "Motion lag time (sine fit)", "s"),
            ("lag_time", "reversal_dwell_s", "Motion lag time (reversal dwell)", "s"),
        ),
    ),
    TableSpec(
        "table5",
        "Table 5: control voltage during the sinusoid (Fig. 5)",
        "paper_sine",
        (
            ("sd", "voltage_sd_V", "SD", "V"),
            ("sddcv", "sddcv_V", "SDDCV", "V"),
        ),
    ),
)


def _row(values: Any, digits: int) -> str:
    if values is None:
        return "—"
    cells = []
    for value in values:
        number = float("nan") if value is None else float(value)
        cells.append("nan" if not math.isfinite(number) else f"{number:.{digits}f}")
    return "(" + ", ".join(cells) + ")"


def _digits(unit: str) -> int:
    return 1 if unit == "s" else 3


def table_markdown(
    spec: TableSpec, outcomes: Mapping[tuple[str, str], RunOutcome], methods: Sequence[Method]
) -> str:
    """One paper table as markdown: the paper's rows beside ours, then the reduced-by rows.

    Our "reduced by" compares the proposed and comparison methods run with the same preset.
    """
    paper = paper_data()["tables"][spec.key]
    joints = ", ".join(paper_data()["joints"])
    header = "| | " + " | ".join(f"{title} [{unit}]" for _, _, title, unit in spec.metrics) + " |"
    lines = [f"### {spec.title}", "", f"Per joint ({joints}).", "", header]
    lines.append("|---" * (len(spec.metrics) + 1) + "|")

    def ours(method: Method) -> list[Any]:
        outcome = outcomes.get((spec.scenario, method.label))
        if outcome is None:
            return [None] * len(spec.metrics)
        if outcome.error:
            return ["diverged"] * len(spec.metrics)
        return [outcome.metrics.get(key) for _, key, *_ in spec.metrics]

    def published(column: str) -> list[Any]:
        return [paper[metric][column] for metric, *_ in spec.metrics]

    def cells(values: list[Any], percent: bool = False) -> str:
        out = []
        for value, (_, _, _, unit) in zip(values, spec.metrics, strict=True):
            if isinstance(value, str) or value is None:
                out.append(value or "—")
            else:
                out.append(_row(value, 2 if percent else _digits(unit)) + (" %" if percent else ""))
        return " | ".join(out)

    def reduced(proposed: Method, comparison: Method) -> list[Any]:
        values = []
        for new, old in zip(ours(proposed), ours(comparison), strict=True):
            if new is None or old is None or isinstance(new, str) or isinstance(old, str):
                values.append("—")
            else:
                values.append(reduced_by(_floats(new), _floats(old)))
        return values

    proposed = [m for m in methods if m.controller == PROPOSED]
    comparison = [m for m in methods if m.controller == COMPARISON]
    lines.append(f"| paper, proposed | {cells(published('proposed'))} |")
    lines += [f"| **ours, {m.label}** | {cells(ours(m))} |" for m in proposed]
    lines.append(f"| paper, method in [17] | {cells(published('comparison'))} |")
    lines += [
        f"| **ours, {m.label}** (reconstructed [17]) | {cells(ours(m))} |" for m in comparison
    ]
    lines.append(f"| paper, reduced by | {cells(published('reduced_percent'), percent=True)} |")
    for new in proposed:
        for old in comparison:
            if new.preset == old.preset:
                label = f"ours, reduced by ({new.preset or 'default'} presets)"
                lines.append(f"| **{label}** | {cells(reduced(new, old), percent=True)} |")
    for method in methods:
        if method.controller not in (PROPOSED, COMPARISON):
            lines.append(f"| ours, {method.label} (baseline) | {cells(ours(method))} |")
    return "\n".join(lines) + "\n"


def _floats(values: Sequence[Any]) -> np.ndarray:
    return np.array([np.nan if v is None else float(v) for v in values])


def comparison_notes(
    outcomes: Mapping[tuple[str, str], RunOutcome], methods: Sequence[Method]
) -> list[str]:
    """Where our results agree or disagree with the paper's claims, one sentence each.

    Section 4 claims the proposed method reduces overshoot and steady-state error
    (Tables 2, 3), MATE, SDE and lag (Table 4) and SDDCV (Table 5) relative to [17],
    with a similar SD. For each preset run by both methods, each metric's "reduced by"
    is compared in sign with the paper's, joint by joint.
    """
    notes = []
    joints = paper_data()["joints"]
    pairs = [
        (new, old)
        for new in methods
        for old in methods
        if new.controller == PROPOSED and old.controller == COMPARISON and new.preset == old.preset
    ]
    for spec in TABLES:
        for new, old in pairs:
            first = outcomes.get((spec.scenario, new.label))
            second = outcomes.get((spec.scenario, old.label))
            if first is None or second is None:
                continue
            where = f"{spec.key} ({new.preset or 'default'} presets)"
            if first.error or second.error:
                who = [o.method.label for o in (first, second) if o.error]
                notes.append(f"{where}: not comparable, {' and '.join(who)} diverged.")
                continue
            for paper_key, key, title, _ in spec.metrics:
                ours = reduced_by(_floats(first.metrics[key]), _floats(second.metrics[key]))
                paper = np.array(paper_data()["tables"][spec.key][paper_key]["reduced_percent"])
                undefined = ~np.isfinite(ours)
                disagree = ~undefined & (np.sign(ours) != np.sign(paper))
                parts = []
                if disagree.any():
                    names = [j for j, bad in zip(joints, disagree, strict=True) if bad]
                    parts.append(f"disagrees in sign on {', '.join(names)}")
                else:
                    parts.append("agrees in sign on every joint where defined")
                if undefined.any():
                    names = [j for j, bad in zip(joints, undefined, strict=True) if bad]
                    parts.append(f"undefined on {', '.join(names)} (both methods 0)")
                verdict = "; ".join(parts)
                notes.append(
                    f"{where} {title}: ours reduced by {_row(ours, 1)} % vs the paper's "
                    f"{_row(paper, 1)} % — {verdict}."
                )
    return notes
