"""``uvms reproduce``: the paper's experiments, our numbers beside the paper's, figures.

Runs both step sets (Tables 2, 3), the eq. 32 sinusoid (Table 4) and its control
voltages (Table 5) for the proposed controller (``asmc_pid_fat``), the comparison
method (``fat_zirkohi``, a reconstruction of [17]) and the baselines, each run
into its own run directory (:mod:`uvms_dyn.reproduce.experiments`), then prints and
writes (``report.md``) one table per paper table (:mod:`uvms_dyn.reproduce.tables`):
the paper's values beside ours, and the paper's "reduced by" percentages beside ours.
Figures in the manner of Figs. 3, 4 and 5 (:mod:`uvms_dyn.analysis.figures`), plus one
the paper could not draw: the true lumped uncertainty H beside the controller's Ĥ. The
report ends with the bound validation of every run (:mod:`uvms_dyn.analysis.bounds`).
The runs, their analyses, pages and the figures are jobs of one pool of worker processes
(:mod:`uvms_dyn.reproduce.pipeline`).

Nothing here is tuned to the paper: every parameter is the scenario file's and
the controller preset's, and the report says where our numbers differ.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from uvms_dyn.analysis import figures, summary
from uvms_dyn.errors import InputError
from uvms_dyn.experiment.atomic import new_directory
from uvms_dyn.experiment.record import RunRecord
from uvms_dyn.reproduce import pipeline
from uvms_dyn.reproduce.experiments import (
    COMPARISON,
    METHODS,
    PAPER_SCENARIOS,
    PROPOSED,
    Method,
    RunOutcome,
)
from uvms_dyn.reproduce.pipeline import FigureSpec
from uvms_dyn.reproduce.tables import TABLES, comparison_notes, table_markdown
from uvms_dyn.reproduce.vehicle import vehicle_markdown


def report_markdown(
    outcomes: Mapping[tuple[str, str], RunOutcome],
    methods: Sequence[Method],
    quick: bool,
    figure_names: Sequence[str],
) -> str:
    """The whole ``report.md`` but its bound-validation section (one row per run)."""
    scenarios = {o.scenario: o for o in outcomes.values() if o.record is not None}
    lines = [
        "# uvms reproduce: Yang et al. 2020, Section 4, in simulation",
        "",
        "Proposed controller `asmc_pid_fat` (eqs. 13, 18-20), comparison `fat_zirkohi` (a "
        "RECONSTRUCTION of [17], whose text is not available), baselines "
        + ", ".join(f"`{m.label}`" for m in methods if m.controller not in (PROPOSED, COMPARISON))
        + ". The proposed and comparison methods run twice: with the paper's literal gains "
        "(preset `paper`) and with the `sim` preset tuned for the shipped arm by "
        "`benchmarks/tune_presets.py` on scenarios other than the paper's. "
        "Paper numbers are pool experiments on the real arm; ours are simulations of the "
        "shipped arm model. Nothing was tuned to match the paper; every parameter is in the "
        "scenario files and controller presets recorded in each run's `scenario.toml`.",
        "",
    ]
    fitted = sorted(
        {m.preset for m in methods if m.controller == PROPOSED and m.preset not in ("paper", "sim")}
    )
    if fitted:
        lines += [
            f"Also run: both methods with the preset(s) {', '.join(f'`{p}`' for p in fitted)}, "
            "the literal gains with the reading fitted together with the calibrated arm "
            "(`uvms calibrate`, docs/calibration.md); that fit used Tables 4 and 5 of the "
            "proposed method only, so Tables 2, 3 and every [17] column are held out.",
            "",
        ]
    if quick:
        lines += ["**QUICK MODE: shortened runs, a smoke test; these are not results.**", ""]
    lines.append("Runs:")
    lines.append("")
    for (scenario, label), outcome in sorted(outcomes.items()):
        status = "completed" if outcome.error is None else f"diverged ({outcome.error})"
        preset = "" if outcome.record is None else outcome.record.provenance.get("preset", "")
        lines.append(f"- `{scenario}` / `{label}` (preset `{preset}`): {status}")
    lines.append("")
    for name, outcome in scenarios.items():
        if outcome.record is not None:
            scenario = outcome.record.scenario
            simulation = scenario.get("simulation", {})
            lines.append(
                f"- `{name}`: duration {simulation.get('duration')} s, plant step "
                f"{simulation.get('plant_step')} s, controller period "
                f"{simulation.get('control_period')} s (SDDCV is per controller sample), "
                f"metric window {scenario.get('metrics', {}).get('window')} s, actuator "
                f"`{scenario.get('actuator', {}).get('model')}`"
            )
    lines.append("")
    for spec in TABLES:
        lines.append(table_markdown(spec, outcomes, methods))
    lines += ["## Agreement with the paper's claims", ""]
    lines += [f"- {note}" for note in comparison_notes(outcomes, methods)]
    lines.append("")
    if figure_names:
        lines += ["## Figures", ""]
        lines += [f"![{name}]({name})" for name in figure_names]
        lines.append("")
    return "\n".join(lines)


def figure_specs(methods: Sequence[Method]) -> list[FigureSpec]:
    """Figures in the manner of Figs. 3-5 and the H/Ĥ comparison, in the report's order.

    One set per preset run by both the proposed and the comparison method, named
    ``fig3a_step1_<preset>.png`` … (drawn by :func:`draw_figure`).
    """
    specs = []
    for m in methods:
        if m.controller != PROPOSED or Method(COMPARISON, m.preset) not in methods:
            continue
        labels = (m.label, Method(COMPARISON, m.preset).label)
        suffix = m.preset or "default"
        specs += [
            FigureSpec(f"fig3a_step1_{suffix}.png", "step", "paper_step1", labels),
            FigureSpec(f"fig3b_step2_{suffix}.png", "step", "paper_step2", labels),
            FigureSpec(f"fig4_sine_{suffix}.png", "sine", "paper_sine", labels),
            FigureSpec(f"fig5_voltage_{suffix}.png", "voltage", "paper_sine", labels),
            FigureSpec(f"uncertainty_sine_{suffix}.png", "uncertainty", "paper_sine", labels),
        ]
    return specs


def draw_figure(figure: FigureSpec, runs: list[tuple[str, RunRecord]], folder: Path) -> bool:
    """Draw one figure of :func:`figure_specs` into ``folder``; return whether it was drawn.

    Args:
        figure: What to draw.
        runs: (label, record) of its runs that have a record (partial, diverged runs are
            drawn up to their end).
        folder: The report folder.

    Returns:
        False when there is nothing to draw: no run, or for the H/Ĥ comparison a first run
        without a finite Ĥ.
    """
    if not runs:
        return False
    path = folder / figure.name
    if figure.kind == "step":
        figures.step_responses(runs, path, f"Step response ({figure.scenario}), cf. Fig. 3")
    elif figure.kind == "sine":
        figures.sine_tracking(runs, path, f"Sinusoid tracking ({figure.scenario}), cf. Fig. 4")
    elif figure.kind == "voltage":
        figures.control_voltages(runs, path, f"Control voltages ({figure.scenario}), cf. Fig. 5")
    else:
        label, record = runs[0]
        if not np.isfinite(record.H_hat).all():
            return False
        title = f"Lumped uncertainty H vs the estimate Ĥ, {label}, {figure.scenario}"
        figures.uncertainty_estimate(record, path, title)
    return True


# --------------------------------------------------------------------------- the command


def reproduce(
    out: str | Path,
    quick: bool = False,
    force: bool = False,
    methods: Sequence[Method] = METHODS,
    progress: bool | None = None,
    log: Callable[[str], None] = print,
    jobs: int | None = None,
    overrides: Sequence[str] = (),
    fixed_overrides: Sequence[str] | None = None,
    vehicle: str | None = None,
    bound_figures: bool = False,
) -> tuple[str, dict[tuple[str, str], RunOutcome]]:
    """Run the paper's experiments and write ``out/report.md``, the figures and every run.

    The report ends with the bound validation of every run (true H against Ĥ and ρ̂,
    details in ``out/bounds/``: each run's ``bounds.json``, and its figures with
    ``bound_figures``).

    The runs of :data:`PAGE_METHODS` also get a standalone playback page,
    ``<scenario>/<method>/playback.html``. The folder is built in a temporary sibling and
    moved into place at the end; the returned records' paths point into the final folder.

    Args:
        out: The new report folder.
        quick: Short runs (a smoke test of the whole pipeline).
        force: Replace an existing folder.
        methods: Controllers and presets.
        progress: Progress lines on stderr.
        jobs: Worker processes; default one per CPU core (at most 4).
        log: Where progress lines and the tables go.
        overrides: ``key=value`` overrides of every paper scenario (``--arm``: ``arm.urdf``;
            ``--vehicle``: ``base.vehicle``).
        fixed_overrides: With a vehicle: the overrides of the same runs on the fixed base,
            run too (into ``fixed_base/``) and set beside the vehicle's
            (:mod:`uvms_dyn.reproduce.vehicle`); None without.
        vehicle: The vehicle's name, for the report (with ``fixed_overrides``).
        bound_figures: Also draw every run's bound figures into ``out/bounds/`` (about half
            the CPU time; ``uvms bounds RUN_DIR`` draws one run's).

    Returns:
        (report markdown, outcomes).

    Raises:
        RunRecordError: ``out`` exists and ``force`` is false.
        InputError: ``jobs`` < 1.
    """
    target = Path(out)
    workers = min(4, os.cpu_count() or 1) if jobs is None else jobs
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"jobs: expected an integer >= 1 (worker processes), got {jobs!r}")
    with new_directory(target, force) as staging:
        results, figure_names = pipeline.execute(
            staging,
            [(name, method) for name in PAPER_SCENARIOS for method in methods],
            figure_specs(methods),
            draw_figure,
            quick,
            overrides,
            workers,
            progress,
            lambda line: log(line.replace(str(staging), str(target))),
            bound_figures,
        )
        outcomes = {key: result.outcome for key, result in results.items()}
        text = report_markdown(outcomes, methods, quick, figure_names)
        if fixed_overrides is not None:
            log("  the same on the fixed base:")
            fixed, _ = pipeline.execute(
                staging / "fixed_base",
                [(name, method) for name in PAPER_SCENARIOS for method in methods],
                (), draw_figure, quick, fixed_overrides, workers, progress,
                lambda line: log(line.replace(str(staging), str(target))), bound_figures,
            )  # fmt: skip
            text += "\n" + vehicle_markdown(
                outcomes, {key: result.outcome for key, result in fixed.items()},
                {key: result.share for key, result in results.items()}, methods,
                vehicle or "the vehicle",
            )  # fmt: skip
        rows = [results[key].row for key in sorted(results) if results[key].row is not None]
        text += "\n" + summary.bounds_markdown(rows)
        (staging / "report.md").write_text(text)
    moved = {
        key: dataclasses.replace(
            outcome,
            record=dataclasses.replace(outcome.record, path=target / key[0] / key[1]),
        )
        if outcome.record is not None
        else outcome
        for key, outcome in outcomes.items()
    }
    return text, moved
