"""Running the paper's experiments: which methods, on which scenarios, into which run folders.

Section 4 of the paper runs both joint-step sets (Tables 2, 3) and the eq. 32 sinusoid
(Tables 4, 5). :data:`METHODS` are the proposed controller (``asmc_pid_fat``) and the
comparison method (``fat_zirkohi``, a reconstruction of [17]), each with the paper's
literal gains and with the ``sim`` preset, and the baselines; :func:`run_experiments`
runs each method on each paper scenario (in worker processes when asked; every run is
deterministic) and writes one run directory each.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uvms_control import registered

from uvms_dyn.errors import SimulationDiverged
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.record import RunRecord, write_run
from uvms_dyn.experiment.scenario import Scenario, load_scenario, with_duration

PROPOSED = "asmc_pid_fat"
COMPARISON = "fat_zirkohi"
QUICK_DURATIONS = {"step": 2.0, "sine": 3.0}
"""Simulated seconds per run of ``uvms reproduce --quick`` (a smoke test, not results)."""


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



def methods_for_arm(arm: str | None) -> tuple[Method, ...]:
    """:data:`METHODS`, plus both FAT methods with the preset named like the arm, if any.

    The pool-calibrated arm (``--arm pool``) comes with presets ``pool`` of the proposed and
    comparison methods (written by ``uvms calibrate``); they run beside the others.
    """
    if arm is None:
        return METHODS
    name = Path(str(arm)).stem.removeprefix("uvms_arm_")
    extra = tuple(
        Method(controller, name)
        for controller in (PROPOSED, COMPARISON)
        if name in registered(controller).presets
    )
    return METHODS + extra if len(extra) == 2 else METHODS


PAGE_METHODS = (Method(PROPOSED, "sim"), Method(COMPARISON, "sim"))
"""Runs of ``uvms reproduce`` that get a standalone playback page (a few MB each)."""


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
    scenario_name: str,
    method: Method,
    quick: bool,
    progress: bool | None,
    overrides: Sequence[str] = (),
) -> tuple[RunRecord | None, str | None]:
    """Run one method on one paper scenario (a worker job: plain, picklable arguments)."""
    scenario = paper_scenario(scenario_name, quick, overrides)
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
    overrides: Sequence[str] = (),
) -> dict[tuple[str, str], RunOutcome]:
    """Run every paper scenario with every method, one run directory each.

    Args:
        out: Folder for the runs: ``out/<scenario>/<method label>/``.
        methods: Controllers and presets.
        quick: Shorten every run to :data:`QUICK_DURATIONS` (a smoke test).
        progress: Progress lines (see
            :func:`uvms_dyn.experiment.loop.simulate`); off with jobs > 1.
        log: Where one line per run goes.
        jobs: Worker processes (1: run in this process). Each run is deterministic, so
            the results do not depend on it.
        overrides: ``key=value`` overrides of every paper scenario (``--arm``: ``arm.urdf``).

    Returns:
        (scenario name, method label) → outcome, in scenario then method order.
    """
    tasks = [(name, method) for name in PAPER_SCENARIOS for method in methods]
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = [
                pool.submit(_run_one, name, m, quick, False, overrides) for name, m in tasks
            ]
            results = [future.result() for future in futures]
    else:
        results = [_run_one(name, m, quick, progress, overrides) for name, m in tasks]
    outcomes: dict[tuple[str, str], RunOutcome] = {}
    for (name, method), (record, error) in zip(tasks, results, strict=True):
        if record is not None:
            record = write_run(record, out / name / method.label)
        status = "ok" if error is None else f"DIVERGED: {error}"
        log(f"  {name:<12} {method.label:<22} {status}")
        outcomes[(name, method.label)] = RunOutcome(name, method, record, error)
    return outcomes


def paper_scenario(name: str, quick: bool = False, overrides: Sequence[str] = ()) -> Scenario:
    """A shipped scenario of Tables 2–5 with ``overrides``.

    It is shortened to :data:`QUICK_DURATIONS` when ``quick``.
    """
    scenario = load_scenario(name, overrides)
    return with_duration(scenario, QUICK_DURATIONS[scenario.kind]) if quick else scenario
