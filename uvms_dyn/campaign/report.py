"""A campaign's report: ``statistics.json`` and ``report.md``, which links its figures.

The report answers the campaign's claims (:mod:`uvms_dyn.campaign.claims`) first (in every
variant, and how each changes between variants), then lists every paired comparison, every
interaction of a campaign with variants and, for a Latin-hypercube sweep, the significant rank
correlations. The figures it links are :mod:`uvms_dyn.campaign.figures`'.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uvms_dyn.campaign.campaign import Campaign
from uvms_dyn.campaign.evaluation import UNITS, VEHICLE_UNITS
from uvms_dyn.campaign.figures import FIGURES
from uvms_dyn.campaign.plan import Arm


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
