"""Scenarios: an experiment as data (a TOML file), loaded into a validated :class:`Scenario`.

A scenario names everything a run uses: the arm, the joints the controller
drives and how the others are held, the reference (a step or the sinusoid of
eq. 32), the water and current, the actuator model, the plant step and the
controller period, the duration, the seed, the sensor model, the metric
windows and the controllers with their presets and parameters. Angles are
paper degrees in the paper's joint order; times are seconds. See
``scenarios/paper_step1.toml`` for a commented example of every key.

Every problem is a :class:`~uvms_dyn.errors.ScenarioError` naming the file (or
the ``--set`` override), the key and the value: unknown keys (with the nearest
valid key suggested), wrong types or lengths, angles outside the joint limits,
non-positive durations or steps, unknown controller, preset, parameter or model
names. :meth:`Scenario.to_mapping` gives back every resolved value, and
:func:`dump_toml` writes it so that :func:`load_scenario` reads the same scenario.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from uvms_control import controller_names, preset_params

from uvms_dyn import assets
from uvms_dyn.errors import (
    ControllerError,
    InputError,
    ModelError,
    ScenarioError,
    did_you_mean,
)
from uvms_dyn.plant.actuator import ACTUATOR_MODELS
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.plant.urdf import load_arm
from uvms_dyn.plant.water import CURRENT_MODELS, make_current

KINDS = ("step", "sine")
DEFAULT_PLANT_STEP = 0.00125
"""Default RK4 step [s]: halving it changes no paper metric of the smooth controllers by more
than 0.001 %; 2.5 ms is not converged on the sinusoid, and 1.25 ms keeps a margin to RK4's
stability limit of the stiffest mode (``benchmarks/convergence_study.py``; numbers in the
README)."""
DEFAULT_CONTROL_PERIOD = 0.01
"""Default controller sample period T_s [s] (the paper does not state its own)."""
_ACTUATOR_OVERRIDES = ("dead_time", "spool_time_constant", "deadband", "voltage_max")


# --------------------------------------------------------------------------- references


@dataclass(frozen=True)
class StepReference:
    """A step of every controlled joint from ``initial`` to ``target`` at ``step_time``.

    Attributes:
        initial: Initial paper angles η(0) [deg], shape (n,); the arm starts there at rest.
        target: Target angles η_f [deg], shape (n,).
        step_time: Time of the step [s] (η_d = initial before it).
    """

    initial: np.ndarray
    target: np.ndarray
    step_time: float = 0.0

    def at(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired (η_d [deg], η̇_d [deg/s], η̈_d [deg/s²]) at t [s], each shape t.shape + (n,)."""
        after = (np.asarray(t, dtype=float) >= self.step_time)[..., None]
        eta_d = np.where(after, self.target, self.initial)
        return eta_d, np.zeros_like(eta_d), np.zeros_like(eta_d)


@dataclass(frozen=True)
class SineReference:
    """The sinusoid of eq. 32, η_d = offset + amplitude·sin(2π t/period).

    Attributes:
        amplitude: [deg], shape (n,).
        offset: [deg], shape (n,).
        period: [s].
        initial: Initial paper angles η(0) [deg], shape (n,) (default: η_d(0) = offset).
    """

    amplitude: np.ndarray
    offset: np.ndarray
    period: float
    initial: np.ndarray

    def at(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired (η_d [deg], η̇_d [deg/s], η̈_d [deg/s²]) at t [s], each shape t.shape + (n,)."""
        omega = 2.0 * math.pi / self.period
        phase = omega * np.asarray(t, dtype=float)[..., None]
        sine, cosine = np.sin(phase), np.cos(phase)
        return (
            self.offset + self.amplitude * sine,
            self.amplitude * omega * cosine,
            -self.amplitude * omega**2 * sine,
        )


# --------------------------------------------------------------------------- scenario


@dataclass(frozen=True)
class ControllerChoice:
    """One controller of a scenario.

    Attributes:
        name: Registry name (``uvms_control.controller_names()``).
        preset: Parameter preset, or None for the controller's default preset.
        params: Parameter overrides (validated against the controller's parameters).
    """

    name: str
    preset: str | None = None
    params: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Scenario:
    """A validated experiment. All angles are paper degrees in the order of ``controlled``.

    Attributes:
        name: Scenario name (the file stem unless given).
        description: One line on what it tests.
        source: Where it comes from (e.g. "Section 4.1.1, 1st set"), or "".
        path: The file it was read from (None when built in code).
        kind: ``"step"`` or ``"sine"``.
        arm_path: The URDF file.
        controlled: Joints the controller drives, paper order, length n.
        hold_angles: Held joint name → hold angle [deg], every other plant joint.
        hold_gain: Proportional voltage hold of the held joints U = gain·(η_h − η) [V/deg].
        reference: :class:`StepReference` or :class:`SineReference`.
        duration: Simulated time [s].
        plant_step: Fixed RK4 step of the plant [s].
        control_period: Controller sample period T_s [s] (a multiple of plant_step).
        seed: Seed of every random stream (sensor noise, current).
        actuator_model: One of ``uvms_dyn.plant.actuator.ACTUATOR_MODELS``.
        actuator_overrides: Actuator parameter → value for every joint (e.g. dead_time [s]).
        density: Water density [kg/m³], or None for the URDF's.
        gravity: Gravitational acceleration [m/s²], or None for the URDF's.
        current_model: One of ``uvms_dyn.plant.water.CURRENT_MODELS``.
        current_params: Keyword parameters of ``uvms_dyn.plant.water.make_current`` for that
            model (world frame, m/s; ``constant``: ``velocity``; ``gauss_markov``:
            ``speed``/``azimuth``/``elevation`` process tables, ``sample_time``,
            ``seed`` (default: the scenario's seed)).
        sensor_noise: Std of the angle noise [deg] (0: off).
        sensor_rate_noise: Std of the rate noise [deg/s] (0: off).
        sensor_quantisation: Angle quantisation step [deg] (0: off).
        steady_window: Final window of the steady-state error T_w [s] (step).
        window: Metric window (start, end) [s] of tracking and voltage metrics.
        divergence_margin: A joint further than this beyond its limits diverges [deg].
        saturation_time: Continuous saturation of a controlled joint for longer
            than this diverges [s].
        controllers: The scenario's controllers (``uvms run`` without ``-c`` runs them).
        arm: The loaded arm (not compared, not printed).
    """

    name: str
    description: str
    source: str
    path: Path | None
    kind: str
    arm_path: Path
    controlled: tuple[str, ...]
    hold_angles: Mapping[str, float]
    hold_gain: float
    reference: StepReference | SineReference
    duration: float
    plant_step: float
    control_period: float
    seed: int
    actuator_model: str
    actuator_overrides: Mapping[str, float]
    density: float | None
    gravity: float | None
    current_model: str
    current_params: Mapping[str, Any]
    sensor_noise: float
    sensor_rate_noise: float
    sensor_quantisation: float
    steady_window: float
    window: tuple[float, float]
    divergence_margin: float
    saturation_time: float
    controllers: tuple[ControllerChoice, ...]
    arm: ArmModel = field(compare=False, repr=False)

    @property
    def n(self) -> int:
        """Number of controlled joints."""
        return len(self.controlled)

    def controller(self, name: str) -> ControllerChoice:
        """The scenario's choice for controller ``name`` (default preset and no overrides)."""
        for choice in self.controllers:
            if choice.name == name:
                return choice
        return ControllerChoice(name)

    def to_mapping(self) -> dict[str, Any]:
        """Every resolved value as plain TOML-ready data (loads back to an equal scenario)."""
        reference: dict[str, Any]
        if isinstance(self.reference, StepReference):
            reference = {
                "initial": _floats(self.reference.initial),
                "target": _floats(self.reference.target),
                "step_time": self.reference.step_time,
            }
        else:
            reference = {
                "amplitude": _floats(self.reference.amplitude),
                "offset": _floats(self.reference.offset),
                "period": self.reference.period,
                "initial": _floats(self.reference.initial),
            }
        water: dict[str, Any] = {"current": {"model": self.current_model, **self.current_params}}
        for key in ("density", "gravity"):
            if getattr(self, key) is not None:
                water[key] = getattr(self, key)
        return {
            "name": self.name,
            "description": self.description,
            "source": self.source,
            "kind": self.kind,
            "arm": {"urdf": str(self.arm_path), "controlled": list(self.controlled)},
            "hold": {"gain": self.hold_gain, "angles": dict(self.hold_angles)},
            "reference": reference,
            "simulation": {
                "duration": self.duration,
                "plant_step": self.plant_step,
                "control_period": self.control_period,
                "seed": self.seed,
                "divergence_margin": self.divergence_margin,
                "saturation_time": self.saturation_time,
            },
            "actuator": {"model": self.actuator_model, **dict(self.actuator_overrides)},
            "water": water,
            "sensor": {
                "noise": self.sensor_noise,
                "rate_noise": self.sensor_rate_noise,
                "quantisation": self.sensor_quantisation,
            },
            "metrics": {"steady_window": self.steady_window, "window": list(self.window)},
            "controllers": {
                "names": [choice.name for choice in self.controllers],
                "options": {
                    choice.name: {
                        **({"preset": choice.preset} if choice.preset is not None else {}),
                        **_plain(choice.params),
                    }
                    for choice in self.controllers
                    if choice.preset is not None or choice.params
                },
            },
        }


def _floats(values: Iterable[float]) -> list[float]:
    return [float(x) for x in values]


def _plain(mapping: Mapping[str, Any]) -> dict[str, Any]:
    return {key: list(v) if isinstance(v, tuple) else v for key, v in mapping.items()}


# --------------------------------------------------------------------------- reading


class _Table:
    """One TOML table being read: records the keys asked for, names the source on errors."""

    def __init__(self, data: Any, prefix: str, sources: _Sources):
        self.prefix = prefix
        self.sources = sources
        if not isinstance(data, Mapping):
            raise self.error(prefix.rstrip("."), data, "must be a table")
        self.data = data
        self.known: list[str] = []

    def key(self, name: str) -> str:
        return f"{self.prefix}{name}"

    def error(self, key: str, value: Any, message: str) -> ScenarioError:
        return ScenarioError(f"{self.sources.where(key)}: key {key!r} = {value!r}: {message}")

    def raw(self, name: str, default: Any = None) -> Any:
        self.known.append(name)
        return self.data.get(name, default)

    def table(self, name: str) -> _Table:
        return _Table(self.raw(name, {}), self.key(name) + ".", self.sources)

    def text(self, name: str, default: str, choices: Sequence[str] | None = None) -> str:
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise self.error(self.key(name), value, "expected a string")
        if choices is not None and value not in choices:
            hint = did_you_mean(value, choices)
            raise self.error(self.key(name), value, f"unknown name{hint}; valid: {list(choices)}")
        return value

    def number(
        self, name: str, default: float | None, minimum: float | None = None, strict: bool = True
    ) -> float:
        value = self.raw(name, default)
        if value is None:
            raise self.error(self.key(name), value, "is required")
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise self.error(self.key(name), value, "expected a finite number")
        if minimum is not None and (value < minimum or (strict and value == minimum)):
            relation = ">" if strict else ">="
            raise self.error(self.key(name), value, f"must be {relation} {minimum:g}")
        return float(value)

    def optional_number(
        self, name: str, minimum: float | None = None, strict: bool = True
    ) -> float | None:
        if self.data.get(name) is None:
            self.known.append(name)
            return None
        return self.number(name, None, minimum, strict)

    def integer(self, name: str, default: int) -> int:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise self.error(self.key(name), value, "expected an integer >= 0")
        return value

    def numbers(self, name: str, size: int | None, default: Any = None) -> np.ndarray:
        value = self.raw(name, default)
        if value is None:
            raise self.error(self.key(name), value, "is required")
        if not isinstance(value, list) or not all(
            isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
            for x in value
        ):
            raise self.error(self.key(name), value, "expected a list of finite numbers")
        if size is not None and len(value) != size:
            raise self.error(self.key(name), value, f"expected {size} numbers, got {len(value)}")
        return np.array(value, dtype=float)

    def finish(self) -> None:
        """Reject keys nobody asked for, suggesting the nearest valid key."""
        for name in self.data:
            if name not in self.known:
                hint = did_you_mean(self.key(name), [self.key(k) for k in self.known])
                raise ScenarioError(
                    f"{self.sources.where(self.key(name))}: unknown key {self.key(name)!r}"
                    f"{hint}; valid keys here: {[self.key(k) for k in self.known]}"
                )


@dataclass
class _Sources:
    """Where each value came from: the file, or a ``--set`` override."""

    file: str
    overrides: dict[str, str] = field(default_factory=dict)

    def where(self, key: str) -> str:
        for prefix, text in self.overrides.items():
            if key == prefix or key.startswith(prefix + "."):
                return f"{self.file}: --set {text}"
        return self.file


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``key=value`` (a dotted key; a TOML value, else a bare string).

    Raises:
        ScenarioError: no ``=`` or an empty key.
    """
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise ScenarioError(
            f"--set {text!r}: expected key=value with a dotted key, e.g. simulation.duration=20"
        )
    try:
        value = tomllib.loads(f"value = {raw.strip()}")["value"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value


def apply_overrides(data: dict[str, Any], overrides: Iterable[str]) -> dict[str, str]:
    """Apply ``key=value`` overrides to raw scenario data in place.

    Returns:
        Dotted key → override text, for error messages.

    Raises:
        ScenarioError: malformed override, or a key path through a non-table value.
    """
    origins: dict[str, str] = {}
    for text in overrides:
        key, value = parse_override(text)
        *parents, leaf = key.split(".")
        table = data
        for depth, part in enumerate(parents):
            table = table.setdefault(part, {})
            if not isinstance(table, dict):
                path = ".".join(parents[: depth + 1])
                raise ScenarioError(f"--set {text}: {path!r} is a value, not a table")
        table[leaf] = value
        origins[key] = text
    return origins


def load_scenario(path: str | Path, overrides: Iterable[str] = ()) -> Scenario:
    """Read, override and validate a scenario file.

    Args:
        path: A TOML file, or the name of a shipped scenario (``paper_sine``).
        overrides: ``key=value`` strings applied before validation (``--set``).

    Raises:
        ScenarioError: missing or malformed file, or any invalid value (the
            message names the file or override, the key and the value).
    """
    file = resolve_path(path)
    try:
        with file.open("rb") as stream:
            data = tomllib.load(stream)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{file}: malformed TOML: {exc}") from None
    sources = _Sources(str(file))
    sources.overrides = apply_overrides(data, overrides)
    return scenario_from_mapping(data, sources, file)


def resolve_path(path: str | Path) -> Path:
    """A scenario file path; a bare name without ``.toml`` means a shipped scenario.

    Raises:
        ScenarioError: the file does not exist (the message lists the shipped ones).
    """
    candidate = Path(path)
    if not candidate.suffix and not candidate.exists():
        candidate = assets.SCENARIO_DIR / f"{candidate}.toml"
    if not candidate.is_file():
        shipped = sorted(p.stem for p in assets.SCENARIO_DIR.glob("*.toml"))
        raise ScenarioError(f"scenario file not found: {path} (shipped scenarios: {shipped})")
    return candidate


def scenario_from_mapping(
    data: Mapping[str, Any], sources: _Sources | None = None, file: Path | None = None
) -> Scenario:
    """Validate raw scenario data (as parsed from TOML) into a :class:`Scenario`.

    Raises:
        ScenarioError: any invalid value (see :func:`load_scenario`).
    """
    sources = sources or _Sources("<scenario>")
    top = _Table(data, "", sources)
    name = top.text("name", file.stem if file is not None else "scenario")
    description = top.text("description", "")
    source = top.text("source", "")
    kind = top.text("kind", "", KINDS)

    arm_table = top.table("arm")
    urdf_text = arm_table.text("urdf", "")
    arm_path = _urdf_path(urdf_text, file)
    try:
        arm = load_arm(arm_path)
    except ModelError as exc:
        raise arm_table.error("arm.urdf", urdf_text, str(exc)) from None
    controlled_raw = arm_table.raw("controlled", ["neck", "shoulder", "elbow", "wrist"])
    controlled = _joint_list(arm_table, "arm.controlled", controlled_raw, arm)
    n = len(controlled)
    arm_table.finish()

    hold_table = top.table("hold")
    hold_gain = hold_table.number("gain", 1.0, minimum=0.0)
    angles_table = hold_table.table("angles")
    hold_angles: dict[str, float] = {}
    for joint in arm.joints:
        if joint.name in controlled:
            continue
        default = float(joint.angle_map.to_paper(0.0))
        hold_angles[joint.name] = angles_table.number(joint.name, default)
    angles_table.finish()
    hold_table.finish()
    for joint, angle in hold_angles.items():
        _check_angles(arm, {joint: [angle]}, angles_table, f"hold.angles.{joint}", angle)

    reference_table = top.table("reference")
    reference: StepReference | SineReference
    if kind == "step":
        initial = reference_table.numbers("initial", n)
        target = reference_table.numbers("target", n)
        step_time = reference_table.number("step_time", 0.0, minimum=0.0, strict=False)
        reference = StepReference(initial, target, step_time)
        checks = {"reference.initial": initial, "reference.target": target}
    else:
        amplitude = reference_table.numbers("amplitude", n)
        offset = reference_table.numbers("offset", n)
        period = reference_table.number("period", None, minimum=0.0)
        initial = reference_table.numbers("initial", n, default=[float(x) for x in offset])
        reference = SineReference(amplitude, offset, period, initial)
        checks = {
            "reference.offset - amplitude": offset - np.abs(amplitude),
            "reference.offset + amplitude": offset + np.abs(amplitude),
            "reference.initial": initial,
        }
    reference_table.finish()
    for key, values in checks.items():
        angles = {joint: [float(v)] for joint, v in zip(controlled, values, strict=True)}
        _check_angles(arm, angles, reference_table, key, [float(v) for v in values])

    simulation = top.table("simulation")
    duration = simulation.number("duration", None, minimum=0.0)
    plant_step = simulation.number("plant_step", DEFAULT_PLANT_STEP, minimum=0.0)
    control_period = simulation.number("control_period", DEFAULT_CONTROL_PERIOD, minimum=0.0)
    ratio = control_period / plant_step
    if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
        raise simulation.error(
            "simulation.control_period",
            control_period,
            f"must be a whole multiple (>= 1) of simulation.plant_step = {plant_step:g} s",
        )
    seed = simulation.integer("seed", 0)
    divergence_margin = simulation.number("divergence_margin", 30.0, minimum=0.0)
    saturation_time = simulation.number("saturation_time", 20.0, minimum=0.0)
    simulation.finish()

    actuator = top.table("actuator")
    actuator_model = actuator.text("model", arm.joints[0].actuator.model, ACTUATOR_MODELS)
    actuator_overrides = {}
    for key in _ACTUATOR_OVERRIDES:
        value = actuator.optional_number(key, minimum=0.0, strict=key == "voltage_max")
        if value is not None:
            actuator_overrides[key] = value
    actuator.finish()

    water = top.table("water")
    # density 0 is the arm in vacuum (no added mass, drag or buoyancy): a dry reference run
    density = water.optional_number("density", minimum=0.0, strict=False)
    gravity = water.optional_number("gravity", minimum=0.0, strict=False)
    current = water.table("current")
    current_model = current.text("model", "constant", CURRENT_MODELS)
    current_params = {k: v for k, v in current.data.items() if k != "model"}
    current.known.extend(current_params)
    if current_model == "constant" and "velocity" not in current_params:
        current_params["velocity"] = [float(x) for x in arm.water.current.velocity(0.0)]
    if current_model == "gauss_markov" and "seed" not in current_params:
        current_params["seed"] = seed
    try:
        make_current(current_model, current_params)
    except InputError as exc:
        raise current.error("water.current", dict(current.data), str(exc)) from None
    current.finish()
    water.finish()

    sensor = top.table("sensor")
    sensor_noise = sensor.number("noise", 0.0, minimum=0.0, strict=False)
    sensor_rate_noise = sensor.number("rate_noise", 0.0, minimum=0.0, strict=False)
    sensor_quantisation = sensor.number("quantisation", 0.0, minimum=0.0, strict=False)
    sensor.finish()

    metrics_table = top.table("metrics")
    steady_window = metrics_table.number("steady_window", 5.0, minimum=0.0)
    window_values = metrics_table.numbers("window", 2, default=[0.0, duration])
    window = (float(window_values[0]), float(window_values[1]))
    if not 0.0 <= window[0] < window[1] <= duration + 1e-9:
        raise metrics_table.error(
            "metrics.window",
            list(window),
            f"expected 0 <= start < end <= duration = {duration:g} s",
        )
    if steady_window >= duration:
        raise metrics_table.error(
            "metrics.steady_window", steady_window, f"must be shorter than duration {duration:g} s"
        )
    metrics_table.finish()

    controllers = _controllers(top.table("controllers"))
    top.raw("provenance")  # written by a run beside the scenario; not an input
    top.finish()

    return Scenario(
        name=name,
        description=description,
        source=source,
        path=file,
        kind=kind,
        arm_path=arm_path,
        controlled=controlled,
        hold_angles=hold_angles,
        hold_gain=hold_gain,
        reference=reference,
        duration=duration,
        plant_step=plant_step,
        control_period=control_period,
        seed=seed,
        actuator_model=actuator_model,
        actuator_overrides=actuator_overrides,
        density=density,
        gravity=gravity,
        current_model=current_model,
        current_params=current_params,
        sensor_noise=sensor_noise,
        sensor_rate_noise=sensor_rate_noise,
        sensor_quantisation=sensor_quantisation,
        steady_window=steady_window,
        window=window,
        divergence_margin=divergence_margin,
        saturation_time=saturation_time,
        controllers=controllers,
        arm=arm,
    )


def _urdf_path(text: str, file: Path | None) -> Path:
    if not text:
        return assets.SHIPPED_ARM
    path = Path(text)
    if not path.is_absolute() and file is not None:
        path = file.parent / path
    return path


def _joint_list(table: _Table, key: str, value: Any, arm: ArmModel) -> tuple[str, ...]:
    if not isinstance(value, list) or not value or not all(isinstance(x, str) for x in value):
        raise table.error(key, value, "expected a non-empty list of joint names")
    for name in value:
        if name not in arm.joint_names:
            hint = did_you_mean(name, arm.joint_names)
            raise table.error(
                key, value, f"unknown joint {name!r}{hint}; joints: {list(arm.joint_names)}"
            )
    if len(set(value)) != len(value):
        raise table.error(key, value, "names a joint twice")
    return tuple(value)


def _check_angles(
    arm: ArmModel, angles: dict[str, list[float]], table: _Table, key: str, value: Any
) -> None:
    try:
        arm.check_paper_angles(angles, key)
    except ModelError as exc:
        raise table.error(key, value, str(exc)) from None


def _controllers(table: _Table) -> tuple[ControllerChoice, ...]:
    valid = controller_names()
    names_raw = table.raw("names", [])
    if not isinstance(names_raw, list) or not all(isinstance(x, str) for x in names_raw):
        raise table.error("controllers.names", names_raw, "expected a list of controller names")
    options = table.table("options")
    choices = []
    for name in names_raw:
        if name not in valid:
            hint = did_you_mean(name, valid)
            raise table.error(
                "controllers.names", names_raw, f"unknown controller {name!r}{hint}; valid: {valid}"
            )
        entry = options.table(name)
        params = dict(entry.data)
        preset = params.pop("preset", None)
        entry.known.extend(entry.data)
        try:
            preset_params(name, preset, **params)
        except ControllerError as exc:
            raise entry.error(f"controllers.options.{name}", dict(entry.data), str(exc)) from None
        choices.append(ControllerChoice(name, preset, params))
    for extra in options.data:
        if extra not in names_raw:
            raise options.error(
                f"controllers.options.{extra}",
                options.data[extra],
                f"options for a controller not in controllers.names {names_raw}",
            )
    options.known.extend(options.data)
    options.finish()
    table.finish()
    return tuple(choices)


def with_duration(scenario: Scenario, duration: float) -> Scenario:
    """A copy with another duration; the metric window is clipped to it.

    Raises:
        ScenarioError: duration <= 0, or not longer than the steady-state window.
    """
    data = scenario.to_mapping()
    data["simulation"]["duration"] = duration
    start, end = scenario.window
    end = min(end, duration)
    if start >= end:
        start = 0.0
    data["metrics"]["window"] = [start, end]
    data["metrics"]["steady_window"] = min(scenario.steady_window, 0.5 * duration)
    file = str(scenario.path) if scenario.path is not None else "<scenario>"
    return scenario_from_mapping(data, _Sources(f"{file} (--duration {duration:g})"), scenario.path)


# --------------------------------------------------------------------------- writing


def dump_toml(data: Mapping[str, Any]) -> str:
    """Write plain data (str, bool, int, float, lists of those, nested tables) as TOML text.

    Raises:
        ScenarioError: a value of a type TOML cannot hold here (or a non-finite float).
    """
    lines: list[str] = []
    _dump_table(data, [], lines)
    return "\n".join(lines).lstrip("\n") + "\n"


def _dump_table(data: Mapping[str, Any], path: list[str], lines: list[str]) -> None:
    scalars = {k: v for k, v in data.items() if not isinstance(v, Mapping)}
    tables = {k: v for k, v in data.items() if isinstance(v, Mapping)}
    if path and (scalars or not tables):
        lines.append("")
        lines.append(f"[{'.'.join(_toml_key(p) for p in path)}]")
    for key, value in scalars.items():
        lines.append(f"{_toml_key(key)} = {_toml_value(value, [*path, key])}")
    for key, value in tables.items():
        _dump_table(value, [*path, str(key)], lines)


def _toml_key(key: str) -> str:
    if key and all(c.isalnum() or c in "_-" for c in key):
        return key
    return _toml_value(key, [key])


def _toml_value(value: Any, path: list[str]) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        if not math.isfinite(value):
            raise ScenarioError(f"{'.'.join(path)}: cannot write the non-finite number {value}")
        return repr(float(value))
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
        return f'"{escaped}"'
    if isinstance(value, list | tuple | np.ndarray):
        return "[" + ", ".join(_toml_value(v, path) for v in value) + "]"
    raise ScenarioError(f"{'.'.join(path)}: cannot write a {type(value).__name__} as TOML")
