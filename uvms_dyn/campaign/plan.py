"""A campaign's runs: tasks keyed by content, the arms they form, the pairs compared, the columns.

A task is one (scenario, sample, controller[, sweep point]) run. Its key is
``<campaign hash>-<scenario>-s<sample>-<controller>[-p<point>]``, where the campaign
hash covers every value that decides a run's result (see
:meth:`~uvms_dyn.campaign.schema.Campaign.to_mapping`), so a stored row is reused only
for the very same run. A controller the sweep does not change (a sweep over another
controller's options) runs once per sample, without a sweep point.

An *arm* is what a comparison compares: one controller at one sweep point (or at none)
in one scenario; its rows are paired with another arm's by sample. Compared are every
pair of controllers (at each sweep point, the first listed being "A"), and for each swept
controller every one-at-a-time point against the nominal point (A the changed value) and
every pair of grid points. Latin-hypercube points differ in every swept key at once, so
they are summarised by rank correlations against the swept values instead
(:func:`uvms_dyn.campaign.statistics.rank_correlations`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

from uvms_dyn.campaign import adapter, draws
from uvms_dyn.campaign.engine import WALL_TIME, Task
from uvms_dyn.campaign.evaluation import METRIC_UNITS, RunTask
from uvms_dyn.campaign.schema import Campaign, ControllerSpec

IDENTITY = ("scenario", "sweep_point", "sample", "controller")
"""The columns that name a run."""
SEED = "simulation.seed"
"""The column (and scenario key) of a sample's scenario seed."""


@dataclass(frozen=True)
class Arm:
    """One controller at one sweep point (None: unswept) in one scenario.

    Attributes:
        scenario: Scenario name.
        controller: Controller label (``NAME`` or ``NAME@PRESET``).
        point: Sweep point index, or None.
    """

    scenario: str
    controller: str
    point: int | None

    @property
    def label(self) -> str:
        """``controller`` or ``controller #point``."""
        return self.controller if self.point is None else f"{self.controller} #{self.point}"

    def holds(self, row: Mapping[str, Any]) -> bool:
        """Whether a table row is a run of this arm."""
        return (
            row.get("scenario") == self.scenario
            and row.get("controller") == self.controller
            and row.get("sweep_point") == self.point
        )


class Pair(NamedTuple):
    """Two arms compared paired by sample: differences are A − B.

    Attributes:
        a: Arm A (the first listed controller, or the lower sweep point).
        b: Arm B.
        kind: ``"controllers"`` or ``"sweep"``.
    """

    a: Arm
    b: Arm
    kind: str


def campaign_hash(campaign: Campaign) -> str:
    """SHA-256 of everything that decides a run's result (hex)."""
    text = json.dumps(campaign.to_mapping(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def manifest(campaign: Campaign) -> dict[str, Any]:
    """The store manifest of a campaign: its hash and its content as plain data."""
    return {
        "kind": "campaign",
        "hash": campaign_hash(campaign),
        "name": campaign.name,
        "file": str(campaign.file),
        "samples": campaign.samples,
        "controllers": [c.label for c in campaign.controllers],
        "campaign": campaign.to_mapping(),
    }


def sweep_points(campaign: Campaign) -> tuple[dict[str, Any], ...]:
    """The campaign's sweep points (empty without a sweep)."""
    if campaign.sweep is None:
        return ()
    return draws.sweep_points(campaign.sweep, campaign.seed)


def points_of(campaign: Campaign, controller: ControllerSpec) -> list[int | None]:
    """The sweep points a controller runs at: all of them, or [None] when it is unswept."""
    sweep = campaign.sweep
    if sweep is None or not sweep.affects(controller.name):
        return [None]
    return list(range(sweep.points))


def arms(campaign: Campaign) -> list[Arm]:
    """Every arm: scenario, then controller, then sweep point."""
    return [
        Arm(scenario, controller.label, point)
        for scenario in campaign.scenario_names
        for controller in campaign.controllers
        for point in points_of(campaign, controller)
    ]


def pairs(campaign: Campaign) -> list[Pair]:
    """The compared pairs (see the module docstring), in a fixed order."""
    out: list[Pair] = []
    sweep = campaign.sweep
    points: list[int | None] = [None] if sweep is None else list(range(sweep.points))
    for scenario in campaign.scenario_names:
        seen = set()
        for point in points:
            for first, second in itertools.combinations(campaign.controllers, 2):
                pair = Pair(
                    Arm(scenario, first.label, _at(campaign, first, point)),
                    Arm(scenario, second.label, _at(campaign, second, point)),
                    "controllers",
                )
                if pair not in seen:
                    seen.add(pair)
                    out.append(pair)
        if sweep is not None:
            for controller in campaign.controllers:
                if sweep.affects(controller.name):
                    out += _sweep_pairs(scenario, controller.label, sweep.designs())
    return out


def _sweep_pairs(scenario: str, controller: str, designs: Sequence[str]) -> list[Pair]:
    """One controller's sweep pairs: one-at-a-time points against the nominal one, grid pairs."""
    points = {name: [p for p, design in enumerate(designs) if design == name] for name in designs}
    out = []
    for p in points.get("each", []):
        nominal = points["nominal"][0]
        out.append(Pair(Arm(scenario, controller, p), Arm(scenario, controller, nominal), "sweep"))
    for p, q in itertools.combinations(points.get("grid", []), 2):
        out.append(Pair(Arm(scenario, controller, p), Arm(scenario, controller, q), "sweep"))
    return out


def _at(campaign: Campaign, controller: ControllerSpec, point: int | None) -> int | None:
    sweep = campaign.sweep
    return point if sweep is not None and sweep.affects(controller.name) else None


def task_key(digest: str, scenario: str, sample: int, controller: str, point: int | None) -> str:
    """The content key of one run (a file name: ``/`` and ``:`` are replaced)."""
    key = f"{digest[:16]}-{scenario}-s{sample:05d}-{controller}"
    key += "" if point is None else f"-p{point:04d}"
    return key.replace("/", "_").replace(":", "+")


def flat_columns(values: Mapping[str, Any]) -> dict[str, Any]:
    """Key → value with list values split into ``key[0]``, ``key[1]``, ...."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        if isinstance(value, list):
            out |= {f"{key}[{j}]": v for j, v in enumerate(value)}
        else:
            out[key] = value
    return out


def tasks(campaign: Campaign, keep_records: bool = False) -> list[Task]:
    """Every run of the campaign: scenario, then sample, then controller, then sweep point."""
    digest = campaign_hash(campaign)
    points = sweep_points(campaign)
    swept_keys = campaign.sweep.keys if campaign.sweep is not None else ()
    out = []
    for index, (scenario, ref, base) in enumerate(
        zip(campaign.scenario_names, campaign.scenarios, campaign.base_overrides, strict=True)
    ):
        for sample in range(campaign.samples):
            seed = draws.sample_seed(campaign.seed, sample)
            drawn = draws.draws(campaign, sample, index)
            settings = {
                key: value
                for p in campaign.perturbations
                for key, value in p.settings(drawn[p.key]).items()
            }
            seeded = (*base, adapter.override(SEED, seed))
            perturbed = tuple(adapter.override(k, v) for k, v in settings.items())
            for controller in campaign.controllers:
                for point in points_of(campaign, controller):
                    values = points[point] if point is not None else {}
                    swept = tuple(adapter.override(k, v) for k, v in values.items())
                    request = adapter.RunRequest(
                        scenario=ref,
                        overrides=(*seeded, *swept, *perturbed),
                        duration=campaign.duration,
                        controller=controller.name,
                        preset=controller.preset,
                        oracle_overrides=(*seeded, *swept)
                        if campaign.oracle_model == "nominal"
                        else None,
                    )
                    identity = {
                        "scenario": scenario,
                        "sweep_point": point,
                        "sample": sample,
                        "controller": controller.label,
                        SEED: seed,
                        **flat_columns({k: values.get(k) for k in swept_keys}),
                        **flat_columns(settings),
                    }
                    key = task_key(digest, scenario, sample, controller.label, point)
                    out.append(Task(key, identity, RunTask(request, keep_records)))
    return out


def _joints(campaign: Campaign) -> list[str]:
    return list(dict.fromkeys(j for names in campaign.scenario_joints for j in names))


def _metric_of(column: str, joints: Sequence[str]) -> tuple[int, str, str] | None:
    """(metric index, metric, joint) of a ``<metric>_<joint>`` column, else None."""
    for index, metric in enumerate(METRIC_UNITS):
        joint = column[len(metric) + 1 :]
        if column.startswith(f"{metric}_") and joint in joints:
            return index, metric, joint
    return None


def metric_columns(campaign: Campaign, columns: Sequence[str]) -> list[tuple[str, str, str]]:
    """(column, metric, joint) of every metric column among ``columns``, in their order."""
    joints = _joints(campaign)
    found = ((column, _metric_of(column, joints)) for column in columns)
    return [(column, parsed[1], parsed[2]) for column, parsed in found if parsed is not None]


def columns(campaign: Campaign, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The table's column order.

    Identity, status, message, wall time, seed, sweep values, drawn values, then the
    metrics (in :data:`METRIC_UNITS` order, each by joint), then any other column.
    """
    joints = _joints(campaign)
    present = list(dict.fromkeys(column for row in rows for column in row))
    leading = [*IDENTITY, "status", "message", WALL_TIME, SEED]
    swept = list(campaign.sweep.keys) if campaign.sweep is not None else []
    drawn = [t for p in campaign.perturbations for t in (p.targets or (p.key,))]

    def rank(column: str) -> tuple[int, int, int, str]:
        if column in leading:
            return (0, leading.index(column), 0, "")
        for group, keys in ((1, swept), (2, drawn)):
            for index, key in enumerate(keys):
                if column == key:
                    return (group, index, -1, "")
                if column.startswith(f"{key}[") and column.endswith("]"):
                    return (group, index, int(column[len(key) + 1 : -1]), "")
        parsed = _metric_of(column, joints)
        if parsed is not None:
            return (3, parsed[0], joints.index(parsed[2]), "")
        return (4, 0, 0, column)

    return sorted(set(present) | set(leading), key=rank)
