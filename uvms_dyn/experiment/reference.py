"""The reference trajectories of a scenario: a joint step, the sinusoid of eq. 32, a table.

Each is the ``[reference]`` section of a scenario (its keys declared with
:mod:`uvms_dyn.experiment.schema`), chosen by the scenario's ``kind``
(:data:`REFERENCES`); the recorded table of ``kind = "table"`` is
:mod:`uvms_dyn.experiment.table_reference`. Angles are paper degrees of the controlled
joints, in the order of ``arm.controlled``; every angle a reference reaches is checked
against the joint limits when the scenario is read.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvms_dyn.experiment.schema import Context, Section, number, numbers
from uvms_dyn.experiment.table_reference import TableReference
from uvms_dyn.experiment.tomlio import Table

AMPLITUDE_FRACTION = 0.5
"""Default sine amplitude of a joint with limits: at most this fraction of half its range."""
UNBOUNDED_AMPLITUDE = 30.0
"""Default sine amplitude of a joint without limits (a continuous joint): at most this [deg]."""
SPEED_FRACTION = 0.5
"""Default sine amplitude: at most the one whose peak rate is this fraction of the joint
actuator's no-load speed (A·2π/period ≤ SPEED_FRACTION·K_v)."""


def _joint_count(context: Context) -> int:
    return len(context["arm"].controlled)


def _controlled_limits(context: Context) -> list[tuple[float, float]]:
    arm = context["arm"]
    return [arm.model.joints[arm.model.joint_index(j)].paper_limits for j in arm.controlled]


def _middle(context: Context, values: Mapping[str, Any]) -> list[float]:
    """The middle of each controlled joint's range [deg]; its angle at q = 0 without limits."""
    arm = context["arm"].model
    return [
        0.5 * (low + high)
        if math.isfinite(low) and math.isfinite(high)
        else float(arm.joints[arm.joint_index(joint)].angle_map.offset)
        for joint, (low, high) in zip(context["arm"].controlled, _controlled_limits(context),
                                      strict=True)
    ]  # fmt: skip


def _amplitude(context: Context, values: Mapping[str, Any]) -> list[float]:
    """Per controlled joint the smaller of a range and a speed bound [deg].

    The range bound is AMPLITUDE_FRACTION of the joint's half range (UNBOUNDED_AMPLITUDE
    without limits); the speed bound the amplitude whose peak rate is SPEED_FRACTION of its
    actuator's no-load speed at the sine's period.
    """
    arm = context["arm"].model
    amplitudes = []
    for joint, (low, high) in zip(
        context["arm"].controlled, _controlled_limits(context), strict=True
    ):
        bounded = math.isfinite(low) and math.isfinite(high)
        by_range = AMPLITUDE_FRACTION * 0.5 * (high - low) if bounded else UNBOUNDED_AMPLITUDE
        speed = arm.joints[arm.joint_index(joint)].actuator.no_load_speed
        by_speed = SPEED_FRACTION * math.degrees(speed) * values["period"] / (2.0 * math.pi)
        amplitudes.append(min(by_range, by_speed))
    return amplitudes


def _check_limits(table: Table, context: Context, name: str, angles: np.ndarray) -> None:
    """Angles of the controlled joints [deg], shape (n,), within the joint limits."""
    arm = context["arm"]
    values = [float(v) for v in angles]
    arm.check_angles(table, table.key(name), dict(zip(arm.controlled, values, strict=True)), values)


@dataclass(frozen=True, eq=False)
class StepReference(Section):
    """A step of every controlled joint from ``initial`` to ``target`` at ``step_time``.

    With ``smoothing`` T_f > 0 the step passes through a critically damped second-order
    filter (the rig's reference generator): with Δ = target − initial and
    τ = (t − step_time)/T_f, for t ≥ step_time

        η_d = initial + Δ·(1 − (1 + τ)·e^−τ),  η̇_d = Δ·τ·e^−τ / T_f,
        η̈_d = Δ·(1 − τ)·e^−τ / T_f²,

    rising monotonically from ``initial`` to ``target`` (never beyond). With T_f = 0 the step
    is ideal: η_d jumps to ``target`` and η̇_d = η̈_d = 0. Before ``step_time``
    η_d = initial, η̇_d = η̈_d = 0.

    Attributes:
        initial: Initial paper angles η(0) [deg], shape (n,); the arm starts there at rest.
        target: Target angles η_f [deg], shape (n,).
        step_time: Time of the step [s] (η_d = initial before it).
        smoothing: Time constant T_f of the critically damped filter per controlled joint
            [s], shape (n,) (0: that joint's step is ideal); given as one number or one per
            joint.
    """

    initial: np.ndarray = numbers(
        doc="the arm starts here at rest", unit="deg", size=_joint_count
    )
    target: np.ndarray = numbers(doc="target angles", unit="deg", size=_joint_count)
    step_time: float = number(0.0, doc="time of the step", unit="s", minimum=0.0, strict=False)
    smoothing: np.ndarray = numbers(
        0.0, doc="time constant T_f of a critically damped filter on the step (one number, or "
        "one per controlled joint); 0: ideal", unit="s", size=_joint_count, minimum=0.0,
        strict=False, scalar=True,
    )

    def at(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired (η_d [deg], η̇_d [deg/s], η̈_d [deg/s²]) at t [s], each shape t.shape + (n,)."""
        times = np.asarray(t, dtype=float)[..., None]
        after = times >= self.step_time
        ideal = np.where(after, self.target, self.initial)
        smooth = self.smoothing > 0.0
        time_constant = np.where(smooth, self.smoothing, 1.0)  # 1: unused where ideal
        tau = np.where(after, times - self.step_time, 0.0) / time_constant
        decay = np.exp(-tau)
        delta = np.where(after, self.target - self.initial, 0.0)
        return (
            np.where(smooth, self.initial + delta * (1.0 - (1.0 + tau) * decay), ideal),
            np.where(smooth, delta * tau * decay / time_constant, 0.0),
            np.where(smooth, delta * (1.0 - tau) * decay / time_constant**2, 0.0),
        )

    def check(self, table: Table, context: Context) -> None:
        """Both angle sets lie within the joint limits."""
        _check_limits(table, context, "initial", self.initial)
        _check_limits(table, context, "target", self.target)


@dataclass(frozen=True, eq=False)
class SineReference(Section):
    """The sinusoid of eq. 32, η_d = offset + amplitude·sin(2π t/period).

    Attributes:
        period: [s].
        amplitude: [deg], shape (n,); default :data:`AMPLITUDE_FRACTION` of each joint's half
            range (:data:`UNBOUNDED_AMPLITUDE` for a joint without limits), at most the one
            whose peak rate is :data:`SPEED_FRACTION` of the actuator's no-load speed.
        offset: [deg], shape (n,); default the middle of each joint's range, its angle at
            q = 0 for a joint without limits.
        initial: Initial paper angles η(0) [deg], shape (n,) (default: η_d(0) = offset).
    """

    period: float = number(doc="period of eq. 32", unit="s", minimum=0.0)
    amplitude: np.ndarray = numbers(
        _amplitude, unit="deg", size=_joint_count,
        doc="amplitude of eq. 32; default: half of each joint's half range (30 deg without "
        "limits), at most the one whose peak rate is half the actuator's no-load speed",
    )
    offset: np.ndarray = numbers(
        _middle, unit="deg", size=_joint_count,
        doc="offset of eq. 32; default: the middle of each joint's range (its angle at q = 0 "
        "without limits)",
    )
    initial: np.ndarray = numbers(
        lambda context, values: values["offset"],
        doc="the arm starts here at rest; default: the offset, η_d(0)",
        unit="deg",
        size=_joint_count,
    )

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

    def check(self, table: Table, context: Context) -> None:
        """Both extremes of the sinusoid and the initial angles lie within the joint limits."""
        _check_limits(table, context, "offset - amplitude", self.offset - np.abs(self.amplitude))
        _check_limits(table, context, "offset + amplitude", self.offset + np.abs(self.amplitude))
        _check_limits(table, context, "initial", self.initial)


Reference = StepReference | SineReference | TableReference
"""The reference section of a scenario, any kind."""

REFERENCES: dict[str, type[Reference]] = {
    "step": StepReference,
    "sine": SineReference,
    "table": TableReference,
}
"""The reference section of each scenario ``kind``."""
