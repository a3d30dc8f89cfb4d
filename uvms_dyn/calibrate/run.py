"""``run_calibration``: a calibration file in; the fitted arm, its presets and a report out.

The stages, each a batch of evaluations through the campaign engine and its store
(:class:`~uvms_dyn.calibrate.runner.Runner`):

1. the screening of the family with the literal law (:mod:`.screening`): is the departure
   (scales on λ1, λ2) needed?
2. the fit (:mod:`.fit`): restarted block CMA-ES, then the discrete search over the reading;
3. identifiability (:mod:`.identifiability`): the restarts' spread, a profile of the
   objective along each parameter, the strongest correlations;
4. validation (:mod:`.validation`): the fit table and the held-out tables;
5. the result (``DIR/result.json``, ``DIR/report.md``, the table of every evaluation
   ``DIR/results.parquet`` and ``.csv``) and, unless ``ship=False``, the shipped files
   (:mod:`.ship`).

The folder ``DIR`` is the store (``manifest.json``, ``rows/``). Everything is seeded and the
stages ask for the same candidates in the same order, so ``resume=True`` after a kill (or
Ctrl-C) reads what is stored and runs only the rest, and gives the result an uninterrupted
run gives (wall times aside).
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from uvms_dyn import assets
from uvms_dyn.calibrate import identifiability, report, ship
from uvms_dyn.calibrate.config import CalibrationConfig, load_config
from uvms_dyn.calibrate.evaluation import Candidate, evaluate
from uvms_dyn.calibrate.family import (
    Family,
    actuator_values,
    controller_overrides,
    scenario_overrides,
)
from uvms_dyn.calibrate.fit import fit
from uvms_dyn.calibrate.objective import fitted_targets, residuals
from uvms_dyn.calibrate.runner import Runner
from uvms_dyn.calibrate.screening import screen
from uvms_dyn.calibrate.structures import screen_structures
from uvms_dyn.calibrate.validation import validate
from uvms_dyn.campaign.engine import Evaluation, dask_client
from uvms_dyn.campaign.store import ResultStore, _write_atomic
from uvms_dyn.experiment.provenance import provenance

RESULT = "result.json"
REPORT = "report.md"
SESSIONS = "sessions.json"
"""Wall times and simulation counts of every session that worked on the folder (a killed
and resumed calibration has several): the result's timing is their sum."""


class CalibrationOutcome(NamedTuple):
    """Where a finished calibration's outputs are.

    Attributes:
        directory: The calibration folder (the store).
        result: The full result (``DIR/result.json``).
        report: ``DIR/report.md``.
        shipped: The shipped files written (empty with ``ship=False``).
    """

    directory: Path
    result: dict[str, Any]
    report: Path
    shipped: list[Path]


def manifest(config: CalibrationConfig, urdf: Path, vehicle: Path | None = None) -> dict[str, Any]:
    """The store's manifest: its hash covers the file, the base arm (and its overlay), a vehicle.

    The hash is of contents only, so a calibration resumes from another checkout.
    """
    content = hashlib.sha256()
    content.update(config.digest.encode())
    content.update(urdf.read_bytes())
    overlay = assets.arm_overlay(urdf)
    if overlay:
        content.update(json.dumps(overlay, sort_keys=True).encode())
    if vehicle is not None:
        content.update(vehicle.read_bytes())
    return {
        "kind": "calibration",
        "name": config.name,
        "hash": content.hexdigest(),
        "config": str(config.path),
        "arm": str(urdf),
        "vehicle": "" if vehicle is None else str(vehicle),
    }


def run_calibration(
    file: str | Path,
    out: str | Path,
    jobs: int | None = None,
    resume: bool = False,
    arm: str | Path | None = None,
    vehicle: str | Path | None = None,
    *,
    ship_files: bool = True,
    progress: bool | None = None,
    command: Sequence[str] | None = None,
    evaluate: Callable[[Candidate], Evaluation] = evaluate,
) -> CalibrationOutcome:
    """Run every stage of a calibration (module docstring).

    Args:
        file: The calibration TOML file.
        out: The calibration folder (must not exist unless ``resume``).
        jobs: Worker processes of the local Dask cluster (default: one per core).
        resume: Continue the calibration stored in ``out``.
        arm: A shipped arm's name or a URDF replacing the file's ``fit.arm``.
        vehicle: A shipped vehicle's name or a vehicle file the arm rides in every run.
        ship_files: Write the shipped arm, overlay, presets and stored result.
        progress: Progress bar on stderr (default: when stderr is a terminal).
        command: The command line recorded in the provenance (default: rebuilt from the
            arguments).
        evaluate: The evaluation function run in the workers (default: the simulation;
            the tests hand in a toy with a known optimum).

    Raises:
        CalibrationError: a bad calibration file.
        CampaignError: ``out`` exists without ``resume`` or holds another study.
        KeyboardInterrupt: Ctrl-C; every finished evaluation is stored for ``resume``.
    """
    config = load_config(file)
    urdf = assets.arm_path(arm if arm is not None else config.arm)
    vehicle_file = assets.vehicle_path(vehicle) if vehicle is not None else None
    directory = Path(out)
    origin = provenance(config.seed, list(command) if command is not None else None)
    origin["arm"] = str(urdf)
    origin["arm_overlay"] = assets.arm_overlay(urdf)
    origin["vehicle"] = "" if vehicle_file is None else str(vehicle_file)
    store = ResultStore.open(directory, manifest(config, urdf, vehicle_file), resume)
    workers = jobs
    with dask_client(jobs) as client:
        workers = len(client.scheduler_info()["workers"])
        runner = Runner(client, store, progress, evaluate)
        try:
            result = _stages(config, urdf, runner, vehicle_file)
        finally:
            runner.close()
    result["provenance"] = {**origin, "jobs": workers}
    result["timing"] = _sessions(directory, result)
    result["command"] = canonical_command(config, workers)
    stored = stored_result(result, config.with_structure(result["structure"]), urdf)
    result["stored"] = stored
    _write_atomic(directory / RESULT, json.dumps(result, indent=2, sort_keys=True) + "\n")
    text = report.report_markdown(result)
    _write_atomic(directory / REPORT, text)
    rows = store.rows(store.statuses())
    columns = sorted({column for row in rows for column in row})
    store.write_table(rows, columns)
    shipped = ship.write_shipped(stored) if ship_files else []
    return CalibrationOutcome(directory, result, directory / REPORT, shipped)


def _stages(
    config: CalibrationConfig, urdf: Path, runner: Runner, vehicle: Path | None
) -> dict[str, Any]:
    began = time.perf_counter()
    literal = Family(config, departure=False, urdf=urdf, vehicle=vehicle)
    screening = screen(config, literal, runner)
    screening_runs = runner.evaluations
    departure = screening.departure_needed and bool(config.departure)
    structures = None
    if config.structures:
        structures = screen_structures(config, departure, runner, urdf, vehicle)
        config = config.with_structure(structures.chosen)
    structure_runs = runner.evaluations - screening_runs
    family = Family(config, departure=departure, urdf=urdf, vehicle=vehicle)
    targets = fitted_targets(config.lag_metric, config.tables, config.steady_metric)
    fitted = fit(config, family, runner, targets)
    best = fitted.best
    if best is None:  # fit() always sets it; this keeps the type checker and readers honest
        raise RuntimeError("the fit returned no best run")
    runner.status("profiles", best.objective)
    profiles = identifiability.profiles(best, family, runner, targets, config.profile_points)
    runner.status("held-out", best.objective)
    validation = validate(best.setting, best.row, family, runner, targets)
    return {
        "name": config.name,
        "config": str(config.path),
        "joints": list(family.joints),
        "departure": departure,
        "screening": screening.summary(family.joints),
        "structures": None if structures is None else structures.summary(literal.config),
        "structure": config.structure,
        "best": {
            "setting": best.setting.as_dict(),
            "objective": best.objective,
            "objectives": dict(zip(family.joints, best.objectives.tolist(), strict=True)),
            "residuals": residuals(best.row, targets, family.joints).tolist(),
            "key": best.key,
            "row": best.row,
        },
        "restarts": [
            {
                "label": r.label, "seed": r.seed, "objective": r.best.objective,
                "evaluations": r.evaluations, "history": r.history, "start": r.start,
                "setting": r.best.setting.as_dict(), "covariance": r.covariance,
            }
            for r in fitted.restarts
        ],
        "discrete": fitted.discrete,
        "spread": identifiability.spread(fitted, family),
        "profiles": profiles,
        "correlations": identifiability.strongest_correlations(fitted, family),
        "validation": validation,
        "evaluations": {
            "screening": screening_runs,
            "structures": structure_runs,
            "fit": fitted.evaluations,
            "total": runner.evaluations,
            "simulated": runner.simulated,
        },
        "timing": {
            "fit_seconds": fitted.seconds,
            "total_seconds": time.perf_counter() - began,
        },
        "family": {
            "joint_parameters": [p.name for p in config.joint_parameters],
            "shared_parameters": [p.name for p in family.shared_parameters],
            "fixed": dict(config.fixed),
            "tables": list(config.tables),
            "steady_metric": config.steady_metric,
            "reading": {k: list(v) for k, v in config.reading.items()},
        },
    }


def _sessions(directory: Path, result: dict[str, Any]) -> dict[str, Any]:
    """Add this session to ``DIR/sessions.json``; the timing summed over the sessions.

    A session that only read stored rows (a resume after everything finished) adds nothing.
    """
    path = directory / SESSIONS
    sessions = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else []
    if result["evaluations"]["simulated"] > 0:
        sessions.append(
            {**result["timing"], "simulated": result["evaluations"]["simulated"],
             "jobs": result["provenance"]["jobs"], "date": result["provenance"]["date"],
             "revision": result["provenance"]["git_revision"]}
        )  # fmt: skip
        _write_atomic(path, json.dumps(sessions, indent=2) + "\n")
    if not sessions:
        return {**result["timing"], "sessions": 0, "simulated": 0}
    revisions = [s.get("revision", result["provenance"]["git_revision"]) for s in sessions]
    return {
        "fit_seconds": sum(s["fit_seconds"] for s in sessions),
        "total_seconds": sum(s["total_seconds"] for s in sessions),
        "sessions": len(sessions),
        "simulated": sum(s["simulated"] for s in sessions),
        "revisions": list(dict.fromkeys(revisions)),
    }


def canonical_command(config: CalibrationConfig, jobs: int) -> str:
    """The command that reproduces the calibration (the file relative to the checkout)."""
    root = assets.PACKAGE_DIR.parent
    try:
        name = config.path.relative_to(root).as_posix()
    except ValueError:
        name = config.path.name
    return f"uvms calibrate {name} --out DIR --jobs {jobs}"


def stored_result(result: dict[str, Any], config: CalibrationConfig, urdf: Path) -> dict[str, Any]:
    """What the shipped files are written from (``calibration/<name>.result.json``)."""
    from uvms_dyn.calibrate.family import Setting

    setting = Setting.from_dict(result["best"]["setting"])
    controllers = [config.controller] + ([config.comparison] if config.comparison else [])
    keys = assets.arm_overlay(urdf)  # what the fit ran under, and the fitted keys over it
    for override in scenario_overrides(setting, config, "step", result["joints"]):
        key, _, value = override.partition("=")
        keys[key] = json.loads(value)
    try:
        base = urdf.relative_to(assets.URDF_DIR).as_posix()
    except ValueError:
        base = str(urdf)
    fit_table = result["validation"]["fit"]
    return {
        "name": config.name,
        "config": result["command"].split()[2],
        "command": result["command"],
        "revision": ", ".join(
            result["timing"].get("revisions", [result["provenance"]["git_revision"]])
        ),
        "objective": result["best"]["objective"],
        "evaluations": result["evaluations"]["total"],
        "simulated": result["timing"].get("simulated", result["evaluations"]["simulated"]),
        "fit_minutes": result["timing"]["fit_seconds"] / 60.0,
        "jobs": result["provenance"]["jobs"],
        "fit": {"count": fit_table["count"], "within": fit_table["within"]},
        "held_out_steps": {
            "count": result["validation"]["held_out_steps_count"],
            "within": result["validation"]["held_out_steps_within"],
        },
        "departure": result["departure"],
        "base_arm": base,
        "actuators": {
            joint: dict(values)
            for joint, values in actuator_values(setting, config, result["joints"])
        },
        "scenario_keys": keys,
        "preset": config.preset,
        "presets": {c: controller_overrides(setting, c, config) for c in controllers},
    }
