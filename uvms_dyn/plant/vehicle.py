"""The vehicle: an underwater vehicle's rigid body, hydrodynamics, thrusters and arm mount.

A vehicle is data: a URDF whose root link holds the hull's rigid body (and its visual and
collision geometry), with a ``<vehicle_extension>`` (read by
:mod:`uvms_dyn.plant.vehicle_urdf`). :func:`~uvms_dyn.plant.urdf.load_arm` with
``vehicle=...`` mounts an arm on it and makes the vehicle's body the root of a Pinocchio
free flyer (:mod:`uvms_dyn.plant.system`).

Frames: the body frame B is FLU (x forward, y to port, z up), with its origin at the point
of the hull the file states; every vector and matrix here is in B. The vehicle's twist is
Fossen's ν = [u v w p q r] = [v_b; ω_b], the LOCAL twist of Pinocchio's free flyer.
Units SI.

Both dataclasses check themselves on construction (an :class:`~uvms_dyn.errors.InputError`
naming the field and the value) and hold read-only copies of their arrays; the checks of
one field are the functions below (:func:`check_inertia`, :func:`check_added_mass`, ...),
which the file reader also applies element by element to name the file and line.

:func:`override_vehicle` and :func:`override_thruster` give a vehicle or a thruster changed from
its file (a perturbed plant of a campaign): new objects, checked as the file's were. A changed
rigid body reaches a system's Pinocchio model through :func:`uvms_dyn.plant.system.
replace_vehicle`; the hydrodynamics and the thrusters are data the plant reads.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uvms_dyn.errors import InputError, did_you_mean
from uvms_dyn.plant.hydro import (
    LINK_ADDED,
    LINK_BUOYANCY,
    LINK_BUOYANCY_MOMENT,
    LINK_DAMPING,
    LINK_QUADRATIC,
    LINK_WIDTH,
    LinkTable,
    congruence,
)

THRUSTER_MODELS = ("ideal", "first_order", "yoerger")
"""Thruster models: the thrust is the command; a first-order lag of the thrust; Yoerger et
al. 1990 (Ω̇ = βτ − αΩ|Ω|, T = C_t Ω|Ω|)."""

MODEL_PARAMETERS = {
    "ideal": (),
    "first_order": ("time_constant",),
    "yoerger": ("alpha", "beta", "thrust_coefficient"),
}
"""The :class:`Thruster` fields each model needs (each > 0); the others keep their 0."""

VEHICLE_CHANGES = (
    "mass_scale", "added_mass_scale", "damping_linear_scale", "damping_quadratic_scale",
    "center_of_gravity", "center_of_buoyancy",
)  # fmt: skip
"""What :func:`override_vehicle` changes: four factors (numbers) and two points (3 numbers)."""
THRUSTER_CHANGES = (
    "f_min", "f_max", "deadband", "time_constant", "alpha", "beta", "thrust_coefficient"
)  # fmt: skip
"""What :func:`override_thruster` replaces: the limits, the dead band and the model's parameters."""

VEHICLE_DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
"""The vehicle's degrees of freedom in the order of ν and of a body wrench [X Y Z K M N]."""

#: Relative tolerance of the symmetry and definiteness checks (of the largest magnitude).
TOLERANCE = 1e-9


def frozen_array(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """A read-only float copy of ``value`` of exactly ``shape``, every entry finite.

    Raises:
        InputError: another shape, or an entry that is not a finite number (named).
    """
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected numbers of shape {shape}, got {value!r}") from exc
    if array.shape != shape:
        raise InputError(f"{name}: expected shape {shape}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InputError(f"{name}: non-finite entry in {array.tolist()}")
    array.setflags(write=False)
    return array


def _number(name: str, value: object, minimum: float, strict: bool = False) -> float:
    """``value`` as a finite float >= ``minimum`` (> with ``strict``)."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        number = math.nan
    relation = ">" if strict else ">="
    if (
        isinstance(value, bool | str)
        or not math.isfinite(number)
        or number < minimum
        or (strict and number == minimum)
    ):
        shown = f"{number:g}" if math.isfinite(number) else repr(value)
        raise InputError(f"{name}={shown}, expected a finite number {relation} {minimum:g}")
    return number


def check_added_mass(value: object) -> np.ndarray:
    """M_A, shape (6, 6), read-only: symmetric and positive semi-definite.

    Raises:
        InputError: not 6×6 and finite; an entry (i, j) unlike (j, i); a negative eigenvalue.
    """
    name = "added_mass"
    matrix = frozen_array(name, value, (6, 6))
    scale = max(float(abs(matrix).max()), 1e-300)
    asymmetry = abs(matrix - matrix.T)
    if asymmetry.max() > TOLERANCE * scale:
        i, j = np.unravel_index(np.argmax(asymmetry), matrix.shape)
        raise InputError(
            f"{name} is not symmetric: entry ({i},{j}) = {matrix[i, j]:g} "
            f"but ({j},{i}) = {matrix[j, i]:g}"
        )
    smallest = float(np.linalg.eigvalsh(matrix)[0])
    if smallest < -TOLERANCE * scale:
        raise InputError(f"{name} is not positive semi-definite (smallest eigenvalue {smallest:g})")
    return matrix


def check_damping_linear(value: object) -> np.ndarray:
    """D_l, shape (6, 6), read-only: it dissipates, its symmetric part positive semi-definite.

    Raises:
        InputError: not 6×6 and finite, or a direction in which it feeds energy (a negative
            eigenvalue of (D_l + D_lᵀ)/2; for a diagonal D_l, the negative entry named).
    """
    matrix = frozen_array("damping_linear", value, (6, 6))
    diagonal = np.diag(np.diag(matrix))
    if np.array_equal(matrix, diagonal) and np.any(np.diag(matrix) < 0.0):
        index = int(np.flatnonzero(np.diag(matrix) < 0.0)[0])
        raise InputError(
            f"damping_linear entry {index} ({VEHICLE_DOFS[index]}) is {matrix[index, index]:g}, "
            "expected >= 0"
        )
    scale = max(float(abs(matrix).max()), 1e-300)
    smallest = float(np.linalg.eigvalsh(0.5 * (matrix + matrix.T))[0])
    if smallest < -TOLERANCE * scale:
        raise InputError(
            "damping_linear feeds energy: its symmetric part is not positive semi-definite "
            f"(smallest eigenvalue {smallest:g})"
        )
    return matrix


def check_damping_quadratic(value: object) -> np.ndarray:
    """D_q, the diagonal, shape (6,), read-only, each entry >= 0.

    Raises:
        InputError: not 6 finite numbers, or a negative entry (its DOF named).
    """
    vector = frozen_array("damping_quadratic", value, (6,))
    if np.any(vector < 0.0):
        index = int(np.flatnonzero(vector < 0.0)[0])
        raise InputError(
            f"damping_quadratic entry {index} ({VEHICLE_DOFS[index]}) is {vector[index]:g}, "
            "expected >= 0"
        )
    return vector


def check_inertia(value: object, definite: bool = True) -> np.ndarray:
    """A rigid body's rotational inertia about its CG, shape (3, 3), read-only.

    Args:
        value: The inertia [kg m²].
        definite: Whether it must be positive definite (a body); else semi-definite (a point
            mass or a rod among the parts of a body).

    Raises:
        InputError: not 3×3, finite and symmetric; not positive (semi-)definite; principal
            moments that break the triangle inequality I1 + I2 >= I3 (no rigid body has them).
    """
    matrix = frozen_array("inertia", value, (3, 3))
    scale = max(float(abs(matrix).max()), 1e-300)
    if abs(matrix - matrix.T).max() > TOLERANCE * scale:
        raise InputError(f"inertia is not symmetric: {matrix.tolist()}")
    moments = np.linalg.eigvalsh(matrix)
    shown = np.array2string(moments, precision=6)
    if moments[0] < (TOLERANCE if definite else -TOLERANCE) * scale:
        kind = "definite" if definite else "semi-definite"
        raise InputError(f"inertia is not positive {kind} (principal moments {shown} kg m^2)")
    if moments[0] + moments[1] < moments[2] * (1.0 - TOLERANCE):
        raise InputError(
            f"inertia: principal moments {shown} kg m^2 break the triangle inequality "
            "I1 + I2 >= I3 (no rigid body has them)"
        )
    return matrix


def check_placement(name: str, value: object) -> np.ndarray:
    """A pose as a homogeneous matrix, shape (4, 4), read-only.

    Raises:
        InputError: not 4×4 and finite, a last row other than [0 0 0 1], or a rotation
            block that is not orthonormal with determinant +1.
    """
    matrix = frozen_array(name, value, (4, 4))
    rotation = matrix[:3, :3]
    if (
        not np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0], rtol=0.0, atol=1e-12)
        or not np.allclose(rotation.T @ rotation, np.eye(3), rtol=0.0, atol=1e-9)
        or np.linalg.det(rotation) < 0.0
    ):
        raise InputError(f"{name} is not a rigid placement: {matrix.tolist()}")
    return matrix


def check_passive(names: Sequence[str]) -> tuple[str, ...]:
    """DOF names of :data:`VEHICLE_DOFS`, each at most once.

    Raises:
        InputError: a name that is not a DOF (with the closest one), or a name given twice.
    """
    passive = tuple(names)
    for name in passive:
        if name not in VEHICLE_DOFS:
            raise InputError(
                f"passive DOF {name!r} is not a DOF{did_you_mean(name, VEHICLE_DOFS)}; "
                f"DOFs: {list(VEHICLE_DOFS)}"
            )
    if len(set(passive)) != len(passive):
        raise InputError(f"passive DOFs {list(passive)}: a DOF is named twice")
    return passive


@dataclass(frozen=True)
class Thruster:
    """One thruster: where it pushes, which way, and within which limits.

    Its column of the thruster configuration matrix is [d; r × d], so that a thrust f [N]
    puts the body wrench f·[d; r × d] on the vehicle.

    Attributes:
        name: The thruster's name in the vehicle file.
        position: r, where the thrust acts, body frame [m], shape (3,).
        direction: d, the unit direction of a positive thrust, body frame, shape (3,). A
            direction of another length is normalised on construction (one of zero length
            is an error).
        model: One of :data:`THRUSTER_MODELS`.
        f_min: Most negative (reverse) thrust [N], <= 0.
        f_max: Largest forward thrust [N], >= 0.
        deadband: Commands of magnitude below this give no thrust [N], >= 0.
        time_constant: Lag of the thrust (``first_order``) [s], > 0 for that model.
        alpha: Yoerger's quadratic drag of the propeller α [1/rad] (``yoerger``), > 0 for
            that model.
        beta: Yoerger's torque gain β [rad/(s² N m)] (``yoerger``), > 0 for that model.
        thrust_coefficient: Yoerger's C_t, thrust per Ω|Ω| [N s²/rad²] (``yoerger``), > 0
            for that model.

    Raises:
        InputError: an empty name, a position or direction that is not 3 finite numbers, a
            direction of zero length, an unknown model, f_min > 0, f_max < 0 or
            f_min >= f_max, a negative
            parameter, or a parameter its model needs that is not > 0 (the field named).
    """

    name: str
    position: np.ndarray
    direction: np.ndarray
    model: str
    f_min: float
    f_max: float
    deadband: float = 0.0
    time_constant: float = 0.0
    alpha: float = 0.0
    beta: float = 0.0
    thrust_coefficient: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"thruster name {self.name!r}, expected a non-empty string")
        where = f"thruster {self.name!r}"
        set_field = object.__setattr__
        set_field(self, "position", frozen_array(f"{where}: position", self.position, (3,)))
        direction = frozen_array(f"{where}: direction", self.direction, (3,))
        length = float(np.linalg.norm(direction))
        if not length > 1e-12:
            raise InputError(f"{where}: direction {direction.tolist()} has zero length")
        unit = direction / length
        unit.setflags(write=False)
        set_field(self, "direction", unit)
        if self.model not in THRUSTER_MODELS:
            hint = did_you_mean(self.model, THRUSTER_MODELS)
            raise InputError(f"{where}: model {self.model!r}{hint}; valid: {list(THRUSTER_MODELS)}")
        f_min = _number(f"{where}: f_min", self.f_min, -math.inf)
        if f_min > 0.0:
            raise InputError(f"{where}: f_min={f_min:g} N, expected <= 0 (the reverse limit)")
        set_field(self, "f_min", f_min)
        f_max = _number(f"{where}: f_max", self.f_max, 0.0)
        if f_min >= f_max:
            raise InputError(
                f"{where}: f_min={f_min:g} N >= f_max={f_max:g} N, expected f_min < f_max"
            )
        set_field(self, "f_max", f_max)
        needed = MODEL_PARAMETERS[self.model]
        for field in ("deadband", *(p for ps in MODEL_PARAMETERS.values() for p in ps)):
            value = _number(f"{where}: {field}", getattr(self, field), 0.0, field in needed)
            set_field(self, field, value)

    @property
    def column(self) -> np.ndarray:
        """[d; r × d], this thruster's column of the configuration matrix, shape (6,)."""
        d = np.asarray(self.direction)
        return np.concatenate([d, np.cross(np.asarray(self.position), d)])


@dataclass(frozen=True)
class Vehicle:
    """An immutable, validated underwater vehicle (every array read-only).

    Attributes:
        name: The vehicle's name (the URDF robot name).
        path: The vehicle file.
        mass: Rigid mass m [kg], > 0.
        inertia: Rotational inertia about the CG in body axes [kg m²], shape (3, 3), SPD and
            meeting the triangle inequality.
        center_of_gravity: r_G, body frame [m], shape (3,).
        center_of_buoyancy: r_B, body frame [m], shape (3,).
        volume: Displaced volume V [m³], > 0.
        added_mass: M_A about the origin of ``added_mass_origin``, in that frame's axes,
            [kg | kg m | kg m²] blocks, shape (6, 6), symmetric positive semi-definite.
        added_mass_origin: The pose of that frame in the body frame, homogeneous [m],
            shape (4, 4).
        damping_linear: D_l about the body origin, body axes, shape (6, 6): the wrench
            −D_l ν_r [N s/m | N m s/rad]; its symmetric part positive semi-definite.
        damping_quadratic: D_q, diagonal, shape (6,): the wrench −D_q ∘ |ν_r| ∘ ν_r
            [N s²/m² | N m s²/rad²], each >= 0.
        thrusters: The thrusters, in the file's order.
        passive: DOFs (names of :data:`VEHICLE_DOFS`) the file declares the thrusters do not
            control.
        mount: The pose of the arm's base in the body frame, homogeneous [m], shape (4, 4).

    Raises:
        InputError: a value that breaks one of the conditions above (the checks of
            :func:`check_inertia`, :func:`check_added_mass`, :func:`check_damping_linear`,
            :func:`check_damping_quadratic`, :func:`check_placement`, :func:`check_passive`),
            a mass or volume that is not > 0, a thruster that is not a :class:`Thruster`, or
            two thrusters of one name.
    """

    name: str
    path: Path
    mass: float
    inertia: np.ndarray
    center_of_gravity: np.ndarray
    center_of_buoyancy: np.ndarray
    volume: float
    added_mass: np.ndarray
    added_mass_origin: np.ndarray
    damping_linear: np.ndarray
    damping_quadratic: np.ndarray
    thrusters: tuple[Thruster, ...]
    passive: tuple[str, ...]
    mount: np.ndarray

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"vehicle name {self.name!r}, expected a non-empty string")
        set_field = object.__setattr__
        set_field(self, "path", Path(self.path))
        set_field(self, "mass", _number("mass", self.mass, 0.0, strict=True))
        set_field(self, "volume", _number("volume", self.volume, 0.0, strict=True))
        set_field(self, "inertia", check_inertia(self.inertia))
        for field in ("center_of_gravity", "center_of_buoyancy"):
            set_field(self, field, frozen_array(field, getattr(self, field), (3,)))
        set_field(self, "added_mass", check_added_mass(self.added_mass))
        for field in ("added_mass_origin", "mount"):
            set_field(self, field, check_placement(field, getattr(self, field)))
        set_field(self, "damping_linear", check_damping_linear(self.damping_linear))
        set_field(self, "damping_quadratic", check_damping_quadratic(self.damping_quadratic))
        thrusters = tuple(self.thrusters)
        names = [thruster.name for thruster in thrusters if isinstance(thruster, Thruster)]
        if len(names) != len(thrusters):
            raise InputError(f"thrusters: expected Thruster objects, got {thrusters!r}")
        if len(set(names)) != len(names):
            twice = sorted({name for name in names if names.count(name) > 1})
            raise InputError(f"thrusters: the name(s) {twice} are given twice")
        set_field(self, "thrusters", thrusters)
        set_field(self, "passive", check_passive(self.passive))

    @property
    def configuration_matrix(self) -> np.ndarray:
        """T, shape (6, number of thrusters): the body wrench [X Y Z K M N] is T f."""
        if not self.thrusters:
            return np.zeros((6, 0))
        return np.column_stack([thruster.column for thruster in self.thrusters])

    @property
    def thrust_limits(self) -> np.ndarray:
        """Each thruster's (f_min, f_max) [N], shape (2, number of thrusters)."""
        low = [thruster.f_min for thruster in self.thrusters]
        high = [thruster.f_max for thruster in self.thrusters]
        return np.array([low, high], dtype=float).reshape(2, len(self.thrusters))


def override_vehicle(vehicle: Vehicle, changes: Mapping[str, object]) -> Vehicle:
    """The vehicle with some of :data:`VEHICLE_CHANGES` applied (a new object, checked).

    * ``mass_scale`` s > 0: the rigid mass m and the inertia about the CG times s (a body of
      the same shape and CG, s times as dense); the displaced volume stays, so s ≠ 1 makes the
      vehicle heavier or lighter in the water;
    * ``center_of_gravity``: the CG moved to this point of the body frame [m], shape (3,), the
      mass and the inertia about the CG kept;
    * ``added_mass_scale``, ``damping_linear_scale``, ``damping_quadratic_scale`` (each >= 0):
      factors on M_A, D_l and D_q;
    * ``center_of_buoyancy``: r_B replaced, body frame [m], shape (3,).

    Args:
        vehicle: The vehicle (as its file gives it).
        changes: Name → value (a number for a factor, 3 numbers for a point).

    Raises:
        InputError: an unknown name (the valid ones listed), a factor that is not a finite
            number (> 0 for the mass, >= 0 for the others), a point that is not 3 finite
            numbers (the name and the value given).
    """
    unknown = sorted(set(changes) - set(VEHICLE_CHANGES))
    if unknown:
        raise InputError(
            f"vehicle {vehicle.name!r}: unknown change(s) {unknown}; valid: {list(VEHICLE_CHANGES)}"
        )
    where = f"vehicle {vehicle.name!r}"
    factors = {
        name: _number(f"{where}: {name}", changes.get(name, 1.0), 0.0, name == "mass_scale")
        for name in ("mass_scale", "added_mass_scale", "damping_linear_scale",
                     "damping_quadratic_scale")
    }  # fmt: skip
    replaced: dict[str, object] = {
        "mass": factors["mass_scale"] * vehicle.mass,
        "inertia": factors["mass_scale"] * np.asarray(vehicle.inertia),
        "added_mass": factors["added_mass_scale"] * np.asarray(vehicle.added_mass),
        "damping_linear": factors["damping_linear_scale"] * np.asarray(vehicle.damping_linear),
        "damping_quadratic": factors["damping_quadratic_scale"]
        * np.asarray(vehicle.damping_quadratic),
    }
    for name in ("center_of_gravity", "center_of_buoyancy"):
        if name in changes:
            replaced[name] = frozen_array(f"{where}: {name}", changes[name], (3,))
    return dataclasses.replace(vehicle, **replaced)  # type: ignore[arg-type]


def override_thruster(thruster: Thruster, changes: Mapping[str, float]) -> Thruster:
    """The thruster with some of :data:`THRUSTER_CHANGES` replaced (a new object, checked).

    Args:
        thruster: The thruster (as its file gives it).
        changes: Name → value: ``f_min``, ``f_max`` [N], ``deadband`` [N], and the
            parameters of the thruster's own model (``time_constant`` [s] of a first-order
            thruster; Yoerger's ``alpha`` [1/rad], ``beta`` [rad/(s² N m)],
            ``thrust_coefficient`` [N s²/rad²]).

    Raises:
        InputError: an unknown name, a parameter of another model than the thruster's, or a
            value the :class:`Thruster` refuses (f_min > 0, a time constant <= 0, ...), each
            naming the thruster, the name and the value.
    """
    where = f"thruster {thruster.name!r}"
    unknown = sorted(set(changes) - set(THRUSTER_CHANGES))
    if unknown:
        raise InputError(f"{where}: unknown change(s) {unknown}; valid: {list(THRUSTER_CHANGES)}")
    own = MODEL_PARAMETERS[thruster.model]
    foreign = [name for ps in MODEL_PARAMETERS.values() for name in ps if name in changes]
    for name in foreign:
        if name not in own:
            raise InputError(
                f"{where}: {name}={changes[name]!r} belongs to another model than its model "
                f"{thruster.model!r} (whose parameters are {list(own)})"
            )
    return dataclasses.replace(thruster, **changes)  # type: ignore[arg-type]


def with_vehicle(
    table: LinkTable, vehicle: Vehicle, density: float, gravity: float, declared_scale: float = 1.0
) -> LinkTable:
    """The links' table with the vehicle's row appended (the last), for the compiled kernels.

    The row sits on the free-flyer root (joint index 0) and holds, in the body frame: the
    added mass moved from its origin to the body origin (congruence Xᵀ M_A X), the linear and
    quadratic damping, the buoyancy ρgV [N] and its moment arm ρgV·r_B [N m]; no envelope and
    no drag strips.

    Args:
        table: The arm's links (:func:`uvms_dyn.plant.hydro.link_table`).
        vehicle: The vehicle.
        density: Fluid density ρ [kg/m³] (buoyancy).
        gravity: Gravitational acceleration g [m/s²].
        declared_scale: Factor on the added mass and damping: ρ over the density the
            vehicle's numbers were declared for (the arm's water).
    """
    row = np.zeros(LINK_WIDTH)
    added = congruence(np.asarray(vehicle.added_mass_origin), np.asarray(vehicle.added_mass))
    row[LINK_ADDED : LINK_ADDED + 36] = declared_scale * added.ravel()
    row[LINK_DAMPING : LINK_DAMPING + 36] = (
        declared_scale * np.asarray(vehicle.damping_linear).ravel()
    )
    row[LINK_QUADRATIC : LINK_QUADRATIC + 6] = declared_scale * np.asarray(
        vehicle.damping_quadratic
    )
    lift = density * gravity * vehicle.volume
    row[LINK_BUOYANCY] = lift
    row[LINK_BUOYANCY_MOMENT : LINK_BUOYANCY_MOMENT + 3] = lift * np.asarray(
        vehicle.center_of_buoyancy
    )
    ints = np.array([[0, table.strips.shape[0], 0]], dtype=np.int64)
    return LinkTable(
        np.concatenate([table.ints, ints]), np.vstack([table.values, row]), table.strips
    )
