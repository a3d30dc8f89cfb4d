"""``[base]``: what the arm's base is fixed to: the world, or a vehicle floating in the pool.

A fixed base (``kind = "fixed"``, the default without a vehicle) bolts ``base_link`` to the
world, as every run before vehicles did. A floating one (``kind = "floating"``, the default
with a vehicle) mounts the arm on the vehicle (:func:`uvms_dyn.plant.system.mount_arm`) and
lets both move: the vehicle starts at ``initial`` and must stay in ``pool``. ``"dp"`` (the
default for a vehicle with thrusters) holds the vehicle at ``[base.dp]``'s set-point with
its thrusters (:mod:`uvms_dyn.experiment.dp_section`). An explicit ``kind`` always wins:
``kind = "fixed"`` with a vehicle runs the fixed base (the vehicle is recorded, not used),
``"floating"`` with a thrusted vehicle leaves its thrusters off.

Frames: world z up; the vehicle's body frame FLU (:mod:`uvms_dyn.plant.vehicle`). Angles of
the poses are URDF roll-pitch-yaw [rad], R = R_z(yaw) R_y(pitch) R_x(roll).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from uvms_dyn import assets
from uvms_dyn.errors import ModelError
from uvms_dyn.experiment.dp_section import DpSection, VehicleSensorSection
from uvms_dyn.experiment.schema import Context, Section, custom, derived, numbers, section, text
from uvms_dyn.experiment.tomlio import Table
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.plant.system import mount_arm, placement_matrix, pose_configuration
from uvms_dyn.plant.vehicle import Vehicle
from uvms_dyn.plant.vehicle_urdf import load_vehicle

BASE_KINDS = ("fixed", "floating", "dp")
"""``base.kind``: bolted to the world, on a passive vehicle, on a vehicle in DP."""
POOL_SIZE = (8.0, 5.0, 5.0)
"""The paper's pool, 8.0 m × 5.0 m × 5.0 m (Section 4): ``base.pool``'s default, centred
on the vehicle's start."""


def _read_vehicle(table: Table, name: str, context: Context, values: Mapping[str, Any]) -> Any:
    given = table.text(name, "")
    if not given:
        return None
    candidate = Path(given)
    if not candidate.is_absolute() and context["file"] is not None:
        beside = context["file"].parent / candidate
        candidate = beside if beside.is_file() else candidate
    try:
        return assets.vehicle_path(candidate if candidate.is_file() else given)
    except ModelError as exc:
        raise table.error(table.key(name), given, str(exc)) from None


def _write_vehicle(path: Path | None) -> str:
    return "" if path is None else str(path)


def _default_kind(context: Context, values: Mapping[str, Any]) -> str:
    """The kind: fixed without a vehicle, dp with one with thrusters, else floating."""
    vehicle = values["model"]
    if vehicle is None:
        return "fixed"
    return "dp" if vehicle.thrusters else "floating"


def _load(table: Table, context: Context, values: Mapping[str, Any]) -> Vehicle | None:
    if values["vehicle"] is None:
        return None
    try:
        return load_vehicle(values["vehicle"])
    except ModelError as exc:
        raise table.error(table.key("vehicle"), str(values["vehicle"]), str(exc)) from None


def _mount_default(part: str) -> Any:
    def default(context: Context, values: Mapping[str, Any]) -> list[float]:
        vehicle = context["model"]
        if vehicle is None:
            return [0.0, 0.0, 0.0]
        mount = np.asarray(vehicle.mount)
        if part == "xyz":
            return [float(x) for x in mount[:3, 3]]
        return [float(x) for x in pin.rpy.matrixToRpy(mount[:3, :3])]

    return default


@dataclass(frozen=True, eq=False, kw_only=True)
class MountSection(Section):
    """``[base.mount]``: the pose of the arm's base in the vehicle's body frame.

    Attributes:
        xyz: Its position [m], shape (3,); default the vehicle file's ``<mount>``.
        rpy: Its roll, pitch, yaw [rad], shape (3,); default the vehicle file's.
    """

    xyz: np.ndarray = numbers(
        _mount_default("xyz"), size=3, unit="m", doc="arm base in the body frame; default: file"
    )
    rpy: np.ndarray = numbers(
        _mount_default("rpy"), size=3, unit="rad", doc="its roll, pitch, yaw; default: file"
    )

    @property
    def placement(self) -> np.ndarray:
        """The mount as a homogeneous pose [m], shape (4, 4)."""
        return placement_matrix(self.xyz, self.rpy)


@dataclass(frozen=True, eq=False, kw_only=True)
class InitialSection(Section):
    """``[base.initial]``: the vehicle's state at t = 0.

    Attributes:
        xyz: Position of its body origin in the world [m], shape (3,).
        rpy: Roll, pitch, yaw of its body frame in the world [rad], shape (3,).
        twist: Body twist ν = [u v w p q r] [m/s, rad/s], body frame, shape (6,).
    """

    xyz: np.ndarray = numbers(
        lambda context, values: [0.0, 0.0, 0.0], size=3, unit="m",
        doc="vehicle origin in the world at t = 0",
    )  # fmt: skip
    rpy: np.ndarray = numbers(
        lambda context, values: [0.0, 0.0, 0.0], size=3, unit="rad",
        doc="vehicle roll, pitch, yaw at t = 0",
    )  # fmt: skip
    twist: np.ndarray = numbers(
        lambda context, values: [0.0] * 6, size=6, unit="m/s, rad/s",
        doc="body twist [u v w p q r] at t = 0",
    )  # fmt: skip

    @property
    def configuration(self) -> np.ndarray:
        """The free flyer's q: position [m] and quaternion (x, y, z, w), shape (7,)."""
        return pose_configuration(self.xyz, self.rpy)


def _read_pool(table: Table, name: str, context: Context, values: Mapping[str, Any]) -> Any:
    start = np.asarray(values["initial"].xyz)
    half = 0.5 * np.array(POOL_SIZE)
    default = [list(start - half), list(start + half)]
    given = table.raw(name, default)
    corners = np.array(given, dtype=object)
    valid = corners.shape == (2, 3) and all(
        isinstance(x, int | float) and not isinstance(x, bool) and np.isfinite(x)
        for x in corners.ravel()
    )
    if not valid:
        raise table.error(
            table.key(name), given, "expected [[x0, y0, z0], [x1, y1, z1]], six finite numbers"
        )
    box = np.array(given, dtype=float)
    box.setflags(write=False)
    return box


def _write_pool(box: np.ndarray) -> list[list[float]]:
    return [[float(x) for x in corner] for corner in box]


def _system(table: Table, context: Context, values: Mapping[str, Any]) -> ArmModel | None:
    if values["kind"] == "fixed" or values["model"] is None:
        return None
    try:
        return mount_arm(context["arm"].model, values["model"], values["mount"].placement)
    except ModelError as exc:
        raise table.error(table.key("vehicle"), str(values["vehicle"]), str(exc)) from None


@dataclass(frozen=True, eq=False, kw_only=True)
class BaseSection(Section):
    """``[base]``: the arm's base, fixed to the world or on a vehicle.

    Attributes:
        vehicle: The vehicle file (a shipped name or a path; relative: to the scenario), or
            None; written as the resolved path.
        kind: One of :data:`BASE_KINDS`; default ``"floating"`` with a vehicle, else
            ``"fixed"``.
        model: The vehicle loaded (not a key), or None.
        mount: Where the arm sits on the vehicle.
        initial: The vehicle's pose and twist at t = 0.
        pool: The box its origin must stay in, world frame [m], shape (2, 3): low and high
            corners; leaving it stops the run as diverged. Default: the paper's pool
            (:data:`POOL_SIZE`) centred on ``initial.xyz``.
        system: The arm mounted on the vehicle (not a key), or None on a fixed base.
    """

    vehicle: Path | None = custom(
        _read_vehicle, _write_vehicle,
        doc='vehicle: a shipped name (uvic1, bluerov2_heavy) or a file; "": none',
    )  # fmt: skip
    model: Vehicle | None = derived(_load, doc="the vehicle loaded from its file")
    kind: str = text(
        _default_kind, choices=BASE_KINDS,
        doc="fixed (to the world), floating (a passive vehicle) or dp (holding station with "
        "its thrusters); default: dp with a vehicle that has thrusters, floating with one "
        "without, else fixed",
    )  # fmt: skip
    mount: MountSection = section(MountSection, doc="the arm's base on the vehicle")
    initial: InitialSection = section(InitialSection, doc="the vehicle at t = 0")
    pool: np.ndarray = custom(
        _read_pool, _write_pool, unit="m",
        doc="[[x0, y0, z0], [x1, y1, z1]]: the vehicle origin stays in this box; default: "
        "the paper's 8 x 5 x 5 m pool around the start",
    )  # fmt: skip
    dp: DpSection = section(DpSection, doc="the station keeping of a vehicle in dp")
    sensor: VehicleSensorSection = section(
        VehicleSensorSection, doc="what the DP measures of the vehicle"
    )
    system: ArmModel | None = derived(_system, doc="the arm mounted on the vehicle")

    @property
    def floating(self) -> bool:
        """Whether the arm rides a vehicle in the run."""
        return self.system is not None

    @property
    def setpoint(self) -> np.ndarray:
        """The pose the vehicle's errors are measured from [m, quaternion], shape (7,).

        The DP's set-point when it holds station, else its start pose.
        """
        held = self.dp.setpoint if self.holding else self.initial
        return held.configuration

    @property
    def holding(self) -> bool:
        """Whether the vehicle holds station with its thrusters (kind ``dp``)."""
        return self.kind == "dp"

    def check(self, table: Table, context: Context) -> None:
        """A moving base has a vehicle, dp one with thrusters; start and set-point in the pool."""
        if self.kind != "fixed" and self.vehicle is None:
            raise table.error(
                table.key("kind"), self.kind, "a moving base needs a vehicle (base.vehicle)"
            )
        if self.model is not None and not self.model.thrusters:
            if self.kind == "dp" or table.data.get("dp"):
                key, value = ("kind", self.kind) if self.kind == "dp" else ("dp", table.data["dp"])
                raise table.error(
                    table.key(key), value,
                    f"dynamic positioning needs thrusters; vehicle {self.model.name!r} "
                    f"({self.vehicle}) has none",
                )  # fmt: skip
        low, high = self.pool
        if not np.all(low < high):
            raise table.error(
                table.key("pool"), _write_pool(self.pool), "expected low < high on each axis"
            )
        start = np.asarray(self.initial.xyz)
        if not np.all((low <= start) & (start <= high)):
            raise table.error(
                table.key("pool"), _write_pool(self.pool),
                f"the vehicle's start {start.tolist()} m lies outside the pool",
            )  # fmt: skip
        held = np.asarray(self.dp.setpoint.xyz)
        if self.holding and not np.all((low <= held) & (held <= high)):
            raise table.error(
                table.key("dp.setpoint.xyz"), held.tolist(),
                f"the set-point lies outside the pool {_write_pool(self.pool)} m",
            )  # fmt: skip
