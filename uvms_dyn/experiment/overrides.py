"""``--set key=value`` overrides of a scenario's raw data, applied before it is validated.

The key is dotted (``simulation.duration``, ``water.current.model``); the value is
read as a TOML value (``20``, ``[1, 2.5]``, ``"x y"``), else taken as a bare string
(``valve``). A key may name the scenario kind it is for, ``step:reference.smoothing=2``: it
applies to scenarios of that kind and leaves the others alone (an arm's overlay sets the pool
rig's step smoothing this way, on every scenario ``--arm pool`` is given with).
:func:`apply_overrides` records which override set which key, so that an invalid value is
reported as coming from the override, not from the file.

:func:`portable_override` is an override's identity on any machine: what a result store keys
by (a campaign's hash, a calibration candidate's key) names a file by its content, never by
where this checkout happens to lie, so that ``--resume`` finds the stored results from another
checkout (and a changed file is another key).
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from uvms_dyn.errors import ScenarioError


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


KINDS = ("step", "sine", "table")
"""The scenario kinds a key may name (``step:reference.smoothing``)."""


def apply_overrides(data: dict[str, Any], overrides: Iterable[str]) -> dict[str, str]:
    """Apply ``key=value`` overrides to raw scenario data in place.

    A ``kind:key=value`` override applies only if the data's ``kind`` is that kind.

    Returns:
        Dotted key → override text, for error messages.

    Raises:
        ScenarioError: malformed override, an unknown kind, or a key path through a
            non-table value.
    """
    origins: dict[str, str] = {}
    for text in overrides:
        key, value = parse_override(text)
        kind, qualified, bare = key.rpartition(":")
        if qualified:
            if kind not in KINDS:
                raise ScenarioError(f"--set {text}: kind {kind!r}: expected one of {list(KINDS)}")
            if data.get("kind") != kind:
                continue
            key = bare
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


def portable_value(value: Any) -> Any:
    """``value``, or ``"sha256:<hex>"`` of the file's bytes if it is a file's absolute path.

    A shipped name (``paper_sine``), a relative path and any other value are returned as they
    are: they name nothing of this machine.
    """
    if isinstance(value, str) and Path(value).is_absolute() and Path(value).is_file():
        return "sha256:" + hashlib.sha256(Path(value).read_bytes()).hexdigest()
    return value


def portable_override(text: str) -> str:
    """``key=value`` with a file's absolute path as the value replaced by :func:`portable_value`.

    ``--arm`` and ``--vehicle`` write ``arm.urdf`` and ``base.vehicle`` so: ``arm.urdf=`` and the
    resolved path of ``urdf/uvms_arm_pool.urdf`` in this checkout becomes
    ``arm.urdf="sha256:…"``, the same in every checkout. Any other override is returned as it is.

    Raises:
        ScenarioError: a malformed override (:func:`parse_override`).
    """
    key, value = parse_override(text)
    portable = portable_value(value)
    return text if portable is value else f"{key}={json.dumps(portable)}"
