"""A campaign's report: ``statistics.json``, ``report.md`` and its figures (matplotlib, PNG).

Figures: per scenario and metric, the paired differences A − B of every compared
pair, per joint (each sample a dot; the median with its 95 % interval as a bar); for a
sweep, per scenario, swept controller and swept key, every metric's median over the
samples against the swept value (a list value: its mean), per joint, with its 95 %
interval as a band.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uvms_dyn.campaign.evaluation import METRIC_UNITS
from uvms_dyn.campaign.plan import Arm, Pair
from uvms_dyn.campaign.schema import Campaign
from uvms_dyn.campaign.statistics import paired_values

FIGURES = "figures"


def write_statistics(directory: Path, statistics: Mapping[str, Any]) -> Path:
    """Write ``DIR/statistics.json`` (atomically); return its path."""
    path = directory / "statistics.json"
    staging = path.with_name(f".{path.name}.tmp")
    staging.write_text(json.dumps(statistics, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    os.replace(staging, path)
    return path


def _number(value: float | None, digits: int = 3) -> str:
    return "–" if value is None or not np.isfinite(value) else f"{value:.{digits}g}"


def _interval(values: Sequence[float | None]) -> str:
    return f"[{_number(values[0])}, {_number(values[1])}]"


def report_markdown(
    campaign: Campaign,
    statistics: Mapping[str, Any],
    points: Sequence[Mapping[str, Any]],
    figures: Sequence[str],
) -> str:
    """The text of ``report.md``.

    Args:
        campaign: The campaign.
        statistics: :func:`~uvms_dyn.campaign.statistics.campaign_statistics` output.
        points: The sweep points (empty without a sweep).
        figures: Figure file names relative to the report.
    """
    lines = [f"# Campaign {campaign.name}", ""]
    if campaign.description:
        lines += [campaign.description, ""]
    perturbed = ", ".join(f"`{p.key}` ({p.distribution})" for p in campaign.perturbations)
    lines += [
        f"- File: `{campaign.file.name}`; scenarios: {', '.join(campaign.scenario_names)}",
        f"- Controllers: {', '.join(c.label for c in campaign.controllers)}",
        f"- Samples: {campaign.samples}, seed {campaign.seed}; perturbed: {perturbed or 'nothing'}",
        f"- Oracle model: {campaign.oracle_model}; duration: "
        + (f"{campaign.duration:g} s" if campaign.duration is not None else "the scenarios'"),
    ]
    if campaign.sweep is not None:
        lines.append(
            f"- Sweep ({campaign.sweep.kind}, {campaign.sweep.points} points) over "
            + ", ".join(f"`{k}`" for k in campaign.sweep.keys)
        )
    lines += [
        "",
        "## Runs",
        "",
        "| scenario | arm | ok | diverged | failed |",
        "|---|---|---|---|---|",
    ]
    for arm in statistics["arms"]:
        lines.append(
            f"| {arm['scenario']} | {arm['label']} | {arm['ok']} | {arm['diverged']} "
            f"| {arm['failed']} |"
        )
    if points:
        lines += ["", "## Sweep points", "", "| point | " + " | ".join(points[0]) + " |"]
        lines.append("|---" * (len(points[0]) + 1) + "|")
        for index, point in enumerate(points):
            lines.append(f"| {index} | " + " | ".join(str(v) for v in point.values()) + " |")
    lines += [
        "",
        "## Paired comparisons",
        "",
        statistics["rule"],
        f"Differences are A − B (lower is better for every metric), medians with "
        f"{100 * statistics['confidence']:g} % BCa bootstrap intervals; p is the two-sided "
        f"Wilcoxon signed-rank test, Holm-corrected across all {statistics['tests']} tests; "
        f"* marks p_Holm < {statistics['alpha']:g}.",
        "",
        "| scenario | A | B | metric | joint | n | median A − B [CI] | reduced by % [CI] "
        "| A wins | p | p_Holm |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in statistics["comparisons"]:
        unit = METRIC_UNITS.get(c["metric"], "")
        star = " *" if c["significant"] else ""
        lines.append(
            f"| {c['scenario']} | {c['a']} | {c['b']} | {c['metric']} [{unit}] | {c['joint']} "
            f"| {c['n']} | {_number(c['median_difference'])} {_interval(c['ci'])} "
            f"| {_number(c['reduced_by'])} {_interval(c['reduced_by_ci'])} "
            f"| {100 * c['win_rate']:.0f} % | {_number(c['p_value'])} "
            f"| {_number(c['p_holm'])}{star} |"
        )
    if figures:
        lines += ["", "## Figures", ""]
        lines += [f"![{name}]({FIGURES}/{name})" for name in figures]
    return "\n".join(lines) + "\n"


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_figures(
    directory: Path,
    campaign: Campaign,
    rows: Sequence[Mapping[str, Any]],
    pairs: Sequence[Pair],
    metrics: Sequence[tuple[str, str, str]],
    statistics: Mapping[str, Any],
    points: Sequence[Mapping[str, Any]],
) -> list[str]:
    """Write the figures into ``DIR/figures``; return their file names.

    Args:
        directory: The campaign folder.
        campaign: The campaign.
        rows: The table rows.
        pairs: The compared pairs.
        metrics: (column, metric, joint) of every metric column.
        statistics: The campaign statistics (arm medians and intervals).
        points: The sweep points (empty without a sweep).
    """
    plt = _pyplot()
    folder = directory / FIGURES
    folder.mkdir(exist_ok=True)
    names: list[str] = []

    def save(figure: Any, name: str) -> None:
        figure.tight_layout()
        figure.savefig(folder / name, dpi=90)
        plt.close(figure)
        names.append(name)

    for scenario in campaign.scenario_names:
        compared = [p for p in pairs if p.a.scenario == scenario and p.kind == "controllers"]
        for metric in dict.fromkeys(m for _, m, _ in metrics):
            columns = [(c, j) for c, m, j in metrics if m == metric]
            figure = _differences(plt, rows, compared, columns, metric, statistics)
            if figure is not None:
                save(figure, f"{scenario}_{metric}_differences.png")
        if campaign.sweep is not None:
            for controller in campaign.controllers:
                arms = [
                    a for a in statistics["arms"]
                    if a["scenario"] == scenario and a["controller"] == controller.label
                    and a["point"] is not None
                ]  # fmt: skip
                for key in campaign.sweep.keys if arms else ():
                    figure = _sweep_figure(plt, arms, points, key, metrics)
                    slug = key.replace(".", "_")
                    save(figure, f"{scenario}_{controller.label}_{slug}_sweep.png")
    return names


def _differences(
    plt: Any,
    rows: Sequence[Mapping[str, Any]],
    pairs: Sequence[Pair],
    columns: Sequence[tuple[str, str]],
    metric: str,
    statistics: Mapping[str, Any],
) -> Any:
    """Paired differences A − B per joint (one panel each), every pair side by side."""
    if not pairs or not columns:
        return None
    intervals = {(c["scenario"], c["a"], c["b"], c["column"]): c for c in statistics["comparisons"]}
    figure, axes = plt.subplots(1, len(columns), figsize=(3.2 * len(columns), 3.4), squeeze=False)
    jitter = np.random.default_rng(0)
    drawn = False
    for axis, (column, joint) in zip(axes[0], columns, strict=True):
        for index, pair in enumerate(pairs):
            a, b = paired_values(_rows(rows, pair.a), _rows(rows, pair.b), column)
            if not a.size:
                continue
            difference = a - b
            x = index + jitter.uniform(-0.15, 0.15, difference.size)
            axis.plot(x, difference, ".", color="0.55", markersize=4)
            drawn = True
            found = intervals.get((pair.a.scenario, pair.a.label, pair.b.label, column))
            if found is None:
                continue
            median = found["median_difference"]
            low, high = (np.nan if v is None else v for v in found["ci"])
            axis.errorbar([index], [median], [[median - low], [high - median]], fmt="o", color="C0")
        axis.axhline(0.0, color="k", linewidth=0.8)
        axis.set_xticks(
            range(len(pairs)), [f"{p.a.label}\n− {p.b.label}" for p in pairs], fontsize=7
        )
        axis.set_title(joint)
    axes[0][0].set_ylabel(f"{metric} A − B [{METRIC_UNITS.get(metric, '')}]")
    if not drawn:
        plt.close(figure)
        return None
    return figure


def _rows(rows: Sequence[Mapping[str, Any]], arm: Arm) -> list[Mapping[str, Any]]:
    return [row for row in rows if arm.holds(row)]


def _sweep_figure(
    plt: Any,
    arms: Sequence[Mapping[str, Any]],
    points: Sequence[Mapping[str, Any]],
    key: str,
    metrics: Sequence[tuple[str, str, str]],
) -> Any:
    """Each metric's median (and interval band) against the swept value, per joint."""
    names = list(dict.fromkeys(m for _, m, _ in metrics))
    figure, axes = plt.subplots(len(names), 1, figsize=(6.0, 2.4 * len(names)), squeeze=False)
    x = np.array([float(np.mean(points[a["point"]][key])) for a in arms])
    order = np.argsort(x, kind="stable")
    for axis, metric in zip(axes[:, 0], names, strict=True):
        for column, _, joint in (m for m in metrics if m[1] == metric):
            summary = [a["metrics"].get(column) for a in arms]
            median = np.array([s["median"] if s else np.nan for s in summary], dtype=float)
            low = np.array(
                [s["ci"][0] if s and s["ci"][0] is not None else np.nan for s in summary],
                dtype=float,
            )
            high = np.array(
                [s["ci"][1] if s and s["ci"][1] is not None else np.nan for s in summary],
                dtype=float,
            )
            (line,) = axis.plot(x[order], median[order], "o-", label=joint, markersize=3)
            axis.fill_between(x[order], low[order], high[order], color=line.get_color(), alpha=0.2)
        axis.set_ylabel(f"{metric} [{METRIC_UNITS.get(metric, '')}]")
    axes[-1, 0].set_xlabel(key)
    axes[0, 0].legend(fontsize=7)
    return figure


def write_report(
    directory: Path,
    campaign: Campaign,
    statistics: Mapping[str, Any],
    points: Sequence[Mapping[str, Any]],
    figures: Sequence[str],
) -> Path:
    """Write ``DIR/report.md`` (atomically); return its path."""
    path = directory / "report.md"
    staging = path.with_name(f".{path.name}.tmp")
    staging.write_text(report_markdown(campaign, statistics, points, figures), encoding="utf-8")
    os.replace(staging, path)
    return path
