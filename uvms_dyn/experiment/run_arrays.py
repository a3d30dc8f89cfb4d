"""The arrays of a run, declared once: name, shape, unit, which runs have them, who makes them.

:data:`RUN_ARRAYS` is the one list. Everything else that names a run's arrays is made from it:

* :class:`RunLog`, the NamedTuple the numba kernels of :mod:`uvms_dyn.experiment.kernel`
  write a row of per controller sample (the :data:`LOGGED` arrays, in this order), and
  :func:`allocate_log`, its arrays for a run's :class:`RunSizes`;
* the array fields of :class:`~uvms_dyn.experiment.record.RunRecord` (:func:`record_fields`),
  the keys, shapes and dtypes ``trajectory.npz`` is written and read with
  (:mod:`uvms_dyn.experiment.record`);
* the numbers a run holds per sample (:func:`numbers_per_sample`, for
  :mod:`uvms_dyn.experiment.limits`);
* the table of ``docs/records.md`` (:func:`markdown_table`; a test keeps the page equal to it).

Dimensions of a shape: N samples (the record's rows: every ``record_every``-th controller
sample), nv plant joints (Pinocchio order), n controlled joints (paper order), nt thrusters
at work (a vehicle in dynamic positioning); a number is a fixed width; ``()`` a scalar.
Angles of the paper (η and its relatives) are in degrees, joint coordinates q in radians;
the vehicle's pose is in the world frame, its twist and acceleration in its body frame.

Which runs have an array (:attr:`RunArray.runs`): :data:`ALWAYS`, :data:`FLOATING` (an arm
on a vehicle), :data:`DP` (a vehicle in dynamic positioning). The log holds every logged
array in every run (zero-width where the run has none, so that one compiled type serves all);
the record holds None there and ``trajectory.npz`` leaves it out.

Who makes an array (:attr:`RunArray.source`): the compiled loop logs it (:data:`LOGGED`),
the record derives it from logged arrays (:data:`DERIVED`, :func:`derived_arrays`), it
describes the run (:data:`DESCRIBED`: the joint names, from the scenario), or it is the run's
outcome (:data:`OUTCOME`, set when the run ends).

The numba kernels are compiled against :class:`RunLog`'s field order, and numba checks a
cached kernel against the time stamp of its own file only: this file names numba, so it is
one of the compiled sources whose hash names the cache folder (:mod:`uvms_dyn.numba_cache`),
and a change here compiles the kernels afresh.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

ALWAYS = "always"
"""Every run has the array."""
FLOATING = "floating base"
"""A run of an arm on a vehicle (a floating base) has it."""
DP = "dynamic positioning"
"""A run of a vehicle in dynamic positioning (its thrusters at work) has it."""

LOGGED = "logged"
"""The compiled loop writes a row per sample (a field of :class:`RunLog`)."""
DERIVED = "derived"
"""The record computes it from logged arrays (:func:`derived_arrays`)."""
DESCRIBED = "described"
"""It describes the run (from the scenario), one entry per joint."""
OUTCOME = "outcome"
"""How the run ended, set when it ends."""


@dataclass(frozen=True)
class RunArray:
    """One array of a run.

    Attributes:
        name: Its name: the record's attribute, the log's field, the key in ``trajectory.npz``.
        shape: Its dimensions, each ``"N"``, ``"nv"``, ``"n"``, ``"nt"`` or a fixed width;
            ``()`` a scalar.
        unit: Its unit (``""``: a name, a flag or text).
        meaning: What it holds.
        runs: Which runs have it: :data:`ALWAYS`, :data:`FLOATING` or :data:`DP`.
        source: Who makes it: :data:`LOGGED`, :data:`DERIVED`, :data:`DESCRIBED` or
            :data:`OUTCOME`.
        kind: The numpy dtype kind stored: ``"f"`` float64, ``"U"`` text, ``"b"`` bool.
        since: The format version of ``run.json`` that added it
            (:data:`~uvms_dyn.experiment.record.FORMAT_VERSION`).
    """

    name: str
    shape: tuple[str | int, ...]
    unit: str
    meaning: str
    runs: str = ALWAYS
    source: str = LOGGED
    kind: str = "f"
    since: int = 1

    @property
    def shape_text(self) -> str:
        """The declared shape as text: ``(N, nv)``, ``(N,)``, ``()``."""
        return self.shape_text_in({})

    def shape_text_in(self, dims: Mapping[str, int]) -> str:
        """The shape as text with the sizes of ``dims`` put in (a size below 0: its name)."""
        known = [str(dims[d]) if isinstance(d, str) and dims.get(d, -1) >= 0 else str(d)
                 for d in self.shape]  # fmt: skip
        return f"({known[0]},)" if len(known) == 1 else f"({', '.join(known)})"

    @property
    def per_sample(self) -> bool:
        """Whether it has a row per sample (its first dimension is N)."""
        return self.shape[:1] == ("N",)

    @property
    def record_type(self) -> Any:
        """The type of the record's attribute: an array, a bool or a str (None where absent)."""
        if self.shape == ():
            return bool if self.kind == "b" else str
        return np.ndarray if self.runs == ALWAYS else np.ndarray | None

    def present(self, sizes: RunSizes) -> bool:
        """Whether a run of these sizes has the array."""
        if self.runs == FLOATING:
            return sizes.floating
        if self.runs == DP:
            return sizes.thrusters > 0
        return True

    def shape_of(self, sizes: RunSizes) -> tuple[int, ...]:
        """Its shape in a run of these sizes; the width is 0 where the run has none (the log's)."""
        shape = self.shape_in(sizes.dimensions())
        return shape if self.present(sizes) else (*shape[:1], *(0 for _ in shape[1:]))

    def shape_in(self, dims: Mapping[str, int]) -> tuple[int, ...]:
        """Its shape with the named dimensions put in: ``dims`` maps N, nv, n, nt to sizes.

        Raises:
            KeyError: a dimension that ``dims`` does not name.
        """
        return tuple(dims[d] if isinstance(d, str) else d for d in self.shape)


class RunSizes(NamedTuple):
    """The sizes a run's arrays are made of.

    Attributes:
        samples: Rows N (samples of the record, or of the log's ring).
        nv: Plant joints.
        n: Controlled joints.
        floating: Whether the arm rides a vehicle.
        thrusters: Thrusters at work nt (a vehicle in DP; 0 without).
    """

    samples: int
    nv: int
    n: int
    floating: bool = False
    thrusters: int = 0

    def dimensions(self) -> dict[str, int]:
        """The named dimensions: N, nv, n, nt."""
        return {"N": self.samples, "nv": self.nv, "n": self.n, "nt": self.thrusters}


_DECLARED = (
    RunArray("t", ("N",), "s", "sample times t_k = k·T_s"),
    RunArray("joint_names", ("nv",), "", "the plant's joints, Pinocchio order",
             source=DESCRIBED, kind="U"),
    RunArray("controlled_joints", ("n",), "", "the joints the controller drives, paper order",
             source=DESCRIBED, kind="U"),
    RunArray("q", ("N", "nv"), "rad", "joint positions"),
    RunArray("q_dot", ("N", "nv"), "rad/s", "joint rates"),
    RunArray("q_ddot", ("N", "nv"), "rad/s²", "exact plant acceleration of every joint"),
    RunArray("q_des", ("N", "nv"), "rad", "desired configuration (held joints at their hold "
             "angle)"),
    RunArray("eta", ("N", "n"), "deg", "true paper angles η"),
    RunArray("eta_dot", ("N", "n"), "deg/s", "true paper rates η̇"),
    RunArray("eta_measured", ("N", "n"), "deg", "the angles the controller measured (sensor "
             "noise, quantisation)", since=2),
    RunArray("eta_dot_measured", ("N", "n"), "deg/s", "the rates the controller measured",
             since=2),
    RunArray("eta_ddot", ("N", "n"), "deg/s²", "exact plant acceleration η̈ (not a difference "
             "quotient)"),
    RunArray("eta_des", ("N", "n"), "deg", "reference η_d"),
    RunArray("eta_des_dot", ("N", "n"), "deg/s", "reference rate η̇_d"),
    RunArray("eta_des_ddot", ("N", "n"), "deg/s²", "reference acceleration η̈_d"),
    RunArray("U", ("N", "n"), "V", "the controller's saturated command"),
    RunArray("tau", ("N", "n"), "N m", "actuator torque"),
    RunArray("H_true", ("N", "n"), "V ≡ deg/s²", "lumped uncertainty U − η̈ (eq. 4)",
             source=DERIVED),
    RunArray("H_hat", ("N", "n"), "V", "the controller's estimate Ĥ, NaN when it has none"),
    RunArray("rho_hat", ("N", "n"), "V", "the controller's error bound ρ̂, NaN when it has "
             "none"),
    RunArray("s", ("N", "n"), "", "the controller's sliding variable, NaN when it has none"),
    RunArray("diverged", (), "", "whether the run stopped on divergence", source=OUTCOME,
             kind="b"),
    RunArray("status", (), "", "'completed', 'diverged: <message>' or 'interrupted: "
             "<message>'", source=OUTCOME, kind="U"),
    RunArray("vehicle_pose", ("N", 7), "m, quaternion (x, y, z, w)", "the vehicle's body frame "
             "in the world", runs=FLOATING, since=3),
    RunArray("vehicle_twist", ("N", 6), "m/s, rad/s", "body twist ν = [u v w p q r] (Fossen's), "
             "body frame", runs=FLOATING, since=3),
    RunArray("vehicle_acceleration", ("N", 6), "m/s², rad/s²", "ν̇, exact plant acceleration, "
             "body frame", runs=FLOATING, since=3),
    RunArray("thrust", ("N", "nt"), "N", "each thruster's thrust", runs=DP, since=3),
    RunArray("dp_wrench", ("N", 6), "N, N m", "the DP's demanded body wrench [X Y Z K M N]",
             runs=DP, since=3),
    RunArray("dp_setpoint", ("N", 7), "m, quaternion (x, y, z, w)", "the DP's set-point in the "
             "world", runs=DP, since=3),
)  # fmt: skip
RUN_ARRAYS: Mapping[str, RunArray] = {array.name: array for array in _DECLARED}
"""Every array of a run by name, in the order of ``trajectory.npz``."""


def names(runs: str | None = None, source: str | None = None) -> tuple[str, ...]:
    """The names of the arrays that ``runs`` have and ``source`` makes (None: any), in order."""
    chosen = (a for a in RUN_ARRAYS.values() if runs in (None, a.runs))
    return tuple(a.name for a in chosen if source in (None, a.source))


def numbers_per_sample(selected: Iterable[str], sizes: RunSizes) -> int:
    """Numbers a sample (a row) of the ``selected`` per-sample arrays holds in a run of ``sizes``.

    Arrays the run does not have count 0; arrays without a row per sample are not counted.
    """
    arrays = (RUN_ARRAYS[name] for name in selected)
    return sum(math.prod(a.shape_of(sizes)[1:]) for a in arrays if a.per_sample)


def derived_arrays(logged: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The :data:`DERIVED` arrays from the logged ones: H_true = U − η̈ (eq. 4) [V ≡ deg/s²].

    Args:
        logged: At least ``U`` and ``eta_ddot``, shape (N, n) each.
    """
    return {"H_true": logged["U"] - logged["eta_ddot"]}


def _documented(fields: Any) -> Any:
    """The namedtuple ``fields`` with each field's docstring its meaning, unit and shape."""
    for index, name in enumerate(fields._fields):
        array = RUN_ARRAYS[name]
        unit = f" [{array.unit}]" if array.unit else ""
        text = f"Field {index}: {array.meaning}{unit}, shape {array.shape_text}."
        getattr(fields, name).__doc__ = text
    return fields


_RunLogFields: Any = _documented(
    collections.namedtuple("_RunLogFields", names(source=LOGGED), module=__name__)
)
"""The logged arrays as a namedtuple (typed Any: mypy reads a namedtuple's fields from a literal
only, and these are made from the declaration)."""


class RunLog(_RunLogFields):
    """The run's :data:`LOGGED` arrays, one row per sample: what the compiled loop writes.

    A NamedTuple of float64 C arrays, one field per logged entry of :data:`RUN_ARRAYS`
    (in its order), shapes as :meth:`RunArray.shape_of` gives for the log's
    :class:`RunSizes` (zero width where the run has none). Made by :func:`allocate_log`.
    """

    __slots__ = ()


def allocate_log(sizes: RunSizes) -> RunLog:
    """The log's arrays for a run of these sizes (``sizes.samples`` rows), not filled.

    The loop writes every field of a row (NaN where a controller has no estimate) and only
    written rows are read, so pages are touched as the run goes.

    Raises:
        MemoryError: the arrays do not fit in memory.
    """
    return RunLog(*(np.empty(RUN_ARRAYS[name].shape_of(sizes)) for name in RunLog._fields))


def record_fields() -> list[tuple[str, Any, Any]]:
    """The record's array fields for :func:`dataclasses.make_dataclass`: (name, type, field).

    An array only some runs have defaults to None.
    """
    return [
        (a.name, a.record_type, field(default=None) if a.runs != ALWAYS else field())
        for a in RUN_ARRAYS.values()
    ]


def markdown_table() -> str:
    """The table of every array, as ``docs/records.md`` shows it (one line per array)."""
    lines = [
        "| array | shape | unit | meaning | runs | made by | since |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for a in RUN_ARRAYS.values():
        cells = (f"`{a.name}`", a.shape_text, a.unit or "—", a.meaning, a.runs, a.source,
                 str(a.since))  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
