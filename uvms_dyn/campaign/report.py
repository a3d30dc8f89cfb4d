"""A campaign's report: ``statistics.json``, ``report.md`` and its figures (matplotlib, PNG).

The report answers the campaign's claims (:mod:`uvms_dyn.campaign.claims`) first (in every
variant, and how each changes between variants), then lists every paired comparison, every
interaction of a campaign with variants and, for a Latin-hypercube sweep, the significant rank
correlations. Figures: per scenario and metric, the paired differences A − B of every
compared pair of unswept (or nominal) arms, per joint (:func:`difference_figure`: a row per
pair, each sample a dot, the median on its 95 % interval); for a sweep, per scenario, swept
controller and swept key, every metric's median over the samples against the one-at-a-time
or grid values (a list value: its mean), per joint, with its 95 % interval as a band and the
nominal point's median dashed, and every Latin-hypercube run against its value.
"""

from __future__ import annotations

import itertools
import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uvms_dyn.campaign.campaign import Campaign
from uvms_dyn.campaign.evaluation import UNITS, VEHICLE_UNITS
from uvms_dyn.campaign.plan import Arm, Pair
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
        f"- Oracle model: {campaign.oracle_model}; duration: {_durations(campaign)}",
    ]
    if campaign.variants:
        lines.append(
            "- Variants: "
            + "; ".join(f"{v.name} (`{' '.join(v.overrides)}`)" for v in campaign.variants)
        )
    if campaign.metrics:
        lines.append(f"- Metrics tested: {', '.join(campaign.metrics)}")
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
    if points and campaign.sweep is not None:
        lines += _sweep_table(campaign.sweep.keys, campaign.sweep.designs(), points)
    if statistics.get("claims"):
        lines += _claims_section(statistics)
    if statistics.get("claim_interactions"):
        lines += _claim_changes_section(statistics)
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
        unit = UNITS.get(c["metric"], "")
        star = " *" if c["significant"] else ""
        lines.append(
            f"| {c['scenario']} | {c['a']} | {c['b']} | {c['metric']} [{unit}] | {c['joint']} "
            f"| {c['n']} | {_number(c['median_difference'])} {_interval(c['ci'])} "
            f"| {_number(c['reduced_by'])} {_interval(c['reduced_by_ci'])} "
            f"| {100 * c['win_rate']:.0f} % | {_number(c['p_value'])} "
            f"| {_number(c['p_holm'])}{star} |"
        )
    if statistics.get("interactions"):
        lines += _interactions_section(statistics)
    if statistics.get("correlations") is not None:
        lines += _correlations_section(statistics["correlations"], statistics["alpha"])
    if figures:
        lines += ["", "## Figures", ""]
        lines += [f"![{name}]({FIGURES}/{name})" for name in figures]
    return "\n".join(lines) + "\n"


def _durations(campaign: Campaign) -> str:
    """The campaign's duration as text: seconds, seconds by scenario, or the scenarios' own."""
    if isinstance(campaign.duration, Mapping):
        given = ", ".join(f"{name} {seconds:g} s" for name, seconds in campaign.duration.items())
        return f"{given} (the others their own)"
    return f"{campaign.duration:g} s" if campaign.duration is not None else "the scenarios'"


def _value(value: Any) -> str:
    """A swept value as text: a float to 4 significant digits, anything else as it is."""
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _sweep_table(
    keys: Sequence[str], designs: Sequence[str], points: Sequence[Mapping[str, Any]]
) -> list[str]:
    """The sweep points as a table: design and the value of each key (– where not set)."""
    lines = ["", "## Sweep points", "", "| point | design | " + " | ".join(keys) + " |"]
    lines.append("|---" * (len(keys) + 2) + "|")
    for index, (design, point) in enumerate(zip(designs, points, strict=True)):
        cells = [_value(point[key]) if key in point else "–" for key in keys]
        lines.append(f"| {index} | {design} | " + " | ".join(cells) + " |")
    return lines


def _claims_section(statistics: Mapping[str, Any]) -> list[str]:
    """Per claim of the paper: its verdict per metric and joint, with the numbers."""
    alpha = statistics["alpha"]
    lines = [
        "",
        "## Claims of the paper",
        "",
        f"A claim holds when the Holm-corrected p < {alpha:g} and the whole "
        f"{100 * statistics['confidence']:g} % BCa interval of the median difference A − B lies "
        "below 0; it is reversed when both hold the other way, and not shown otherwise. "
        '"paper" is the reduction the paper reports in that table.',
    ]
    for claim in statistics["claims"]:
        where = ""
        if claim.get("variant") is not None:
            where = f" (variant {claim['variant']})"
        if claim.get("controller") is not None:
            where = f" ({claim['controller']})"
        lines += [
            "",
            f"### {claim['source']}, {claim['scenario']}: {claim['lower']} lower than "
            f"{claim['than']}{where}",
            "",
        ]
        for metric, counts in claim["summary"].items():
            shown = ", ".join(f"{name} on {k}" for name, k in counts.items() if k)
            lines.append(f"- **{metric}** ({_parts(metric, counts)}): {shown}")
        lines += [
            "",
            "| metric | joint | verdict | n | median A − B [CI] | reduced by % [CI] | paper % "
            "| p_Holm |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in claim["results"]:
            unit = UNITS.get(r["metric"], "")
            if r["n"] == 0:
                lines.append(f"| {r['metric']} [{unit}] | {r['joint']} | no data | 0 | | | | |")
                continue
            lines.append(
                f"| {r['metric']} [{unit}] | {r['joint']} | **{r['verdict']}** | {r['n']} "
                f"| {_number(r['median_difference'])} {_interval(r['ci'])} "
                f"| {_number(r['reduced_by'])} {_interval(r['reduced_by_ci'])} "
                f"| {_number(r['paper_reduced_by'], 4)} | {_number(r['p_holm'])} |"
            )
    return lines


def _parts(metric: str, counts: Mapping[str, int]) -> str:
    """What a claim's metric was judged on: ``the vehicle`` or ``n joints``."""
    return "the vehicle" if metric in VEHICLE_UNITS else f"{sum(counts.values())} joints"


def _claim_changes_section(statistics: Mapping[str, Any]) -> list[str]:
    """Per claim and pair of variants: how A − B changes, per metric and joint."""
    lines = [
        "",
        "## How the claims change between variants",
        "",
        "The interaction: per sample, A − B in the later variant minus A − B in the earlier, "
        f"its median with the {100 * statistics['confidence']:g} % BCa interval; "
        f"**stronger** when p_Holm < {statistics['alpha']:g} and the interval lies below 0 "
        "(A's lead grows in the later variant), **weaker** when above, not shown otherwise.",
    ]
    for claim in statistics["claim_interactions"]:
        lines += [
            "",
            f"### {claim['source']}, {claim['scenario']}: {claim['lower']} lower than "
            f"{claim['than']}, {claim['variant']} against {claim['reference']}",
            "",
        ]
        for metric, counts in claim["summary"].items():
            shown = ", ".join(f"{name} on {k}" for name, k in counts.items() if k)
            lines.append(f"- **{metric}** ({_parts(metric, counts)}): {shown}")
        lines += [
            "",
            f"| metric | joint | verdict | n | A − B in {claim['reference']} | A − B in "
            f"{claim['variant']} | change [CI] | p_Holm |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in claim["results"]:
            unit = UNITS.get(r["metric"], "")
            if r["n"] == 0:
                lines.append(f"| {r['metric']} [{unit}] | {r['joint']} | no data | 0 | | | | |")
                continue
            lines.append(
                f"| {r['metric']} [{unit}] | {r['joint']} | **{r['verdict']}** | {r['n']} "
                f"| {_number(r['median_reference'])} | {_number(r['median_variant'])} "
                f"| {_number(r['median_difference'])} {_interval(r['ci'])} "
                f"| {_number(r['p_holm'])} |"
            )
    return lines


def _interactions_section(statistics: Mapping[str, Any]) -> list[str]:
    """Every interaction: what a later variant changes in each pair's A − B."""
    lines = [
        "",
        "## Interactions between variants",
        "",
        "Per sample, A − B in the variant minus A − B in the reference variant (a sample enters "
        "when all four runs ran ok); medians with BCa intervals; p is the one-sample Wilcoxon "
        "signed-rank test of these differences, in the same Holm family as the comparisons; "
        f"* marks p_Holm < {statistics['alpha']:g}.",
        "",
        "| scenario | A | B | variant − reference | metric | joint | n | A − B ref. "
        "| A − B var. | change [CI] | p | p_Holm |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in statistics["interactions"]:
        unit = UNITS.get(c["metric"], "")
        star = " *" if c["significant"] else ""
        lines.append(
            f"| {c['scenario']} | {c['a']} | {c['b']} | {c['variant']} − {c['reference']} "
            f"| {c['metric']} [{unit}] | {c['joint']} | {c['n']} "
            f"| {_number(c['median_reference'])} | {_number(c['median_variant'])} "
            f"| {_number(c['median_difference'])} {_interval(c['ci'])} "
            f"| {_number(c['p_value'])} | {_number(c['p_holm'])}{star} |"
        )
    return lines


def _correlations_section(correlations: Sequence[Mapping[str, Any]], alpha: float) -> list[str]:
    """The Latin-hypercube rank correlations with p_Holm < alpha, strongest first."""
    significant = sorted(
        (c for c in correlations if c["significant"]), key=lambda c: -abs(c["rho"])
    )
    lines = [
        "",
        "## Rank correlations over the Latin hypercube",
        "",
        f"Spearman's ρ of each metric with each swept value over every run at the "
        f"Latin-hypercube points (all samples), Holm-corrected across these "
        f"{len(correlations)} tests; {len(significant)} have p_Holm < {alpha:g} (listed, "
        "strongest first; all in statistics.json).",
        "",
        "| scenario | controller | key | metric | joint | n | ρ | p_Holm |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in significant:
        unit = UNITS.get(c["metric"], "")
        arm = Arm(c["scenario"], c["controller"], None, c["variant"]).label
        lines.append(
            f"| {c['scenario']} | {arm} "
            f"| `{c['key']}` | {c['metric']} [{unit}] "
            f"| {c['joint']} | {c['n']} | {c['rho']:+.2f} | {_number(c['p_holm'])} |"
        )
    return lines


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
