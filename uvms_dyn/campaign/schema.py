"""The campaign file: a Monte Carlo study or a parameter sweep as data (TOML), validated.

::

    name = "demo"
    scenario = "paper_step1"                # shipped name or path; or scenarios = [...]
    duration = 5.0                          # optional: replaces simulation.duration [s]
    controllers = ["pid", "asmc_pid_fat@sim"]   # NAME or NAME@PRESET
    samples = 8                             # Monte Carlo samples (each one drawn plant)
    seed = 1
    oracle_model = "nominal"                # the oracle's model: "nominal" or "drawn" plant
    [perturb]                               # any key `uvms run --set` accepts
    "actuator.deadband" = { relative = 0.2, shared = true }  # nominal·(1 ± 0.2), uniform
    "sensor.noise" = { uniform = [0.0, 0.05] }
    "water.current.velocity" = { normal = [[0.1, 0.0, 0.0], [0.05, 0.05, 0.0]] }
    [sweep]                                 # optional: a grid ...
    "controllers.options.asmc_pid_fat.omega" = [0.1, 0.2, 0.5]
    # ... or a Latin hypercube: "<key>" = { lhs = [lo, hi] } with sweep_points = N

Distributions draw one value per element of the key's value (a vector such as the
current velocity gets independent elements) unless ``shared = true``, which draws one
standard variate for all elements. A key that sets one value for every joint at once
(today's ``actuator.<param>``) must say ``shared = true``: per-joint keys, drawn
independently per joint, come with the per-joint scenario schema. Every perturbation
and sweep key is checked by applying it to every scenario (the perturbation's extreme
values, or its mean for a normal, and every sweep value), so a key that does not exist
or a value the scenario rejects is a :class:`~uvms_dyn.errors.CampaignError` naming the
campaign file, the key and the scenario's own message, before anything runs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uvms_dyn import assets
from uvms_dyn.campaign import adapter
from uvms_dyn.errors import CampaignError, UvmsError, did_you_mean
from uvms_dyn.experiment.controller_spec import ControllerSpec, resolve_controller
from uvms_dyn.experiment.limits import check_limits
from uvms_dyn.experiment.tomlio import read_toml

TOP_KEYS = (
    "name", "description", "scenario", "scenarios", "duration", "controllers", "samples",
    "seed", "oracle_model", "perturb", "sweep", "sweep_points",
)  # fmt: skip
DISTRIBUTIONS = ("relative", "uniform", "normal")
ORACLE_MODELS = ("nominal", "drawn")
RESERVED_KEYS = {
    "simulation.seed": "each sample draws its own seed from the campaign seed",
    "simulation.duration": "the campaign's duration sets it",
    "controllers.names": "the campaign's controllers set it",
    "arm.urdf": "--arm sets it",
}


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
    """

    key: str
    distribution: str
    first: Any
    second: Any
    nominals: tuple[Any, ...] | None
    shared: bool

    def shape(self, scenario: int) -> tuple[int, ...]:
        """Shape of the drawn value in scenario ``scenario``: () or (k,)."""
        reference = self.nominals[scenario] if self.nominals is not None else self.first
        return np.shape(reference)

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


@dataclass(frozen=True)
class Sweep:
    """A grid (every combination of the listed values) or a Latin hypercube over keys.

    Attributes:
        keys: Dotted scenario keys.
        grid: The values of each key (grid), or None.
        bounds: (low, high) of each key (Latin hypercube), or None.
        points: Number of sweep points (the grid's product, or ``sweep_points``).
    """

    keys: tuple[str, ...]
    grid: tuple[tuple[Any, ...], ...] | None
    bounds: tuple[tuple[float, float], ...] | None
    points: int

    @property
    def kind(self) -> str:
        """``"grid"`` or ``"lhs"``."""
        return "grid" if self.grid is not None else "lhs"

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
        if self.grid is not None:
            return {"grid": {k: list(v) for k, v in zip(self.keys, self.grid, strict=True)}}
        bounds = {k: list(b) for k, b in zip(self.keys, self.bounds or (), strict=True)}
        return {"lhs": bounds, "points": self.points}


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
        base_overrides: Per scenario: the overrides every run of it gets (arm, controllers).
        duration: Simulated time [s] replacing each scenario's, or None.
        controllers: The controllers, in file order (the first is "A" of each pair).
        samples: Monte Carlo samples.
        seed: Campaign seed (of every draw and every sample's scenario seed).
        perturbations: The drawn keys, file order.
        oracle_model: ``"nominal"`` or ``"drawn"``: the plant a model-based controller knows.
        sweep: The sweep, or None.
        arm: The URDF replacing every scenario's arm (``--arm``), or None.
    """

    name: str
    description: str
    file: Path
    scenarios: tuple[str, ...]
    scenario_names: tuple[str, ...]
    scenario_digests: tuple[str, ...]
    scenario_joints: tuple[tuple[str, ...], ...]
    base_overrides: tuple[tuple[str, ...], ...]
    duration: float | None
    controllers: tuple[ControllerSpec, ...]
    samples: int
    seed: int
    perturbations: tuple[Perturbation, ...]
    oracle_model: str
    sweep: Sweep | None
    arm: Path | None

    def to_mapping(self) -> dict[str, Any]:
        """Every value that decides a run's result, as plain data (the campaign hash's input).

        The name, description, sample count and controller list are left out: they
        choose which runs exist, not what one run gives, so ``--resume`` may add samples
        or controllers to a stored campaign.
        """
        return {
            "scenarios": [
                {"scenario": name, "digest": digest}
                for name, digest in zip(self.scenario_names, self.scenario_digests, strict=True)
            ],
            "base_overrides": [list(o) for o in self.base_overrides],
            "duration": self.duration,
            "seed": self.seed,
            "perturb": {p.key: p.to_mapping() for p in self.perturbations},
            "oracle_model": self.oracle_model,
            "sweep": self.sweep.to_mapping() if self.sweep is not None else None,
        }


def resolve_campaign(path: str | Path) -> Path:
    """A campaign file path; a bare name without ``.toml`` means a shipped campaign.

    Raises:
        CampaignError: the file does not exist.
    """
    candidate = Path(path)
    if not candidate.suffix and not candidate.exists():
        candidate = assets.CAMPAIGN_DIR / f"{candidate}.toml"
    if not candidate.is_file():
        shipped = sorted(p.stem for p in assets.CAMPAIGN_DIR.glob("*.toml"))
        raise CampaignError(f"campaign file not found: {path} (shipped campaigns: {shipped})")
    return candidate


def load_campaign(
    path: str | Path, arm: str | Path | None = None, allow_large: bool = False
) -> Campaign:
    """Read and validate a campaign file; every key is checked against every scenario.

    Every scenario, and every scenario with one perturbation at an extreme or one sweep
    value, is also checked against the resource limits of
    :mod:`uvms_dyn.experiment.limits` (unless ``allow_large``).

    Args:
        path: A TOML file, or the name of a shipped campaign.
        arm: ``--arm``: a shipped arm's name or a URDF path replacing the scenarios' arm.
        allow_large: Lift the resource limits.

    Raises:
        CampaignError: a missing or malformed file, an unknown key (with the nearest
            valid key), a bad value, a key or value a scenario rejects, or a run beyond a
            resource limit.
    """
    file = resolve_campaign(path)
    data = read_toml(file, CampaignError)
    where = _Where(file)
    where.known_keys(data, TOP_KEYS, "")
    arm_path = assets.arm_path(arm) if arm is not None else None

    name = where.text(data, "name", file.stem)
    description = where.text(data, "description", "")
    references = _scenario_list(data, where)
    duration = data.get("duration")
    if duration is not None and not (_is_number(duration) and duration > 0):
        raise where.error("duration", duration, "expected a number of seconds > 0")
    controllers = _controllers(data, where)
    samples = where.integer(data, "samples", None, minimum=1)
    seed = where.integer(data, "seed", 0, minimum=0)
    oracle_model = where.text(data, "oracle_model", "nominal")
    if oracle_model not in ORACLE_MODELS:
        hint = did_you_mean(oracle_model, ORACLE_MODELS)
        raise where.error("oracle_model", oracle_model, f"expected one of {ORACLE_MODELS}{hint}")

    refs, names, digests, bases, loaded = [], [], [], [], []
    for text in references:
        try:
            ref = adapter.scenario_reference(text, file.parent)
            arm_override = [adapter.override("arm.urdf", str(arm_path))] if arm_path else []
            scenario = adapter.check(ref, arm_override, duration)
            check_limits(scenario, allow_large)
        except UvmsError as exc:
            raise where.error("scenario", text, str(exc)) from None
        listed = list(scenario.controllers.names)
        wanted = list(dict.fromkeys([*listed, *(c.name for c in controllers)]))
        base = (*arm_override, adapter.override("controllers.names", wanted))
        refs.append(ref)
        names.append(scenario.name)
        digests.append(adapter.digest(scenario))
        bases.append(base)
        loaded.append(scenario)
    if len(set(names)) != len(names):
        raise where.error("scenarios", references, f"names a scenario twice (names {names})")

    perturbations = tuple(
        _perturbation(key, entry, loaded, where)
        for key, entry in where.table(data, "perturb").items()
    )
    sweep = _sweep(data, where)
    if sweep is not None:
        both = sorted(set(sweep.keys) & {p.key for p in perturbations})
        if both:
            raise where.error("sweep", both, "keys both swept and perturbed")
    campaign = Campaign(
        name=name,
        description=description,
        file=file,
        scenarios=tuple(refs),
        scenario_names=tuple(names),
        scenario_digests=tuple(digests),
        scenario_joints=tuple(scenario.arm.controlled for scenario in loaded),
        base_overrides=tuple(bases),
        duration=float(duration) if duration is not None else None,
        controllers=controllers,
        samples=samples,
        seed=seed,
        perturbations=perturbations,
        oracle_model=oracle_model,
        sweep=sweep,
        arm=arm_path,
    )
    _check_keys(campaign, where, allow_large)
    return campaign


# --------------------------------------------------------------------------- sections


class _Where:
    """Error messages that name the campaign file, the key and the value."""

    def __init__(self, file: Path):
        self.file = file

    def error(self, key: str, value: Any, problem: str) -> CampaignError:
        return CampaignError(f"{self.file}: key {key!r} = {value!r}: {problem}")

    def known_keys(self, data: Mapping[str, Any], valid: Sequence[str], prefix: str) -> None:
        for key in data:
            if key not in valid:
                full = f"{prefix}{key}"
                hint = did_you_mean(full, [f"{prefix}{v}" for v in valid])
                raise CampaignError(
                    f"{self.file}: unknown key {full!r}{hint}; valid keys here: {list(valid)}"
                )

    def text(self, data: Mapping[str, Any], key: str, default: str) -> str:
        value = data.get(key, default)
        if not isinstance(value, str):
            raise self.error(key, value, "expected a string")
        return value

    def integer(self, data: Mapping[str, Any], key: str, default: int | None, minimum: int) -> int:
        value = data.get(key, default)
        if value is None:
            raise CampaignError(f"{self.file}: key {key!r} is required")
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.error(key, value, f"expected an integer >= {minimum}")
        return value

    def table(self, data: Mapping[str, Any], key: str) -> dict[str, Any]:
        value = data.get(key, {})
        if not isinstance(value, dict):
            raise self.error(key, value, "expected a table")
        return value


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _plain(array: np.ndarray) -> Any:
    return array.tolist() if array.ndim else float(array)


def _scenario_list(data: Mapping[str, Any], where: _Where) -> list[str]:
    if ("scenario" in data) == ("scenarios" in data):
        raise CampaignError(f"{where.file}: give exactly one of 'scenario' or 'scenarios'")
    if "scenario" in data:
        value = data["scenario"]
        if not isinstance(value, str):
            raise where.error("scenario", value, "expected a scenario name or path")
        return [value]
    value = data["scenarios"]
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise where.error("scenarios", value, "expected a non-empty list of scenario names")
    return value


def _controllers(data: Mapping[str, Any], where: _Where) -> tuple[ControllerSpec, ...]:
    value = data.get("controllers")
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise where.error("controllers", value, "expected a non-empty list of NAME or NAME@PRESET")
    specs = []
    for text in value:
        try:
            specs.append(resolve_controller(text))
        except UvmsError as exc:
            raise where.error("controllers", text, str(exc)) from None
    labels = [spec.label for spec in specs]
    if len(set(labels)) != len(labels):
        raise where.error("controllers", value, "names a controller twice")
    return tuple(specs)


def _numbers(value: Any) -> np.ndarray | None:
    """A float or a flat list of floats as an array, else None."""
    if _is_number(value):
        return np.asarray(float(value))
    if isinstance(value, list) and value and all(_is_number(v) for v in value):
        return np.asarray(value, dtype=float)
    return None


def _perturbation(key: str, entry: Any, scenarios: Sequence[Any], where: _Where) -> Perturbation:
    label = f"perturb.{key}"
    if not isinstance(entry, dict):
        raise where.error(label, entry, "expected a table such as { relative = 0.2 }")
    where.known_keys(entry, (*DISTRIBUTIONS, "shared"), f"perturb.{key}.")
    chosen = [name for name in DISTRIBUTIONS if name in entry]
    if len(chosen) != 1:
        raise where.error(label, entry, f"expected exactly one distribution of {DISTRIBUTIONS}")
    distribution = chosen[0]
    shared = entry.get("shared", False)
    if not isinstance(shared, bool):
        raise where.error(f"{label}.shared", shared, "expected true or false")
    if key in RESERVED_KEYS:
        raise where.error(label, entry, f"cannot be perturbed: {RESERVED_KEYS[key]}")
    if adapter.names_every_joint(key) and not shared:
        raise where.error(
            label, entry, "sets one value for every joint at once: add shared = true "
            "(independent per-joint draws need per-joint keys)",
        )  # fmt: skip
    value = entry[distribution]
    if distribution == "relative":
        first = _numbers(value)
        if first is None or first.ndim or first < 0:
            raise where.error(f"{label}.relative", value, "expected a number >= 0")
        nominals = []
        for scenario in scenarios:
            nominal = adapter.nominal_value(scenario, key)
            if _numbers(nominal) is None:
                raise where.error(
                    label, entry, f"has no single numeric nominal value in scenario "
                    f"{scenario.name!r} ({nominal!r}); give uniform or normal bounds instead",
                )  # fmt: skip
            nominals.append(nominal)
        return Perturbation(key, distribution, float(first), None, tuple(nominals), shared)
    pair = value if isinstance(value, list) and len(value) == 2 else [None, None]
    first, second = _numbers(pair[0]), _numbers(pair[1])
    names = "[low, high]" if distribution == "uniform" else "[mean, standard deviation]"
    if first is None or second is None or first.shape != second.shape:
        raise where.error(f"{label}.{distribution}", value, f"expected {names}, numbers or lists")
    if distribution == "uniform" and np.any(first > second):
        raise where.error(f"{label}.uniform", value, "low must not exceed high")
    if distribution == "normal" and np.any(second < 0):
        raise where.error(f"{label}.normal", value, "the standard deviation must be >= 0")
    return Perturbation(key, distribution, _plain(first), _plain(second), None, shared)


def _sweep(data: Mapping[str, Any], where: _Where) -> Sweep | None:
    table = where.table(data, "sweep")
    points_value = data.get("sweep_points")
    if not table:
        if points_value is not None or "sweep" in data:
            raise where.error("sweep", table, "an empty sweep: give keys with values or bounds")
        return None
    keys = tuple(table)
    for key in keys:
        if key in RESERVED_KEYS:
            raise where.error(f"sweep.{key}", table[key], f"cannot be swept: {RESERVED_KEYS[key]}")
    is_lhs = [isinstance(v, dict) for v in table.values()]
    if any(is_lhs) and not all(is_lhs):
        raise where.error("sweep", table, "mixes grid lists and { lhs = [low, high] } tables")
    if not all(is_lhs):
        for key, values in table.items():
            if not isinstance(values, list) or not values:
                raise where.error(f"sweep.{key}", values, "expected a non-empty list of values")
        if points_value is not None:
            raise where.error("sweep_points", points_value, "only a Latin hypercube takes it")
        grid = tuple(tuple(table[key]) for key in keys)
        return Sweep(keys, grid, None, int(np.prod([len(v) for v in grid])))
    bounds = []
    for key, entry in table.items():
        where.known_keys(entry, ("lhs",), f"sweep.{key}.")
        low_high = entry.get("lhs")
        if (
            not isinstance(low_high, list)
            or len(low_high) != 2
            or not all(_is_number(v) for v in low_high)
            or low_high[0] >= low_high[1]
        ):
            raise where.error(f"sweep.{key}.lhs", low_high, "expected [low, high], low < high")
        bounds.append((float(low_high[0]), float(low_high[1])))
    points = where.integer(data, "sweep_points", None, minimum=1)
    return Sweep(keys, None, tuple(bounds), points)


def _check_keys(campaign: Campaign, where: _Where, allow_large: bool) -> None:
    """Apply every perturbation's extremes and every sweep value to every scenario."""
    sweep = campaign.sweep
    swept: list[tuple[str, Any]] = []
    if sweep is not None:
        values = sweep.grid if sweep.grid is not None else sweep.bounds or ()
        for key, options in zip(sweep.keys, values, strict=True):
            swept += [(key, option) for option in options]
    for index, (ref, base) in enumerate(
        zip(campaign.scenarios, campaign.base_overrides, strict=True)
    ):
        trials = [(f"sweep.{key}", key, value) for key, value in swept]
        for perturbation in campaign.perturbations:
            label = f"perturb.{perturbation.key}"
            trials += [(label, perturbation.key, v) for v in perturbation.extremes(index)]
        for label, key, value in trials:
            try:
                trial = adapter.check(ref, [*base, adapter.override(key, value)], campaign.duration)
                check_limits(trial, allow_large)
            except UvmsError as exc:
                raise where.error(label, value, str(exc)) from None
