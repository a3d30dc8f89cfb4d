"""The calibration report (``DIR/report.md``): screening, fit, held out, identifiability, cost.

Pure text from the full result (:func:`uvms_dyn.calibrate.run.run_calibration`), so a
stored result can be reported again without running anything.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any


def _number(value: Any, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    if isinstance(value, float):
        magnitude = abs(value)
        if magnitude != 0.0 and (magnitude < 1e-3 or magnitude >= 1e4):
            return f"{value:.{digits - 1}e}"
        return f"{value:.{digits}g}" if magnitude < 1.0 else f"{value:.{digits}f}"
    return str(value)


def ratio_table(table: Mapping[str, Any], joints: Sequence[str]) -> list[str]:
    """A table of ours / paper / ratio per metric (rows) and joint (columns)."""
    lines = [
        "| metric | " + " | ".join(joints) + " |",
        "|---" * (len(joints) + 1) + "|",
    ]
    by_metric: dict[tuple[str, str], dict[str, Mapping[str, Any]]] = {}
    for entry in table["entries"]:
        by_metric.setdefault((entry["table"], entry["title"]), {})[entry["joint"]] = entry
    for (key, title), entries in by_metric.items():
        unit = next(iter(entries.values()))["unit"]
        cells = []
        for joint in joints:
            e = entries[joint]
            mark = "" if e["within"] else " ✗"
            cells.append(
                f"{_number(e['ours'])} / {_number(e['paper'])} = {_number(e['ratio'], 2)}{mark}"
            )
        lines.append(f"| {key} {title} [{unit}] | " + " | ".join(cells) + " |")
    low, high = table["band"]
    lines += [
        "",
        f"Cells: ours / paper = ratio; ✗ outside [{low:g}, {high:g}]. "
        f"{table['within']} of {table['count']} within.",
    ]
    return lines


def setting_lines(setting: Mapping[str, Any], joints: Sequence[str]) -> list[str]:
    """The fitted values: per-joint actuator parameters, shared ones, the reading."""
    names = list(next(iter(setting["joints"].values())))
    lines = ["| parameter | " + " | ".join(joints) + " |", "|---" * (len(joints) + 1) + "|"]
    for name in names:
        cells = [_number(setting["joints"][joint][name], 4) for joint in joints]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines.append("")
    for group in ("shared", "scales", "reading"):
        for key, value in setting.get(group, {}).items():
            lines.append(f"- {key} = {_number(value, 4) if isinstance(value, float) else value}")
    return lines


def report_markdown(result: Mapping[str, Any]) -> str:
    """The whole report of a full result."""
    joints = result["joints"]
    screening = result["screening"]
    best = result["best"]
    validation = result["validation"]
    timing = result["timing"]
    evaluations = result["evaluations"]
    lines = [
        f"# Calibration `{result['name']}`",
        "",
        f"Command: `{result.get('command', '')}`; revision "
        f"`{result.get('provenance', {}).get('git_revision', '')}`.",
        "",
        "## Screening: the literal law on the family",
        "",
        f"{screening['samples']} Latin-hypercube runs of the literal gains over the plant, "
        f"sensor, Ts and reading family; smooth = voltage SD <= {screening['limits']['sd']}x "
        f"and SDDCV <= {screening['limits']['sddcv']}x the paper's on every joint.",
        "",
        f"- statuses: {screening['statuses']}",
        f"- runs smooth on every joint: {screening['smooth_runs']}",
        f"- fraction smooth per joint: {_dict(screening['smooth_fraction_per_joint'])}",
        f"- smallest SD ratio per joint: {_dict(screening['sd_ratio_min_per_joint'])}",
        f"- median SD ratio per joint: {_dict(screening['sd_ratio_median_per_joint'])}",
        f"- smallest SDDCV ratio per joint: {_dict(screening['sddcv_ratio_min_per_joint'])}",
        f"- median SDDCV ratio per joint: {_dict(screening['sddcv_ratio_median_per_joint'])}",
        f"- closest run, worst ratio over its limit: "
        f"{_number(screening['closest_run_worst_ratio_over_limit'])}",
        f"- departure (scales on λ1, λ2) fitted: **{result['departure']}**",
        "",
        "## Fit (Table 4 and Table 5, proposed method)",
        "",
        f"Best objective Σr² = {best['objective']:.4f} (per joint "
        f"{_dict(best['objectives'])}).",
        "",
        *ratio_table(validation["fit"], joints),
        "",
        "Fitted values:",
        "",
        *setting_lines(best["setting"], joints),
        "",
        "## Held out (never in the objective)",
        "",
    ]
    for label, table in validation["held_out"].items():
        lines += [f"### {label} vs the paper's {table['side']} column", ""]
        lines += [*ratio_table(table, joints), ""]
    lines += [
        f"Held-out step numbers of the proposed method within a factor 2: "
        f"{validation['held_out_steps_within']} of {validation['held_out_steps_count']}.",
        "",
        "## Identifiability",
        "",
        "Restarts (objective, evaluations):",
        "",
    ]
    lines += [
        f"- {r['label']} (seed {r['seed']}): {r['objective']:.4f}, {r['evaluations']} runs"
        for r in result["restarts"]
    ]
    lines += ["", "Spread of each parameter over the restarts' best runs:", ""]
    lines += ["| parameter | values | median | (max − min)/median |", "|---|---|---|---|"]
    for key, entry in result["spread"].items():
        if isinstance(entry, dict):
            values = ", ".join(_number(v, 3) for v in entry["values"])
            lines.append(
                f"| {key} | {values} | {_number(entry['median'], 3)} | "
                f"{_number(entry['relative_spread'], 2)} |"
            )
    lines += ["", "Profiles (objective along each parameter, the others at the best run):", ""]
    lines += ["| parameter | rise of Σr² over the box | width within +0.5 (unit) | verdict |"]
    lines += ["|---|---|---|---|"]
    for key, entry in result["profiles"].items():
        if isinstance(entry, dict):
            lines.append(
                f"| {key} | {_number(entry['rise'], 3)} | {_number(entry['width_unit'], 2)} | "
                f"{entry['verdict']} |"
            )
    lines += ["", "Strongest correlations (final σ²C of the best restart):", ""]
    lines += [
        f"- {c['block']}: {c['pair'][0]} ~ {c['pair'][1]}: {c['correlation']:+.2f}"
        for c in result["correlations"]
    ]
    if result["discrete"]:
        lines += ["", "Discrete search (one reading option changed at the best run):", ""]
        lines += [
            f"- {d['option']} = {d['choice']}: {d['objective']:.4f}"
            + (" (adopted)" if d["adopted"] else "")
            for d in result["discrete"]
        ]
    lines += [
        "",
        "## Cost",
        "",
        f"- evaluations: {evaluations['total']} asked ({evaluations['simulated']} simulated "
        f"in this call; screening {evaluations['screening']}, fit {evaluations['fit']})",
        f"- fit (restarts and discrete search): {timing['fit_seconds'] / 60.0:.1f} min; "
        f"everything: {timing['total_seconds'] / 60.0:.1f} min, on "
        f"{result.get('provenance', {}).get('jobs', '?')} worker(s)",
        "",
    ]
    return "\n".join(lines)


def _dict(mapping: Mapping[str, Any]) -> str:
    return ", ".join(f"{k} {_number(v)}" for k, v in mapping.items())
