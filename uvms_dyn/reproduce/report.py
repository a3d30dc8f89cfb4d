"""``uvms reproduce``: the paper's experiments, our numbers beside the paper's, figures.

Runs both step sets (Tables 2, 3), the eq. 32 sinusoid (Table 4) and its control
voltages (Table 5) for the proposed controller (``asmc_pid_fat``), the comparison
method (``fat_zirkohi``, a reconstruction of [17]) and the baselines, each run
into its own run directory, then prints and writes (``report.md``) one table per
paper table: the paper's values beside ours, and the paper's "reduced by"
percentages beside ours, 100·(comparison − proposed)/comparison. Figures in the
manner of Figs. 3, 4 and 5 (matplotlib, Agg backend, PNG), plus one the paper
could not draw: the true lumped uncertainty H beside the controller's Ĥ.

Nothing here is tuned to the paper: every parameter is the scenario file's and
the controller preset's, and the report says where our numbers differ.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uvms_dyn.analysis.bounds import report_section
from uvms_dyn.errors import InputError, SimulationDiverged, ViewerError
from uvms_dyn.metrics import reduced_by
from uvms_dyn.paper import paper_data
from uvms_dyn.experiment.scenario import Scenario, load_scenario, with_duration
from uvms_dyn.experiment.record import RunRecord, new_directory, write_run

PROPOSED = "asmc_pid_fat"
COMPARISON = "fat_zirkohi"
QUICK_DURATIONS = {"step": 2.0, "sine": 3.0}
"""Simulated seconds per run of ``uvms reproduce --quick`` (a smoke test, not results)."""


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
            ("lag_time", "lag_time_s", "Motion lag time", "s"),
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


@dataclass(frozen=True)
class Method:
    """A controller with a parameter preset.

    Attributes:
        controller: Controller name.
        preset: Preset name, or None for the controller's default.
    """

    controller: str
    preset: str | None = None

    @property
    def label(self) -> str:
        """``controller`` or ``controller-preset``: the run folder and table label."""
        return self.controller if self.preset is None else f"{self.controller}-{self.preset}"


METHODS = (
    Method(PROPOSED, "paper"),
    Method(PROPOSED, "sim"),
    Method(COMPARISON, "paper"),
    Method(COMPARISON, "sim"),
    Method("pid"),
    Method("smc"),
    Method("computed_torque"),
)
"""What ``uvms reproduce`` runs: the proposed and comparison methods with the paper's literal
gains and with the documented "sim" preset, and the baselines with their defaults."""

PAGE_METHODS = (Method(PROPOSED, "sim"), Method(COMPARISON, "sim"))
"""Runs of ``uvms reproduce`` that get a standalone playback page (a few MB each)."""


def playback_page(run_dir: Path) -> str:
    """Write ``run_dir/playback.html``, a page that replays the run offline; say what happened.

    A viewer failure (e.g. meshcat missing) is reported in the returned line and the run
    directory is kept as it is.

    Returns:
        One line for the log: the page's path, or why there is none.
    """
    from uvms_dyn.viz import write_run_html

    try:
        return f"playback page {write_run_html(run_dir, run_dir / 'playback.html')}"
    except ViewerError as exc:
        return f"no playback page ({exc})"


@dataclass(frozen=True)
class RunOutcome:
    """One method on one scenario.

    Attributes:
        scenario: Scenario name.
        method: The controller and preset.
        record: The run record (partial when diverged).
        error: The divergence message, or None.
    """

    scenario: str
    method: Method
    record: RunRecord | None
    error: str | None

    @property
    def metrics(self) -> Mapping[str, Any]:
        """The run's metrics (empty when diverged)."""
        return {} if self.record is None or self.error else self.record.metrics


PAPER_SCENARIOS = ("paper_step1", "paper_step2", "paper_sine")


def _run_one(
    scenario_name: str, method: Method, quick: bool, progress: bool | None
) -> tuple[RunRecord | None, str | None]:
    """Run one method on one paper scenario (a worker job: plain, picklable arguments)."""
    from uvms_dyn.experiment.simulate import simulate

    scenario = paper_scenario(scenario_name, quick)
    try:
        return simulate(scenario, method.controller, preset=method.preset, progress=progress), None
    except SimulationDiverged as exc:
        return exc.record, str(exc)


def run_experiments(
    out: Path,
    methods: Sequence[Method] = METHODS,
    quick: bool = False,
    progress: bool | None = None,
    log: Callable[[str], None] = print,
    jobs: int = 1,
) -> dict[tuple[str, str], RunOutcome]:
    """Run every paper scenario with every method, one run directory each.

    Args:
        out: Folder for the runs: ``out/<scenario>/<method label>/``.
        methods: Controllers and presets.
        quick: Shorten every run to :data:`QUICK_DURATIONS` (a smoke test).
        progress: Progress lines (see :func:`uvms_dyn.experiment.simulate.simulate`); off with jobs > 1.
        log: Where one line per run goes.
        jobs: Worker processes (1: run in this process). Each run is deterministic, so
            the results do not depend on it.

    Returns:
        (scenario name, method label) → outcome, in scenario then method order.
    """
    tasks = [(name, method) for name in PAPER_SCENARIOS for method in methods]
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = [pool.submit(_run_one, name, m, quick, False) for name, m in tasks]
            results = [future.result() for future in futures]
    else:
        results = [_run_one(name, method, quick, progress) for name, method in tasks]
    outcomes: dict[tuple[str, str], RunOutcome] = {}
    for (name, method), (record, error) in zip(tasks, results, strict=True):
        if record is not None:
            record = write_run(record, out / name / method.label)
        status = "ok" if error is None else f"DIVERGED: {error}"
        log(f"  {name:<12} {method.label:<22} {status}")
        outcomes[(name, method.label)] = RunOutcome(name, method, record, error)
    return outcomes


def paper_scenario(name: str, quick: bool = False) -> Scenario:
    """A shipped scenario of Tables 2–5, shortened to :data:`QUICK_DURATIONS` when ``quick``."""
    scenario = load_scenario(name)
    return with_duration(scenario, QUICK_DURATIONS[scenario.kind]) if quick else scenario


# --------------------------------------------------------------------------- tables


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


def report_markdown(
    outcomes: Mapping[tuple[str, str], RunOutcome],
    methods: Sequence[Method],
    quick: bool,
    figures: Sequence[str],
) -> str:
    """The whole ``report.md``."""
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
    if figures:
        lines += ["## Figures", ""]
        lines += [f"![{name}]({name})" for name in figures]
        lines.append("")
    return "\n".join(lines)


def metrics_table(record: RunRecord) -> str:
    """A plain-text table of one run's metrics: one row per metric, one column per joint."""
    metrics = record.metrics
    joints = [str(j) for j in metrics.get("joints", record.controlled_joints)]
    preset = record.provenance.get("preset", "?")
    lines = [
        f"{record.scenario_name} / {record.controller} (preset {preset}): {record.status}, "
        f"{record.t[-1]:g} s, window {metrics.get('window_s')} s, "
        f"Ts {metrics.get('control_period_s')} s",
        f"{'metric':<26}" + "".join(f"{j:>12}" for j in joints),
    ]
    for key, value in metrics.items():
        if isinstance(value, list) and len(value) == len(joints) and key != "joints":
            cells = "".join(f"{'nan' if v is None else format(float(v), '.4g'):>12}" for v in value)
            lines.append(f"{key:<26}{cells}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- figures


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def run_figure(record: RunRecord, folder: Path) -> None:
    """``run.png``: angles and voltages of one run (a ``write_run`` figures callback)."""
    plt = _pyplot()
    joints = [str(j) for j in record.controlled_joints]
    figure, axes = plt.subplots(len(joints), 2, figsize=(10, 2.2 * len(joints)), squeeze=False)
    for i, joint in enumerate(joints):
        axes[i, 0].plot(record.t, record.eta_des[:, i], "k--", lw=1, label="desired")
        axes[i, 0].plot(record.t, record.eta[:, i], lw=1.2, label="actual")
        axes[i, 0].set_ylabel(f"{joint} [deg]")
        axes[i, 1].plot(record.t, record.U[:, i], lw=0.8)
        axes[i, 1].set_ylabel("U [V]")
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
    figure.suptitle(f"{record.scenario_name} / {record.controller}: {record.status}")
    figure.tight_layout()
    figure.savefig(folder / "run.png", dpi=90)
    plt.close(figure)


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
    plt = _pyplot()
    names: list[str] = []

    def runs(scenario: str) -> list[tuple[str, RunRecord]]:
        found = [(m.label, outcomes.get((scenario, m.label))) for m in pair]
        return [(label, o.record) for label, o in found if o is not None and o.record is not None]

    def save(figure: Any, name: str) -> None:
        figure.tight_layout()
        figure.savefig(folder / name, dpi=100)
        plt.close(figure)
        names.append(name)

    for scenario, stem in (("paper_step1", "fig3a_step1"), ("paper_step2", "fig3b_step2")):
        step = runs(scenario)
        if not step:
            continue
        figure, axis = plt.subplots(figsize=(8, 5))
        for (label, run), style in zip(step, ("-", "--"), strict=False):
            for i, joint in enumerate(run.controlled_joints):
                axis.plot(run.t, run.eta[:, i], style, lw=1.2, label=f"{joint}, {label}")
        axis.set_xlabel("t [s]")
        axis.set_ylabel("joint angle [deg]")
        axis.set_title(f"Step response ({scenario}), cf. Fig. 3")
        axis.legend(fontsize=7, ncol=2)
        save(figure, f"{stem}_{suffix}.png")

    sine = runs("paper_sine")
    if not sine:
        return names
    figure, axes = plt.subplots(2, 2, figsize=(10, 7))
    reference = sine[0][1]
    for i, (axis, joint) in enumerate(zip(axes.flat, reference.controlled_joints, strict=False)):
        axis.plot(reference.t, reference.eta_des[:, i], "k:", lw=1.5, label="target")
        for label, run in sine:
            axis.plot(run.t, run.eta[:, i], lw=1, label=label)
        axis.set_title(f"{joint} joint")
        axis.set_xlabel("t [s]")
        axis.set_ylabel("angle [deg]")
    axes[0, 0].legend(fontsize=8)
    figure.suptitle("Sinusoid tracking (eq. 32), cf. Fig. 4")
    save(figure, f"fig4_sine_{suffix}.png")

    figure, axes = plt.subplots(len(sine), 1, figsize=(9, 3.5 * len(sine)), squeeze=False)
    for axis, (label, run) in zip(axes[:, 0], sine, strict=True):
        for i, joint in enumerate(run.controlled_joints):
            axis.plot(run.t, run.U[:, i], lw=0.6, label=str(joint))
        axis.set_title(f"Control voltages, {label}")
        axis.set_xlabel("t [s]")
        axis.set_ylabel("U [V]")
        axis.legend(fontsize=8, ncol=4)
    figure.suptitle("cf. Fig. 5")
    save(figure, f"fig5_voltage_{suffix}.png")

    label, proposed = sine[0]
    if np.isfinite(proposed.H_hat).all():
        figure, axes = plt.subplots(2, 2, figsize=(10, 7))
        for i, axis in enumerate(axes.flat[: proposed.H_true.shape[1]]):
            axis.plot(proposed.t, proposed.H_true[:, i], lw=0.5, label="H true = U − η̈")
            axis.plot(proposed.t, proposed.H_hat[:, i], lw=1.2, label="Ĥ (FAT)")
            axis.set_title(str(proposed.controlled_joints[i]))
            axis.set_xlabel("t [s]")
            axis.set_ylabel("[deg/s² = V]")
        axes[0, 0].legend(fontsize=8)
        figure.suptitle(f"Lumped uncertainty H vs the estimate Ĥ, {label}, paper_sine")
        save(figure, f"uncertainty_sine_{suffix}.png")
    return names


# --------------------------------------------------------------------------- the command


def reproduce(
    out: str | Path,
    quick: bool = False,
    force: bool = False,
    methods: Sequence[Method] = METHODS,
    progress: bool | None = None,
    log: Callable[[str], None] = print,
    jobs: int | None = None,
) -> tuple[str, dict[tuple[str, str], RunOutcome]]:
    """Run the paper's experiments and write ``out/report.md``, the figures and every run.

    The report ends with the bound validation of every run (true H against Ĥ and ρ̂,
    :func:`uvms_dyn.analysis.bounds.report_section`, details in ``out/bounds/``).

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
        outcomes = run_experiments(staging, methods, quick, progress, log, workers)
        for (name, label), outcome in outcomes.items():
            if outcome.method in PAGE_METHODS and outcome.record is not None:
                page = playback_page(staging / name / label)
                log(f"  {name:<12} {label:<22} {page.replace(str(staging), str(target))}")
        figures = write_figures(outcomes, methods, staging)
        text = report_markdown(outcomes, methods, quick, figures)
        text += "\n" + report_section(outcomes, staging)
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
