"""The run record of one closed-loop simulation, written to and read from its run directory.

A run directory holds:

* ``trajectory.npz`` — the run's arrays (:mod:`uvms_dyn.experiment.run_arrays`), sampled at
  the controller period (or every K-th sample: ``record_every``); read with ``allow_pickle=False``;
* ``metrics.json`` — the paper metrics of the run from every sample (NaN written as null);
* ``scenario.toml`` — the resolved scenario (every value used) and a ``[provenance]``
  table (package versions, git revision, seed, command line, date;
  :mod:`uvms_dyn.experiment.provenance`);
* ``run.json`` — a small index: format version, controller, scenario, arm URDF, samples,
  ``record_every``, status;
* figures ``*.png`` (optional).

The directory is written atomically (:func:`uvms_dyn.experiment.atomic.new_directory`):
a reader never sees half a run, and an existing directory is refused unless ``force``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
import zipfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uvms_dyn.errors import RunRecordError
from uvms_dyn.experiment.atomic import deferred_interrupt, is_staging, new_directory
from uvms_dyn.experiment.run_arrays import (
    ALWAYS,
    DP,
    FLOATING,
    RUN_ARRAYS,
    RunArray,
    names,
    record_fields,
)
from uvms_dyn.experiment.tomlio import toml_text

ARRAY_FIELDS: tuple[str, ...] = names(runs=ALWAYS)
"""The arrays of every run's ``trajectory.npz`` (all that a fixed base's holds); the vehicle's
and the DP's follow where the run has them (:data:`~uvms_dyn.experiment.run_arrays.RUN_ARRAYS`
declares each array's shape and unit)."""
FILES = ("trajectory.npz", "metrics.json", "scenario.toml", "run.json")
FORMAT_VERSION = 3
"""Version of the run directory's format, in ``run.json``. 2 added ``eta_measured`` and
``eta_dot_measured``, 3 the vehicle's arrays of a floating base and the DP's (each array's
``since`` in :data:`~uvms_dyn.experiment.run_arrays.RUN_ARRAYS`); :func:`load_run` reads
versions 1 and 2 too (see there)."""
_MEASURED = {"eta_measured": "eta", "eta_dot_measured": "eta_dot"}
"""The measured arrays that version 1 lacks, and the true arrays they stand for."""

_RecordArrays: Any = dataclasses.make_dataclass(
    "_RecordArrays", record_fields(), frozen=True, kw_only=True, namespace={"__module__": __name__}
)
"""The record's array fields, one per entry of the declaration (typed Any: made at run time)."""


@dataclass(frozen=True, kw_only=True)
class RunRecord(_RecordArrays):
    """One run: its arrays and its metadata (keyword arguments only).

    The arrays are the fields of
    :data:`~uvms_dyn.experiment.run_arrays.RUN_ARRAYS`, as attributes of the same names
    (``record.t``, ``record.q``, ``record.U``, ...; name, shape, unit and meaning are
    declared there and tabled in ``docs/records.md``): numpy arrays, except ``diverged``
    (bool) and ``status`` (str). The vehicle's arrays (a floating base) and the DP's (a
    vehicle in dynamic positioning) are None in a run without them; a zero-width array, as
    the loop logs them there, becomes None.

    Attributes:
        controller: Controller name.
        scenario: Resolved scenario mapping
            (:meth:`~uvms_dyn.experiment.scenario.Scenario.to_mapping`).
        provenance: Package versions, git revision, seed, command line, date.
        metrics: The paper metrics of the run (plain JSON-ready data), computed from every
            controller sample.
        record_every: The arrays hold every ``record_every``-th controller sample
            (``uvms run --record-every K``; 1: every sample).
        path: The run directory it was loaded from or written to, else None.
    """

    controller: str
    scenario: Mapping[str, Any]
    provenance: Mapping[str, Any] = field(default_factory=dict)
    metrics: Mapping[str, Any] = field(default_factory=dict)
    record_every: int = 1
    path: Path | None = None

    def __post_init__(self) -> None:
        # the loop logs zero-width arrays where the run has none (the vehicle's on a fixed
        # base, the DP's without DP): the record holds None
        for name in _OPTIONAL:
            value = getattr(self, name)
            if value is not None and np.asarray(value).shape[1:] == (0,):
                object.__setattr__(self, name, None)

    @property
    def floating(self) -> bool:
        """Whether the arm rode a vehicle (the record holds the vehicle's arrays)."""
        return self.vehicle_pose is not None

    @property
    def samples(self) -> int:
        """Number of samples N."""
        return int(self.t.shape[0])

    @property
    def scenario_name(self) -> str:
        """The scenario's name."""
        return str(self.scenario.get("name", ""))

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays of ``trajectory.npz`` (those the run has), in the declaration's order."""
        out = {}
        for name, array in RUN_ARRAYS.items():
            value = getattr(self, name)
            if value is not None:
                out[name] = np.asarray(value, dtype=str if array.kind == "U" else None)
        return out

    def index(self) -> dict[str, Any]:
        """The small ``run.json`` index."""
        arm = self.scenario.get("arm", {})
        return {
            "format_version": FORMAT_VERSION,
            "controller": self.controller,
            "scenario": self.scenario_name,
            "arm_urdf": str(arm.get("urdf", "")),
            "samples": self.samples,
            "record_every": self.record_every,
            "duration_s": float(self.t[-1]) if self.samples else 0.0,
            "status": self.status,
            "diverged": bool(self.diverged),
        }


_OPTIONAL = tuple(name for name in RUN_ARRAYS if name not in ARRAY_FIELDS)
"""The arrays only some runs have (None in a record without them)."""
_ALL_OR_NONE = (names(runs=FLOATING), names(runs=DP))
"""A record holds all or none of each: the vehicle's arrays, the DP's."""


def jsonable(value: Any) -> Any:
    """Plain JSON data: arrays become lists, NaN and inf become None."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_run(
    record: RunRecord,
    directory: str | Path,
    force: bool = False,
    figures: Callable[[RunRecord, Path], None] | None = None,
) -> RunRecord:
    """Write a run directory atomically.

    Args:
        record: The run.
        directory: The new run directory.
        force: Replace an existing directory (otherwise refused).
        figures: Optional ``figures(record, folder)`` that writes ``*.png`` into the
            (temporary) folder before it is moved into place.

    Returns:
        The record with ``path`` set to the directory.

    Ctrl-C while the files are written is held back until they are in place (the
    ``figures`` too), so that a finished run is never lost half-written.

    Raises:
        RunRecordError: the directory exists and ``force`` is false, or its parent
            cannot be written.
    """
    target = Path(directory)
    with deferred_interrupt(), new_directory(target, force) as staging:
        np.savez(staging / "trajectory.npz", **record.arrays())
        scenario_text = toml_text({**record.scenario, "provenance": dict(record.provenance)})
        (staging / "scenario.toml").write_text(scenario_text)
        (staging / "metrics.json").write_text(
            json.dumps(jsonable(record.metrics), indent=2, allow_nan=False) + "\n"
        )
        (staging / "run.json").write_text(json.dumps(record.index(), indent=2) + "\n")
        written = dataclasses.replace(record, path=target)
        if figures is not None:
            figures(written, staging)
    return written


def load_run(path: str | Path) -> RunRecord:
    """Read a run directory written by :func:`write_run`.

    Raises:
        RunRecordError: not a directory, a missing file or array, an array of the
            wrong shape, or unreadable JSON/TOML (the message names the file and field).
    """
    directory = Path(path)
    if not directory.is_dir():
        raise RunRecordError(f"{directory}: not a run directory (does not exist)")
    if is_staging(directory):
        raise RunRecordError(
            f"{directory}: a directory still being written (or left by a killed writer), "
            "not a run directory"
        )
    missing = [name for name in FILES if not (directory / name).is_file()]
    if missing:
        raise RunRecordError(f"{directory}: not a run directory; missing {missing}")
    try:
        with np.load(directory / "trajectory.npz", allow_pickle=False) as stored:
            arrays = {name: stored[name] for name in stored.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise RunRecordError(f"{directory / 'trajectory.npz'}: unreadable: {exc}") from None
    try:
        metrics_data = json.loads((directory / "metrics.json").read_text())
        index = json.loads((directory / "run.json").read_text())
        scenario = tomllib.loads((directory / "scenario.toml").read_text())
    except (json.JSONDecodeError, tomllib.TOMLDecodeError, UnicodeDecodeError, OSError) as exc:
        raise RunRecordError(f"{directory}: unreadable metadata: {exc}") from None
    if not isinstance(index, dict) or "controller" not in index:
        raise RunRecordError(f"{directory / 'run.json'}: missing field 'controller'")
    version = index.get("format_version", 1)
    if version not in range(1, FORMAT_VERSION + 1):
        raise RunRecordError(
            f"{directory / 'run.json'}: format_version {version!r}; this uvms-dyn reads "
            f"versions 1 to {FORMAT_VERSION} (a newer uvms-dyn wrote it?)"
        )
    record_every = index.get("record_every", 1)
    if isinstance(record_every, bool) or not isinstance(record_every, int) or record_every < 1:
        raise RunRecordError(
            f"{directory / 'run.json'}: record_every = {record_every!r}, expected an integer >= 1"
        )
    if version == 1:
        _measured_of_version_1(arrays, scenario)
    file = directory / "trajectory.npz"
    required = ARRAY_FIELDS + tuple(
        name for group in _ALL_OR_NONE if any(key in arrays for key in group) for name in group
    )
    absent = [name for name in required if name not in arrays]
    if absent:
        raise RunRecordError(f"{file}: missing arrays {absent}")
    _check_shapes(file, arrays)
    provenance_data = scenario.pop("provenance", {})
    values = {name: _value(RUN_ARRAYS[name], arrays[name]) for name in RUN_ARRAYS if name in arrays}
    return RunRecord(
        **values,
        controller=str(index["controller"]),
        scenario=scenario,
        provenance=provenance_data,
        metrics=metrics_data,
        record_every=record_every,
        path=directory,
    )


def _value(array: RunArray, stored: np.ndarray) -> Any:
    """The record's attribute of a stored array: text as str, a flag as bool, else the array."""
    if array.shape == ():
        return bool(stored) if array.kind == "b" else str(stored)
    return stored.astype(str) if array.kind == "U" else stored


def _measured_of_version_1(arrays: dict[str, np.ndarray], scenario: Mapping[str, Any]) -> None:
    """Version 1 recorded no measured angles: they equal the true ones if the sensor was off.

    With sensor noise or quantisation the measurements are lost, and NaN marks them.
    """
    sensor = scenario.get("sensor", {})
    off = isinstance(sensor, Mapping) and all(
        sensor.get(key, 0.0) == 0.0 for key in ("noise", "rate_noise", "quantisation")
    )
    for measured, true in _MEASURED.items():
        if measured not in arrays and true in arrays:
            arrays[measured] = arrays[true] if off else np.full_like(arrays[true], np.nan)


def _check_shapes(file: Path, arrays: Mapping[str, np.ndarray]) -> None:
    """Every declared array of ``arrays`` has its declared shape, and numbers where it should.

    The sizes come from the arrays: N from ``t``, nv and n from the joint names, nt from
    ``thrust`` (−1, shown by its name, where that array has the wrong number of dimensions).
    """
    lengths = {"N": "t", "nv": "joint_names", "n": "controlled_joints"}
    dims = {d: arrays[key].shape[0] if arrays[key].ndim == 1 else -1 for d, key in lengths.items()}
    thrust = arrays.get("thrust")
    dims["nt"] = thrust.shape[1] if thrust is not None and thrust.ndim == 2 else -1
    for name, array in RUN_ARRAYS.items():
        if name not in arrays:
            continue
        if arrays[name].shape != array.shape_in(dims):
            sizes = ", ".join(f"{d} = {v}" for d, v in dims.items() if d != "nt" or v >= 0)
            raise RunRecordError(
                f"{file}: array {name!r} has shape {arrays[name].shape}, expected "
                f"{array.shape_text_in(dims)} ({sizes})"
            )
        if array.kind != "U" and arrays[name].dtype.kind not in "biuf":
            raise RunRecordError(
                f"{file}: array {name!r} holds {arrays[name].dtype} values, expected numbers"
            )
