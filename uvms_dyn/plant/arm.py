"""The arm model: a URDF with underwater extension elements, loaded and validated.

:func:`load_arm` returns an immutable :class:`ArmModel`: the Pinocchio model and
its geometry, per-link hydrodynamic parameters, per-joint actuator parameters
and paper-angle maps. Everything read is validated; every error is a
:class:`~uvms_dyn.errors.ModelError` naming the file, line, element and value.

Conventions, stated once for the whole project:

* Units: SI inside the plant (m, kg, s, rad, N, N m). Paper-facing values
  (scenarios, controllers, metrics, reports) are degrees and volts.
* Frames: ``base_link`` is the world frame (the AUV hovers); z up. Each joint
  frame J is Pinocchio's joint frame. Twists ν = [v; ω], wrenches w = [f; n],
  linear part first, in the LOCAL (joint) frame unless a name says otherwise.
* Paper-angle map, per joint: η = sign·q + offset, η in [deg], q in [rad]
  converted to degrees first; sign is ±1. Rates map as η̇ = sign·q̇ (in deg/s).
* Joint order: Pinocchio's velocity order (``model.names[1:]``).

Extension elements (top-level children of ``<robot>``; Pinocchio and yourdfpy
ignore them): ``<hydro_environment>``, ``<hydrodynamics link=…>`` and
``<joint_extension joint=…>``; ``urdf/uvms_arm.urdf`` documents every field.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree

from uvms_dyn import assets
from uvms_dyn.errors import ModelError
from uvms_dyn.plant.hydro import strip_added_mass

logger = logging.getLogger(__name__)

ACTUATOR_MODELS = ("valve", "lag", "ideal")
_AXES = {
    "x": np.array([1.0, 0.0, 0.0]),
    "y": np.array([0.0, 1.0, 0.0]),
    "z": np.array([0.0, 0.0, 1.0]),
}


def _frozen(array: Any) -> np.ndarray:
    out = np.array(array, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class Environment:
    """The fluid and gravity declared by the URDF (scenarios may override them).

    Attributes:
        density: Fluid density ρ [kg/m³].
        kinematic_viscosity: ν [m²/s] (for Reynolds numbers; drag coefficients are fixed).
        gravity: Gravitational acceleration magnitude g [m/s²]; it acts along −z of the world.
        current: Default constant current velocity in the world frame [m/s], shape (3,).
    """

    density: float = 1000.0
    kinematic_viscosity: float = 1.0e-6
    gravity: float = 9.81
    current: np.ndarray = field(default_factory=lambda: _frozen(np.zeros(3)))


@dataclass(frozen=True)
class LinkHydro:
    """Hydrodynamic parameters of one link, attached to the joint that carries it.

    Attributes:
        link: URDF link name.
        joint: Name of the Pinocchio joint whose body contains the link.
        joint_id: Index of that joint in ``pin.Model.joints`` (1-based; 0 is the universe).
        joint_M_hydro: Placement of the hydro frame H in the joint frame J,
            homogeneous matrix, shape (4, 4), [m].
        radius: Envelope radius r [m] (added mass and drag only).
        length: Envelope length L [m].
        axis: Unit cylinder axis in H, shape (3,).
        volume: Real displaced volume V [m³] (buoyancy only).
        center_of_buoyancy: Centre of buoyancy in J [m], shape (3,).
        added_mass: M_A in H about the H origin, [kg | kg m | kg m²] blocks, shape (6, 6).
        drag_strips: Number of strips for the drag integration along the axis.
        cd_normal: Cross-flow drag coefficient C_Dn (on the projected area 2rL).
        cd_axial: Axial drag coefficient C_Dax (on the end area πr²).
        linear_damping: Diagonal linear damping in H, [N s/m ×3, N m s/rad ×3], shape (6,).
        link_mass: Rigid mass of the link [kg] (for summaries).
        source: ``"urdf"`` when read from extension elements, ``"geometry"`` when
            derived from collision geometry.
    """

    link: str
    joint: str
    joint_id: int
    joint_M_hydro: np.ndarray
    radius: float
    length: float
    axis: np.ndarray
    volume: float
    center_of_buoyancy: np.ndarray
    added_mass: np.ndarray
    drag_strips: int
    cd_normal: float
    cd_axial: float
    linear_damping: np.ndarray
    link_mass: float
    source: str = "urdf"


@dataclass(frozen=True)
class ActuatorParams:
    """Hydraulic joint actuator parameters (shared/specs/hydrodynamics.md §4).

    Attributes:
        model: Default actuator model, one of ``ACTUATOR_MODELS``.
        voltage_max: Command saturation U_max [V].
        deadband: Valve deadband U₀ [V].
        dead_time: Transport delay T_d [s].
        spool_time_constant: Spool lag T_s [s].
        no_load_speed: K_v, joint speed at full spool and no load [rad/s].
        pressure_gain: B_h, torque per unit speed error [N m s/rad].
        torque_max: Torque clip τ_max [N m].
        viscous: Viscous joint friction [N m s/rad].
        coulomb: Coulomb joint friction [N m].
        velocity_scale: Speed over which Coulomb friction is smoothed by tanh [rad/s].
    """

    model: str = "valve"
    voltage_max: float = 40.0
    deadband: float = 3.0
    dead_time: float = 0.05
    spool_time_constant: float = 0.03
    no_load_speed: float = 0.25
    pressure_gain: float = 100.0
    torque_max: float = 25.0
    viscous: float = 0.0
    coulomb: float = 0.0
    velocity_scale: float = 0.01

    @property
    def gain(self) -> float:
        """Small-speed voltage-to-torque gain λ = B_h K_v/(U_max − U₀) [N m/V] (eq. 3b)."""
        return self.pressure_gain * self.no_load_speed / (self.voltage_max - self.deadband)


@dataclass(frozen=True)
class AngleMap:
    """Paper-angle map of one joint: η [deg] = sign·degrees(q) + offset.

    Attributes:
        sign: +1 or −1.
        offset: η at q = 0 [deg].
    """

    sign: float = 1.0
    offset: float = 0.0

    def to_paper(self, q: np.ndarray | float) -> np.ndarray:
        """Joint position(s) q [rad] → paper angle(s) η [deg]."""
        return self.sign * np.degrees(q) + self.offset

    def to_joint(self, eta: np.ndarray | float) -> np.ndarray:
        """Paper angle(s) η [deg] → joint position(s) q [rad]."""
        return np.radians(self.sign * (np.asarray(eta, dtype=float) - self.offset))


@dataclass(frozen=True)
class JointInfo:
    """One actuated 1-DOF joint.

    Attributes:
        name: URDF joint name.
        index: Index in q and q̇ (Pinocchio's idx_v).
        lower: Lower position limit [rad] (or [m] for a prismatic joint).
        upper: Upper position limit [rad].
        effort: URDF effort limit [N m].
        velocity: URDF velocity limit [rad/s].
        angle_map: Paper-angle map.
        actuator: Actuator parameters.
    """

    name: str
    index: int
    lower: float
    upper: float
    effort: float
    velocity: float
    angle_map: AngleMap
    actuator: ActuatorParams

    @property
    def paper_limits(self) -> tuple[float, float]:
        """(lowest, highest) reachable paper angle [deg]."""
        ends = sorted(float(self.angle_map.to_paper(x)) for x in (self.lower, self.upper))
        return ends[0], ends[1]


@dataclass(frozen=True)
class ArmModel:
    """An immutable, validated underwater arm.

    Treat ``model``, ``visual_model`` and ``collision_model`` as read-only; make
    a copy (``pin.Model(arm.model)``) to modify one. Create Pinocchio data with
    :meth:`create_data`.

    Attributes:
        name: Robot name from the URDF.
        path: The URDF file.
        model: Rigid-body model, fixed base at ``base_link``.
        visual_model: Visual geometry.
        collision_model: Collision geometry.
        joints: Actuated joints in velocity order, length nv.
        links: Hydrodynamic links (one per submerged body part).
        environment: Fluid, gravity and default current.
    """

    name: str
    path: Path
    model: pin.Model
    visual_model: pin.GeometryModel
    collision_model: pin.GeometryModel
    joints: tuple[JointInfo, ...]
    links: tuple[LinkHydro, ...]
    environment: Environment

    @property
    def nv(self) -> int:
        """Number of joints (= nq = nv, all joints are 1-DOF)."""
        return len(self.joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names in velocity order."""
        return tuple(joint.name for joint in self.joints)

    def create_data(self) -> pin.Data:
        """Return a fresh ``pin.Data`` for :attr:`model`."""
        return self.model.createData()

    def joint_index(self, name: str) -> int:
        """Return the velocity index of joint ``name``.

        Raises:
            ModelError: unknown joint (the message lists the valid names).
        """
        for joint in self.joints:
            if joint.name == name:
                return joint.index
        raise ModelError(f"{self.path}: unknown joint {name!r}; joints: {list(self.joint_names)}")

    def _map_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        signs = np.array([joint.angle_map.sign for joint in self.joints])
        offsets = np.array([joint.angle_map.offset for joint in self.joints])
        return signs, offsets

    def to_paper(self, q: np.ndarray) -> np.ndarray:
        """Joint positions q [rad], shape (..., nv) → paper angles η [deg], same shape."""
        signs, offsets = self._map_arrays()
        return signs * np.degrees(q) + offsets

    def to_joint(self, eta: np.ndarray) -> np.ndarray:
        """Paper angles η [deg], shape (..., nv) → joint positions q [rad], same shape."""
        signs, offsets = self._map_arrays()
        return np.radians(signs * (np.asarray(eta, dtype=float) - offsets))

    def rate_to_paper(self, q_dot: np.ndarray) -> np.ndarray:
        """Joint rates q̇ [rad/s] (or accelerations) → paper rates η̇ [deg/s], shape (..., nv)."""
        signs, _ = self._map_arrays()
        return signs * np.degrees(q_dot)

    def rate_to_joint(self, eta_dot: np.ndarray) -> np.ndarray:
        """Paper rates η̇ [deg/s] (or accelerations) → joint rates q̇ [rad/s], shape (..., nv)."""
        signs, _ = self._map_arrays()
        return np.radians(signs * np.asarray(eta_dot, dtype=float))

    @property
    def paper_limits(self) -> np.ndarray:
        """Reachable paper-angle range per joint [deg], shape (nv, 2): (low, high)."""
        return np.array([joint.paper_limits for joint in self.joints])

    def check_paper_angles(self, angles: Mapping[str, Iterable[float]], source: str) -> None:
        """Check that every paper angle lies within its joint's limits.

        Args:
            angles: Mapping joint name -> paper angles [deg].
            source: Where the angles come from, for the message (file and key).

        Raises:
            ModelError: unknown joint, or an angle outside the limits (the
                message names the source, joint, angle and limits).
        """
        for name, values in angles.items():
            low, high = self.joints[self.joint_index(name)].paper_limits
            for value in values:
                if not low - 1e-9 <= value <= high + 1e-9:
                    raise ModelError(
                        f"{source}: joint {name!r} angle {value} deg lies outside its limits "
                        f"[{low:g}, {high:g}] deg (angle map and limits of {self.path})"
                    )


# --------------------------------------------------------------------------- parsing


class _Reader:
    """Reads attributes and texts of one URDF file with file:line error messages."""

    def __init__(self, path: Path):
        self.path = path

    def where(self, element: Any) -> str:
        tag = element.tag
        key = next(
            (f' {k}="{element.get(k)}"' for k in ("link", "joint", "name") if element.get(k)), ""
        )
        return f"{self.path}:{element.sourceline}: <{tag}{key}>"

    def fail(self, element: Any, message: str) -> ModelError:
        return ModelError(f"{self.where(element)}: {message}")

    def child(self, element: Any, tag: str, required: bool = True) -> Any:
        found = element.find(tag)
        if found is None and required:
            raise self.fail(element, f"missing child element <{tag}>")
        return found

    def number(
        self,
        element: Any,
        attribute: str,
        default: float | None = None,
        minimum: float | None = None,
        strict: bool = False,
    ) -> float:
        raw = element.get(attribute)
        if raw is None:
            if default is None:
                raise self.fail(element, f"missing attribute {attribute!r}")
            return default
        try:
            value = float(raw)
        except ValueError:
            raise self.fail(element, f"attribute {attribute}={raw!r} is not a number") from None
        if not np.isfinite(value):
            raise self.fail(element, f"attribute {attribute}={raw!r} is not finite")
        if minimum is not None and (value < minimum or (strict and value == minimum)):
            relation = ">" if strict else ">="
            raise self.fail(
                element, f"attribute {attribute}={raw!r} must be {relation} {minimum:g}"
            )
        return value

    def numbers(self, element: Any, text: str | None, count: int, what: str) -> np.ndarray:
        fields = (text or "").split()
        if len(fields) != count:
            raise self.fail(
                element, f"{what}: expected {count} numbers, got {len(fields)}: {text!r}"
            )
        try:
            values = np.array([float(x) for x in fields])
        except ValueError:
            raise self.fail(element, f"{what}: non-numeric entry in {text!r}") from None
        if not np.all(np.isfinite(values)):
            raise self.fail(element, f"{what}: non-finite entry in {text!r}")
        return values

    def placement(self, element: Any) -> np.ndarray:
        """4×4 transform from an optional <origin xyz rpy> child (identity if absent)."""
        origin = element.find("origin")
        matrix = np.eye(4)
        if origin is None:
            return matrix
        xyz = self.numbers(origin, origin.get("xyz", "0 0 0"), 3, "origin xyz")
        rpy = self.numbers(origin, origin.get("rpy", "0 0 0"), 3, "origin rpy")
        matrix[:3, :3] = pin.rpy.rpyToMatrix(*rpy)
        matrix[:3, 3] = xyz
        return matrix


def _parse_xml(path: Path) -> Any:
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path}")
    try:
        root = etree.parse(str(path)).getroot()
    except etree.XMLSyntaxError as exc:
        line = exc.lineno if exc.lineno is not None else "?"
        raise ModelError(f"{path}:{line}: malformed XML: {exc.msg}") from None
    if root.tag != "robot":
        raise ModelError(
            f"{path}:{root.sourceline}: root element is <{root.tag}>, expected <robot>"
        )
    return root


def _check_inertias(reader: _Reader, root: Any) -> dict[str, float]:
    """Validate every <inertial>; return link name -> mass [kg]."""
    masses: dict[str, float] = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            masses[link.get("name")] = 0.0
            continue
        mass_element = reader.child(inertial, "mass")
        mass = reader.number(mass_element, "value", minimum=0.0)
        masses[link.get("name")] = mass
        inertia = reader.child(inertial, "inertia")
        names = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        ixx, ixy, ixz, iyy, iyz, izz = (reader.number(inertia, k, default=0.0) for k in names)
        matrix = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        if mass == 0.0 and not matrix.any():
            continue
        moments = np.linalg.eigvalsh(matrix)
        scale = max(abs(moments).max(), 1e-300)
        where = f'link "{link.get("name")}"'
        if moments[0] <= 0.0:
            raise reader.fail(
                inertia,
                f"{where}: inertia matrix is not positive definite (principal moments "
                f"{np.array2string(moments, precision=6)} kg m^2)",
            )
        if moments[0] + moments[1] < moments[2] - 1e-9 * scale:
            raise reader.fail(
                inertia,
                f"{where}: principal moments {np.array2string(moments, precision=6)} kg m^2 "
                "violate the triangle inequality I1 + I2 >= I3 (no physical body has them)",
            )
        if mass == 0.0:
            raise reader.fail(mass_element, f"{where}: zero mass with a non-zero inertia")
    return masses


def _parse_environment(reader: _Reader, root: Any) -> Environment:
    elements = root.findall("hydro_environment")
    if not elements:
        return Environment()
    if len(elements) > 1:
        raise reader.fail(elements[1], "more than one <hydro_environment>")
    element = elements[0]
    fluid = element.find("fluid")
    gravity = element.find("gravity")
    current = element.find("current")
    defaults = Environment()
    density = defaults.density if fluid is None else reader.number(fluid, "density", minimum=0.0)
    viscosity = (
        defaults.kinematic_viscosity
        if fluid is None
        else reader.number(
            fluid, "kinematic_viscosity", default=defaults.kinematic_viscosity, minimum=0.0
        )
    )
    g = defaults.gravity if gravity is None else reader.number(gravity, "value", minimum=0.0)
    velocity = np.zeros(3)
    if current is not None:
        if current.get("frame", "world") != "world":
            raise reader.fail(current, f"frame={current.get('frame')!r}; only 'world' is supported")
        velocity = reader.numbers(current, current.get("xyz"), 3, "current xyz")
    return Environment(density, viscosity, g, _frozen(velocity))


def _link_to_joint(model: pin.Model, link: str) -> tuple[int, np.ndarray]:
    """Joint id carrying URDF link ``link`` and the link frame's placement in that joint frame."""
    frame = model.frames[model.getFrameId(link, pin.FrameType.BODY)]
    return int(frame.parentJoint), frame.placement.homogeneous


def _parse_link_hydro(
    reader: _Reader,
    element: Any,
    model: pin.Model,
    environment: Environment,
    masses: dict[str, float],
) -> LinkHydro:
    link = element.get("link")
    joint_id, joint_M_link = _link_to_joint(model, link)
    if joint_id == 0:
        raise reader.fail(
            element,
            f"link {link!r} is fixed to the base; the vehicle's own hydrodynamics are not modelled",
        )
    link_M_hydro = reader.placement(element)
    shape = reader.child(element, "shape")
    if shape.get("type", "cylinder") != "cylinder":
        raise reader.fail(
            shape, f"type={shape.get('type')!r}; only 'cylinder' envelopes are supported"
        )
    radius = reader.number(shape, "radius", minimum=0.0, strict=True)
    length = reader.number(shape, "length", minimum=0.0, strict=True)
    axis_name = shape.get("axis", "x")
    if axis_name not in _AXES:
        raise reader.fail(shape, f"axis={axis_name!r}; expected one of 'x', 'y', 'z'")
    axis = _AXES[axis_name]
    volume = reader.number(reader.child(element, "volume"), "value", minimum=0.0)
    cob_element = element.find("center_of_buoyancy")
    if cob_element is None:
        cob_link = link_M_hydro[:3, 3]
    else:
        cob_frame = cob_element.get("frame", "link")
        cob = reader.numbers(cob_element, cob_element.get("xyz"), 3, "center_of_buoyancy xyz")
        if cob_frame == "link":
            cob_link = cob
        elif cob_frame == "hydro":
            cob_link = link_M_hydro[:3, :3] @ cob + link_M_hydro[:3, 3]
        else:
            raise reader.fail(cob_element, f"frame={cob_frame!r}; expected 'link' or 'hydro'")
    added_mass = _parse_added_mass(
        reader, element, environment, radius, length, axis, masses.get(link, 0.0)
    )
    drag = element.find("drag")
    strips, cd_normal, cd_axial = 12, 1.1, 0.9
    if drag is not None:
        strips = int(reader.number(drag, "strips", default=12, minimum=1))
        cd_normal = reader.number(drag, "cd_normal", default=1.1, minimum=0.0)
        cd_axial = reader.number(drag, "cd_axial", default=0.9, minimum=0.0)
    damping_element = element.find("linear_damping")
    damping = np.zeros(6)
    if damping_element is not None:
        damping = reader.numbers(damping_element, damping_element.text, 6, "linear_damping")
        if np.any(damping < 0):
            raise reader.fail(
                damping_element, f"linear_damping entries must be >= 0, got {damping.tolist()}"
            )
    scaling = element.find("scaling")
    if scaling is not None:
        added_mass = added_mass * reader.number(scaling, "added_mass", default=1.0, minimum=0.0)
        damp_scale = reader.number(scaling, "damping", default=1.0, minimum=0.0)
        cd_normal, cd_axial, damping = (
            cd_normal * damp_scale,
            cd_axial * damp_scale,
            damping * damp_scale,
        )
        volume *= reader.number(scaling, "volume", default=1.0, minimum=0.0)
    joint_M_hydro = joint_M_link @ link_M_hydro
    cob_joint = joint_M_link[:3, :3] @ cob_link + joint_M_link[:3, 3]
    return LinkHydro(
        link=link,
        joint=model.names[joint_id],
        joint_id=joint_id,
        joint_M_hydro=_frozen(joint_M_hydro),
        radius=radius,
        length=length,
        axis=_frozen(axis),
        volume=volume,
        center_of_buoyancy=_frozen(cob_joint),
        added_mass=_frozen(added_mass),
        drag_strips=strips,
        cd_normal=cd_normal,
        cd_axial=cd_axial,
        linear_damping=_frozen(damping),
        link_mass=masses.get(link, 0.0),
    )


def _parse_added_mass(
    reader: _Reader,
    element: Any,
    environment: Environment,
    radius: float,
    length: float,
    axis: np.ndarray,
    link_mass: float,
) -> np.ndarray:
    added = reader.child(element, "added_mass")
    if added.get("frame", "hydro") != "hydro":
        raise reader.fail(
            added, f"frame={added.get('frame')!r}; added mass must be given in 'hydro'"
        )
    if added.get("model") == "strip":
        axial = added.get("axial", "spheroid")
        if axial not in ("spheroid", "fraction"):
            raise reader.fail(added, f"axial={axial!r}; expected 'spheroid' or 'fraction'")
        return strip_added_mass(
            environment.density,
            radius,
            length,
            axis,
            ca=reader.number(added, "ca", default=1.0, minimum=0.0),
            axial=axial,
            axial_fraction=reader.number(added, "fraction", default=0.1, minimum=0.0),
            link_mass=link_mass,
        )
    if added.get("model") not in (None, "matrix"):
        raise reader.fail(added, f"model={added.get('model')!r}; expected 'strip' or 36 numbers")
    matrix = reader.numbers(added, added.text, 36, "added_mass").reshape(6, 6)
    scale = max(abs(matrix).max(), 1e-300)
    if not np.allclose(matrix, matrix.T, rtol=0.0, atol=1e-9 * scale):
        i, j = np.unravel_index(np.argmax(abs(matrix - matrix.T)), matrix.shape)
        raise reader.fail(
            added,
            f"added_mass is not symmetric: entry ({i},{j}) = {matrix[i, j]:g} "
            f"but ({j},{i}) = {matrix[j, i]:g}",
        )
    eigenvalues = np.linalg.eigvalsh(0.5 * (matrix + matrix.T))
    if eigenvalues[0] < -1e-9 * scale:
        raise reader.fail(
            added,
            f"added_mass is not positive semi-definite (smallest eigenvalue {eigenvalues[0]:g})",
        )
    return matrix


def _default_actuator(effort: float, velocity: float) -> ActuatorParams:
    """A valve whose stall torque and no-load speed are the URDF's effort and velocity limits.

    A limit that is missing (0 in Pinocchio) falls back to 10 N m or 1 rad/s.
    """
    speed = velocity if velocity > 0 else 1.0
    torque = effort if effort > 0 else 10.0
    return ActuatorParams(no_load_speed=speed, torque_max=torque, pressure_gain=torque / speed)


def _parse_joint_extension(
    reader: _Reader, element: Any | None, name: str, effort: float, velocity: float
) -> tuple[AngleMap, ActuatorParams]:
    if element is None:
        logger.info("joint %r: no <joint_extension>; identity angle map, default actuator", name)
        return AngleMap(), _default_actuator(effort, velocity)
    angle_element = element.find("angle_map")
    angle_map = AngleMap()
    if angle_element is not None:
        sign = reader.number(angle_element, "sign", default=1.0)
        if sign not in (1.0, -1.0):
            raise reader.fail(
                angle_element, f"sign={angle_element.get('sign')!r}; expected 1 or -1"
            )
        angle_map = AngleMap(sign, reader.number(angle_element, "offset", default=0.0))
    actuator_element = element.find("actuator")
    if actuator_element is None:
        logger.info("joint %r: no <actuator>; default actuator from the URDF limits", name)
        return angle_map, _default_actuator(effort, velocity)
    model_name = actuator_element.get("model", "valve")
    if model_name not in ACTUATOR_MODELS:
        raise reader.fail(
            actuator_element, f"model={model_name!r}; expected one of {list(ACTUATOR_MODELS)}"
        )
    voltage = reader.child(actuator_element, "voltage")
    valve = reader.child(actuator_element, "valve")
    friction = actuator_element.find("friction")
    voltage_max = reader.number(voltage, "max", minimum=0.0, strict=True)
    deadband = reader.number(voltage, "deadband", default=0.0, minimum=0.0)
    if deadband >= voltage_max:
        raise reader.fail(voltage, f"deadband={deadband:g} V must be below max={voltage_max:g} V")
    params = ActuatorParams(
        model=model_name,
        voltage_max=voltage_max,
        deadband=deadband,
        dead_time=reader.number(reader.child(actuator_element, "dead_time"), "value", minimum=0.0),
        spool_time_constant=reader.number(
            reader.child(actuator_element, "spool"), "time_constant", minimum=0.0
        ),
        no_load_speed=reader.number(valve, "no_load_speed", minimum=0.0, strict=True),
        pressure_gain=reader.number(valve, "pressure_gain", minimum=0.0, strict=True),
        torque_max=reader.number(valve, "torque_max", minimum=0.0, strict=True),
        viscous=0.0
        if friction is None
        else reader.number(friction, "viscous", default=0.0, minimum=0.0),
        coulomb=0.0
        if friction is None
        else reader.number(friction, "coulomb", default=0.0, minimum=0.0),
        velocity_scale=0.01
        if friction is None
        else reader.number(friction, "velocity_scale", default=0.01, minimum=0.0, strict=True),
    )
    return angle_map, params


def _keyed_elements(
    reader: _Reader, root: Any, tag: str, key: str, valid: list[str]
) -> dict[str, Any]:
    found: dict[str, Any] = {}
    for element in root.findall(tag):
        name = element.get(key)
        if name is None:
            raise reader.fail(element, f"missing attribute {key!r}")
        if name not in valid:
            raise reader.fail(
                element, f"{key}={name!r} is not a {key} of this robot; valid: {valid}"
            )
        if name in found:
            raise reader.fail(
                element,
                f"second <{tag}> for {key} {name!r} (first at line {found[name].sourceline})",
            )
        found[name] = element
    return found


def load_arm(
    path: str | Path | None = None, package_dirs: Iterable[str | Path] | None = None
) -> ArmModel:
    """Load and validate an underwater arm.

    Args:
        path: URDF file; default the shipped UVIC-I arm ``urdf/uvms_arm.urdf``.
        package_dirs: Folders against which ``package://`` mesh URIs resolve;
            default the URDF's folder and example-robot-data's ``share`` folder
            when installed.

    Returns:
        The validated, immutable arm model.

    Raises:
        ModelError: missing file, malformed XML, invalid inertia, unsupported
            joint, or an invalid extension element; the message names the
            file, line, element and offending value.
    """
    urdf = Path(path) if path is not None else assets.SHIPPED_ARM
    reader = _Reader(urdf)
    root = _parse_xml(urdf)
    masses = _check_inertias(reader, root)
    if package_dirs is None:
        dirs = [str(urdf.parent)]
        try:
            dirs.append(str(assets.example_robot_data_share()))
        except ModelError:
            pass
    else:
        dirs = [str(p) for p in package_dirs]
    try:
        model, collision_model, visual_model = pin.buildModelsFromUrdf(str(urdf), package_dirs=dirs)
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"{urdf}: Pinocchio could not build the model: {exc}") from None
    if model.nq != model.nv or any(j.nq != 1 for j in model.joints[1:]):
        bad = [model.names[i] for i, j in enumerate(model.joints) if i and j.nq != 1]
        raise ModelError(f"{urdf}: only 1-DOF revolute/prismatic joints are supported; got {bad}")

    environment = _parse_environment(reader, root)
    joint_names = list(model.names[1:])
    link_names = [link.get("name") for link in root.findall("link")]
    joint_elements = _keyed_elements(reader, root, "joint_extension", "joint", joint_names)
    hydro_elements = _keyed_elements(reader, root, "hydrodynamics", "link", link_names)

    joints = []
    for joint_id in range(1, model.njoints):
        name = model.names[joint_id]
        index = model.joints[joint_id].idx_v
        lower, upper = (
            float(model.lowerPositionLimit[index]),
            float(model.upperPositionLimit[index]),
        )
        if not lower < upper:
            raise ModelError(f"{urdf}: joint {name!r} has limits lower={lower} >= upper={upper}")
        effort, velocity = float(model.effortLimit[index]), float(model.velocityLimit[index])
        angle_map, actuator = _parse_joint_extension(
            reader, joint_elements.get(name), name, effort, velocity
        )
        joints.append(JointInfo(name, index, lower, upper, effort, velocity, angle_map, actuator))
    joints.sort(key=lambda joint: joint.index)

    links = tuple(
        _parse_link_hydro(reader, element, model, environment, masses)
        for element in hydro_elements.values()
    )
    if not links:
        # imported here: envelope builds on this module's dataclasses
        from uvms_dyn.plant.envelope import derive_link_hydro

        links = derive_link_hydro(model, collision_model, environment, masses)
        logger.info(
            "%s: no <hydrodynamics> elements; derived %d hydrodynamic links from the collision "
            "geometry with default coefficients (uvms_dyn/plant/envelope.py)",
            urdf,
            len(links),
        )
    return ArmModel(
        name=root.get("name", urdf.stem),
        path=urdf,
        model=model,
        visual_model=visual_model,
        collision_model=collision_model,
        joints=tuple(joints),
        links=links,
        environment=environment,
    )
