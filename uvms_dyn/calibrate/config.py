"""The calibration file: what to fit, to which published numbers, with which optimizer (TOML).

::

    name = "pool"
    seed = 7
    [fit]                       # the fitted experiment and the law whose reading is fitted
    scenario = "paper_sine"
    controller = "asmc_pid_fat"
    preset = "paper"
    comparison = "fat_zirkohi"  # given the same reading, reported, never fitted
    lag_metric = "reversal_dwell_s"
    arm = "uvms_arm"
    tables = ["table2", "table3", "table4", "table5"]   # the fitted tables (default 4, 5)
    steady_metric = "steady_state_error_deg"           # reads Tables 2-3's steady state
    held_out = []               # step scenarios of tables not fitted, reported beside them
    [fixed]                     # actuator values set on every controlled joint, not fitted
    velocity_scale = 0.002
    [joint_parameters]          # fitted per controlled joint
    no_load_speed = { bounds = [0.05, 1.0], scale = "log" }
    stiction = { bounds = [[0, 15], [0, 75], [0, 35], [0, 12]] }   # one pair per joint
    rate_noise = { key = "sensor.rate_noise", bounds = [0.01, 3.0], scale = "log" }  # per joint
    [shared_parameters]         # fitted once, under a scenario key
    rate_noise = { key = "sensor.rate_noise", bounds = [0.01, 3.0], scale = "log" }
    [reading]                   # discrete options of the law and Ts; the first is the start
    control_period = [0.01, 0.005, 0.02]
    a_matrix = ["from_gains", "paper_order"]
    [departure]                 # scales on λ1, λ2, fitted only if the screening finds no
    lambda1_scale = { bounds = [1e-6, 1.0], scale = "log" }   # smooth plant
    [screening]
    samples = 64
    [structures]                # structural candidates screened before the fit
    samples = 24
    [structures.prefilter]      # each: more fixed values, shared parameters, a step reading
    shared_parameters = { smoothing = { key = "reference.smoothing", bounds = [0.0, 6.0] } }
    [optimizer]
    method = "cma"
    restarts = 5
    [profiles]
    points = 9

Every parameter lives in a box: ``bounds = [low, high]`` (or one pair per controlled joint),
mapped to the unit interval linearly or, with ``scale = "log"`` (low > 0), logarithmically;
the optimizer searches the unit cube. Every key is listed in ``docs/calibration.md``. Every
problem is a :class:`~uvms_dyn.errors.CalibrationError` naming the file, the key and the
value.
"""

from __future__ import annotations

import hashlib
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from uvms_control import preset_params

from uvms_dyn.calibrate.objective import SINE_TABLES, TABLES
from uvms_dyn.errors import CalibrationError, UvmsError, did_you_mean
from uvms_dyn.plant.actuator import ActuatorParams

TOP_KEYS = (
    "name", "description", "seed", "fit", "fixed", "joint_parameters", "shared_parameters",
    "reading", "departure", "screening", "structures", "optimizer", "profiles", "start",
)  # fmt: skip
FIT_KEYS = (
    "scenario", "controller", "preset", "comparison", "lag_metric", "steady_metric", "arm",
    "tables", "held_out",
)  # fmt: skip
STRUCTURE_KEYS = ("description", "fixed", "joint_parameters", "shared_parameters", "steady_metric")
"""What a structural candidate may change: more fixed actuator values (a fitted joint
parameter of the same name is then not fitted), more fitted parameters (per joint or
shared), the step reading."""
STEADY_METRICS = ("steady_state_error_deg", "steady_state_offset_deg")
"""The readings of the paper's "steady state error" (docs/metrics.md)."""
READING_OPTIONS = ("control_period", "a_matrix", "adaptation_step", "u_c", "sig")
"""The discrete reading: the controller period Ts [s] and the law's documented options."""
SCALES = ("lambda1_scale", "lambda2_scale")
"""The continuous departure: factors on the printed adaptation gains λ1 and λ2."""
SCALED_GAINS = {"lambda1_scale": "lambda1", "lambda2_scale": "lambda2"}
"""Which controller parameter each departure scale multiplies."""
SHARED_KEYS = ("sensor.noise", "sensor.rate_noise", "sensor.quantisation", "reference.smoothing")
"""Scenario keys a shared parameter may set (the sensor, the step's smoothing; Ts is a
reading option). ``reference.smoothing`` is set on the step scenarios only."""
JOINT_KEYS = ("sensor.noise", "sensor.rate_noise", "reference.smoothing")
"""Per-joint scenario keys a joint parameter may set (a list over the controlled joints)."""
PLANT_STEP = 0.0025
"""The largest plant step [s]; a controller period below it is its own plant step."""


@dataclass(frozen=True)
class Parameter:
    """One fitted parameter and its box.

    Attributes:
        name: Its name (an actuator field, a departure scale, or a shared name).
        low: Lower bound per joint (one entry for a shared parameter).
        high: Upper bound per joint, > low.
        log: Whether the box is mapped logarithmically (then low > 0).
        key: The scenario key it sets: a shared parameter's (one value), a per-joint one's
            (a list over the controlled joints); "" for an actuator field or a scale.
    """

    name: str
    low: tuple[float, ...]
    high: tuple[float, ...]
    log: bool
    key: str = ""

    def value(self, unit: float, index: int = 0) -> float:
        """The physical value at unit coordinate ``unit`` ∈ [0, 1] (clipped), of joint ``index``."""
        u = min(max(float(unit), 0.0), 1.0)
        low, high = self.low[index % len(self.low)], self.high[index % len(self.high)]
        if self.log:
            return float(math.exp(math.log(low) + u * (math.log(high) - math.log(low))))
        return float(low + u * (high - low))

    def unit(self, value: float, index: int = 0) -> float:
        """The unit coordinate of a physical value (the inverse of :meth:`value`)."""
        low, high = self.low[index % len(self.low)], self.high[index % len(self.high)]
        if self.log:
            return (math.log(value) - math.log(low)) / (math.log(high) - math.log(low))
        return (value - low) / (high - low)


@dataclass(frozen=True)
class Optimizer:
    """The search: CMA-ES per block, restarted from different seeds.

    Attributes:
        method: ``"cma"``.
        restarts: Independent fits from different seeds and starts (>= 1).
        population: Candidates per generation (every block asks as many).
        generations: Generations per restart.
        sigma0: Initial step size in unit coordinates.
        discrete_rounds: Rounds of the discrete search over the reading after the restarts.
    """

    method: str
    restarts: int
    population: int
    generations: int
    sigma0: float
    discrete_rounds: int


@dataclass(frozen=True)
class Screening:
    """The Latin-hypercube screening of the family with the literal law.

    Attributes:
        samples: Runs (each draws every plant, sensor and reading value).
        smooth_sd: "Smooth": voltage SD at most this times the paper's on every joint ...
        smooth_sddcv: ... and SDDCV at most this times the paper's.
    """

    samples: int
    smooth_sd: float
    smooth_sddcv: float


@dataclass(frozen=True)
class Structure:
    """A structural candidate: a change of the family screened before the fit.

    Attributes:
        name: Its name ("base" is the file's family unchanged).
        description: One line.
        fixed: Actuator field → value added to ``[fixed]`` (no longer fitted).
        joint_parameters: Added to ``[joint_parameters]``.
        shared_parameters: Added to ``[shared_parameters]``.
        steady_metric: The reading of Tables 2-3's steady-state error, or "" (the file's).
    """

    name: str
    description: str = ""
    fixed: Mapping[str, float] = field(default_factory=dict)
    joint_parameters: tuple[Parameter, ...] = ()
    shared_parameters: tuple[Parameter, ...] = ()
    steady_metric: str = ""


BASE_STRUCTURE = Structure("base", "the file's family")


@dataclass(frozen=True)
class CalibrationConfig:
    """A validated calibration file.

    Attributes:
        path: The file.
        name: The calibration's name (the fitted arm is ``urdf/uvms_arm_<name>.urdf``).
        description: One line.
        seed: Seeds the screening and every restart.
        scenario: The fitted scenario (shipped name or absolute path).
        controller: The proposed method whose published results are fitted.
        preset: Its literal preset, the base of the fitted reading.
        comparison: The comparison method given the same reading (never fitted).
        lag_metric: The run-metrics key that reads the paper's "motion lag time".
        steady_metric: The run-metrics key that reads its "steady state error".
        arm: The URDF the fitted arm copies (a shipped arm's name or a file).
        tables: The fitted tables (:data:`~uvms_dyn.calibrate.objective.TABLES`).
        held_out: Step scenarios of tables not fitted, reported beside the paper, never in
            the objective.
        fixed: Actuator field → value set on every controlled joint.
        joint_parameters: Fitted per controlled joint.
        shared_parameters: Fitted once (scenario keys).
        reading: Option name → its choices; the first is the start.
        departure: The departure scales (``lambda1_scale``, ``lambda2_scale``).
        screening: The screening.
        structures: The structural candidates besides ``base``, name → candidate.
        structure_samples: Latin-hypercube runs per structural candidate (0: no screening).
        structure: The candidate applied (:meth:`with_structure`), ``base`` as read.
        optimizer: The search.
        profile_points: Points of each objective profile.
        start: Parameter name → the physical start of the first restart (a number, or one
            per joint); empty: every restart starts at random.
        digest: SHA-256 of the file's text.
    """

    path: Path
    name: str
    description: str
    seed: int
    scenario: str
    controller: str
    preset: str
    comparison: str
    lag_metric: str
    steady_metric: str
    arm: str
    tables: tuple[str, ...]
    held_out: tuple[str, ...]
    fixed: Mapping[str, float]
    joint_parameters: tuple[Parameter, ...]
    shared_parameters: tuple[Parameter, ...]
    reading: Mapping[str, tuple[Any, ...]]
    departure: tuple[Parameter, ...]
    screening: Screening
    structures: Mapping[str, Structure]
    structure_samples: int
    optimizer: Optimizer
    profile_points: int
    start: Mapping[str, tuple[float, ...]]
    digest: str
    structure: str = BASE_STRUCTURE.name

    def start_reading(self) -> dict[str, Any]:
        """The first choice of every reading option."""
        return {name: choices[0] for name, choices in self.reading.items()}

    def candidates(self) -> tuple[Structure, ...]:
        """``base`` and every structural candidate of the file, in order."""
        return (BASE_STRUCTURE, *self.structures.values())

    def with_structure(self, name: str) -> CalibrationConfig:
        """The file with structural candidate ``name`` applied (``base``: unchanged)."""
        if name == BASE_STRUCTURE.name:
            return self
        structure = self.structures[name]
        return replace(
            self,
            fixed={**self.fixed, **structure.fixed},
            joint_parameters=tuple(
                p for p in self.joint_parameters if p.name not in structure.fixed
            ) + structure.joint_parameters,
            shared_parameters=self.shared_parameters + structure.shared_parameters,
            steady_metric=structure.steady_metric or self.steady_metric,
            structure=name,
        )


class _Table:
    """A TOML table with the file and dotted prefix for messages."""

    def __init__(self, path: Path, data: Any, prefix: str = ""):
        self.path, self.prefix = path, prefix
        if not isinstance(data, Mapping):
            raise self.error(prefix.rstrip(".") or "(top)", data, "expected a table")
        self.data = data

    def error(self, key: str, value: Any, message: str) -> CalibrationError:
        return CalibrationError(f"{self.path}: {self.prefix}{key} = {value!r}: {message}")

    def only(self, valid: Sequence[str]) -> None:
        for key in self.data:
            if key not in valid:
                hint = did_you_mean(key, list(valid))
                raise self.error(key, self.data[key], f"unknown key{hint}; valid: {list(valid)}")

    def sub(self, key: str) -> _Table:
        return _Table(self.path, self.data.get(key, {}), f"{self.prefix}{key}.")

    def text(self, key: str, default: str | None = None) -> str:
        value = self.data.get(key, default)
        if not isinstance(value, str) or not value:
            raise self.error(key, value, "expected a non-empty string")
        return value

    def integer(self, key: str, default: int, minimum: int) -> int:
        value = self.data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.error(key, value, f"expected an integer >= {minimum}")
        return value

    def number(self, key: str, default: float, minimum: float = 0.0) -> float:
        value = self.data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(key, value, "expected a number")
        if not math.isfinite(value) or value <= minimum:
            raise self.error(key, value, f"expected a finite number > {minimum:g}")
        return float(value)


def _parameter(table: _Table, name: str, shared: bool) -> Parameter:
    """One parameter's box.

    Its ``key`` must be one of :data:`SHARED_KEYS` (shared) or :data:`JOINT_KEYS` (per
    joint), and a shared parameter has one pair of bounds.
    """
    entry = table.sub(name)
    entry.only(("bounds", "scale", "key", "unit"))
    bounds = entry.data.get("bounds")
    try:
        array = np.array(bounds, dtype=float)
    except (TypeError, ValueError):
        raise entry.error("bounds", bounds, "expected [low, high] or one pair per joint") from None
    if array.shape == (2,):
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != 2 or (shared and array.shape[0] != 1):
        raise entry.error("bounds", bounds, "expected [low, high] (or one pair per joint)")
    scale = entry.data.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise entry.error("scale", scale, "expected 'linear' or 'log'")
    low, high = array[:, 0], array[:, 1]
    if not (np.all(np.isfinite(array)) and np.all(low < high) and np.all(low >= 0.0)):
        raise entry.error("bounds", bounds, "expected finite 0 <= low < high")
    if scale == "log" and np.any(low <= 0.0):
        raise entry.error("bounds", bounds, "a log scale needs low > 0")
    key = entry.data.get("key", "")
    keys = SHARED_KEYS if shared else JOINT_KEYS
    if key and key not in keys:
        raise entry.error("key", key, f"expected one of {list(keys)}")
    return Parameter(name, tuple(low.tolist()), tuple(high.tolist()), scale == "log", key)


def load_config(path: str | Path) -> CalibrationConfig:
    """Read and validate a calibration file.

    Raises:
        CalibrationError: a missing or malformed file, an unknown key, a bad value (the
            message names the file, the key and the value).
    """
    path = Path(path).resolve()
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except OSError as exc:
        raise CalibrationError(f"{path}: cannot read the calibration file: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise CalibrationError(f"{path}: malformed TOML: {exc}") from None
    top = _Table(path, data)
    top.only(TOP_KEYS)
    fit = top.sub("fit")
    fit.only(FIT_KEYS)
    scenario = fit.text("scenario", "paper_sine")
    candidate = Path(scenario)
    if not candidate.is_absolute() and (path.parent / candidate).is_file():
        scenario = str((path.parent / candidate).resolve())
    controller = fit.text("controller", "asmc_pid_fat")
    comparison = fit.data.get("comparison", "")
    if not isinstance(comparison, str):
        raise fit.error("comparison", comparison, "expected a controller name or \"\"")
    preset = fit.text("preset", "paper")
    for name in (controller, comparison) if comparison else (controller,):
        try:
            preset_params(name, preset)
        except UvmsError as exc:
            raise fit.error("controller", name, str(exc)) from None
    held_out = fit.data.get("held_out", [])
    if not isinstance(held_out, list) or not all(isinstance(s, str) for s in held_out):
        raise fit.error("held_out", held_out, "expected a list of scenario names")
    tables = fit.data.get("tables", list(SINE_TABLES))
    if (
        not isinstance(tables, list) or not tables
        or not all(isinstance(t, str) and t in TABLES for t in tables)
    ):  # fmt: skip
        raise fit.error("tables", tables, f"expected a non-empty list of {list(TABLES)}")
    if not set(SINE_TABLES) <= set(tables):
        raise fit.error("tables", tables, f"expected {list(SINE_TABLES)} among them")
    steady_metric = _steady_metric(fit, fit.data.get("steady_metric", STEADY_METRICS[0]))
    fixed_table = top.sub("fixed")
    fields = [f for f in ActuatorParams.names() if f != "model"]
    fixed_table.only(fields)
    fixed = {key: fixed_table.number(key, 0.0, minimum=-1.0) for key in fixed_table.data}
    joints_table = top.sub("joint_parameters")
    joint_parameters = tuple(_parameter(joints_table, name, False) for name in joints_table.data)
    for parameter in joint_parameters:
        if not parameter.key and parameter.name not in fields:
            hint = did_you_mean(parameter.name, fields)
            raise joints_table.error(
                parameter.name, joints_table.data[parameter.name],
                f"not an actuator field{hint} and no key of {list(JOINT_KEYS)}",
            )  # fmt: skip
    if not joint_parameters:
        raise CalibrationError(f"{path}: [joint_parameters]: expected at least one parameter")
    shared_table = top.sub("shared_parameters")
    shared_parameters = tuple(_parameter(shared_table, name, True) for name in shared_table.data)
    for parameter in shared_parameters:
        if not parameter.key:
            raise shared_table.error(f"{parameter.name}.key", "", f"expected one of {SHARED_KEYS}")
    departure_table = top.sub("departure")
    departure_table.only(SCALES)
    departure = tuple(_parameter(departure_table, n, True) for n in departure_table.data)
    reading_table = top.sub("reading")
    reading_table.only(READING_OPTIONS)
    reading = {}
    params = preset_params(controller, preset)
    for name, choices in reading_table.data.items():
        if not isinstance(choices, list) or not choices:
            raise reading_table.error(name, choices, "expected a non-empty list of choices")
        for choice in choices:
            try:
                if name == "control_period":
                    if isinstance(choice, bool) or not isinstance(choice, int | float):
                        raise CalibrationError("expected periods [s]")
                    plant_step(float(choice))
                else:
                    params.with_overrides({name: choice})
            except UvmsError as exc:
                raise reading_table.error(name, choice, str(exc)) from None
        reading[name] = tuple(choices)
    screening = top.sub("screening")
    screening.only(("samples", "smooth_sd", "smooth_sddcv"))
    structures_table = top.sub("structures")
    structures = {
        name: _structure(structures_table, name, fields)
        for name in structures_table.data
        if name != "samples"
    }
    if BASE_STRUCTURE.name in structures:
        raise structures_table.error(BASE_STRUCTURE.name, "", "the name of the file's family")
    optimizer = top.sub("optimizer")
    optimizer.only(
        ("method", "restarts", "population", "generations", "sigma0", "discrete_rounds")
    )
    method = optimizer.text("method", "cma")
    if method != "cma":
        raise optimizer.error("method", method, "expected 'cma' (pycma's CMA-ES)")
    profiles = top.sub("profiles")
    profiles.only(("points",))
    start_table = top.sub("start")
    extra = tuple(
        p for structure in structures.values()
        for p in structure.joint_parameters + structure.shared_parameters
    )  # fmt: skip
    known = {p.name: p for p in joint_parameters + shared_parameters + departure + extra}
    start_table.only(list(known))
    start = {}
    for name, value in start_table.data.items():
        values = value if isinstance(value, list) else [value]
        parameter = known[name]
        bad = [
            v for i, v in enumerate(values)
            if isinstance(v, bool) or not isinstance(v, int | float)
            or not 0.0 <= parameter.unit(float(v), i) <= 1.0
        ]  # fmt: skip
        per_joint = {p.name for p in joint_parameters} | {
            p.name for structure in structures.values() for p in structure.joint_parameters
        }
        if bad or (len(values) != 1 and name not in per_joint):
            raise start_table.error(name, value, "expected a number (or one per joint) in bounds")
        start[name] = tuple(float(v) for v in values)
    return CalibrationConfig(
        path=path,
        name=top.text("name", path.stem),
        description=str(data.get("description", "")),
        seed=top.integer("seed", 0, 0),
        scenario=scenario,
        controller=controller,
        preset=preset,
        comparison=comparison,
        lag_metric=fit.text("lag_metric", "reversal_dwell_s"),
        steady_metric=steady_metric,
        arm=fit.text("arm", "uvms_arm"),
        tables=tuple(tables),
        held_out=tuple(held_out),
        fixed=fixed,
        joint_parameters=joint_parameters,
        shared_parameters=shared_parameters,
        reading=reading,
        departure=departure,
        screening=Screening(
            screening.integer("samples", 64, 1),
            screening.number("smooth_sd", 1.3),
            screening.number("smooth_sddcv", 3.0),
        ),
        structures=structures,
        structure_samples=structures_table.integer("samples", 0, 0) if structures else 0,
        optimizer=Optimizer(
            method,
            optimizer.integer("restarts", 5, 1),
            optimizer.integer("population", 8, 2),
            optimizer.integer("generations", 40, 1),
            optimizer.number("sigma0", 0.25),
            optimizer.integer("discrete_rounds", 1, 0),
        ),
        profile_points=profiles.integer("points", 9, 2),
        start=start,
        digest=hashlib.sha256(text.encode("utf-8")).hexdigest(),
    )


def _steady_metric(table: _Table, value: Any) -> str:
    if value not in STEADY_METRICS:
        raise table.error("steady_metric", value, f"expected one of {list(STEADY_METRICS)}")
    return str(value)


def _structure(table: _Table, name: str, fields: Sequence[str]) -> Structure:
    """One structural candidate ``[structures.<name>]``."""
    entry = table.sub(name)
    entry.only(STRUCTURE_KEYS)
    fixed_table = entry.sub("fixed")
    fixed_table.only(fields)
    joint_table = entry.sub("joint_parameters")
    joint = tuple(_parameter(joint_table, n, False) for n in joint_table.data)
    shared_table = entry.sub("shared_parameters")
    shared = tuple(_parameter(shared_table, n, True) for n in shared_table.data)
    for parameter, keys, sub in [(p, JOINT_KEYS, joint_table) for p in joint] + [
        (p, SHARED_KEYS, shared_table) for p in shared
    ]:
        if not parameter.key:
            raise sub.error(f"{parameter.name}.key", "", f"expected one of {list(keys)}")
    steady = entry.data.get("steady_metric", "")
    return Structure(
        name=name,
        description=str(entry.data.get("description", "")),
        fixed={key: fixed_table.number(key, 0.0, minimum=-1.0) for key in fixed_table.data},
        joint_parameters=joint,
        shared_parameters=shared,
        steady_metric=_steady_metric(entry, steady) if steady else "",
    )


def plant_step(control_period: float) -> float:
    """The plant step [s] of a controller period: the largest h <= 2.5 ms with Ts/h whole.

    Raises:
        CalibrationError: a period that is not a finite number > 0.
    """
    if not (math.isfinite(control_period) and control_period > 0.0):
        raise CalibrationError(f"control period {control_period!r} s: expected > 0")
    return control_period / math.ceil(control_period / PLANT_STEP - 1e-9)
