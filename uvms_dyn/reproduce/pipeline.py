"""The work of ``uvms reproduce`` as jobs for worker processes, and their schedule.

A run job (:func:`run_job`) simulates one method on one paper scenario and, in the same
worker, writes its run directory, analyses it (:func:`analysed_row`: ``bounds/<scenario>/
<label>/`` and the report's table row) and, for the methods of
:data:`~uvms_dyn.reproduce.experiments.PAGE_METHODS`, writes its playback page; only the
outcome and two lines come back. A figure job draws one figure of the report as soon as the
runs it shows are done. :func:`execute` puts every job into one pool of worker processes,
the longest runs first so that the short ones fill the end; each worker uses one BLAS
thread (the workers already use every core). Every job is deterministic, so the results do
not depend on the number of workers or the order in which jobs finish.
"""

from __future__ import annotations

import signal
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, NamedTuple

from threadpoolctl import threadpool_limits

from uvms_dyn.analysis import summary
from uvms_dyn.analysis.bounds import analyse
from uvms_dyn.analysis.output import write_bounds_files, write_bounds_summary
from uvms_dyn.errors import InputError, RunRecordError
from uvms_dyn.reproduce.experiments import (
    PAGE_METHODS,
    Method,
    RunOutcome,
    paper_scenario,
    run_method,
)
from uvms_dyn.viz.playback import playback_page

RunKey = tuple[str, str]
"""(scenario name, method label)."""


class RunResult(NamedTuple):
    """What a run job sends back.

    Attributes:
        outcome: The run (its record at its run directory).
        row: Its row of the report's bound-validation table, or None (no record).
        page: The log line of its playback page, or None (no page for this method).
        share: On a floating base: (the vehicle group's RMS per joint [V], RMS H_true per
            joint [V]) over the metric window; None on a fixed base or without an analysis.
    """

    outcome: RunOutcome
    row: str | None
    page: str | None
    share: tuple[list[float], list[float]] | None = None


class FigureSpec(NamedTuple):
    """One figure of the report: what it shows, drawn by the ``draw`` of :func:`execute`.

    Attributes:
        name: File name (``fig3a_step1_sim.png`` …).
        kind: What the draw function makes of the runs (e.g. ``step``, ``sine``).
        scenario: The scenario of the runs shown.
        labels: Method labels of the runs shown, in order.
    """

    name: str
    kind: str
    scenario: str
    labels: tuple[str, ...]


def analysed_row(
    outcome: RunOutcome, folder: Path, bound_figures: bool = False
) -> tuple[str | None, tuple[list[float], list[float]] | None]:
    """Analyse one run into ``folder/bounds/<scenario>/<label>/``; return its table row.

    A diverged run is analysed up to its divergence; a run that cannot be analysed gets a
    row that says why. The folder gets ``bounds.json``, and the bound figures too with
    ``bound_figures`` (:func:`~uvms_dyn.analysis.figures.bounds_figures`: about half the CPU
    time of a whole ``reproduce``; ``uvms bounds RUN_DIR`` draws them for one run).

    Returns:
        The row (:func:`uvms_dyn.analysis.summary.bounds_row`), or None for an outcome
        without a record; and on a floating base the vehicle group's RMS and RMS H_true per
        joint [V] (:attr:`RunResult.share`), else None.
    """
    if outcome.record is None:
        return None, None
    scenario, label = outcome.scenario, outcome.method.label
    try:
        analysis = analyse(outcome.record)
    except (InputError, RunRecordError) as exc:
        return summary.unanalysed_row(scenario, label, str(exc)), None
    target = folder / "bounds" / scenario / label
    target.mkdir(parents=True, exist_ok=True)
    if bound_figures:
        write_bounds_files(analysis, target)
    else:
        write_bounds_summary(analysis, target)
    share = None
    if outcome.record.floating:
        share = (analysis.group_rms()["vehicle"].tolist(), analysis.rms_H_true().tolist())
    return summary.bounds_row(scenario, label, analysis, bool(outcome.error)), share


def run_job(
    folder: Path,
    scenario_name: str,
    method: Method,
    quick: bool,
    overrides: Sequence[str],
    progress: bool | None,
    bound_figures: bool = False,
) -> RunResult:
    """Run, write, analyse and (for :data:`PAGE_METHODS`) page one method on one scenario."""
    outcome = run_method(folder, scenario_name, method, quick, overrides, progress)
    page = None
    if method in PAGE_METHODS and outcome.record is not None:
        page = playback_page(outcome.record.path)
    row, share = analysed_row(outcome, folder, bound_figures)
    return RunResult(outcome, row, page, share)


def _start_worker() -> None:
    """Worker initialiser: one BLAS thread, and Ctrl-C left to the parent (which cancels)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threadpool_limits(1)


class _InProcess(Executor):
    """An executor that runs each job at once in this process (``jobs=1``)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:  # handed to the caller by future.result(), as a pool does
            future.set_exception(exc)
        return future


def execute(
    folder: Path,
    tasks: Sequence[tuple[str, Method]],
    figures: Sequence[FigureSpec],
    draw: Callable[[FigureSpec, list[tuple[str, Any]], Path], bool],
    quick: bool = False,
    overrides: Sequence[str] = (),
    jobs: int = 1,
    progress: bool | None = None,
    log: Callable[[str], None] = print,
    bound_figures: bool = False,
) -> tuple[dict[RunKey, RunResult], list[str]]:
    """Run every task and draw every figure into ``folder``.

    Args:
        folder: The report folder (runs in ``<scenario>/<label>/``, analyses in ``bounds/``).
        tasks: (scenario name, method) of each run.
        figures: The figures of the report.
        draw: ``draw(figure, runs, folder)`` draws one figure from the (label, record) of its
            runs that have a record, and says whether it did (a module-level function: it
            goes to the workers).
        quick: Shorten every run (a smoke test).
        overrides: ``key=value`` overrides of every scenario.
        jobs: Worker processes (1: every job in this process, in order).
        progress: Progress lines of the runs (only with ``jobs=1``).
        log: Where one line per run and per playback page goes, as each run finishes.
        bound_figures: Also draw each run's bound figures (:func:`analysed_row`).

    Returns:
        (scenario, label) → result in the order of ``tasks``, and the names of the figures
        drawn in the order of ``figures``.
    """
    durations = {
        name: paper_scenario(name, quick, overrides).simulation.duration for name, _ in tasks
    }
    order = sorted(tasks, key=lambda task: -durations[task[0]])
    with threadpool_limits(1):
        if jobs > 1:
            pool: Executor = ProcessPoolExecutor(max_workers=jobs, initializer=_start_worker)
        else:
            pool = _InProcess()
        with pool:
            try:
                return _schedule(pool, folder, order, tasks, figures, draw, quick, overrides,
                                 progress if jobs == 1 else False, log, bound_figures)  # fmt: skip
            except BaseException:
                pool.shutdown(wait=True, cancel_futures=True)
                raise


def _schedule(
    pool: Executor,
    folder: Path,
    order: Sequence[tuple[str, Method]],
    tasks: Sequence[tuple[str, Method]],
    figures: Sequence[FigureSpec],
    draw: Callable[[FigureSpec, list[tuple[str, Any]], Path], bool],
    quick: bool,
    overrides: Sequence[str],
    progress: bool | None,
    log: Callable[[str], None],
    bound_figures: bool,
) -> tuple[dict[RunKey, RunResult], list[str]]:
    """Submit the runs in ``order``, each figure once its runs are done; collect the results."""
    runs = {
        pool.submit(
            run_job, folder, name, method, quick, overrides, progress, bound_figures
        ): (name, method.label)
        for name, method in order
    }
    done: dict[RunKey, RunResult] = {}
    coming = set(runs.values())
    waiting = [spec for spec in figures if any(key in coming for key in _keys(spec))]
    drawn: dict[str, Future] = {}
    for future in as_completed(runs):
        key = runs[future]
        result = done[key] = future.result()
        status = "ok" if result.outcome.error is None else f"DIVERGED: {result.outcome.error}"
        log(f"  {key[0]:<12} {key[1]:<22} {status}")
        if result.page is not None:
            log(f"  {key[0]:<12} {key[1]:<22} {result.page}")
        for spec in [s for s in waiting if all(k in done for k in _keys(s) if k in coming)]:
            waiting.remove(spec)
            drawn[spec.name] = pool.submit(draw, spec, _shown(spec, done), folder)
    results = {(name, method.label): done[(name, method.label)] for name, method in tasks}
    names = [spec.name for spec in figures if spec.name in drawn and drawn[spec.name].result()]
    return results, names


def _keys(spec: FigureSpec) -> list[RunKey]:
    return [(spec.scenario, label) for label in spec.labels]


def _shown(spec: FigureSpec, done: Mapping[RunKey, RunResult]) -> list[tuple[str, Any]]:
    """(label, record) of the runs of a figure that ran and have a record, in its order."""
    results = [done[key].outcome for key in _keys(spec) if key in done]
    return [(o.method.label, o.record) for o in results if o.record is not None]
