"""A campaign as data: what a campaign file asks for, read and checked once, frozen.

:class:`Campaign` (made by :func:`~uvms_dyn.campaign.schema.load_campaign`, checked there)
holds the scenarios, the controllers and the samples with their seed, and its parts: each
perturbed key's :class:`Perturbation` (how it is drawn per sample), the :class:`Sweep` (the
points it runs at), the :class:`Variant` objects (the same runs under more ``--set``
overrides) and the paper's :class:`Claim` objects the report answers. Durations are in
seconds; a key's values are in the units of that scenario key (docs/scenarios.md).
:meth:`Campaign.to_mapping` gives every value that decides a run's result, the input of the
campaign hash (:mod:`uvms_dyn.campaign.plan`).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uvms_dyn.experiment.controller_spec import ControllerSpec
from uvms_dyn.experiment.overrides import portable_override

PAPER_METRICS = {"voltage_sd": "sd", "reversal_dwell": "lag_time"}
"""Our metric names that ``paper.toml`` spells otherwise (the rest are spelt alike; the
reversal dwell is a reading of the paper's motion lag time, docs/metrics.md)."""
VARIANT_NAME = re.compile(r"[A-Za-z0-9_-]+")
"""A variant's name: letters, digits, ``_`` and ``-`` (it is part of the runs' file names)."""


@dataclass(frozen=True)
class Perturbation:
    """How one scenario key is drawn per sample.

    Attributes:
        key: Dotted scenario key (``actuator.deadband``).
        distribution: ``relative`` (uniform on nominal·(1 ± r)), ``uniform`` (on [low, high])
            or ``normal`` (mean, standard deviation).
        first: r, low or mean; a float, or a list for a vector key.
        second: None for relative, else high or the standard deviation (shape of ``first``).
        nominals: Relative only: each scenario's value the range is centred on (campaign
            scenario order), else None.
        shared: One standard variate for every element.
        targets: The per-joint (per-link) keys a key for every joint (link) stands for, one
            per element of the drawn value, else None (the same in every scenario).
    """

    key: str
    distribution: str
    first: Any
    second: Any
    nominals: tuple[Any, ...] | None
    shared: bool
    targets: tuple[str, ...] | None = None

    def shape(self, scenario: int) -> tuple[int, ...]:
        """Shape of the drawn value in scenario ``scenario``: () or (k,)."""
        if self.targets is not None:
            return (len(self.targets),)
        reference = self.nominals[scenario] if self.nominals is not None else self.first
        return np.shape(reference)

    def settings(self, value: Any) -> dict[str, Any]:
        """Scenario key → value of a drawn value: per target, or the key itself."""
        if self.targets is None:
            return {self.key: value}
        values = np.broadcast_to(np.asarray(value, dtype=float), (len(self.targets),))
        return {target: float(v) for target, v in zip(self.targets, values, strict=True)}

    def extremes(self, scenario: int) -> list[Any]:
        """The values a draw lies between (a normal's mean) in scenario ``scenario``."""
        if self.nominals is not None:
            nominal = np.asarray(self.nominals[scenario], dtype=float)
            return [_plain(nominal * (1.0 - self.first)), _plain(nominal * (1.0 + self.first))]
        if self.distribution == "uniform":
            return [self.first, self.second]
        return [self.first]

    def to_mapping(self) -> dict[str, Any]:
        """The perturbation as plain data (manifest and campaign hash)."""
        parameters = self.first if self.second is None else [self.first, self.second]
        out: dict[str, Any] = {self.distribution: parameters, "shared": self.shared}
        if self.nominals is not None:
            out["nominals"] = list(self.nominals)
        return out


SWEEP_DESIGNS = ("nominal", "each", "grid", "lhs")
"""The designs a sweep point belongs to, in the order of the points."""


@dataclass(frozen=True)
class Sweep:
    """The points a sweep runs at: one key at a time, a grid, a Latin hypercube, or several.

    The points are, in this order: with one-at-a-time keys, the *nominal* point (no key
    set: the scenario's and preset's values) and then each listed value of each key alone
    (``each``); every combination of the grid keys' values (``grid``); and ``lhs_points``
    Latin-hypercube points over the ``lhs`` keys' ranges at once (``lhs``).

    Attributes:
        keys: Every swept key, in file order.
        each: Key → its values taken one at a time, file order (may be empty).
        grid: Key → its values, every combination taken (may be empty).
        lhs: Key → (low, high, integer) of the Latin hypercube; an integer key draws whole
            numbers low..high (may be empty).
        lhs_points: Latin-hypercube points (0 without ``lhs`` keys).
    """

    keys: tuple[str, ...]
    each: Mapping[str, tuple[Any, ...]]
    grid: Mapping[str, tuple[Any, ...]]
    lhs: Mapping[str, tuple[float, float, bool]]
    lhs_points: int = 0

    def designs(self) -> tuple[str, ...]:
        """The design of each point (one of :data:`SWEEP_DESIGNS`), in point order."""
        out: list[str] = []
        if self.each:
            out += ["nominal"] + ["each"] * sum(len(v) for v in self.each.values())
        if self.grid:
            out += ["grid"] * int(np.prod([len(v) for v in self.grid.values()]))
        return (*out, *(["lhs"] * self.lhs_points))

    @property
    def points(self) -> int:
        """Number of sweep points."""
        return len(self.designs())

    @property
    def kind(self) -> str:
        """The designs present, joined by ``+`` (``each``, ``grid``, ``lhs``, ``each+lhs``, ...)."""
        present = [name for name, part in (("each", self.each), ("grid", self.grid),
                                           ("lhs", self.lhs)) if part]  # fmt: skip
        return "+".join(present)

    def affects(self, controller: str) -> bool:
        """Whether the sweep changes anything for controller ``controller`` (a registry name).

        ``controllers.options.<name>.<param>`` keys change only controller ``name``.
        """
        for key in self.keys:
            parts = key.split(".")
            if parts[:2] != ["controllers", "options"] or parts[2:3] == [controller]:
                return True
        return False

    def to_mapping(self) -> dict[str, Any]:
        """The sweep as plain data (manifest and campaign hash)."""
        return {
            "each": {k: list(v) for k, v in self.each.items()},
            "grid": {k: list(v) for k, v in self.grid.items()},
            "lhs": {k: list(v) for k, v in self.lhs.items()},
            "lhs_points": self.lhs_points,
        }


@dataclass(frozen=True)
class Claim:
    """A claim of the paper to test: controller ``lower`` has lower metrics than ``than``.

    Attributes:
        source: Where the paper makes it (``Table 2``).
        scenario: The campaign scenario (its name) it is tested on.
        metrics: The metrics claimed lower (names of
            :data:`~uvms_dyn.campaign.evaluation.UNITS`), on every controlled joint (a
            vehicle metric: on the vehicle).
        lower: The controller label claimed lower (listed before ``than``: arm A), or a
            variant's name (listed after ``than``: the later variant is arm A).
        than: The controller label (or variant) it is compared with (arm B).
        paper: The ``paper.toml`` table whose "reduced by" percentages stand beside ours,
            or ``""``.
        kind: ``"controllers"`` (two controllers, in every variant) or ``"variants"`` (two
            variants, for every controller).
    """

    source: str
    scenario: str
    metrics: tuple[str, ...]
    lower: str
    than: str
    paper: str = ""
    kind: str = "controllers"


@dataclass(frozen=True)
class Variant:
    """One variant of every scenario: the same runs with more ``--set`` overrides.

    Attributes:
        name: Its name (:data:`VARIANT_NAME`), in the runs' keys and the table's ``variant``.
        overrides: ``key=value`` overrides, applied after the scenario's own.
    """

    name: str
    overrides: tuple[str, ...]


@dataclass(frozen=True)
class Campaign:
    """A validated campaign file.

    Attributes:
        name: Campaign name (the file stem unless given).
        description: One line on what it studies.
        file: The campaign file.
        scenarios: How workers find each scenario (shipped name or absolute path).
        scenario_names: Each scenario's own name (unique), same order.
        scenario_digests: SHA-256 of each scenario file and its arm URDF, same order.
        scenario_joints: Each scenario's controlled joints, same order.
        base_overrides: Per scenario: the overrides every run of it gets, in this order:
            ``--arm``'s (the URDF and its overlay, :func:`uvms_dyn.assets.arm_overrides`),
            ``--vehicle``'s, the controllers.
        duration: Simulated time [s] replacing each scenario's, a mapping scenario name →
            seconds (the others keep theirs), or None (see :meth:`duration_of`).
        controllers: The controllers, in file order (the first is "A" of each pair).
        samples: Monte Carlo samples.
        seed: Campaign seed (of every draw and every sample's scenario seed).
        perturbations: The drawn keys, file order.
        oracle_model: ``"nominal"`` or ``"drawn"``: the plant a model-based controller knows.
        sweep: The sweep, or None.
        arm: The URDF replacing every scenario's arm (``--arm``; its overlay's keys are in
            ``base_overrides``), or None.
        vehicle: The vehicle file every scenario's arm rides (``--vehicle``), or None.
        claims: Claims of the paper the report answers (``[[claims]]``), file order.
        variants: The scenario variants (``[variants]``), file order; empty without.
        metrics: The metrics the statistics compare (``metrics``); empty: every metric.
    """

    name: str
    description: str
    file: Path
    scenarios: tuple[str, ...]
    scenario_names: tuple[str, ...]
    scenario_digests: tuple[str, ...]
    scenario_joints: tuple[tuple[str, ...], ...]
    base_overrides: tuple[tuple[str, ...], ...]
    duration: float | Mapping[str, float] | None
    controllers: tuple[ControllerSpec, ...]
    samples: int
    seed: int
    perturbations: tuple[Perturbation, ...]
    oracle_model: str
    sweep: Sweep | None
    arm: Path | None
    claims: tuple[Claim, ...] = ()
    vehicle: Path | None = None
    variants: tuple[Variant, ...] = ()
    metrics: tuple[str, ...] = ()

    def duration_of(self, scenario: str) -> float | None:
        """The simulated time [s] of scenario ``scenario`` (its name), or None for its own."""
        if isinstance(self.duration, Mapping):
            return self.duration.get(scenario)
        return self.duration

    @property
    def variant_names(self) -> tuple[str | None, ...]:
        """The variants' names, or (None,) without variants: what every run is repeated in."""
        return tuple(v.name for v in self.variants) or (None,)

    def variant_overrides(self, name: str | None) -> tuple[str, ...]:
        """The overrides of variant ``name`` (none for None)."""
        return next((v.overrides for v in self.variants if v.name == name), ())

    def to_mapping(self) -> dict[str, Any]:
        """Every value that decides a run's result, as plain data (the campaign hash's input).

        The name, description, sample count, controller list, metrics and claims are left
        out: they choose which runs exist or what the report asks, not what one run gives, so
        ``--resume`` may add samples or controllers to a stored campaign. The variants enter
        only when there are some (a campaign without keeps its hash). A file an override names
        by absolute path (``--arm``'s URDF, ``--vehicle``'s file) enters by its content
        (:func:`~uvms_dyn.experiment.overrides.portable_override`), so the hash is the same in
        another checkout.
        """
        variants = {"variants": {v.name: _portable(v.overrides) for v in self.variants}}
        return ({} if not self.variants else variants) | {
            "scenarios": [
                {"scenario": name, "digest": digest}
                for name, digest in zip(self.scenario_names, self.scenario_digests, strict=True)
            ],
            "base_overrides": [_portable(o) for o in self.base_overrides],
            "duration": dict(self.duration)
            if isinstance(self.duration, Mapping)
            else self.duration,
            "seed": self.seed,
            "perturb": {p.key: p.to_mapping() for p in self.perturbations},
            "oracle_model": self.oracle_model,
            "sweep": self.sweep.to_mapping() if self.sweep is not None else None,
        }


def _portable(overrides: Sequence[str]) -> list[str]:
    """The overrides as the campaign hash takes them: files by their content."""
    return [portable_override(text) for text in overrides]


def _plain(array: np.ndarray) -> Any:
    return array.tolist() if array.ndim else float(array)
