"""The fit: restarted block CMA-ES over the family, then a discrete search over the reading.

Each restart draws its start uniformly in [0.15, 0.85] of every unit axis (seeded by the
file's seed; the first restart starts instead from the file's ``[start]`` values where it
gives them) and runs ``generations`` generations of
:class:`~uvms_dyn.calibrate.search.BlockSearch`: a generation that varies every joint's
block together and one that varies the shared block, in turn (:data:`SHARED_EVERY`); the
best run (lowest total objective) of the restart is its result. The discrete search then
evaluates, at the best run so far, every other choice of each reading option (one option
changed at a time); if one improves the objective, it is adopted and one more restart
refines the continuous parameters from the best point with half the initial step, for
``discrete_rounds`` rounds at most.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uvms_dyn.calibrate.config import CalibrationConfig
from uvms_dyn.calibrate.family import SHARED, Family, Setting
from uvms_dyn.calibrate.objective import Target, joint_objectives, merge_rows, scenarios_of
from uvms_dyn.calibrate.runner import Runner
from uvms_dyn.calibrate.search import BlockSearch

START_MARGIN = 0.15
"""Restarts start uniformly in [margin, 1 − margin] of every unit axis."""
SHARED_EVERY = 2
"""Every second generation varies the shared block (the others vary the joints)."""


@dataclass
class Evaluated:
    """One evaluated setting.

    Attributes:
        setting: The setting.
        row: Its row: the stored rows of its runs merged (:func:`.objective.merge_rows`).
        objectives: Σ r² per joint, shape (n,).
        key: Its runs' keys in the store, joined by ``+`` (the fitted scenario's first).
    """

    setting: Setting
    row: dict[str, Any]
    objectives: np.ndarray
    key: str

    @property
    def objective(self) -> float:
        """The total Σ r² over the fitted numbers."""
        return float(np.sum(self.objectives))


@dataclass
class RestartResult:
    """One restart of the search.

    Attributes:
        label: ``restart-<i>`` or ``refine-<round>``.
        seed: The strategies' seed.
        start: The start in unit coordinates, block → list.
        best: The restart's best run.
        history: The best total objective after each generation.
        covariance: Per block, σ²C at the end (unit coordinates), lists.
        evaluations: Runs asked for.
    """

    label: str
    seed: int
    start: dict[str, list[float]]
    best: Evaluated
    history: list[float]
    covariance: dict[str, list[list[float]]]
    evaluations: int


@dataclass
class FitResult:
    """The restarts and the discrete search.

    Attributes:
        restarts: Every restart, refinements included, in order.
        discrete: Every option tried in the discrete search (option, choice, objective).
        best: The best run of all.
        seconds: Wall time of the fit [s].
        evaluations: Runs asked for by the fit.
    """

    restarts: list[RestartResult]
    discrete: list[dict[str, Any]] = field(default_factory=list)
    best: Evaluated | None = None
    seconds: float = 0.0
    evaluations: int = 0


def evaluate_settings(
    settings: Sequence[Setting],
    family: Family,
    runner: Runner,
    targets: Sequence[Target],
    stage: str,
) -> list[Evaluated]:
    """Run (or read) every scenario the targets read at each setting, with its objectives.

    The runs of all the settings go to the engine as one batch.
    """
    scenarios = scenarios_of(targets)
    candidates = [[family.candidate(s, scenario=name or None) for name in scenarios]
                  for s in settings]  # fmt: skip
    rows = runner.rows([c for runs in candidates for c in runs], stage)
    out = []
    for i, setting in enumerate(settings):
        own = rows[i * len(scenarios) : (i + 1) * len(scenarios)]
        row = merge_rows(dict(zip(scenarios, own, strict=True)))
        key = "+".join(c.key() for c in candidates[i])
        out.append(Evaluated(setting, row, joint_objectives(row, targets, family.joints), key))
    return out


def restart(
    config: CalibrationConfig,
    family: Family,
    runner: Runner,
    targets: Sequence[Target],
    start: Mapping[str, Sequence[float]],
    reading: Mapping[str, Any],
    seed: int,
    label: str,
    sigma0: float,
    best_so_far: float | None = None,
) -> RestartResult:
    """One restart: ``generations`` generations of the block search from ``start``."""
    optimizer = config.optimizer
    search = BlockSearch(start, sigma0, optimizer.population, seed)
    leaders: list[Evaluated] = []  # the best run after each generation
    history = []
    evaluations = 0
    for generation in range(optimizer.generations):
        shared = SHARED in search.strategies and generation % SHARED_EVERY == SHARED_EVERY - 1
        points = search.ask([SHARED] if shared else list(family.joints))
        settings = [family.setting(point, reading) for point in points]
        evaluated = evaluate_settings(settings, family, runner, targets, label)
        evaluations += len(evaluated)
        if shared:
            objectives = {SHARED: [e.objective for e in evaluated]}
        else:
            objectives = {
                joint: [float(e.objectives[i]) for e in evaluated]
                for i, joint in enumerate(family.joints)
            }
        search.tell(points, objectives)
        leaders.append(min([*leaders[-1:], *evaluated], key=lambda e: e.objective))
        history.append(leaders[-1].objective)
        overall = min(history[-1], history[-1] if best_so_far is None else best_so_far)
        runner.status(f"{label} gen {generation + 1}/{optimizer.generations}", overall)
        if search.converged():
            break
    best = leaders[-1]  # generations >= 1 (the file is checked): there is one
    return RestartResult(
        label=label,
        seed=seed,
        start={k: [float(x) for x in v] for k, v in start.items()},
        best=best,
        history=history,
        covariance={k: search.covariance(k).tolist() for k in search.strategies},
        evaluations=evaluations,
    )


def fit(
    config: CalibrationConfig,
    family: Family,
    runner: Runner,
    targets: Sequence[Target],
) -> FitResult:
    """The restarts, then the discrete search over the reading (module docstring)."""
    began = time.perf_counter()
    optimizer = config.optimizer
    rng = np.random.default_rng([config.seed, 2])
    reading = config.start_reading()
    result = FitResult(restarts=[])
    for index in range(optimizer.restarts):
        start = {
            name: rng.uniform(START_MARGIN, 1.0 - START_MARGIN, size)
            for name, size in family.blocks.items()
        }
        if index == 0 and config.start:
            start = family.start_units(start, config.start)
        so_far = min((r.best.objective for r in result.restarts), default=None)
        one = restart(
            config, family, runner, targets, start, reading, config.seed * 100 + index,
            f"restart-{index}", optimizer.sigma0, so_far,
        )  # fmt: skip
        result.restarts.append(one)
    best = min((r.best for r in result.restarts), key=lambda e: e.objective)  # restarts >= 1
    for round_index in range(optimizer.discrete_rounds):
        tried = discrete_neighbours(config, best.setting)
        runner.status(f"discrete {round_index + 1}", best.objective)
        evaluated = evaluate_settings(
            [s for _, _, s in tried], family, runner, targets, f"discrete-{round_index}"
        )
        for (option, choice, _), e in zip(tried, evaluated, strict=True):
            result.discrete.append(
                {"round": round_index, "option": option, "choice": choice,
                 "objective": e.objective, "key": e.key, "adopted": False}
            )  # fmt: skip
        improved = [e for e in evaluated if e.objective < best.objective]
        if not improved:
            break
        winner = min(improved, key=lambda e: e.objective)
        for entry in result.discrete[-len(tried) :]:
            entry["adopted"] = entry["key"] == winner.key
        refine = restart(
            config, family, runner, targets, family.units(winner.setting),
            winner.setting.reading, config.seed * 100 + 90 + round_index,
            f"refine-{round_index}", 0.5 * optimizer.sigma0, winner.objective,
        )  # fmt: skip
        result.restarts.append(refine)
        best = min((winner, refine.best), key=lambda e: e.objective)
    result.best = best
    result.seconds = time.perf_counter() - began
    result.evaluations = sum(r.evaluations for r in result.restarts) + len(result.discrete)
    return result


def discrete_neighbours(
    config: CalibrationConfig, setting: Setting
) -> list[tuple[str, Any, Setting]]:
    """Every setting that differs from ``setting`` in one reading option: (option, choice, it)."""
    out = []
    for option, choices in config.reading.items():
        for choice in choices:
            if choice != setting.reading.get(option):
                reading = {**setting.reading, option: choice}
                changed = Setting(setting.joints, setting.shared, setting.scales, reading)
                out.append((option, choice, changed))
    return out
