"""A campaign's runs: tasks keyed by content, the arms they form, the pairs compared, the columns.

A task is one (scenario[, variant], sample, controller[, sweep point]) run. Its key is
``<campaign hash>-<scenario>[-<variant>]-s<sample>-<controller>[-p<point>]``, where the
campaign hash covers every value that decides a run's result (see
:meth:`~uvms_dyn.campaign.campaign.Campaign.to_mapping`), so a stored row is reused only
for the very same run. A controller the sweep does not change (a sweep over another
controller's options) runs once per sample, without a sweep point.

An *arm* is what a comparison compares: one controller at one sweep point (or at none)
in one scenario and variant; its rows are paired with another arm's by sample. Compared
are, in every variant, every pair of controllers (at each sweep point, the first listed
being "A"), and for each swept controller every one-at-a-time point against the nominal
point (A the changed value) and every pair of grid points; and, with variants, every
controller (at each point) in each later variant against itself in each earlier one (A
the later). Latin-hypercube points differ in every swept key at once, so they are
summarised by rank correlations against the swept values instead
(:func:`uvms_dyn.campaign.statistics.rank_correlations`).

An *interaction* (:func:`interactions`) is a pair of controllers in a later variant beside
the same pair in an earlier one: per sample, (a − b) in the later minus (a − b) in the
earlier, what the variant changes in the comparison.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

from uvms_dyn import assets
from uvms_dyn.campaign import adapter, draws
from uvms_dyn.campaign.campaign import Campaign
from uvms_dyn.campaign.engine import WALL_TIME, Task
from uvms_dyn.campaign.evaluation import UNITS, VEHICLE, VEHICLE_UNITS, RunTask
from uvms_dyn.experiment.controller_spec import ControllerSpec

IDENTITY = ("scenario", "variant", "sweep_point", "sample", "controller")
"""The columns that name a run (``variant`` only in a campaign with variants)."""
SEED = "simulation.seed"
"""The column (and scenario key) of a sample's scenario seed."""


@dataclass(frozen=True)
class Arm:
    """One controller at one sweep point (None: unswept) in one scenario and variant.

    Attributes:
        scenario: Scenario name.
        controller: Controller label (``NAME`` or ``NAME@PRESET``).
        point: Sweep point index, or None.
        variant: Variant name, or None (a campaign without variants).
    """

    scenario: str
    controller: str
    point: int | None
    variant: str | None = None

    @property
    def label(self) -> str:
        """``controller``, ``controller #point``, each followed by `` [variant]`` if any."""
        text = self.controller if self.point is None else f"{self.controller} #{self.point}"
        return text if self.variant is None else f"{text} [{self.variant}]"

    @property
    def plain(self) -> str:
        """The label without the variant."""
        return dataclasses.replace(self, variant=None).label

    def holds(self, row: Mapping[str, Any]) -> bool:
        """Whether a table row is a run of this arm."""
        return (
            row.get("scenario") == self.scenario
            and row.get("controller") == self.controller
            and row.get("sweep_point") == self.point
            and row.get("variant") == self.variant
        )


class Pair(NamedTuple):
    """Two arms compared paired by sample: differences are A − B.

    Attributes:
        a: Arm A (the first listed controller, the lower sweep point, the later variant).
        b: Arm B.
        kind: ``"controllers"``, ``"sweep"`` or ``"variants"``.
    """

    a: Arm
    b: Arm
    kind: str


class Interaction(NamedTuple):
    """A pair of controllers in a later variant beside the same pair in an earlier one.

    Per sample the difference is (a − b) of ``pair`` minus (a − b) of ``reference``.

    Attributes:
        pair: The controllers in the later variant.
        reference: The same controllers in the earlier variant.
    """

    pair: Pair
    reference: Pair


def campaign_hash(campaign: Campaign) -> str:
    """SHA-256 of everything that decides a run's result (hex)."""
    text = json.dumps(campaign.to_mapping(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def manifest(campaign: Campaign) -> dict[str, Any]:
    """The store manifest of a campaign: its hash and its content as plain data.

    Beside them, as a run's provenance has them: ``arm`` (``--arm``'s URDF, "" without),
    ``arm_overlay`` (the keys its overlay set) and ``vehicle`` (``--vehicle``'s file, "").
    """
    arm = campaign.arm
    return {
        "kind": "campaign",
        "hash": campaign_hash(campaign),
        "name": campaign.name,
        "file": str(campaign.file),
        "samples": campaign.samples,
        "controllers": [c.label for c in campaign.controllers],
        "arm": "" if arm is None else str(arm),
        "arm_overlay": {} if arm is None else assets.arm_overlay(arm),
        "vehicle": "" if campaign.vehicle is None else str(campaign.vehicle),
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
    """Every arm: scenario, then variant, then controller, then sweep point."""
    return [
        Arm(scenario, controller.label, point, variant)
        for scenario in campaign.scenario_names
        for variant in campaign.variant_names
        for controller in campaign.controllers
        for point in points_of(campaign, controller)
    ]


def _controller_pairs(campaign: Campaign, scenario: str, variant: str | None) -> list[Pair]:
    """Every pair of controllers at every sweep point, in one scenario and variant."""
    sweep = campaign.sweep
    points: list[int | None] = [None] if sweep is None else list(range(sweep.points))
    out: list[Pair] = []
    for point in points:
        for first, second in itertools.combinations(campaign.controllers, 2):
            pair = Pair(
                Arm(scenario, first.label, _at(campaign, first, point), variant),
                Arm(scenario, second.label, _at(campaign, second, point), variant),
                "controllers",
            )
            if pair not in out:
                out.append(pair)
    return out


def pairs(campaign: Campaign) -> list[Pair]:
    """The compared pairs (see the module docstring), in a fixed order."""
    out: list[Pair] = []
    sweep = campaign.sweep
    for scenario in campaign.scenario_names:
        for variant in campaign.variant_names:
            out += _controller_pairs(campaign, scenario, variant)
            if sweep is not None:
                for controller in campaign.controllers:
                    if sweep.affects(controller.name):
                        out += _sweep_pairs(scenario, controller.label, sweep.designs(), variant)
        for earlier, later in itertools.combinations([v.name for v in campaign.variants], 2):
            for controller in campaign.controllers:
                for point in points_of(campaign, controller):
                    out.append(Pair(
                        Arm(scenario, controller.label, point, later),
                        Arm(scenario, controller.label, point, earlier),
                        "variants",
                    ))  # fmt: skip
    return out


def interactions(campaign: Campaign) -> list[Interaction]:
    """Every pair of controllers in each later variant beside itself in each earlier one."""
    out = []
    names = [v.name for v in campaign.variants]
    for scenario in campaign.scenario_names:
        for earlier, later in itertools.combinations(names, 2):
            before = _controller_pairs(campaign, scenario, earlier)
            after = _controller_pairs(campaign, scenario, later)
            out += [Interaction(a, b) for a, b in zip(after, before, strict=True)]
    return out


def _sweep_pairs(
    scenario: str, controller: str, designs: Sequence[str], variant: str | None = None
) -> list[Pair]:
    """One controller's sweep pairs: one-at-a-time points against the nominal one, grid pairs."""
    points = {name: [p for p, design in enumerate(designs) if design == name] for name in designs}

    def arm(point: int) -> Arm:
        return Arm(scenario, controller, point, variant)

    out = [Pair(arm(p), arm(points["nominal"][0]), "sweep") for p in points.get("each", [])]
    grid = itertools.combinations(points.get("grid", []), 2)
    out += [Pair(arm(p), arm(q), "sweep") for p, q in grid]
    return out


def _at(campaign: Campaign, controller: ControllerSpec, point: int | None) -> int | None:
    sweep = campaign.sweep
    return point if sweep is not None and sweep.affects(controller.name) else None


def task_key(
    digest: str,
    scenario: str,
    sample: int,
    controller: str,
    point: int | None,
    variant: str | None = None,
) -> str:
    """The content key of one run (a file name: ``/`` and ``:`` are replaced)."""
    where = scenario if variant is None else f"{scenario}-{variant}"
    key = f"{digest[:16]}-{where}-s{sample:05d}-{controller}"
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
    """Every run: scenario, then variant, then sample, then controller, then sweep point.

    The overrides of a run are the scenario's own (arm, vehicle, controllers), the
    variant's, the sample's seed, the sweep point's and the sample's draws, in this order;
    the nominal model's (``oracle_model = "nominal"``) the same without the draws.
    """
    digest = campaign_hash(campaign)
    points = sweep_points(campaign)
    swept_keys = campaign.sweep.keys if campaign.sweep is not None else ()
    out = []
    for index, (scenario, ref, base) in enumerate(
        zip(campaign.scenario_names, campaign.scenarios, campaign.base_overrides, strict=True)
    ):
        for variant in campaign.variant_names:
            named = {} if variant is None else {"variant": variant}
            for sample in range(campaign.samples):
                seed = draws.sample_seed(campaign.seed, sample)
                drawn = draws.draws(campaign, sample, index)
                settings = {
                    key: value
                    for p in campaign.perturbations
                    for key, value in p.settings(drawn[p.key]).items()
                }
                seeded = (*base, *campaign.variant_overrides(variant), adapter.override(SEED, seed))
                perturbed = tuple(adapter.override(k, v) for k, v in settings.items())
                for controller in campaign.controllers:
                    for point in points_of(campaign, controller):
                        values = points[point] if point is not None else {}
                        swept = tuple(adapter.override(k, v) for k, v in values.items())
                        request = adapter.RunRequest(
                            scenario=ref,
                            overrides=(*seeded, *swept, *perturbed),
                            duration=campaign.duration_of(scenario),
                            controller=controller.name,
                            preset=controller.preset,
                            oracle_overrides=(*seeded, *swept)
                            if campaign.oracle_model == "nominal"
                            else None,
                        )
                        identity = {
                            "scenario": scenario,
                            **named,
                            "sweep_point": point,
                            "sample": sample,
                            "controller": controller.label,
                            SEED: seed,
                            **flat_columns({k: values.get(k) for k in swept_keys}),
                            **flat_columns(settings),
                        }
                        key = task_key(digest, scenario, sample, controller.label, point, variant)
                        out.append(Task(key, identity, RunTask(request, keep_records)))
    return out


def _joints(campaign: Campaign) -> list[str]:
    return list(dict.fromkeys(j for names in campaign.scenario_joints for j in names))


def _metric_of(column: str, joints: Sequence[str]) -> tuple[int, str, str] | None:
    """(metric index, metric, joint) of a metric column, else None.

    A per-joint metric's column is ``<metric>_<joint>``; a vehicle metric's is the metric, its
    joint :data:`~uvms_dyn.campaign.evaluation.VEHICLE`.
    """
    for index, metric in enumerate(UNITS):
        if metric in VEHICLE_UNITS:
            if column == metric:
                return index, metric, VEHICLE
            continue
        joint = column[len(metric) + 1 :]
        if column.startswith(f"{metric}_") and joint in joints:
            return index, metric, joint
    return None


def metric_columns(campaign: Campaign, columns: Sequence[str]) -> list[tuple[str, str, str]]:
    """(column, metric, joint) of every metric column among ``columns``, in their order.

    Only the campaign's ``metrics`` when it names some.
    """
    joints = _joints(campaign)
    found = ((column, _metric_of(column, joints)) for column in columns)
    return [
        (column, parsed[1], parsed[2])
        for column, parsed in found
        if parsed is not None and (not campaign.metrics or parsed[1] in campaign.metrics)
    ]


def columns(campaign: Campaign, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The table's column order.

    Identity, status, message, wall time, seed, sweep values, drawn values, then the
    metrics (in :data:`METRIC_UNITS` order, each by joint), then any other column.
    """
    joints = _joints(campaign)
    present = list(dict.fromkeys(column for row in rows for column in row))
    identity = [c for c in IDENTITY if c != "variant" or campaign.variants]
    leading = [*identity, "status", "message", WALL_TIME, SEED]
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
            part = joints.index(parsed[2]) if parsed[2] in joints else len(joints)
            return (3, parsed[0], part, "")
        return (4, 0, 0, column)

    return sorted(set(present) | set(leading), key=rank)
