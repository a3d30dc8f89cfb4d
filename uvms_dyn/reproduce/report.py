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
from uvms_dyn.analysis.bounds import analyse
from uvms_dyn.analysis.output import write_bounds_files
from uvms_dyn.errors import InputError, RunRecordError
from uvms_dyn.experiment.atomic import new_directory
from uvms_dyn.experiment.record import RunRecord
from uvms_dyn.reproduce.experiments import (
    COMPARISON,
    METHODS,
    PAGE_METHODS,
    PROPOSED,
    Method,
    RunOutcome,
    run_experiments,
)
from uvms_dyn.reproduce.tables import TABLES, comparison_notes, table_markdown
from uvms_dyn.viz.playback import playback_page


def report_markdown(
    outcomes: Mapping[tuple[str, str], RunOutcome],
    methods: Sequence[Method],
    quick: bool,
    figure_names: Sequence[str],
) -> str:
    """The whole ``report.md`` but its bound-validation section (:func:`bounds_section`)."""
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


def write_figures(
    outcomes: Mapping[tuple[str, str], RunOutcome], methods: Sequence[Method], folder: Path
) -> list[str]:
    """Figures in the manner of Figs. 3-5 and the H/Ĥ comparison; returns the file names.

    One set per preset run by both the proposed and the comparison method, named
    ``fig3a_step1_<preset>.png`` …; partial (diverged) runs are drawn up to their end.
    """
    names: list[str] = []
    presets = [
        m.preset
        for m in methods
        if m.controller == PROPOSED and Method(COMPARISON, m.preset) in methods
    ]
    for preset in presets:
        pair = (Method(PROPOSED, preset), Method(COMPARISON, preset))
        names += _figure_set(outcomes, pair, folder, preset or "default")
    return names


def _figure_set(
    outcomes: Mapping[tuple[str, str], RunOutcome],
    pair: tuple[Method, Method],
    folder: Path,
    suffix: str,
) -> list[str]:
    """The figures of one (proposed, comparison) pair of methods; returns the file names."""
    names: list[str] = []

    def runs(scenario: str) -> list[tuple[str, RunRecord]]:
        found = [(m.label, outcomes.get((scenario, m.label))) for m in pair]
        return [(label, o.record) for label, o in found if o is not None and o.record is not None]

    for scenario, stem in (("paper_step1", "fig3a_step1"), ("paper_step2", "fig3b_step2")):
        step = runs(scenario)
        if step:
            name = f"{stem}_{suffix}.png"
            figures.step_responses(step, folder / name, f"Step response ({scenario}), cf. Fig. 3")
            names.append(name)
    sine = runs("paper_sine")
    if not sine:
        return names
    name = f"fig4_sine_{suffix}.png"
    figures.sine_tracking(sine, folder / name, "Sinusoid tracking (eq. 32), cf. Fig. 4")
    names.append(name)
    name = f"fig5_voltage_{suffix}.png"
    figures.control_voltages(sine, folder / name, "cf. Fig. 5")
    names.append(name)
    label, proposed = sine[0]
    if np.isfinite(proposed.H_hat).all():
        name = f"uncertainty_sine_{suffix}.png"
        title = f"Lumped uncertainty H vs the estimate Ĥ, {label}, paper_sine"
        figures.uncertainty_estimate(proposed, folder / name, title)
        names.append(name)
    return names


def bounds_section(outcomes: Mapping[tuple[str, str], RunOutcome], folder: Path) -> str:
    """The bound-validation section of the report (markdown), one table row per run.

    Analyses every run of ``outcomes`` that holds a record (a diverged run: its samples
    up to the divergence) and writes its ``bounds.json`` and figures into
    ``folder/bounds/<scenario>/<label>/``.
    """
    rows = []
    for (scenario, label), outcome in sorted(outcomes.items()):
        if outcome.record is None:
            continue
        try:
            analysis = analyse(outcome.record)
        except (InputError, RunRecordError) as exc:
            rows.append(summary.unanalysed_row(scenario, label, str(exc)))
            continue
        target = folder / "bounds" / scenario / label
        target.mkdir(parents=True, exist_ok=True)
        write_bounds_files(analysis, target)
        rows.append(summary.bounds_row(scenario, label, analysis, bool(outcome.error)))
    return summary.bounds_markdown(rows)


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
) -> tuple[str, dict[tuple[str, str], RunOutcome]]:
    """Run the paper's experiments and write ``out/report.md``, the figures and every run.

    The report ends with the bound validation of every run (true H against Ĥ and ρ̂,
    :func:`bounds_section`, details in ``out/bounds/``).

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
        overrides: ``key=value`` overrides of every paper scenario (``--arm``: ``arm.urdf``).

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
        outcomes = run_experiments(staging, methods, quick, progress, log, workers, overrides)
        for (name, label), outcome in outcomes.items():
            if outcome.method in PAGE_METHODS and outcome.record is not None:
                page = playback_page(staging / name / label)
                log(f"  {name:<12} {label:<22} {page.replace(str(staging), str(target))}")
        figure_names = write_figures(outcomes, methods, staging)
        text = report_markdown(outcomes, methods, quick, figure_names)
        text += "\n" + bounds_section(outcomes, staging)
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
