"""The campaign file: a Monte Carlo study or a parameter sweep as TOML, read and checked.

:func:`load_campaign` reads the file below into a frozen
:class:`~uvms_dyn.campaign.campaign.Campaign` (the campaign as data), every key and value
checked, and every perturbed and swept key tried on every scenario::

    name = "demo"
    scenario = "paper_step1"                # shipped name or path; or scenarios = [...]
    duration = 5.0                          # optional: replaces simulation.duration [s]
                                            # (or a table: scenario name -> seconds)
    controllers = ["pid", "asmc_pid_fat@sim"]   # NAME or NAME@PRESET
    samples = 8                             # Monte Carlo samples (each one drawn plant)
    seed = 1
    oracle_model = "nominal"                # the oracle's and the DP's model: "nominal"/"drawn"
    metrics = ["overshoot", "mate"]         # optional: the metrics the statistics test
    [variants]                              # optional: the same runs under scenario variants
    fixed = ['base.vehicle="uvic1"', 'base.kind="fixed"']
    dp = ['base.vehicle="uvic1"', 'base.kind="dp"']
    [perturb]                               # any key `uvms run --set` accepts
    "actuator.deadband" = { relative = 0.2 }  # each joint's nominal·(1 ± 0.2), uniform
    "sensor.noise" = { uniform = [0.0, 0.05] }
    "water.current.velocity" = { normal = [[0.1, 0.0, 0.0], [0.05, 0.05, 0.0]] }
    [sweep]                                 # optional: a grid (every combination) ...
    "controllers.options.asmc_pid_fat.omega" = [0.1, 0.2, 0.5]
    # ... one key at a time: "<key>" = { each = [v1, v2, ...] } (beside the nominal point),
    # a Latin hypercube: "<key>" = { lhs = [lo, hi] } (integer = true for whole numbers)
    # with sweep_points = N, or several of these (one table may hold each and lhs)
    [[claims]]                              # optional: claims of the paper the report answers
    source = "Table 2"
    scenario = "paper_step1"
    metrics = ["overshoot", "steady_state_error"]
    lower = "asmc_pid_fat@sim"              # claimed lower than ... (or two variants)
    than = "pid"                            # ... this one (listed after it)
    paper = "table2"                        # optional: the paper's "reduced by" beside ours

Distributions draw one value per element of the key's value (a vector such as the
current velocity gets independent elements) unless ``shared = true``, which draws one
standard variate for all elements. A key that sets one value for every joint or link
(``actuator.<param>``, ``hydro.<param>``) stands for its per-joint (per-link) keys
(:func:`uvms_dyn.campaign.adapter.targets`): it is drawn as one element per joint (link),
each around that joint's own nominal value for ``relative``, independently unless
``shared = true``, and set and tabled per joint (``actuator.neck.deadband``). Every perturbation
and sweep key is checked by applying it to every scenario (the perturbation's extreme
values, or its mean for a normal, and every sweep value), so a key that does not exist
or a value the scenario rejects is a :class:`~uvms_dyn.errors.CampaignError` naming the
campaign file, the key and the scenario's own message, before anything runs.

Variants (``[variants]``: a name → ``--set`` overrides each) run every sample, controller and
sweep point once more per variant, on the same draws (common random numbers): each variant's
overrides come after the scenario's own and before the sweep's and the draws'. A key a
variant sets may be neither perturbed nor swept, and every perturbed key must have the same
nominal value and the same per-name keys in every variant of a scenario, so that a sample is
the same plant in each. A claim's ``lower`` and ``than`` name either two controllers (the
claim is answered in every variant, and its change between variants, the interaction,
beside) or two variants (the same controller in both, for every controller).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uvms_dyn import assets
from uvms_dyn.campaign import adapter
from uvms_dyn.campaign.campaign import (
    PAPER_METRICS,
    VARIANT_NAME,
    Campaign,
    Claim,
    Perturbation,
    Sweep,
    Variant,
    _plain,
)
from uvms_dyn.campaign.evaluation import UNITS
from uvms_dyn.errors import CampaignError, UvmsError, did_you_mean
from uvms_dyn.experiment.controller_spec import ControllerSpec, resolve_controller
from uvms_dyn.experiment.limits import check_limits
from uvms_dyn.experiment.overrides import parse_override
from uvms_dyn.experiment.scenario import Scenario
from uvms_dyn.experiment.tomlio import read_toml
from uvms_dyn.paper import paper_data

TOP_KEYS = (
    "name", "description", "scenario", "scenarios", "duration", "controllers", "samples",
    "seed", "oracle_model", "metrics", "variants", "perturb", "sweep", "sweep_points", "claims",
)  # fmt: skip
CLAIM_KEYS = ("source", "scenario", "metrics", "lower", "than", "paper")
DISTRIBUTIONS = ("relative", "uniform", "normal")
ORACLE_MODELS = ("nominal", "drawn")
RESERVED_KEYS = {
    "simulation.seed": "each sample draws its own seed from the campaign seed",
    "simulation.duration": "the campaign's duration sets it",
    "controllers.names": "the campaign's controllers set it",
    "arm.urdf": "--arm sets it",
}


def resolve_campaign(path: str | Path) -> Path:
    """A campaign file path; a bare name without ``.toml`` means a shipped campaign.

    Raises:
        CampaignError: the file does not exist.
    """
    candidate = Path(path)
    if not candidate.suffix and not candidate.is_file():  # a folder of that name is no campaign
        candidate = assets.CAMPAIGN_DIR / f"{candidate}.toml"
    if not candidate.is_file():
        shipped = sorted(p.stem for p in assets.CAMPAIGN_DIR.glob("*.toml"))
        raise CampaignError(f"campaign file not found: {path} (shipped campaigns: {shipped})")
    return candidate


def load_campaign(
    path: str | Path,
    arm: str | Path | None = None,
    allow_large: bool = False,
    vehicle: str | Path | None = None,
) -> Campaign:
    """Read and validate a campaign file; every key is checked against every scenario.

    Every scenario, and every scenario with one perturbation at an extreme or one sweep
    value, is also checked against the resource limits of
    :mod:`uvms_dyn.experiment.limits` (unless ``allow_large``).

    Args:
        path: A TOML file, or the name of a shipped campaign.
        arm: ``--arm``: a shipped arm's name or a URDF path replacing the scenarios' arm,
            with its overlay (as ``uvms run --arm``: under the campaign's own keys).
        allow_large: Lift the resource limits.
        vehicle: ``--vehicle``: a shipped vehicle's name or a vehicle file every scenario's
            arm rides (``base.vehicle``).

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
    vehicle_path = assets.vehicle_path(vehicle) if vehicle is not None else None
    arm_and_vehicle = (*assets.arm_overrides(arm_path), *assets.vehicle_overrides(vehicle_path))

    name = where.text(data, "name", file.stem)
    description = where.text(data, "description", "")
    references = _scenario_list(data, where)
    duration = _duration(data, where)
    controllers = _controllers(data, where)
    samples = where.integer(data, "samples", None, minimum=1)
    seed = where.integer(data, "seed", 0, minimum=0)
    oracle_model = where.text(data, "oracle_model", "nominal")
    if oracle_model not in ORACLE_MODELS:
        hint = did_you_mean(oracle_model, ORACLE_MODELS)
        raise where.error("oracle_model", oracle_model, f"expected one of {ORACLE_MODELS}{hint}")
    metrics = _metrics(data, where)
    variants = _variants(data, where, controllers)

    refs, names, digests, bases, loaded = [], [], [], [], []
    for text in references:
        try:
            ref = adapter.scenario_reference(text, file.parent)
            own = _own(duration, adapter.load(ref, arm_and_vehicle).name)
            scenario = adapter.check(ref, arm_and_vehicle, own)
            check_limits(scenario, allow_large)
        except UvmsError as exc:
            raise where.error("scenario", text, str(exc)) from None
        listed = list(scenario.controllers.names)
        wanted = list(dict.fromkeys([*listed, *(c.name for c in controllers)]))
        base = (*arm_and_vehicle, adapter.override("controllers.names", wanted))
        refs.append(ref)
        names.append(scenario.name)
        digests.append(adapter.digest(scenario))
        bases.append(base)
        loaded.append(_in_variants(ref, base, own, variants, where, allow_large) or (scenario,))
    if len(set(names)) != len(names):
        raise where.error("scenarios", references, f"names a scenario twice (names {names})")
    if isinstance(duration, dict) and set(duration) - set(names):
        unknown = sorted(set(duration) - set(names))
        raise where.error("duration", unknown, f"not scenarios of the campaign {names}")
    first = variants[0].overrides if variants else ()

    def probe(index: int, label: str, key: str) -> None:
        """Raise the scenario's own error if it rejects ``key`` (set to 1) at all."""
        overrides = [*bases[index], *first, adapter.override(key, 1.0)]
        try:
            adapter.check(refs[index], overrides, _own(duration, names[index]))
        except UvmsError as exc:
            raise where.error(label, key, str(exc)) from None

    perturbations = tuple(
        _perturbation(key, entry, loaded, where, probe)
        for key, entry in where.table(data, "perturb").items()
    )
    settings = [key for p in perturbations for key in (p.targets or (p.key,))]
    twice = sorted({key for key in settings if settings.count(key) > 1})
    if twice:
        raise where.error(
            "perturb", twice, "perturbs these keys twice (a key for every joint or link "
            "stands for its per-joint or per-link keys)",
        )  # fmt: skip
    sweep = _sweep(data, where)
    if sweep is not None:
        both = sorted(set(sweep.keys) & {p.key for p in perturbations})
        if both:
            raise where.error("sweep", both, "keys both swept and perturbed")
    drawn = {*settings, *(p.key for p in perturbations), *(sweep.keys if sweep else ())}
    for variant in variants:
        clash = sorted({parse_override(text)[0] for text in variant.overrides} & drawn)
        if clash:
            raise where.error(
                f"variants.{variant.name}", list(variant.overrides),
                f"sets {clash}, which the campaign also perturbs or sweeps",
            )  # fmt: skip
    campaign = Campaign(
        name=name,
        description=description,
        file=file,
        scenarios=tuple(refs),
        scenario_names=tuple(names),
        scenario_digests=tuple(digests),
        scenario_joints=tuple(scenario[0].arm.controlled for scenario in loaded),
        base_overrides=tuple(bases),
        duration=duration,
        controllers=controllers,
        samples=samples,
        seed=seed,
        perturbations=perturbations,
        oracle_model=oracle_model,
        sweep=sweep,
        arm=arm_path,
        claims=_claims(data, where, tuple(names), controllers, variants),
        vehicle=vehicle_path,
        variants=variants,
        metrics=metrics,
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


def _duration(data: Mapping[str, Any], where: _Where) -> float | dict[str, float] | None:
    """``duration``: seconds for every scenario, a table scenario name → seconds, or None."""
    value = data.get("duration")
    if value is None:
        return None
    if isinstance(value, dict) and value:
        for scenario, seconds in value.items():
            if not (_is_number(seconds) and seconds > 0):
                raise where.error(f"duration.{scenario}", seconds, "expected seconds > 0")
        return {scenario: float(seconds) for scenario, seconds in value.items()}
    if not (_is_number(value) and value > 0):
        raise where.error(
            "duration", value, "expected a number of seconds > 0, or a table of them by scenario"
        )
    return float(value)


def _own(duration: float | Mapping[str, float] | None, scenario: str) -> float | None:
    """The duration [s] of scenario ``scenario`` (None: its own)."""
    return duration.get(scenario) if isinstance(duration, Mapping) else duration


def _metrics(data: Mapping[str, Any], where: _Where) -> tuple[str, ...]:
    """``metrics``: the metrics the statistics test (empty: every one)."""
    value = data.get("metrics")
    if value is None:
        return ()
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise where.error("metrics", value, "expected a non-empty list of metric names")
    for metric in value:
        if metric not in UNITS:
            hint = did_you_mean(metric, UNITS)
            raise where.error("metrics", metric, f"unknown metric{hint}; valid: {list(UNITS)}")
    return tuple(dict.fromkeys(value))


def _variants(
    data: Mapping[str, Any], where: _Where, controllers: Sequence[ControllerSpec]
) -> tuple[Variant, ...]:
    """``[variants]``: two or more named lists of ``--set`` overrides."""
    table = where.table(data, "variants")
    if not table:
        if "variants" in data:
            raise where.error("variants", table, "expected two or more variants")
        return ()
    if len(table) < 2:
        raise where.error("variants", table, "expected two or more variants to compare")
    labels = {c.label for c in controllers}
    out = []
    for name, overrides in table.items():
        label = f"variants.{name}"
        if not VARIANT_NAME.fullmatch(name) or name in labels:
            raise where.error(
                label, overrides, "a variant's name is letters, digits, _ and -, and no "
                "controller's label",
            )  # fmt: skip
        if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
            raise where.error(label, overrides, "expected a list of key=value overrides")
        for text in overrides:
            try:
                key, _ = parse_override(text)
            except UvmsError as exc:
                raise where.error(label, text, str(exc)) from None
            if key in RESERVED_KEYS:
                raise where.error(label, text, f"cannot be set by a variant: {RESERVED_KEYS[key]}")
        out.append(Variant(name, tuple(overrides)))
    return tuple(out)


def _in_variants(
    ref: str,
    base: Sequence[str],
    duration: float | None,
    variants: Sequence[Variant],
    where: _Where,
    allow_large: bool,
) -> tuple[Scenario, ...]:
    """The scenario in each variant (empty without variants), each checked."""
    out = []
    for variant in variants:
        try:
            scenario = adapter.check(ref, [*base, *variant.overrides], duration)
            check_limits(scenario, allow_large)
        except UvmsError as exc:
            raise where.error(f"variants.{variant.name}", list(variant.overrides),
                              str(exc)) from None  # fmt: skip
        out.append(scenario)
    return tuple(out)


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


def _perturbation(
    key: str,
    entry: Any,
    scenarios: Sequence[Sequence[Scenario]],
    where: _Where,
    probe: Callable[[int, str, str], None],
) -> Perturbation:
    """One ``[perturb]`` entry, resolved in every scenario (each in every variant)."""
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
    per_name = {adapter.targets(one, key) for variants in scenarios for one in variants}
    if len(per_name) > 1:
        raise where.error(
            label, entry, "stands for other joints, links or thrusters in each scenario or variant"
        )
    targets = per_name.pop()
    value = entry[distribution]
    if distribution == "relative":
        first = _numbers(value)
        if first is None or first.ndim or first < 0:
            raise where.error(f"{label}.relative", value, "expected a number >= 0")
        nominals = []
        for index, variants in enumerate(scenarios):
            scenario = variants[0]
            nominal = adapter.nominal_value(scenario, key)
            if _numbers(nominal) is None:
                probe(index, label, key)  # the scenario's own message for a key it lacks
                raise where.error(
                    label, entry, f"has no single numeric nominal value in scenario "
                    f"{scenario.name!r} ({nominal!r}); give uniform or normal bounds instead",
                )  # fmt: skip
            others = [adapter.nominal_value(one, key) for one in variants[1:]]
            if any(other != nominal for other in others):
                raise where.error(
                    label, entry, f"has another nominal value in each variant of scenario "
                    f"{scenario.name!r} ({[nominal, *others]!r}): a sample would be another "
                    "plant in each",
                )  # fmt: skip
            nominals.append(nominal)
        return Perturbation(key, distribution, float(first), None, tuple(nominals), shared, targets)
    pair = value if isinstance(value, list) and len(value) == 2 else [None, None]
    first, second = _numbers(pair[0]), _numbers(pair[1])
    names = "[low, high]" if distribution == "uniform" else "[mean, standard deviation]"
    if first is None or second is None or first.shape != second.shape:
        raise where.error(f"{label}.{distribution}", value, f"expected {names}, numbers or lists")
    if targets is not None and first.shape not in ((), (len(targets),)):
        raise where.error(
            f"{label}.{distribution}", value,
            f"expected numbers, or lists of {len(targets)} (one per name of {list(targets)})",
        )  # fmt: skip
    if distribution == "uniform" and np.any(first > second):
        raise where.error(f"{label}.uniform", value, "low must not exceed high")
    if distribution == "normal" and np.any(second < 0):
        raise where.error(f"{label}.normal", value, "the standard deviation must be >= 0")
    return Perturbation(key, distribution, _plain(first), _plain(second), None, shared, targets)


def _sweep(data: Mapping[str, Any], where: _Where) -> Sweep | None:
    table = where.table(data, "sweep")
    points_value = data.get("sweep_points")
    if not table:
        if points_value is not None or "sweep" in data:
            raise where.error("sweep", table, "an empty sweep: give keys with values or bounds")
        return None
    each: dict[str, tuple[Any, ...]] = {}
    grid: dict[str, tuple[Any, ...]] = {}
    lhs: dict[str, tuple[float, float, bool]] = {}
    for key, entry in table.items():
        label = f"sweep.{key}"
        if key in RESERVED_KEYS:
            raise where.error(label, entry, f"cannot be swept: {RESERVED_KEYS[key]}")
        if isinstance(entry, list):
            if not entry:
                raise where.error(label, entry, "expected a non-empty list of values")
            grid[key] = tuple(entry)
            continue
        if not isinstance(entry, dict) or not entry:
            raise where.error(
                label, entry, "expected a list of values (grid), or a table with each = [...] "
                "(one at a time) and/or lhs = [low, high] (Latin hypercube)",
            )  # fmt: skip
        where.known_keys(entry, ("each", "lhs", "integer"), f"{label}.")
        if "each" in entry:
            values = entry["each"]
            if not isinstance(values, list) or not values:
                raise where.error(f"{label}.each", values, "expected a non-empty list of values")
            each[key] = tuple(values)
        integer = entry.get("integer", False)
        if not isinstance(integer, bool):
            raise where.error(f"{label}.integer", integer, "expected true or false")
        if "lhs" in entry:
            low_high = entry["lhs"]
            if (
                not isinstance(low_high, list)
                or len(low_high) != 2
                or not all(_is_number(v) for v in low_high)
                or low_high[0] >= low_high[1]
                or (integer and not all(float(v).is_integer() for v in low_high))
            ):
                whole = ", whole numbers (integer = true)" if integer else ""
                raise where.error(
                    f"{label}.lhs", low_high, f"expected [low, high], low < high{whole}"
                )
            lhs[key] = (float(low_high[0]), float(low_high[1]), integer)
        elif integer:
            raise where.error(f"{label}.integer", integer, "only a Latin hypercube takes it")
    if lhs:
        lhs_points = where.integer(data, "sweep_points", None, minimum=1)
    elif points_value is not None:
        raise where.error("sweep_points", points_value, "only a Latin hypercube takes it")
    else:
        lhs_points = 0
    return Sweep(tuple(table), each, grid, lhs, lhs_points)


def _claims(
    data: Mapping[str, Any],
    where: _Where,
    scenarios: Sequence[str],
    controllers: Sequence[ControllerSpec],
    variants: Sequence[Variant] = (),
) -> tuple[Claim, ...]:
    entries = data.get("claims", [])
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise where.error("claims", entries, "expected an array of tables ([[claims]])")
    labels = [c.label for c in controllers]
    names = [v.name for v in variants]
    tables = paper_data()["tables"]
    claims = []
    for index, entry in enumerate(entries):
        label = f"claims[{index}]"
        where.known_keys(entry, CLAIM_KEYS, f"{label}.")
        for key in ("source", "scenario", "lower", "than"):
            if not isinstance(entry.get(key), str) or not entry[key]:
                raise where.error(f"{label}.{key}", entry.get(key), "expected a non-empty string")
        if entry["scenario"] not in scenarios:
            raise where.error(
                f"{label}.scenario",
                entry["scenario"],
                f"not a scenario of the campaign {scenarios}",
            )
        kind = "variants" if entry["lower"] in names else "controllers"
        valid = names if kind == "variants" else labels
        for key in ("lower", "than"):
            if entry[key] not in valid:
                hint = did_you_mean(entry[key], valid)
                what = "variant" if kind == "variants" else "controller"
                raise where.error(
                    f"{label}.{key}",
                    entry[key],
                    f"not a {what} of the campaign{hint}: {valid} (lower and than name two "
                    "controllers or two variants)",
                )
        if kind == "controllers" and labels.index(entry["lower"]) >= labels.index(entry["than"]):
            raise where.error(
                f"{label}.lower", entry["lower"],
                f"must be listed before {entry['than']!r} in controllers (A of the pair)",
            )  # fmt: skip
        if kind == "variants" and names.index(entry["lower"]) <= names.index(entry["than"]):
            raise where.error(
                f"{label}.lower", entry["lower"],
                f"must be listed after {entry['than']!r} in variants (the later variant is A)",
            )  # fmt: skip
        metrics = entry.get("metrics")
        if not isinstance(metrics, list) or not metrics:
            raise where.error(f"{label}.metrics", metrics, "expected a non-empty list of metrics")
        for metric in metrics:
            if metric not in UNITS:
                hint = did_you_mean(str(metric), UNITS)
                raise where.error(
                    f"{label}.metrics", metric, f"unknown metric{hint}; valid: {list(UNITS)}"
                )
        paper = entry.get("paper", "")
        if paper and kind == "variants":
            message = "the paper compares controllers, not variants"
            raise where.error(f"{label}.paper", paper, message)
        if paper:
            if paper not in tables:
                hint = did_you_mean(str(paper), tables)
                raise where.error(f"{label}.paper", paper, f"not a table of paper.toml{hint}")
            missing = [m for m in metrics if PAPER_METRICS.get(m, m) not in tables[paper]]
            if missing:
                raise where.error(f"{label}.paper", paper, f"has no column for {missing}")
        claims.append(
            Claim(entry["source"], entry["scenario"], tuple(metrics), entry["lower"],
                  entry["than"], paper, kind)
        )  # fmt: skip
    return tuple(claims)


def _check_keys(campaign: Campaign, where: _Where, allow_large: bool) -> None:
    """Apply every perturbation's extremes and every sweep value to every scenario."""
    sweep = campaign.sweep
    swept: list[tuple[str, Any]] = []
    if sweep is not None:
        for design in (sweep.each, sweep.grid):
            swept += [(key, value) for key, values in design.items() for value in values]
        for key, (low, high, integer) in sweep.lhs.items():
            swept += [(key, int(v) if integer else v) for v in (low, high)]
    for index, (name, ref, base) in enumerate(
        zip(campaign.scenario_names, campaign.scenarios, campaign.base_overrides, strict=True)
    ):
        trials = [(f"sweep.{key}", {key: value}, value) for key, value in swept]
        for perturbation in campaign.perturbations:
            label = f"perturb.{perturbation.key}"
            trials += [(label, perturbation.settings(v), v) for v in perturbation.extremes(index)]
        for variant in campaign.variant_names:
            chosen = campaign.variant_overrides(variant)
            for label, settings, value in trials:
                overrides = [adapter.override(k, v) for k, v in settings.items()]
                try:
                    trial = adapter.check(
                        ref, [*base, *chosen, *overrides], campaign.duration_of(name)
                    )
                    check_limits(trial, allow_large)
                except UvmsError as exc:
                    suffix = f" (variant {variant})" if variant is not None else ""
                    raise where.error(label, value, f"{exc}{suffix}") from None
