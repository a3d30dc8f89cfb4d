"""Where the shipped data lives: the arm and vehicle URDFs, the scenarios, example-robot-data.

The data travels inside the package. ``uvms_dyn/data/`` holds one entry per
shipped top-level folder of the repository, named like it (``urdf``,
``scenarios``): a symbolic link to that folder in the checkout, a copy of it in
an installed wheel. A checkout on ``PYTHONPATH``, an editable install and a
wheel therefore all find the files the same way, as paths inside the package
(real files on disk, which Pinocchio and the TOML reader open by name).

Shipping another top-level folder is one symlink beside the others in ``uvms_dyn/data/``;
the wheel picks it up through ``pyproject.toml``'s package-data glob, and its
path here is ``(DATA_DIR / "X").resolve()``.
"""

from __future__ import annotations

import json
import sys
import tomllib
from pathlib import Path
from typing import Any

from uvms_dyn.errors import ModelError, did_you_mean

#: The ``uvms_dyn`` package folder (in the checkout, or in site-packages once installed).
PACKAGE_DIR = Path(__file__).resolve().parent
#: The shipped data folders, one entry each (see the module docstring).
DATA_DIR = PACKAGE_DIR / "data"
#: Shipped URDFs (the checkout's ``urdf/``).
URDF_DIR = (DATA_DIR / "urdf").resolve()
#: Shipped scenarios (the checkout's ``scenarios/``).
SCENARIO_DIR = (DATA_DIR / "scenarios").resolve()
#: Shipped campaigns (the checkout's ``campaigns/``).
CAMPAIGN_DIR = (DATA_DIR / "campaigns").resolve()
SHIPPED_ARM = URDF_DIR / "uvms_arm.urdf"
#: Shipped vehicles (the checkout's ``vehicles/``; outside ``urdf/``, whose every file is an arm).
VEHICLE_DIR = (DATA_DIR / "vehicles").resolve()


def shipped_arms() -> dict[str, Path]:
    """The shipped arms by name: ``uvms_arm``, ``pool`` (``uvms_arm_pool.urdf``), any other.

    ``uvms_arm`` is the default and ``pool`` the pool-calibrated arm; a shipped file
    ``uvms_arm_X.urdf`` is named ``X``, any other ``Y.urdf`` is named ``Y``.
    """
    arms = {}
    for path in sorted(URDF_DIR.glob("*.urdf")):
        name = path.stem
        arms[name.removeprefix("uvms_arm_") if name.startswith("uvms_arm_") else name] = path
    return arms


def arm_path(arm: str | Path) -> Path:
    """The URDF that ``--arm NAME|PATH`` names: a shipped arm's name, or a URDF file.

    Raises:
        ModelError: neither (the message lists the shipped arms).
    """
    candidate = Path(arm)
    if candidate.is_file():
        return candidate.resolve()
    arms = shipped_arms()
    if str(arm) in arms:
        return arms[str(arm)]
    raise ModelError(
        f"--arm {arm}: neither a URDF file nor a shipped arm{did_you_mean(arm, arms)}; "
        f"shipped arms: {sorted(arms)}"
    )


def shipped_vehicles() -> dict[str, Path]:
    """The shipped vehicles by name: ``vehicles/<name>.urdf`` is named ``<name>``."""
    return {path.stem: path for path in sorted(VEHICLE_DIR.glob("*.urdf"))}


def vehicle_path(vehicle: str | Path) -> Path:
    """The vehicle file that ``--vehicle NAME|PATH`` names: a shipped vehicle's name, or a file.

    Raises:
        ModelError: neither (the message gives the closest name and lists the shipped ones).
    """
    candidate = Path(vehicle)
    if candidate.is_file():
        return candidate.resolve()
    vehicles = shipped_vehicles()
    if str(vehicle) in vehicles:
        return vehicles[str(vehicle)]
    raise ModelError(
        f"--vehicle {vehicle}: neither a vehicle file nor a shipped vehicle"
        f"{did_you_mean(vehicle, vehicles)}; shipped vehicles: {sorted(vehicles)}"
    )


OVERLAY_KEYS = {"sensor": ("noise", "rate_noise", "quantisation"),
                "simulation": ("control_period", "plant_step"),
                "reference": ("smoothing",)}
"""The scenario keys an arm's overlay may set (what is not arm data: the sensor, Ts and the
rig's step smoothing)."""
OVERLAY_KINDS = {"reference": "step"}
"""Overlay tables that apply to scenarios of one kind only (the smoothing of a step)."""


def arm_overlay(urdf: str | Path) -> dict[str, Any]:
    """The scenario keys that come with an arm: ``<stem>.toml`` beside its URDF, if any.

    The pool-calibrated arm ships its sensor and controller period this way
    (``urdf/uvms_arm_pool.toml``, written by ``uvms calibrate``); ``--arm`` applies them
    (:func:`arm_overrides`).

    Returns:
        Dotted scenario key → value (``{"sensor.noise": 0.01, ...}``); empty without a file.

    Raises:
        ModelError: a malformed overlay, or a key outside :data:`OVERLAY_KEYS`.
    """
    path = Path(urdf).with_suffix(".toml")
    if not path.is_file():
        return {}
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{path}: malformed TOML: {exc}") from None
    keys = {}
    for table, entries in data.items():
        for key, value in (entries.items() if isinstance(entries, dict) else [(None, entries)]):
            if key not in OVERLAY_KEYS.get(table, ()):
                raise ModelError(
                    f"{path}: {table}.{key}: an arm's overlay may set only {OVERLAY_KEYS}"
                )
            keys[f"{table}.{key}"] = value
    return keys


def arm_overrides(arm: str | Path | None) -> list[str]:
    """The scenario overrides that ``--arm NAME|PATH`` stands for, wherever it is given.

    ``arm.urdf`` (the resolved file), then the keys of its overlay (:func:`arm_overlay`), in
    the overlay's order, those of a table in :data:`OVERLAY_KINDS` for its kind of scenario
    only (``step:reference.smoothing=…``); none without an arm. ``uvms run`` (and
    ``reproduce``, ``bounds``, ``view``), ``uvms campaign`` and ``uvms calibrate`` all put
    these before their own keys (``--set``; a campaign's variants, sweep and draws; a
    calibration's fitted sensor and
    T_s), so those win over the overlay and the overlay wins over the scenario file.

    Raises:
        ModelError: neither a shipped arm nor a URDF file, or a malformed overlay.
    """
    if arm is None:
        return []
    path = arm_path(arm)
    overlay = []
    for key, value in arm_overlay(path).items():
        kind = OVERLAY_KINDS.get(key.partition(".")[0])
        overlay.append(f"{kind + ':' if kind else ''}{key}={json.dumps(value)}")
    return [f"arm.urdf={json.dumps(str(path))}", *overlay]


def vehicle_overrides(vehicle: str | Path | None) -> list[str]:
    """The scenario overrides that ``--vehicle NAME|PATH`` stands for: ``base.vehicle``.

    None without a vehicle. The scenario's own ``base.kind`` stays; without one, a vehicle
    makes the base floating.

    Raises:
        ModelError: neither a shipped vehicle nor a vehicle file.
    """
    if vehicle is None:
        return []
    return [f"base.vehicle={json.dumps(str(vehicle_path(vehicle)))}"]


#: URDFs of example-robot-data used to show that any arm can go underwater,
#: relative to ``<prefix>/share/example-robot-data/robots``.
EXAMPLE_ROBOTS = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
}


def example_robot_data_share() -> Path:
    """Return the ``share`` folder that holds example-robot-data (its package dir).

    example-robot-data >= 4.4 installs its robots under
    ``<site-packages>/cmeel.prefix/share/example-robot-data/robots``; Pinocchio
    resolves ``package://`` mesh paths against this ``share`` folder.

    Raises:
        ModelError: example-robot-data is not installed.
    """
    for entry in map(Path, sys.path):
        candidate = entry / "cmeel.prefix" / "share"
        if (candidate / "example-robot-data" / "robots").is_dir():
            return candidate
    raise ModelError(
        "example-robot-data not found under any sys.path entry "
        "(expected <site-packages>/cmeel.prefix/share/example-robot-data); "
        "install it with `pip install example-robot-data`"
    )


def example_robot_urdf(name: str) -> Path:
    """Return the URDF path of an example-robot-data arm, e.g. ``"ur5"``.

    Raises:
        ModelError: unknown name (the message lists the known ones) or missing file.
    """
    if name not in EXAMPLE_ROBOTS:
        raise ModelError(f"unknown example robot {name!r}; known: {sorted(EXAMPLE_ROBOTS)}")
    path = example_robot_data_share() / "example-robot-data" / "robots" / EXAMPLE_ROBOTS[name]
    if not path.is_file():
        raise ModelError(f"example robot {name!r}: file not found: {path}")
    return path
