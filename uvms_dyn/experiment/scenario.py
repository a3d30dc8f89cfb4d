"""Scenarios: an experiment as data (a TOML file), loaded into a validated :class:`Scenario`.

A scenario names everything a run uses, one TOML table per section: ``[arm]`` (the URDF
and the joints the controller drives), ``[base]`` (fixed to the world or a vehicle),
``[hold]`` (how the other joints are held), ``[reference]`` (a step, the sinusoid of eq. 32 or
a recorded table, by ``kind``), ``[simulation]`` (duration, plant step, controller period,
seed, divergence limits), ``[actuator]`` (with ``[actuator.<joint>]``), ``[water]`` with its
``[water.current]``, ``[hydro]`` (with ``[hydro.<link>]``), ``[payload]``, ``[vehicle]`` and
``[thruster]`` (with ``[thruster.<name>]``: the vehicle changed from its file), ``[sensor]``,
``[metrics]`` (the metric windows) and ``[controllers]`` (names, presets, parameters). Angles
are paper degrees in the paper's joint order; times are seconds. See
``scenarios/paper_step1.toml`` for a commented example of every key
(``scenarios/table_replay.toml`` for a table's).

Each section is a frozen dataclass whose fields declare their keys once
(:mod:`uvms_dyn.experiment.schema`): the same declaration reads a table, checks it and
writes it back (:meth:`Scenario.to_mapping`; as TOML text with
:func:`~uvms_dyn.experiment.tomlio.toml_text`), so that :func:`load_scenario` reads a
written scenario back to an equal one. Every problem is a
:class:`~uvms_dyn.errors.ScenarioError` naming the file (or the ``--set`` override), the key
and the value: unknown keys (with the nearest valid key suggested), wrong types or lengths,
angles outside the joint limits, a reference table that does not span the run,
non-positive durations or steps, a controller period that
is not a whole multiple of the plant step, unknown controller, preset, parameter or model
names.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uvms_control import controller_names, preset_params

from uvms_dyn import assets
from uvms_dyn.errors import ControllerError, ScenarioError, did_you_mean
from uvms_dyn.experiment.base_section import BaseSection
from uvms_dyn.experiment.dp_section import check_periods
from uvms_dyn.experiment.overrides import apply_overrides
from uvms_dyn.experiment.reference import REFERENCES, Reference, SineReference, StepReference
from uvms_dyn.experiment.schema import Context, Section, custom, derived, names, section, text
from uvms_dyn.experiment.sections import (
    ActuatorSection,
    ArmSection,
    HoldSection,
    HydroSection,
    MetricsSection,
    PayloadSection,
    SensorSection,
    SimulationSection,
    WaterSection,
)
from uvms_dyn.experiment.table_reference import TableReference
from uvms_dyn.experiment.tomlio import Sources, Table, read_toml
from uvms_dyn.experiment.vehicle_section import ThrusterSection, VehicleSection
from uvms_dyn.metrics import RunDefinition
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.plant.vehicle import Vehicle

KINDS = tuple(REFERENCES)
"""The scenario kinds: the reference each names."""


# --------------------------------------------------------------------------- [controllers]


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

    def table(self) -> dict[str, Any]:
        """Its ``[controllers.options.<name>]`` table: the preset (if any) and the overrides."""
        preset = {} if self.preset is None else {"preset": self.preset}
        params = {k: list(v) if isinstance(v, tuple) else v for k, v in self.params.items()}
        return {**preset, **params}


def _read_options(
    table: Table, name: str, context: Context, values: Mapping[str, Any]
) -> dict[str, ControllerChoice]:
    valid = controller_names()
    listed = values["names"]
    options = table.table(name)
    choices = {}
    for controller in listed:
        if controller not in valid:
            hint = did_you_mean(controller, valid)
            message = f"unknown controller {controller!r}{hint}; valid: {valid}"
            raise table.error(table.key("names"), listed, message)
        entry = options.table(controller)
        params = dict(entry.data)
        preset = params.pop("preset", None)
        entry.known.extend(entry.data)
        if preset is not None and not isinstance(preset, str):
            raise entry.error(entry.key("preset"), preset, "expected a preset name (a string)")
        try:
            preset_params(controller, preset, **params)
        except ControllerError as exc:
            raise entry.error(options.key(controller), dict(entry.data), str(exc)) from None
        choices[controller] = ControllerChoice(controller, preset, params)
    for extra in options.data:
        if extra not in listed:
            raise options.error(
                options.key(extra),
                options.data[extra],
                f"options for a controller not in {table.key('names')} {listed}",
            )
    options.known.extend(options.data)
    options.finish()
    return choices


def _write_options(choices: Mapping[str, ControllerChoice]) -> dict[str, Any]:
    return {
        name: choice.table()
        for name, choice in choices.items()
        if choice.preset is not None or choice.params
    }


@dataclass(frozen=True, eq=False, kw_only=True)
class ControllersSection(Section):
    """``[controllers]``: what ``uvms run`` runs without ``-c``, with presets and parameters.

    Attributes:
        names: The scenario's controllers, in order.
        options: Controller name → its choice of preset and parameters, for every name.
    """

    names: tuple[str, ...] = names((), what="controller", doc="the scenario's controllers")
    options: Mapping[str, ControllerChoice] = custom(
        _read_options, _write_options,
        doc='per controller: preset = "paper" | "sim" and parameter overrides; default: none',
    )

    def choice(self, name: str) -> ControllerChoice:
        """The choice for controller ``name`` (default preset and no overrides if not listed)."""
        return self.options.get(name, ControllerChoice(name))


# --------------------------------------------------------------------------- the scenario


def _file_stem(context: Context, values: Mapping[str, Any]) -> str:
    return context["file"].stem if context["file"] is not None else "scenario"


@dataclass(frozen=True, eq=False, kw_only=True)
class Scenario(Section):
    """A validated experiment. All angles are paper degrees in the order of ``arm.controlled``.

    Attributes:
        name: Scenario name (the file stem unless given).
        description: One line on what it tests.
        source: Where it comes from (e.g. "Section 4.1.1, 1st set"), or "".
        kind: ``"step"``, ``"sine"`` or ``"table"``: the type of ``reference``.
        arm: The arm and the controlled joints.
        base: The arm's base: fixed to the world, or a vehicle.
        hold: How the other joints are held.
        reference: :class:`StepReference`, :class:`SineReference` or :class:`TableReference`.
        simulation: Duration, steps, seed, divergence limits.
        actuator: The actuator model, parameters for every joint and per joint.
        water: Density, gravity and current.
        hydro: Hydrodynamic coefficients for every link and per link.
        payload: A payload held at the claw (none by default).
        vehicle: The vehicle's rigid body and hydrodynamics changed from its file.
        thruster: The thrusters changed from the file, for every thruster and per thruster.
        sensor: Noise and quantisation of the measurements.
        metrics: The metric windows.
        controllers: The scenario's controllers.
        path: The file it was read from (None when built from a mapping; not a key).
    """

    name: str = text(_file_stem, doc="scenario name; default: the file stem")
    description: str = text("", doc="one line on what it tests")
    source: str = text("", doc="where it comes from (paper section, table, figure)")
    kind: str = text(doc="the reference: step, sine or table", choices=KINDS)
    arm: ArmSection = section(ArmSection, doc="the arm and the controlled joints")
    base: BaseSection = section(BaseSection, doc="the arm's base: the world or a vehicle")
    hold: HoldSection = section(HoldSection, doc="the joints not in arm.controlled")
    reference: Reference = section(
        REFERENCES, by="kind", doc="the reference trajectory of the kind"
    )
    simulation: SimulationSection = section(SimulationSection, doc="time, steps, seed")
    actuator: ActuatorSection = section(ActuatorSection, doc="the actuators of every joint")
    water: WaterSection = section(WaterSection, doc="the fluid and its current")
    hydro: HydroSection = section(HydroSection, doc="hydrodynamic coefficients of the links")
    payload: PayloadSection = section(PayloadSection, doc="a payload held at the claw")
    vehicle: VehicleSection = section(
        VehicleSection, doc="the vehicle's rigid body and hydrodynamics changed from its file"
    )
    thruster: ThrusterSection = section(
        ThrusterSection, doc="the vehicle's thrusters changed from its file"
    )
    sensor: SensorSection = section(SensorSection, doc="measurement noise (off by default)")
    metrics: MetricsSection = section(MetricsSection, doc="the metric windows")
    controllers: ControllersSection = section(ControllersSection, doc="the controllers")
    path: Path | None = derived(
        lambda table, context, values: context["file"], doc="the file it was read from"
    )

    @property
    def n(self) -> int:
        """Number of controlled joints."""
        return len(self.arm.controlled)

    @property
    def system(self) -> ArmModel:
        """The arm mounted on the file's vehicle, or the fixed-base arm (the kinematics).

        The plant's system has :attr:`plant_vehicle` under it
        (:func:`~uvms_dyn.experiment.build.build_plant`).
        """
        return self.base.system if self.base.system is not None else self.arm.model

    @property
    def plant_vehicle(self) -> Vehicle | None:
        """``base.vehicle``'s vehicle with ``[vehicle]`` and ``[thruster]`` applied, or None."""
        model = self.base.model
        return None if model is None else self.thruster.applied(self.vehicle.applied(model))

    def check(self, table: Table, context: Context) -> None:
        """A reference table spans the run within the joint limits; the DP's periods fit."""
        if isinstance(self.reference, TableReference):
            self.reference.check_run(table, {"arm": self.arm}, self.simulation)
        if self.base.holding:
            simulation = self.simulation
            check_periods(
                table, self.base.dp, self.base.sensor, simulation.plant_step,
                simulation.control_period,
            )  # fmt: skip

    def run_definition(self) -> RunDefinition:
        """What the paper metrics of a run of this scenario need besides its arrays."""
        reference = self.reference
        step = reference if isinstance(reference, StepReference) else None
        sine = reference if isinstance(reference, SineReference) else None
        return RunDefinition(
            kind=self.kind,
            joints=tuple(self.arm.controlled),
            control_period=self.simulation.control_period,
            window=tuple(self.metrics.window),
            steady_window=self.metrics.steady_window,
            initial=None if step is None else step.initial,
            target=None if step is None else step.target,
            period=None if sine is None else sine.period,
            offset=None if sine is None else sine.offset,
            sensor=self.sensor.on,
            setpoint=self.base.setpoint if self.base.floating else None,
            thruster_limits=self.plant_vehicle.thrust_limits  # type: ignore[union-attr]
            if self.base.holding
            else None,
        )

    def controller_names(self, requested: Sequence[str] = ()) -> tuple[str, ...]:
        """The controllers to run: those requested (``-c NAME``), else the scenario's.

        Raises:
            ScenarioError: none requested and the scenario names none.
        """
        chosen = tuple(requested) or self.controllers.names
        if not chosen:
            raise ScenarioError(f"{self.path}: names no controllers; give one with -c NAME")
        return chosen

    def to_mapping(self) -> dict[str, Any]:
        """Every resolved value as plain TOML-ready data (loads back to an equal scenario)."""
        return self.to_table()

    @classmethod
    def from_mapping(
        cls, data: Any, file: Path | None = None, sources: Sources | None = None
    ) -> Scenario:
        """Validate raw scenario data (as parsed from TOML) into a scenario.

        Args:
            data: The top-level table.
            file: The file it was read from (resolves relative paths; names the scenario).
            sources: Where each value came from (default: ``<scenario>``).

        Raises:
            ScenarioError: any invalid value (see :func:`load_scenario`).
        """
        top = Table(data, "", sources or Sources("<scenario>"))
        top.raw("provenance")  # written by a run beside the scenario; not an input
        return cls.from_table(top, {"file": file})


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
    data = read_toml(file, ScenarioError)
    sources = Sources(str(file))
    sources.overrides = apply_overrides(data, overrides)
    return Scenario.from_mapping(data, file, sources)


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


def with_duration(scenario: Scenario, duration: float) -> Scenario:
    """A copy with another duration; the metric window is clipped to it.

    Raises:
        ScenarioError: duration <= 0, or not longer than the steady-state window.
    """
    data = scenario.to_mapping()
    data["simulation"]["duration"] = duration
    start, end = scenario.metrics.window
    end = min(end, duration)
    if start >= end:
        start = 0.0
    data["metrics"]["window"] = [start, end]
    data["metrics"]["steady_window"] = min(scenario.metrics.steady_window, 0.5 * duration)
    file = str(scenario.path) if scenario.path is not None else "<scenario>"
    sources = Sources(f"{file} (--duration {duration:g})")
    return Scenario.from_mapping(data, scenario.path, sources)
