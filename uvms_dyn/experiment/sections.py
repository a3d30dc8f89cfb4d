"""The sections of a scenario that describe the plant side of a run, one per TOML table.

``[arm]`` (:class:`ArmSection`), ``[hold]``, ``[simulation]``, ``[actuator]`` (with a
table per joint), ``[water]`` with ``[water.current]``, ``[hydro]`` (with a table per link),
``[payload]``, ``[sensor]`` and ``[metrics]``: frozen dataclasses whose fields
declare their keys (:mod:`uvms_dyn.experiment.schema`), so that one declaration reads, checks
and writes each key. The reference sections are in :mod:`uvms_dyn.experiment.reference`, the
controllers and the scenario itself in :mod:`uvms_dyn.experiment.scenario`. A reader sees
what was read before it: the hold, the reference and the actuator defaults need the arm, the
current's default seed and the metric window the simulation.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uvms_dyn import assets
from uvms_dyn.errors import InputError, ModelError, did_you_mean
from uvms_dyn.experiment.schema import (
    Context,
    Section,
    custom,
    derived,
    integer,
    interval,
    keys,
    names,
    number,
    numbers,
    optional_number,
    section,
    text,
)
from uvms_dyn.experiment.tomlio import Table
from uvms_dyn.plant.actuator import ACTUATOR_MODELS
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.plant.hydro import LinkHydro, override_link
from uvms_dyn.plant.payload import Payload, body_links, default_link
from uvms_dyn.plant.urdf import load_arm
from uvms_dyn.plant.water import CURRENT_MODELS, CurrentModel, make_current

DEFAULT_PLANT_STEP = 0.0025
"""Default plant step [s] of the default integrator: with the Rosenbrock step at 2.5 ms every
paper metric of the smooth methods stays within 0.1 % of RK4 at 0.3125 ms but SDDCV, which
depends on T_s (``benchmarks/convergence_study.py --against-reference``; numbers in
docs/reproduce.md). At 5 ms some steady-state errors and overshoots move by 0.2-0.7 %."""
DEFAULT_CONTROL_PERIOD = 0.01
"""Default controller sample period T_s [s] (the paper does not state its own)."""
INTEGRATORS = ("rk4", "rosenbrock")
"""Plant integration methods (:data:`uvms_dyn.plant.compiled.METHODS`)."""
DEFAULT_INTEGRATOR = "rosenbrock"
"""Default plant integration method: the ROS34PW2 Rosenbrock-W step, stable at any step for
the valve's damping (RK4 needs Δt ≤ 1.4 ms on the shipped arm)."""
DEFAULT_CONTROLLED = ("neck", "shoulder", "elbow", "wrist")
"""Default ``arm.controlled`` of an arm that has these joints (the shipped arm, calibrated
or not): the four joints of the paper's experiments. Any other arm: every joint."""
COUNT_LIMIT = 2.0**53
"""Most samples or plant steps per sample a scenario may ask for (exact as a float)."""


# --------------------------------------------------------------------------- [arm]


def _read_urdf(table: Table, name: str, context: Context, values: Mapping[str, Any]) -> Path:
    given = table.text(name, "")
    if not given:
        return assets.SHIPPED_ARM
    path = Path(given)
    if not path.is_absolute() and context["file"] is not None:
        path = context["file"].parent / path
    return path


def _load_arm(table: Table, context: Context, values: Mapping[str, Any]) -> ArmModel:
    try:
        return load_arm(values["urdf"])
    except ModelError as exc:
        raise table.error(table.key("urdf"), table.data.get("urdf", ""), str(exc)) from None


def _default_controlled(context: Context, values: Mapping[str, Any]) -> tuple[str, ...]:
    joints = values["model"].joint_names
    return DEFAULT_CONTROLLED if set(DEFAULT_CONTROLLED) <= set(joints) else joints


@dataclass(frozen=True, eq=False, kw_only=True)
class ArmSection(Section):
    """``[arm]``: the arm and the joints the controller drives.

    Attributes:
        urdf: The URDF file, resolved (the shipped arm for ``""``; a relative path from the
            scenario file's folder) and written so.
        model: The arm loaded from it (not a key).
        controlled: Joints the controller drives, in the paper's order, length n; default
            :data:`DEFAULT_CONTROLLED` on an arm that has those joints, else every joint of
            the arm in its joint order.
    """

    urdf: Path = custom(
        _read_urdf, str, doc='URDF file; "" (default): the shipped arm; relative: to the scenario'
    )
    model: ArmModel = derived(_load_arm, doc="the arm loaded from urdf")
    controlled: tuple[str, ...] = names(
        _default_controlled, what="joint", nonempty=True,
        doc="joints the controller drives; default: the paper's four on the shipped arm, "
        "every joint on another",
    )

    @property
    def held(self) -> tuple[str, ...]:
        """The other joints of the arm, in its joint order (held by ``[hold]``)."""
        return tuple(name for name in self.model.joint_names if name not in self.controlled)

    def check(self, table: Table, context: Context) -> None:
        """Every controlled joint is a joint of the arm, named once."""
        key, listed = table.key("controlled"), list(self.controlled)
        for name in listed:
            if name not in self.model.joint_names:
                joints = list(self.model.joint_names)
                hint = did_you_mean(name, joints)
                raise table.error(key, listed, f"unknown joint {name!r}{hint}; joints: {joints}")
        if len(set(listed)) != len(listed):
            raise table.error(key, listed, "names a joint twice")

    def check_angles(self, table: Table, key: str, angles: Mapping[str, float], value: Any) -> None:
        """Paper angles [deg] by joint within the joint limits, else an error at ``key = value``."""
        try:
            self.model.check_paper_angles({joint: [a] for joint, a in angles.items()}, key)
        except ModelError as exc:
            raise table.error(key, value, str(exc)) from None


# --------------------------------------------------------------------------- [hold]


def _read_hold_angles(
    table: Table, name: str, context: Context, values: Mapping[str, Any]
) -> dict[str, float]:
    angles = table.table(name)
    arm = context["arm"]
    out = {}
    for joint in arm.held:
        default = float(arm.model.joints[arm.model.joint_index(joint)].angle_map.to_paper(0.0))
        out[joint] = angles.number(joint, default)
    angles.finish()
    return out


@dataclass(frozen=True, eq=False, kw_only=True)
class HoldSection(Section):
    """``[hold]``: the joints not in ``arm.controlled`` (the claw) hold an angle.

    Attributes:
        gain: Proportional voltage hold U = gain·(η_h − η) [V/deg], clipped to ±U_max.
        angles: Held joint name → hold angle [deg], every joint of ``ArmSection.held``.
    """

    gain: float = number(
        1.0, doc="proportional voltage hold U = gain·(angle − η)", unit="V/deg", minimum=0.0
    )
    angles: Mapping[str, float] = custom(
        _read_hold_angles, dict, doc="hold angle per held joint; default: its angle at q = 0",
        unit="deg",
    )

    def check(self, table: Table, context: Context) -> None:
        """Every hold angle lies within its joint's limits."""
        for joint, angle in self.angles.items():
            context["arm"].check_angles(table, table.key(f"angles.{joint}"), {joint: angle}, angle)


# --------------------------------------------------------------------------- [simulation]


@dataclass(frozen=True, eq=False, kw_only=True)
class SimulationSection(Section):
    """``[simulation]``: time, steps, seed and when a run counts as diverged.

    Attributes:
        duration: Simulated time [s].
        plant_step: Fixed step of the plant integrator [s].
        control_period: Controller sample period T_s [s], a whole multiple of plant_step.
        integrator: The plant's integration method, one of :data:`INTEGRATORS`.
        seed: Seed of every random stream (sensor noise, current).
        divergence_margin: A joint further than this beyond its limits diverges [deg].
        saturation_time: Continuous saturation of a controlled joint for longer than this
            diverges [s].
    """

    duration: float = number(doc="simulated time", unit="s", minimum=0.0)
    plant_step: float = number(
        DEFAULT_PLANT_STEP, doc="fixed step of the plant integrator", unit="s", minimum=0.0
    )
    control_period: float = number(
        DEFAULT_CONTROL_PERIOD, doc="controller sample period Ts, a multiple of plant_step",
        unit="s", minimum=0.0,
    )
    integrator: str = text(
        DEFAULT_INTEGRATOR, choices=INTEGRATORS,
        doc="plant integration: rosenbrock (ROS34PW2, the actuator damping implicit) or rk4",
    )
    seed: int = integer(0, doc="seeds the sensor noise and the Gauss-Markov current")
    divergence_margin: float = number(
        30.0, doc="a joint this far beyond its limits has diverged", unit="deg", minimum=0.0
    )
    saturation_time: float = number(
        20.0, doc="a controlled joint saturated this long has diverged", unit="s", minimum=0.0
    )

    @property
    def substeps(self) -> int:
        """Plant steps per controller sample."""
        return round(self.control_period / self.plant_step)

    @property
    def samples(self) -> int:
        """Controller samples of a run, t = 0 and t = duration included."""
        return round(self.duration / self.control_period) + 1

    def check(self, table: Table, context: Context) -> None:
        """A whole number (>= 1) of plant steps per sample; at least two samples; counts that fit.

        The counts must be exact integers (at most 2⁵³); the limits a machine sets are
        checked before a run starts (:mod:`uvms_dyn.experiment.limits`).
        """
        ratio = self.control_period / self.plant_step
        if not ratio <= COUNT_LIMIT:
            raise table.error(
                table.key("plant_step"), self.plant_step,
                f"{ratio:.3g} plant steps per controller sample "
                f"({table.key('control_period')} = {self.control_period:g} s): too many to count",
            )  # fmt: skip
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise table.error(
                table.key("control_period"),
                self.control_period,
                f"must be a whole multiple (>= 1) of {table.key('plant_step')} = "
                f"{self.plant_step:g} s",
            )
        if self.control_period > self.duration * (1.0 + 1e-9):
            raise table.error(
                table.key("control_period"), self.control_period,
                f"longer than {table.key('duration')} = {self.duration:g} s: a run needs at "
                "least two controller samples",
            )  # fmt: skip
        if not self.duration / self.control_period <= COUNT_LIMIT:
            raise table.error(
                table.key("duration"), self.duration,
                f"{self.duration / self.control_period:.3g} controller samples of "
                f"{self.control_period:g} s: too many to count",
            )  # fmt: skip


# --------------------------------------------------------------------------- per-name tables


def per_name(cls: type[Section], valid: Callable[[Context], Sequence[str]]) -> Callable[..., Any]:
    """A reader of the sub-tables of a section named by ``valid(context)`` (joints, links).

    Each sub-table present is read as a ``cls`` section; the other names are made known so
    that a misspelt one is met by the nearest valid name.
    """

    def read(
        table: Table, name: str, context: Context, values: Mapping[str, Any]
    ) -> dict[str, Section]:
        names = list(valid(context))
        found = {
            key: cls.from_table(table.table(key), context) for key in names if key in table.data
        }
        table.known.extend(key for key in names if key not in found)
        return found

    return read


def write_per_name(tables: Mapping[str, Section]) -> dict[str, Any]:
    """The per-name tables of :func:`per_name` written back, the empty ones left out."""
    written = {name: section.to_table() for name, section in tables.items()}
    return {name: table for name, table in written.items() if table}


def set_values(section: Section) -> dict[str, float]:
    """The optional numbers a section sets (name → value)."""
    return {
        name: getattr(section, name)
        for name, key in keys(type(section))
        if key.kind == "optional_number" and getattr(section, name) is not None
    }


# --------------------------------------------------------------------------- [actuator]


@dataclass(frozen=True, eq=False, kw_only=True)
class JointActuatorSection(Section):
    """``[actuator.<joint>]``: actuator parameters of one joint, each absent for the URDF's.

    ``[actuator]`` itself holds the same keys for every joint; a joint's own table wins.
    Units as :class:`~uvms_dyn.plant.actuator.ActuatorParams` (rad for a revolute joint).
    """

    dead_time: float | None = optional_number(
        doc="dead time T_d", unit="s", minimum=0.0, strict=False
    )
    spool_time_constant: float | None = optional_number(
        doc="spool time constant T_s (the lag of the lag model)", unit="s", minimum=0.0,
        strict=False,
    )
    deadband: float | None = optional_number(
        doc="valve deadband U0, below voltage_max", unit="V", minimum=0.0, strict=False
    )
    voltage_max: float | None = optional_number(
        doc="saturation voltage U_max", unit="V", minimum=0.0
    )
    no_load_speed: float | None = optional_number(
        doc="K_v: joint speed at full spool and no load", unit="rad/s", minimum=0.0
    )
    pressure_gain: float | None = optional_number(
        doc="B_h: torque per unit speed error", unit="N m s/rad", minimum=0.0
    )
    torque_max: float | None = optional_number(doc="torque clip", unit="N m", minimum=0.0)
    viscous: float | None = optional_number(
        doc="viscous joint friction", unit="N m s/rad", minimum=0.0, strict=False
    )
    coulomb: float | None = optional_number(
        doc="Coulomb joint friction", unit="N m", minimum=0.0, strict=False
    )
    velocity_scale: float | None = optional_number(
        doc="speed over which the Coulomb friction is smoothed (tanh)", unit="rad/s", minimum=0.0
    )
    stiction: float | None = optional_number(
        doc="breakaway torque above the Coulomb level at rest (0: none)", unit="N m",
        minimum=0.0, strict=False,
    )
    stribeck_speed: float | None = optional_number(
        doc="speed over which the stiction falls to the Coulomb level", unit="rad/s",
        minimum=0.0,
    )


def _joint_names(context: Context) -> tuple[str, ...]:
    return context["arm"].model.joint_names


@dataclass(frozen=True, eq=False, kw_only=True)
class ActuatorSection(JointActuatorSection):
    """``[actuator]``: the actuator model, parameters for every joint, and tables per joint.

    Attributes:
        model: One of ``uvms_dyn.plant.actuator.ACTUATOR_MODELS`` (default: the URDF's),
            for every joint.
        joints: Joint name → its own parameters (``[actuator.<joint>]``), which win over
            the ones of every joint; only the joints that have a table.

    The parameters of :class:`JointActuatorSection` here set every joint.
    """

    model: str = text(
        lambda context, values: context["arm"].model.joints[0].actuator.model,
        doc="actuator model: valve (dead time, deadband, spool lag), lag or ideal",
        choices=ACTUATOR_MODELS,
    )
    joints: Mapping[str, JointActuatorSection] = custom(
        per_name(JointActuatorSection, _joint_names), write_per_name, inline=True,
        doc="[actuator.<joint>]: the keys above for one joint; win over the ones of every joint",
    )

    def overrides_for(self, joint: str) -> dict[str, float]:
        """Actuator parameter → value of joint ``joint``: its own table over every joint's."""
        own = self.joints.get(joint)
        return {**set_values(self), **(set_values(own) if own is not None else {})}

    def joint_overrides(self, joints: Sequence[str]) -> dict[str, dict[str, float]]:
        """:meth:`overrides_for` of each joint (the overrides of ``ActuatorBank``)."""
        return {joint: self.overrides_for(joint) for joint in joints}

    def value(self, arm: ArmModel, joint: str, param: str) -> float:
        """The parameter ``param`` of joint ``joint``: set here, else the URDF's."""
        default = getattr(arm.joints[arm.joint_index(joint)].actuator, param)
        return float(self.overrides_for(joint).get(param, default))

    def check(self, table: Table, context: Context) -> None:
        """Every joint's resolved parameters are valid (a deadband below U_max, ...)."""
        for joint in context["arm"].model.joints:
            changes = self.overrides_for(joint.name)
            try:
                dataclasses.replace(joint.actuator, model=self.model, **changes)
            except InputError as exc:
                # the key of the first parameter the message names (else of the first set)
                named = [name for name in changes if f"{name}=" in str(exc)] or list(changes)
                own = self.joints.get(joint.name)
                param = named[0]
                key = (
                    table.key(f"{joint.name}.{param}")
                    if own is not None and getattr(own, param) is not None
                    else table.key(param)
                )
                message = f"joint {joint.name!r}: {exc}"
                raise table.error(key, changes[param], message) from None


# --------------------------------------------------------------------------- [hydro]


@dataclass(frozen=True, eq=False, kw_only=True)
class LinkHydroSection(Section):
    """``[hydro.<link>]``: hydrodynamic coefficients of one link, each absent for the URDF's.

    ``[hydro]`` itself holds the same keys for every link; a link's own table wins
    (:func:`uvms_dyn.plant.hydro.override_link` applies them).
    """

    added_mass_scale: float | None = optional_number(
        doc="factor on the link's added-mass matrix M_A; absent: 1", minimum=0.0, strict=False
    )
    cd_normal: float | None = optional_number(
        doc="cross-flow drag coefficient C_Dn (on the projected area 2rL)", minimum=0.0,
        strict=False,
    )
    cd_axial: float | None = optional_number(
        doc="axial drag coefficient C_Dax (on the end area pi r^2)", minimum=0.0, strict=False
    )
    volume: float | None = optional_number(
        doc="displaced volume of the buoyancy", unit="m^3", minimum=0.0, strict=False
    )


def _link_names(context: Context) -> tuple[str, ...]:
    return tuple(link.link for link in context["arm"].model.links)


@dataclass(frozen=True, eq=False, kw_only=True)
class HydroSection(LinkHydroSection):
    """``[hydro]``: hydrodynamic coefficients for every link, and tables per link.

    Attributes:
        links: Link name → its own coefficients (``[hydro.<link>]``), which win over the
            ones of every link; only the links that have a table.

    The coefficients of :class:`LinkHydroSection` here set every hydrodynamic link.
    """

    links: Mapping[str, LinkHydroSection] = custom(
        per_name(LinkHydroSection, _link_names), write_per_name, inline=True,
        doc="[hydro.<link>]: the keys above for one link; win over the ones of every link",
    )

    def overrides_for(self, link: str) -> dict[str, float]:
        """Coefficient → value of link ``link``: its own table over every link's."""
        own = self.links.get(link)
        return {**set_values(self), **(set_values(own) if own is not None else {})}

    def applied(self, arm: ArmModel) -> tuple[LinkHydro, ...]:
        """The arm's hydrodynamic links with these coefficients (``Plant(links=...)``)."""
        return tuple(override_link(link, self.overrides_for(link.link)) for link in arm.links)

    def value(self, arm: ArmModel, link: str, param: str) -> float:
        """The coefficient ``param`` of link ``link``: set here, else the URDF's (scale 1)."""
        declared = next(entry for entry in arm.links if entry.link == link)
        default = 1.0 if param == "added_mass_scale" else getattr(declared, param)
        return float(self.overrides_for(link).get(param, default))


# --------------------------------------------------------------------------- [payload]


def _default_payload_link(context: Context, values: Mapping[str, Any]) -> str:
    return default_link(context["arm"].model.model)


@dataclass(frozen=True, eq=False, kw_only=True)
class PayloadSection(Section):
    """``[payload]``: a point mass with its buoyancy held by a link (the claw); none by default.

    Attributes:
        mass: Its mass [kg] (0: none).
        volume: Its displaced volume [m³] (0: none); the buoyancy acts at the same point.
        offset: Its position in the frame of ``link`` [m], shape (3,).
        link: The link that holds it (default: the child link of the arm's last joint).
    """

    mass: float = number(0.0, doc="mass of the payload", unit="kg", minimum=0.0, strict=False)
    volume: float = number(
        0.0, doc="displaced volume of the payload", unit="m^3", minimum=0.0, strict=False
    )
    offset: np.ndarray = numbers(
        lambda context, values: [0.0, 0.0, 0.0], size=3, unit="m",
        doc="position of the payload in the frame of link; default: its origin",
    )
    link: str = text(
        _default_payload_link, doc="the link that holds it; default: the last joint's link"
    )

    def build(self) -> Payload | None:
        """The plant's payload, or None for no mass and no volume."""
        if self.mass == 0.0 and self.volume == 0.0:
            return None
        return Payload(self.mass, self.volume, self.offset, self.link)

    def check(self, table: Table, context: Context) -> None:
        """The link is a moving link of the arm."""
        valid = body_links(context["arm"].model.model)
        if self.link not in valid:
            hint = did_you_mean(self.link, valid)
            message = f"not a moving link of the arm{hint}; links: {valid}"
            raise table.error(table.key("link"), self.link, message)


# --------------------------------------------------------------------------- [water]


def _read_current_params(
    table: Table, name: str, context: Context, values: Mapping[str, Any]
) -> dict[str, Any]:
    params = {key: value for key, value in table.data.items() if key not in values}
    table.known.extend(params)
    if values["model"] == "constant" and "velocity" not in params:
        params["velocity"] = [float(x) for x in context["arm"].model.water.current.velocity(0.0)]
    if values["model"] == "gauss_markov" and "seed" not in params:
        params["seed"] = context["simulation"].seed
    return params


@dataclass(frozen=True, eq=False, kw_only=True)
class CurrentSection(Section):
    """``[water.current]``: the current model and its parameters.

    Attributes:
        model: One of ``uvms_dyn.plant.water.CURRENT_MODELS``.
        params: Keyword parameters of ``uvms_dyn.plant.water.make_current`` for that model
            (world frame, m/s; ``constant``: ``velocity``, default the URDF's;
            ``gauss_markov``: ``speed``/``azimuth``/``elevation`` process tables,
            ``sample_time``, ``seed``, default the scenario's seed).
    """

    model: str = text("constant", doc="current model", choices=CURRENT_MODELS)
    params: Mapping[str, Any] = custom(
        _read_current_params, dict, doc="the keys of make_current for the model", inline=True
    )

    def build(self) -> CurrentModel:
        """The current (a new object with its own random stream)."""
        return make_current(self.model, dict(self.params))

    def check(self, table: Table, context: Context) -> None:
        """The plant accepts the parameters; a sampled current has countably many samples."""
        try:
            current = self.build()
        except InputError as exc:
            raise table.error(table.prefix.rstrip("."), dict(table.data), str(exc)) from None
        sample_time = getattr(current, "sample_time", None)
        duration = context["simulation"].duration
        if sample_time is not None and not duration / sample_time <= COUNT_LIMIT:
            raise table.error(
                table.key("sample_time"), sample_time,
                f"{duration / sample_time:.3g} current samples over the run: too many to count",
            )  # fmt: skip


@dataclass(frozen=True, eq=False, kw_only=True)
class WaterSection(Section):
    """``[water]``: the fluid and its current.

    Attributes:
        density: Water density [kg/m³], or None for the URDF's (0: the arm in vacuum, a dry
            reference run without added mass, drag or buoyancy).
        gravity: Gravitational acceleration [m/s²], or None for the URDF's.
        current: The current.
    """

    density: float | None = optional_number(
        doc="water density; absent: the URDF's; 0: in vacuum", unit="kg/m^3", minimum=0.0,
        strict=False,
    )
    gravity: float | None = optional_number(
        doc="gravitational acceleration; absent: the URDF's", unit="m/s^2", minimum=0.0,
        strict=False,
    )
    current: CurrentSection = section(CurrentSection, doc="the current")


# --------------------------------------------------------------------------- [sensor], [metrics]


def _controlled_count(context: Context) -> int:
    return len(context["arm"].controlled)


@dataclass(frozen=True, eq=False, kw_only=True)
class SensorSection(Section):
    """``[sensor]``: what the controller measures besides the true state (all off by default).

    ``noise`` and ``rate_noise`` are given as one number (every controlled joint) or one per
    controlled joint, in the order of ``arm.controlled``.

    Attributes:
        noise: Std of the angle noise per controlled joint [deg], shape (n,) (0: off).
        rate_noise: Std of the rate noise per controlled joint [deg/s], shape (n,) (0: off).
        quantisation: Angle quantisation step [deg] (0: off).
    """

    noise: np.ndarray = numbers(
        0.0, doc="angle noise std: one number, or one per controlled joint", unit="deg",
        size=_controlled_count, minimum=0.0, strict=False, scalar=True,
    )
    rate_noise: np.ndarray = numbers(
        0.0, doc="rate noise std: one number, or one per controlled joint", unit="deg/s",
        size=_controlled_count, minimum=0.0, strict=False, scalar=True,
    )
    quantisation: float = number(
        0.0, doc="angle quantisation step", unit="deg", minimum=0.0, strict=False
    )

    @property
    def on(self) -> bool:
        """Whether the measurements differ from the true state (any noise or quantisation)."""
        noisy = np.any(self.noise > 0.0) or np.any(self.rate_noise > 0.0)
        return bool(noisy or self.quantisation > 0.0)

    def check(self, table: Table, context: Context) -> None:
        """Each joint's angle noise and the quantisation step are narrower than its range.

        A standard deviation or a step as wide as a controlled joint's whole range leaves
        nothing of the angle to measure; the error names the narrowest such joint.
        """
        arm = context["arm"]
        joints = arm.model.joints
        ranges = np.array([
            high - low
            for low, high in (joints[arm.model.joint_index(j)].paper_limits for j in arm.controlled)
        ])  # fmt: skip
        for name in ("noise", "quantisation"):
            wide = np.flatnonzero(np.broadcast_to(getattr(self, name), ranges.shape) >= ranges)
            if wide.size:
                i = wide[np.argmin(ranges[wide])]
                raise table.error(
                    table.key(name), self.to_table()[name],
                    f"must be smaller than the range of joint {arm.controlled[i]!r}, "
                    f"{ranges[i]:g} deg: the sensor would measure nothing",
                )  # fmt: skip


@dataclass(frozen=True, eq=False, kw_only=True)
class MetricsSection(Section):
    """``[metrics]``: the windows of the paper metrics.

    Attributes:
        steady_window: Final window of the steady-state error T_w [s] (step).
        window: Metric window (start, end) [s] of tracking and voltage metrics.
    """

    steady_window: float = number(
        5.0, doc="steady-state error: mean |target − η| over this final window", unit="s",
        minimum=0.0,
    )
    window: tuple[float, float] = interval(
        lambda context, values: [0.0, context["simulation"].duration],
        doc="window of tracking and voltage metrics; default: [0, duration]",
        unit="s",
    )

    def check(self, table: Table, context: Context) -> None:
        """Both windows lie within the run and hold at least two controller samples."""
        simulation = context["simulation"]
        duration, period = simulation.duration, simulation.control_period
        start, end = self.window
        if not 0.0 <= start < end <= duration + 1e-9:
            raise table.error(
                table.key("window"),
                list(self.window),
                f"expected 0 <= start < end <= duration = {duration:g} s",
            )
        if end - start < period * (1.0 - 1e-9):
            raise table.error(
                table.key("window"), list(self.window),
                f"shorter than one controller period ({period:g} s): it must hold two samples",
            )  # fmt: skip
        if self.steady_window >= duration:
            raise table.error(
                table.key("steady_window"),
                self.steady_window,
                f"must be shorter than duration {duration:g} s",
            )
        if self.steady_window < period * (1.0 - 1e-9):
            raise table.error(
                table.key("steady_window"), self.steady_window,
                f"shorter than one controller period ({period:g} s): it must hold two samples",
            )  # fmt: skip
