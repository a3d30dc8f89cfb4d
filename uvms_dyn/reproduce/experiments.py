"""Running the paper's experiments: which methods, on which scenarios, into which run folders.

Section 4 of the paper runs both joint-step sets (Tables 2, 3) and the eq. 32 sinusoid
(Tables 4, 5). :data:`METHODS` are the proposed controller (``asmc_pid_fat``) and the
comparison method (``fat_zirkohi``, a reconstruction of [17]), each with the paper's
literal gains and with the ``sim`` preset, and the baselines; :func:`run_method` runs one
method on one paper scenario (every run is deterministic) and writes its run directory.
:mod:`uvms_dyn.reproduce.pipeline` runs them all in worker processes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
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


def run_method(
    out: Path,
    scenario_name: str,
    method: Method,
    quick: bool = False,
    overrides: Sequence[str] = (),
    progress: bool | None = None,
) -> RunOutcome:
    """Run one method on one paper scenario into ``out/<scenario>/<method label>/``.

    Args:
        out: Folder of the runs.
        scenario_name: One of :data:`PAPER_SCENARIOS`.
        method: The controller and preset.
        quick: Shorten the run to :data:`QUICK_DURATIONS` (a smoke test).
        overrides: ``key=value`` overrides of the scenario (``--arm``: ``arm.urdf``).
        progress: Progress lines (see :func:`uvms_dyn.experiment.loop.simulate`).

    Returns:
        The outcome, its record (partial when the run diverged) at its run directory.
    """
    scenario = paper_scenario(scenario_name, quick, overrides)
    error = None
    try:
        record = simulate(scenario, method.controller, preset=method.preset, progress=progress)
    except SimulationDiverged as exc:
        record, error = exc.record, str(exc)
    if record is not None:
        record = write_run(record, out / scenario_name / method.label)
    return RunOutcome(scenario_name, method, record, error)


def paper_scenario(name: str, quick: bool = False, overrides: Sequence[str] = ()) -> Scenario:
    """A shipped scenario of Tables 2–5 with ``overrides``.

    It is shortened to :data:`QUICK_DURATIONS` when ``quick``.
    """
    scenario = load_scenario(name, overrides)
    return with_duration(scenario, QUICK_DURATIONS[scenario.kind]) if quick else scenario
