"""A campaign's figures (matplotlib, PNG, in ``DIR/figures``), drawn from its table and statistics.

Per scenario and metric, the paired differences A − B of every compared pair of unswept (or
nominal) arms, per joint (:func:`difference_figure`: a row per pair, each sample a dot, the
median on its 95 % interval); for a sweep, per scenario, swept controller and swept key, every
metric's median over the samples against the one-at-a-time or grid values (a list value: its
mean), per joint, with its 95 % interval as a band and the nominal point's median dashed, and
every Latin-hypercube run against its value. ``report.md`` links them
(:mod:`uvms_dyn.campaign.report`).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uvms_dyn.campaign.campaign import Campaign
from uvms_dyn.campaign.evaluation import UNITS
from uvms_dyn.campaign.plan import Arm, Pair
from uvms_dyn.campaign.statistics import paired_values

FIGURES = "figures"
"""The campaign folder's sub-folder of figures."""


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

    sweep = campaign.sweep
    designs = sweep.designs() if sweep is not None else ()
    for scenario in campaign.scenario_names:
        compared = [
            p for p in pairs if p.a.scenario == scenario and p.kind in ("controllers", "variants")
        ]
        unswept = [p for p in compared if _plain_arm(p.a, designs) and _plain_arm(p.b, designs)]
        for metric in dict.fromkeys(m for _, m, _ in metrics):
            columns = [(c, j) for c, m, j in metrics if m == metric]
            figure = difference_figure(plt, rows, unswept or compared, columns, metric, statistics)
            if figure is not None:
                save(figure, f"{scenario}_{metric}_differences.png")
        if sweep is None:
            continue
        for controller, variant in itertools.product(campaign.controllers, campaign.variant_names):
            arms = {
                a["point"]: a for a in statistics["arms"]
                if a["scenario"] == scenario and a["controller"] == controller.label
                and a["point"] is not None and a.get("variant") == variant
            }  # fmt: skip
            nominal = arms.get(0) if designs and designs[0] == "nominal" else None
            for key in sweep.keys if arms else ():
                where = scenario if variant is None else f"{scenario}_{variant}"
                slug = f"{where}_{controller.label}_{key.replace('.', '_')}"
                curve = [
                    (points[p][key], arm) for p, arm in arms.items()
                    if designs[p] in ("each", "grid") and key in points[p]
                ]  # fmt: skip
                if curve:
                    save(_sweep_figure(plt, curve, nominal, key, metrics), f"{slug}_sweep.png")
                lhs = {p: points[p][key] for p in arms if designs[p] == "lhs"}
                if lhs:
                    runs = [r for r in rows if r.get("scenario") == scenario
                            and r.get("controller") == controller.label
                            and r.get("variant") == variant]  # fmt: skip
                    save(_lhs_figure(plt, runs, lhs, key, metrics), f"{slug}_lhs.png")
    return names


def difference_figure(
    plt: Any,
    rows: Sequence[Mapping[str, Any]],
    pairs: Sequence[Pair],
    columns: Sequence[tuple[str, str]],
    metric: str,
    statistics: Mapping[str, Any],
) -> Any:
    """Paired differences A − B of one metric: a panel per joint, a row per pair with data.

    In each row every sample's difference is a dot; the median is a circle (filled when
    p_Holm < alpha) on its BCa interval, a bar with end ticks; the zero line is solid. The
    pairs are named once, on the first panel's y axis, one line each.

    Args:
        plt: matplotlib.pyplot.
        rows: The table rows.
        pairs: The pairs to draw (those without any paired sample are left out).
        columns: (column, joint) of the metric's columns, one panel each.
        metric: The metric's name.
        statistics: The campaign statistics (its comparisons give the medians and intervals).

    Returns:
        The figure, or None when no pair has data.
    """
    values = {
        (pair, column): paired_values(_rows(rows, pair.a), _rows(rows, pair.b), column)
        for pair in pairs
        for column, _ in columns
    }
    pairs = [p for p in pairs if any(values[p, column][0].size for column, _ in columns)]
    if not pairs:
        return None
    intervals = {(c["scenario"], c["a"], c["b"], c["column"]): c for c in statistics["comparisons"]}
    figure, axes = plt.subplots(
        1, len(columns), figsize=(2.6 * len(columns) + 3.0, 0.42 * len(pairs) + 1.8),
        squeeze=False, sharey=True,
    )  # fmt: skip
    jitter = np.random.default_rng(0)
    for axis, (column, joint) in zip(axes[0], columns, strict=True):
        for index, pair in enumerate(pairs):
            a, b = values[pair, column]
            if not a.size:
                continue
            y = index + jitter.uniform(-0.2, 0.2, a.size)
            axis.plot(a - b, y, ".", color="0.6", markersize=4, gid="samples")
            found = intervals.get((pair.a.scenario, pair.a.label, pair.b.label, column))
            if found is None:
                continue
            low, high = (np.nan if v is None else v for v in found["ci"])
            axis.plot([low, high], [index, index], "|-", color="C0", lw=2, ms=9, gid="interval")
            axis.plot([found["median_difference"]], [index], "o", color="C0", ms=6,
                      mfc="C0" if found["significant"] else "white", gid="median")  # fmt: skip
        axis.axvline(0.0, color="k", linewidth=0.8)
        axis.set_title(joint)
        axis.set_xlabel(f"A − B [{UNITS.get(metric, '')}]")
        axis.locator_params(axis="x", nbins=4)
    axes[0][0].set_yticks(range(len(pairs)), [_pair_label(p) for p in pairs], fontsize=8)
    axes[0][0].set_ylim(len(pairs) - 0.5, -0.5)
    confidence, alpha = 100 * statistics["confidence"], statistics["alpha"]
    figure.suptitle(
        f"{pairs[0].a.scenario}, {metric}: paired differences A − B (dots: samples; circle and "
        f"bar: median and {confidence:g} % interval, filled: p_Holm < {alpha:g})",
        fontsize=9,
    )
    return figure


def _pair_label(pair: Pair) -> str:
    """A tick label: ``A − B`` (with the variant below), or ``A: later − earlier``."""
    if pair.kind == "variants":
        return f"{pair.a.plain}: {pair.a.variant} − {pair.b.variant}"
    text = f"{pair.a.plain} − {pair.b.plain}"
    return text if pair.a.variant is None else f"{text} [{pair.a.variant}]"


def _rows(rows: Sequence[Mapping[str, Any]], arm: Arm) -> list[Mapping[str, Any]]:
    return [row for row in rows if arm.holds(row)]


def _plain_arm(arm: Arm, designs: Sequence[str]) -> bool:
    """Whether an arm runs unswept or at the nominal point of a sweep."""
    return arm.point is None or designs[arm.point] == "nominal"


def _summary_arrays(
    arms: Sequence[Mapping[str, Any]], column: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Median, low and high of ``column`` in each arm's summary (NaN where absent)."""
    summary = [a["metrics"].get(column) for a in arms]

    def pick(get: Any) -> np.ndarray:
        return np.array([get(s) if s else np.nan for s in summary], dtype=float)

    return (
        pick(lambda s: s["median"]),
        pick(lambda s: np.nan if s["ci"][0] is None else s["ci"][0]),
        pick(lambda s: np.nan if s["ci"][1] is None else s["ci"][1]),
    )


def _sweep_figure(
    plt: Any,
    curve: Sequence[tuple[Any, Mapping[str, Any]]],
    nominal: Mapping[str, Any] | None,
    key: str,
    metrics: Sequence[tuple[str, str, str]],
) -> Any:
    """Each metric's median (and interval band) against the swept value, per joint.

    The nominal point's median, when there is one, is a dashed line.
    """
    names = list(dict.fromkeys(m for _, m, _ in metrics))
    figure, axes = plt.subplots(len(names), 1, figsize=(6.0, 2.4 * len(names)), squeeze=False)
    x = np.array([float(np.mean(value)) for value, _ in curve])
    order = np.argsort(x, kind="stable")
    arms = [arm for _, arm in curve]
    style = "o-" if np.unique(x).size == x.size else "o"
    for axis, metric in zip(axes[:, 0], names, strict=True):
        for column, _, joint in (m for m in metrics if m[1] == metric):
            median, low, high = _summary_arrays(arms, column)
            (line,) = axis.plot(x[order], median[order], style, label=joint, markersize=3)
            axis.fill_between(x[order], low[order], high[order], color=line.get_color(), alpha=0.2)
            if nominal is not None and nominal["metrics"].get(column):
                axis.axhline(nominal["metrics"][column]["median"], color=line.get_color(),
                             linestyle="--", linewidth=0.8)  # fmt: skip
        axis.set_ylabel(f"{metric} [{UNITS.get(metric, '')}]")
    axes[-1, 0].set_xlabel(key)
    axes[0, 0].legend(fontsize=7)
    return figure


def _lhs_figure(
    plt: Any,
    runs: Sequence[Mapping[str, Any]],
    values: Mapping[int, Any],
    key: str,
    metrics: Sequence[tuple[str, str, str]],
) -> Any:
    """Every Latin-hypercube run's metric against its value of ``key``, per joint."""
    names = list(dict.fromkeys(m for _, m, _ in metrics))
    figure, axes = plt.subplots(len(names), 1, figsize=(6.0, 2.4 * len(names)), squeeze=False)
    chosen = [r for r in runs if r.get("sweep_point") in values and r.get("status") == "ok"]
    x = np.array([float(values[r["sweep_point"]]) for r in chosen])
    for axis, metric in zip(axes[:, 0], names, strict=True):
        for column, _, joint in (m for m in metrics if m[1] == metric):
            y = np.array([np.nan if r.get(column) is None else r[column] for r in chosen], float)
            axis.plot(x, y, ".", label=joint, markersize=3)
        axis.set_ylabel(f"{metric} [{UNITS.get(metric, '')}]")
    axes[-1, 0].set_xlabel(f"{key} (Latin hypercube)")
    axes[0, 0].legend(fontsize=7)
    return figure
