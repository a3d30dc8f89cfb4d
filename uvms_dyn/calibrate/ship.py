"""What a calibration ships, written from its stored result (never edited by hand).

From the stored result (``calibration/<name>.result.json``, :func:`result_path`):

* the arm, ``urdf/uvms_arm_<name>.urdf``: the base arm's URDF with the fitted actuator
  values set as XML attributes (lxml; every other line of the file stays as it was, the
  joint's ``<limit velocity>`` follows its no-load speed as on the shipped arm) and a
  provenance comment (command, revision, objective, evaluations) before ``<robot>``;
* its overlay, ``urdf/uvms_arm_<name>.toml``: the scenario keys that are not arm data (the
  sensor, the controller period with its plant step, the rig's step smoothing), applied over
  the scenario file's keys wherever ``--arm <name>`` is given
  (:func:`uvms_dyn.assets.arm_overrides`);
* the presets ``<name>`` of the proposed and comparison controllers,
  ``control/uvms_control/presets/<name>.toml``: the literal preset and the fitted reading
  (read by the controller registry, :mod:`uvms_control.presets`).

:func:`shipped_files` computes every file's text from a result; :func:`write_shipped`
writes them. A test regenerates the texts from the stored result and compares them with
the files in the repository.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import tomli_w
import uvms_control
from lxml import etree

from uvms_dyn import assets
from uvms_dyn.campaign.store import _write_atomic as write_text_atomic  # the one atomic writer
from uvms_dyn.errors import CalibrationError
from uvms_dyn.plant.urdf import ACTUATOR_ATTRIBUTES

CALIBRATION_DIR = (assets.DATA_DIR / "calibration").resolve()
"""Shipped calibration files (the checkout's ``calibration/``)."""
PRESET_DIR = Path(uvms_control.__file__).resolve().parent / "presets"
"""Controller presets stored as data (one TOML file per preset name)."""
FIELDS = {field: (tag, attribute) for tag, attribute, field, _ in ACTUATOR_ATTRIBUTES}
"""Actuator field → (child element of ``<actuator>``, attribute)."""


def result_path(name: str) -> Path:
    """The stored result of calibration ``name``: ``calibration/<name>.result.json``."""
    return CALIBRATION_DIR / f"{name}.result.json"


def arm_name(name: str) -> str:
    """The file stem of calibration ``name``'s arm: ``uvms_arm_<name>``."""
    return f"uvms_arm_{name}"


def provenance_lines(result: Mapping[str, Any]) -> list[str]:
    """The provenance of a result as text lines (no ``--``: they go into XML comments)."""
    fit = result["fit"]
    lines = [
        f"Written by uvms calibrate {result['config']} (never edit by hand);",
        f"revision {result['revision']}.",
        f"Objective sum of squared log-ratio residuals {result['objective']:.4f} over "
        f"{fit['count']} published numbers ({fit['within']} within +-30 %);",
        f"{result['evaluations']} evaluations ({result['simulated']} simulated), "
        f"fit {result['fit_minutes']:.1f} min on {result['jobs']} worker(s).",
    ]
    return [line.replace("--", "- -") for line in lines]


def arm_text(base: str, actuators: Mapping[str, Mapping[str, float]], comment: list[str]) -> str:
    """The base URDF's text with the actuator values of ``actuators`` and a comment.

    Args:
        base: The base URDF's text.
        actuators: Joint name → actuator field → value.
        comment: Lines of the provenance comment, inserted before ``<robot``.

    Raises:
        CalibrationError: a joint without ``<joint_extension><actuator>``, an unknown field.
    """
    start = base.index("<robot")
    root = etree.fromstring(base.encode("utf-8"))
    for joint, values in actuators.items():
        actuator = root.find(f"joint_extension[@joint='{joint}']/actuator")
        if actuator is None:
            raise CalibrationError(f"base URDF: joint {joint!r} has no <joint_extension><actuator>")
        for field, value in values.items():
            if field not in FIELDS:
                raise CalibrationError(f"joint {joint!r}: unknown actuator field {field!r}")
            tag, attribute = FIELDS[field]
            child = actuator.find(tag)
            if child is None:
                child = etree.SubElement(actuator, tag)
            child.set(attribute, repr(float(value)))
            if field == "no_load_speed":
                limit = root.find(f"joint[@name='{joint}']/limit")
                if limit is not None:
                    limit.set("velocity", repr(float(value)))
    note = "\n".join(f"  {line}" for line in comment)
    body = etree.tostring(root, encoding="unicode")
    return f"{base[:start]}<!--\n{note}\n-->\n{body}\n"


def overlay_data(result: Mapping[str, Any]) -> dict[str, Any]:
    """The overlay's tables as fitted: ``[sensor]``, ``[simulation]``, ``[reference]``.

    ``[simulation]`` holds Ts and its plant step, ``[reference]`` the step smoothing (applied
    to step scenarios only, :data:`uvms_dyn.assets.OVERLAY_KINDS`).
    """
    data: dict[str, Any] = {}
    for key, value in result["scenario_keys"].items():
        table, _, name = key.partition(".")
        data.setdefault(table, {})[name] = value
    return data


def overlay_text(result: Mapping[str, Any]) -> str:
    """``urdf/uvms_arm_<name>.toml``: a comment and the overlay's tables."""
    lines = [
        f"# The scenario keys of the {result['name']}-calibrated arm that are not arm data,",
        f"# applied over the scenario file's keys (under --set) wherever --arm {result['name']}",
        "# is given; [reference] only to step scenarios.",
        *(f"# {line}" for line in provenance_lines(result)),
        "",
    ]
    return "\n".join(lines) + tomli_w.dumps(overlay_data(result))


def presets_text(result: Mapping[str, Any]) -> str:
    """``control/uvms_control/presets/<name>.toml``: per controller, its base and reading."""
    lines = [
        f"# Preset {result['name']!r}: the literal preset {result['preset']!r} and the reading",
        "# fitted with the calibrated arm (docs/calibration.md).",
        *(f"# {line}" for line in provenance_lines(result)),
        "",
    ]
    data = {
        controller: {"base": result["preset"], **params}
        for controller, params in result["presets"].items()
    }
    return "\n".join(lines) + tomli_w.dumps(data)


def shipped_files(result: Mapping[str, Any]) -> dict[Path, str]:
    """Every shipped file of a stored result and its text."""
    name = result["name"]
    base = (assets.URDF_DIR / result["base_arm"]).read_text(encoding="utf-8")
    comment = provenance_lines(result)
    return {
        assets.URDF_DIR / f"{arm_name(name)}.urdf": arm_text(base, result["actuators"], comment),
        assets.URDF_DIR / f"{arm_name(name)}.toml": overlay_text(result),
        PRESET_DIR / f"{name}.toml": presets_text(result),
    }


def load_result(path: str | Path) -> dict[str, Any]:
    """A stored result.

    Raises:
        CalibrationError: a missing or malformed file.
    """
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        message = f"{path}: cannot read the stored calibration result: {exc}"
        raise CalibrationError(message) from None


def write_shipped(result: Mapping[str, Any]) -> list[Path]:
    """Write the stored result and every shipped file of it; return their paths.

    The files are made from the result as stored (its keys sorted), the form that
    :func:`load_result` reads back, so that they can be regenerated from the stored file.
    """
    path = result_path(result["name"])
    stored = json.dumps(result, indent=2, sort_keys=True) + "\n"
    write_text_atomic(path, stored)
    written = [path]
    for target, text in shipped_files(json.loads(stored)).items():
        target.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(target, text)
        written.append(target)
    return written
