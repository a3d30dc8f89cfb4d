"""Ground truth of the lumped uncertainty H(η, t) of eqs. 4-5, and its split into physical terms.

The paper's controller assumes U = η̈ + H(η, t) (eq. 4) and lumps into H
everything it does not know (eq. 5). The simulator knows the plant, so H is
exact at every controller sample:

    H_true = U − η̈        [V ≡ deg/s²; the paper equates the two units in eq. 4]

with η̈ the plant's exact acceleration (recorded by the simulator, not a
difference quotient). This module splits H_true into the terms of eq. 5,
recomputed from the plant model at the recorded state. For controlled joint c
(paper direction, sign S = ±1 of its angle map, small-speed actuator gain
λ [N m/V]), the controlled rows of M q̈ + b = τ give, with τ = λU + (τ − λU),

    H = λ⁻¹S·(M_RB,cc q̈_c) − η̈          inertia_rigid:  (λ⁻¹S M_RB,cc S·π/180 − I) η̈
      + λ⁻¹S·(M_A,cc q̈_c)               inertia_added:  the water's added inertia
      + λ⁻¹S·(M_ch q̈_h)                 held_coupling:  inertia coupling to the held joints
      + λ⁻¹S·(C_RB q̇)_c                 coriolis_rigid
      + λ⁻¹S·(b_A|v_c=0)_c              added_mass_coriolis: M_A J̇q̇ and ν ×* (M_A ν)
      + λ⁻¹S·g_c + λ⁻¹S·(b_B)_c          gravity, buoyancy
      + λ⁻¹S·(b_D|v_c=0)_c              drag in still water
      + λ⁻¹S·(b_A + b_D − (b_A + b_D)|v_c=0)_c      current: all that the current changes
      + U − λ⁻¹S·τ_c                     the actuator remainder, split below

(q̈_c = (π/180)·S·η̈ in radians; "|v_c=0" is the same state in still water).

On a floating base (the arm on a vehicle) the rows gain the vehicle group, what the base's
motion puts into each joint's row, and the velocity and weight terms above are taken with the
base at rest and at its start attitude:

      + λ⁻¹S·(M_cb ν̇_b)                  vehicle_inertial: coupling to the base's acceleration
      + λ⁻¹S·(b − b|ν_b=0)_c             vehicle_velocity: the bias terms that vanish at ν_b = 0
                                          (rigid and added-mass Coriolis, drag, current)
      + λ⁻¹S·((g + b_B) − (g + b_B)|R_0)_c   vehicle_attitude: the weight and buoyancy rows'
                                          change from the base's attitude against R_0 at t = 0

(M_cb: the controlled rows' columns of the vehicle's twist in the total mass matrix; "|ν_b=0"
the same state with the vehicle's twist zero; "|R_0" with the vehicle's start attitude). On a
fixed base the three are zero.
The held joints (the claw, kept by its voltage hold) are not controlled, but
their acceleration q̈_h reaches the controlled rows through M_ch: that is the
explicit ``held_coupling`` term. The actuator remainder telescopes along the
valve chain of :mod:`uvms_dyn.plant.actuator` (per joint, paper direction, in V):

    dead_time = U − U_d                      U_d = U(t − T_d), rebuilt from the recorded U
    saturation = U_d − u_s                   u_s = clip(U_d, ±U_max)
    deadband = u_s − dz(u_s)                 dz(u) = 0 for |u| ≤ U₀, else u − U₀·sgn u
    lag = dz − λ⁻¹(τ + f + B_h q̇)            spool lag (and the torque limit τ_max when it binds)
    hydraulic_damping = λ⁻¹B_h q̇             the valve's −B_h q̇ term
    friction = λ⁻¹f,  f = c_v q̇ + c_c tanh(q̇/q̇_s)

For the ``lag`` actuator: dead_time, and lag = U_d − λ⁻¹τ (the first-order lag);
for ``ideal``: lag = U − λ⁻¹τ, zero up to rounding. U_d is exact: the dead time
is d plant steps, so at sample k the valve sees U[k − ⌈d/substeps⌉] (0 before
the start), the FIFO of :class:`~uvms_dyn.plant.actuator.DelayLine`.

Every term is computed from recorded quantities (q, q̇, the exact plant
accelerations ``q_ddot`` of every joint, U and the actuator torque τ) and the
plant model, independently of H_true; the terms sum to H_true up to rounding
exactly when the plant model reproduces the recorded motion
(:meth:`Decomposition.closure_error`, a check of the record and the model).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from uvms_dyn.errors import InputError, RunRecordError, ScenarioError
from uvms_dyn.experiment.build import build_plant
from uvms_dyn.experiment.run_arrays import RUN_ARRAYS, RunSizes
from uvms_dyn.experiment.scenario import Scenario
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.water import ConstantCurrent


class Term(NamedTuple):
    """One term of the split of H.

    Attributes:
        name: Key in :attr:`Decomposition.terms`.
        group: Coarser group for figures: ``inertia``, ``held_coupling``, ``coriolis``,
            ``net_weight`` (gravity and buoyancy, which nearly cancel for a near-neutral
            arm), ``hydrodynamic``, ``vehicle`` (a floating base's), ``actuator``.
        description: What it is, one line.
    """

    name: str
    group: str
    description: str


TERMS: tuple[Term, ...] = (
    Term("inertia_rigid", "inertia", "(λ⁻¹S M_RB,cc S·π/180 − I) η̈: rigid inertia vs unit gain"),
    Term("inertia_added", "inertia", "λ⁻¹S M_A,cc S·π/180 η̈: added inertia of the water"),
    Term("held_coupling", "held_coupling", "λ⁻¹S M_ch q̈_h: inertia coupling to held joints"),
    Term("coriolis_rigid", "coriolis", "λ⁻¹S C_RB q̇: rigid Coriolis and centripetal"),
    Term("added_mass_coriolis", "hydrodynamic", "λ⁻¹S b_A (still water): added-mass Coriolis"),
    Term("gravity", "net_weight", "λ⁻¹S g: gravity"),
    Term("buoyancy", "net_weight", "λ⁻¹S b_B: buoyancy"),
    Term("drag", "hydrodynamic", "λ⁻¹S b_D (still water): drag"),
    Term("current", "hydrodynamic", "λ⁻¹S Δ(b_A + b_D): what the current adds"),
    Term("vehicle_inertial", "vehicle", "λ⁻¹S M_cb ν̇_b: coupling to the base's acceleration"),
    Term("vehicle_velocity", "vehicle", "λ⁻¹S (b − b|ν_b=0): bias from the base's twist"),
    Term("vehicle_attitude", "vehicle", "λ⁻¹S Δ(g + b_B): weight rows from the base's tilt"),
    Term("dead_time", "actuator", "U − U(t − T_d): the actuator's dead time"),
    Term("saturation", "actuator", "U_d − clip(U_d, ±U_max): valve saturation"),
    Term("deadband", "actuator", "u_s − dz(u_s): valve deadband U₀"),
    Term("lag", "actuator", "spool lag (+ torque limit) or first-order lag"),
    Term("hydraulic_damping", "actuator", "λ⁻¹B_h q̇: the valve's hydraulic damping"),
    Term("friction", "actuator", "λ⁻¹(c_v q̇ + c_c tanh(q̇/q̇_s)): joint friction"),
)
TERM_NAMES: tuple[str, ...] = tuple(term.name for term in TERMS)
GROUPS: tuple[str, ...] = tuple(dict.fromkeys(term.group for term in TERMS))
DYNAMICS_GROUPS: tuple[str, ...] = tuple(group for group in GROUPS if group != "actuator")
"""The groups of the plant's dynamics rows: each sample's terms need that sample's state only
(the actuator's dead time reads the commands before it)."""

REQUIRED_FIELDS = (
    "t", "joint_names", "controlled_joints", "q", "q_dot", "q_ddot", "eta_ddot", "U", "tau",
    "H_true", "scenario",
)  # fmt: skip
"""Fields of a run record (:class:`~uvms_dyn.experiment.record.RunRecord`) that the split reads."""
_ROWS = tuple(
    name for name in REQUIRED_FIELDS if name in RUN_ARRAYS and RUN_ARRAYS[name].per_sample
)
"""The required arrays with a row per sample, checked against their declared shapes."""


@dataclass(frozen=True)
class Decomposition:
    """H_true of one run and its terms, per controlled joint, in V ≡ deg/s².

    Attributes:
        t: Sample times [s], shape (N,).
        joints: Controlled joint names, length n.
        held_joints: The other plant joints, whose acceleration enters ``held_coupling``.
        H_true: U − η̈ from the record, shape (N, n).
        terms: Term name → values, shape (N, n), in :data:`TERM_NAMES` order.
        actuator_models: Actuator model of each controlled joint.
    """

    t: np.ndarray
    joints: tuple[str, ...]
    held_joints: tuple[str, ...]
    H_true: np.ndarray
    terms: Mapping[str, np.ndarray]
    actuator_models: tuple[str, ...]

    @property
    def total(self) -> np.ndarray:
        """Sum of every term, shape (N, n) (equals H_true up to rounding)."""
        return np.sum([self.terms[name] for name in TERM_NAMES], axis=0)

    def groups(self) -> dict[str, np.ndarray]:
        """Sum of the terms of each group of :data:`GROUPS`, each shape (N, n)."""
        out = {group: np.zeros_like(self.H_true) for group in GROUPS}
        for term in TERMS:
            out[term.group] = out[term.group] + self.terms[term.name]
        return out

    def closure_error(self) -> np.ndarray:
        """max_k |Σ terms − H_true| / max_k Σ |terms| per joint, shape (n,) (rounding: ~1e-15)."""
        stacked = np.stack([self.terms[name] for name in TERM_NAMES])
        scale = np.abs(stacked).sum(axis=0).max(axis=0)
        error = np.abs(stacked.sum(axis=0) - self.H_true).max(axis=0)
        return error / np.where(scale > 0.0, scale, 1.0)

    def select(self, start: float, end: float) -> Decomposition:
        """The samples with start <= t <= end [s] (inclusive)."""
        keep = (self.t >= start) & (self.t <= end)
        return dataclasses.replace(
            self,
            t=self.t[keep],
            H_true=self.H_true[keep],
            terms={name: values[keep] for name, values in self.terms.items()},
        )


# --------------------------------------------------------------------------- reading a record


def record_arrays(record: Any) -> dict[str, Any]:
    """The fields of a run record the split needs, checked for presence and shape.

    Args:
        record: A :class:`~uvms_dyn.experiment.record.RunRecord` (or any object with its fields).

    Returns:
        Field name → value for :data:`REQUIRED_FIELDS` (arrays as float arrays).

    Raises:
        RunRecordError: a missing field, or an array of the wrong shape (the
            message names the field, its shape and the expected one).
    """
    where = _where(record)
    missing = [name for name in REQUIRED_FIELDS if getattr(record, name, None) is None]
    if missing:
        raise RunRecordError(f"{where}: run record lacks the field(s) {missing} that H needs")
    out: dict[str, Any] = {"scenario": record.scenario}
    out["joint_names"] = tuple(str(x) for x in np.asarray(record.joint_names).ravel())
    out["controlled_joints"] = tuple(str(x) for x in np.asarray(record.controlled_joints).ravel())
    nv, n = len(out["joint_names"]), len(out["controlled_joints"])
    t = np.asarray(record.t, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise RunRecordError(f"{where}: field 't' has shape {t.shape}, expected (N,) with N >= 1")
    sizes = RunSizes(t.size, nv, n)
    for name in _ROWS:
        value = np.asarray(getattr(record, name), dtype=float)
        expected = RUN_ARRAYS[name].shape_of(sizes)
        if value.shape != expected:
            raise RunRecordError(
                f"{where}: field {name!r} has shape {value.shape}, expected {expected}"
            )
        out[name] = value
    return out


def _where(record: Any) -> str:
    path = getattr(record, "path", None)
    return str(path) if path is not None else "run record"


def record_scenario(record: Any) -> Scenario:
    """The validated scenario a run record was made with.

    Raises:
        RunRecordError: the record's scenario mapping is not a valid scenario.
    """
    try:
        return Scenario.from_mapping(dict(record.scenario))
    except (ScenarioError, TypeError, ValueError) as exc:
        raise RunRecordError(f"{_where(record)}: its scenario is not valid: {exc}") from None


# --------------------------------------------------------------------------- the split


def decompose(record: Any, plant: Any | None = None) -> Decomposition:
    """Split H_true = U − η̈ of a run into the terms of eq. 5 (module docstring).

    Args:
        record: The run (:class:`~uvms_dyn.experiment.record.RunRecord`, possibly partial).
        plant: The :class:`~uvms_dyn.plant.actuated.ActuatedPlant` the run was simulated
            with; default :func:`~uvms_dyn.experiment.build.build_plant` of the record's scenario
            (pass it when the run used a plant the scenario cannot describe).

    Returns:
        The decomposition, one row per recorded sample.

    Raises:
        RunRecordError: missing or malformed fields, an invalid scenario, or
            controlled joints the plant does not have.
    """
    arrays = record_arrays(record)
    scenario = record_scenario(record)
    if plant is None:
        plant = build_plant(scenario)
    columns, held = _joint_columns(record, arrays, plant)
    arm = plant.plant.arm
    signs = arm.angle_map(columns).sign
    gains = plant.actuators.gains[columns]
    substeps = scenario.simulation.substeps

    rows = _dynamics_rows(plant.plant, arrays, columns, held, _vehicle_arrays(record, scenario))
    terms = _in_volts(rows, signs / gains, arrays["eta_ddot"])
    terms.update(_actuator_terms(plant.actuators, arrays, columns, signs, gains, substeps))
    return Decomposition(
        t=arrays["t"],
        joints=arrays["controlled_joints"],
        held_joints=tuple(arm.joint_names[j] for j in held),
        H_true=arrays["H_true"],
        terms={name: terms[name] for name in TERM_NAMES},
        actuator_models=tuple(plant.actuators.models[j] for j in columns),
    )


class GroupShare(NamedTuple):
    """One group of the split of H over a window: its RMS beside H's, per controlled joint.

    Attributes:
        joints: The controlled joints, length n.
        group: The group (one of :data:`DYNAMICS_GROUPS`).
        rms: RMS of the group's sum over the samples [V], shape (n,).
        H_rms: RMS of H_true over the same samples [V], shape (n,).
        samples: How many samples the RMS are taken over.
    """

    joints: tuple[str, ...]
    group: str
    rms: np.ndarray
    H_rms: np.ndarray
    samples: int

    @property
    def share(self) -> np.ndarray:
        """The ratio rms / H_rms per joint, shape (n,) (NaN where H_rms is 0)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.H_rms > 0.0, self.rms / self.H_rms, np.nan)


def group_share(
    record: Any,
    group: str,
    start: float,
    end: float,
    every: int = 1,
    plant: Any | None = None,
) -> GroupShare:
    """The RMS of one group of the split of H over [start, end] and the RMS of H_true.

    The group's terms are those :func:`decompose` gives, computed at every ``every``-th
    recorded sample of the window only (each sample's dynamics terms depend on its own state
    alone), and H_true is taken at the same samples.

    Args:
        record: The run (:class:`~uvms_dyn.experiment.record.RunRecord`).
        group: One of :data:`DYNAMICS_GROUPS` (``vehicle``: what the base's motion puts into
            the joints' rows).
        start: Start of the window [s].
        end: Its end [s] (inclusive).
        every: Take every ``every``-th sample of the window (>= 1).
        plant: As :func:`decompose`'s.

    Raises:
        RunRecordError: as :func:`decompose`, or no sample in the window.
        InputError: a group that is not one of :data:`DYNAMICS_GROUPS`, or ``every`` < 1.
    """
    if group not in DYNAMICS_GROUPS:
        raise InputError(f"group: {group!r}; the dynamics groups are {list(DYNAMICS_GROUPS)}")
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise InputError(f"every: expected an integer >= 1, got {every!r}")
    arrays = record_arrays(record)
    scenario = record_scenario(record)
    if plant is None:
        plant = build_plant(scenario)
    columns, held = _joint_columns(record, arrays, plant)
    t = arrays["t"]
    chosen = np.flatnonzero((t >= start) & (t <= end))[::every]
    if chosen.size == 0:
        raise RunRecordError(f"{_where(record)}: no sample in the window [{start:g}, {end:g}] s")
    subset = {
        **arrays,
        **{name: arrays[name][chosen] for name in ("t", "q", "q_dot", "q_ddot", "eta_ddot")},
    }
    vehicle = _vehicle_arrays(record, scenario)
    if vehicle is not None:
        vehicle = vehicle._replace(
            pose=vehicle.pose[chosen],
            twist=vehicle.twist[chosen],
            acceleration=vehicle.acceleration[chosen],
        )
    rows = _dynamics_rows(plant.plant, subset, columns, held, vehicle)
    gains = plant.actuators.gains[columns]
    terms = _in_volts(rows, plant.plant.arm.angle_map(columns).sign / gains, subset["eta_ddot"])
    total = np.sum([terms[term.name] for term in TERMS if term.group == group], axis=0)
    return GroupShare(
        joints=arrays["controlled_joints"],
        group=group,
        rms=np.sqrt(np.mean(total**2, axis=0)),
        H_rms=np.sqrt(np.mean(arrays["H_true"][chosen] ** 2, axis=0)),
        samples=int(chosen.size),
    )


def _joint_columns(
    record: Any, arrays: Mapping[str, Any], plant: Any
) -> tuple[np.ndarray, np.ndarray]:
    """(controlled columns, held columns) of the plant's joints, checked against the record."""
    arm = plant.plant.arm
    if tuple(arm.joint_names) != arrays["joint_names"]:
        raise RunRecordError(
            f"{_where(record)}: record joints {list(arrays['joint_names'])} are not the plant's "
            f"{list(arm.joint_names)}"
        )
    columns = np.array([arm.joint_names.index(name) for name in arrays["controlled_joints"]])
    held = np.array([j for j in range(arm.nv) if j not in set(columns.tolist())], dtype=int)
    return columns, held


def _in_volts(
    rows: Mapping[str, np.ndarray], to_volts: np.ndarray, eta_ddot: np.ndarray
) -> dict[str, np.ndarray]:
    """The dynamics rows [N m] as terms of H [V] (paper direction), each shape (N, n).

    ``to_volts`` is λ⁻¹S per joint, shape (n,); the rigid inertia's term is taken against the
    unit gain (η̈ subtracted).
    """
    terms = {name: to_volts * values for name, values in rows.items()}
    terms["inertia_rigid"] = terms["inertia_rigid"] - eta_ddot
    return terms


class VehicleArrays(NamedTuple):
    """What a floating base's record adds for the split (absent on a fixed base).

    Attributes:
        pose: The vehicle's position [m] and quaternion (x, y, z, w), shape (N, 7).
        twist: Its body twist ν_b [m/s, rad/s], shape (N, 6).
        acceleration: ν̇_b [m/s², rad/s²], shape (N, 6).
        start: Its configuration at t = 0 (``[base.initial]``), shape (7,).
    """

    pose: np.ndarray
    twist: np.ndarray
    acceleration: np.ndarray
    start: np.ndarray


def _vehicle_arrays(record: Any, scenario: Scenario) -> VehicleArrays | None:
    """The record's vehicle arrays, or None on a fixed base.

    Raises:
        RunRecordError: a floating scenario whose record lacks them.
    """
    if not scenario.base.floating:
        return None
    fields = ("vehicle_pose", "vehicle_twist", "vehicle_acceleration")
    values = [getattr(record, name, None) for name in fields]
    if any(value is None for value in values):
        raise RunRecordError(
            f"{_where(record)}: a floating base's record lacks {list(fields)} that H needs"
        )
    pose, twist, acceleration = (np.asarray(value, dtype=float) for value in values)
    return VehicleArrays(pose, twist, acceleration, scenario.base.initial.configuration)


def _dynamics_rows(
    plant: Plant,
    arrays: Mapping[str, Any],
    columns: np.ndarray,
    held: np.ndarray,
    vehicle: VehicleArrays | None,
) -> dict[str, np.ndarray]:
    """Joint-space controlled rows [N m] of every plant term at each sample, shape (N, n).

    On a floating base the rows are those of the system's joints (the columns shifted by the
    vehicle's six) and the vehicle group is filled; on a fixed base it is zero.
    """
    t, q, v = arrays["t"], arrays["q"], arrays["q_dot"]
    base = 0 if vehicle is None else 6
    rows, held_rows = columns + base, held + base
    if vehicle is not None:
        q = np.hstack([vehicle.pose, q])
        v = np.hstack([vehicle.twist, v])
    current = plant.water.current
    still_water = isinstance(current, ConstantCurrent) and not np.any(current.velocity(0.0))
    at_rest = v.copy()
    at_rest[:, :base] = 0.0
    terms = plant.terms_along(q, v, t)
    resting = terms if vehicle is None else plant.terms_along(q, at_rest, t)
    calm = resting if still_water else plant.terms_along(q, at_rest, t, np.zeros((t.size, 3)))
    qdd_c = plant.arm.angle_map(columns).rate_to_joint(arrays["eta_ddot"])
    qdd_h = arrays["q_ddot"][:, held]
    change = (resting.added_mass - calm.added_mass) + (resting.drag - calm.drag)
    out = {
        "inertia_rigid": _block_times(terms.mass_rigid, rows, rows, qdd_c),
        "inertia_added": _block_times(terms.mass_added, rows, rows, qdd_c),
        "held_coupling": _block_times(terms.mass, rows, held_rows, qdd_h),
        "coriolis_rigid": resting.coriolis_rigid[:, rows],
        "added_mass_coriolis": calm.added_mass[:, rows],
        "gravity": terms.gravity[:, rows],
        "buoyancy": terms.buoyancy[:, rows],
        "drag": calm.drag[:, rows],
        "current": change[:, rows],
    }
    zeros = np.zeros((t.size, len(columns)))
    if vehicle is None:
        return out | {name: zeros for name in ("vehicle_inertial", "vehicle_velocity",
                                               "vehicle_attitude")}  # fmt: skip
    moving = (terms.coriolis_rigid + terms.added_mass + terms.drag) - (
        resting.coriolis_rigid + resting.added_mass + resting.drag
    )
    level = q.copy()
    level[:, 3:7] = vehicle.start[3:7]
    upright = plant.terms_along(level, at_rest, t)
    weight = terms.gravity + terms.buoyancy
    out["gravity"] = upright.gravity[:, rows]
    out["buoyancy"] = upright.buoyancy[:, rows]
    out["vehicle_inertial"] = _block_times(
        terms.mass, rows, np.arange(base), vehicle.acceleration
    )
    out["vehicle_velocity"] = moving[:, rows]
    out["vehicle_attitude"] = (weight - upright.gravity - upright.buoyancy)[:, rows]
    return out


def _block_times(
    matrices: np.ndarray, rows: np.ndarray, columns: np.ndarray, x: np.ndarray
) -> np.ndarray:
    """matrices[k][rows, columns] @ x[k] at every sample k: shape (N, len(rows))."""
    return np.einsum("kij,kj->ki", matrices[:, rows[:, None], columns], x)


def delayed_command(U: np.ndarray, delays: np.ndarray, substeps: int) -> np.ndarray:
    """The command the actuator sees at each controller sample, U(t − T_d) [V].

    The simulator holds U_k over the ``substeps`` plant steps of sample k and delays
    joint j by d_j plant steps through :class:`~uvms_dyn.plant.actuator.DelayLine` (a FIFO
    that starts at 0 V): over the first plant step p = k·substeps of sample k, joint j sees
    (1 − f) u[p − m] + f u[p − m − 1], m = ⌊d_j⌋, f = d_j − m, where u[p] is the command
    held over plant step p (U of its sample, 0 before the start).

    Args:
        U: Commands per controller sample [V], shape (N, n).
        delays: Dead time per joint in plant steps d_j >= 0, float, shape (n,).
        substeps: Plant steps per controller sample (>= 1).

    Returns:
        U_d, shape (N, n).
    """
    samples = U.shape[0]
    first_step = np.arange(samples) * substeps

    def held(step: np.ndarray, j: int) -> np.ndarray:
        sample = np.floor_divide(step, substeps)
        return np.where(step >= 0, U[np.clip(sample, 0, samples - 1), j], 0.0)

    out = np.zeros_like(U)
    for j, delay in enumerate(np.asarray(delays, dtype=float)):
        whole = math.floor(delay)
        fraction = delay - whole
        out[:, j] = held(first_step - whole, j)
        if fraction > 0.0:
            out[:, j] = (1.0 - fraction) * out[:, j] + fraction * held(first_step - whole - 1, j)
    return out


def _actuator_terms(
    actuators: Any,
    arrays: Mapping[str, Any],
    columns: np.ndarray,
    signs: np.ndarray,
    gains: np.ndarray,
    substeps: int,
) -> dict[str, np.ndarray]:
    """The actuator remainder U − λ⁻¹τ split along the valve chain [V], each (N, n)."""
    U, tau = arrays["U"], arrays["tau"]
    names = ("dead_time", "saturation", "deadband", "lag", "hydraulic_damping", "friction")
    out = {name: np.zeros_like(U) for name in names}
    U_d = delayed_command(U, actuators.delays[columns], substeps)
    out["dead_time"] = U - U_d
    rates = signs * arrays["q_dot"][:, columns]  # paper-direction joint rates [rad/s]
    for i, column in enumerate(columns):
        p = actuators.params[column]
        lam = gains[i]
        if p.model != "valve":
            out["lag"][:, i] = U_d[:, i] - tau[:, i] / lam
            continue
        u_s = np.clip(U_d[:, i], -p.voltage_max, p.voltage_max)
        dz = np.where(np.abs(u_s) <= p.deadband, 0.0, u_s - p.deadband * np.sign(u_s))
        qd = rates[:, i]
        friction = p.friction(qd)
        out["saturation"][:, i] = U_d[:, i] - u_s
        out["deadband"][:, i] = u_s - dz
        out["lag"][:, i] = dz - (tau[:, i] + friction + p.pressure_gain * qd) / lam
        out["hydraulic_damping"][:, i] = p.pressure_gain * qd / lam
        out["friction"][:, i] = friction / lam
    return out
