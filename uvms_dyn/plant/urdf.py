"""The URDF reader: a URDF with underwater extension elements → a validated :class:`ArmModel`.

:func:`load_arm` reads the file with lxml (for line numbers), builds the
Pinocchio model and geometry, and reads the extension elements (top-level
children of ``<robot>``; Pinocchio and yourdfpy ignore them):

* ``<hydro_environment>``: the water the arm declares (:class:`~uvms_dyn.plant.water.Water`);
* ``<hydrodynamics link=…>``: a link's :class:`~uvms_dyn.plant.hydro.LinkHydro`; an
  arm without any gets them from its collision geometry
  (:func:`~uvms_dyn.plant.envelope.derive_link_hydro`);
* ``<joint_extension joint=…>``: a joint's :class:`~uvms_dyn.plant.arm.AngleMap` and
  :class:`~uvms_dyn.plant.actuator.ActuatorParams`.

``urdf/uvms_arm.urdf`` documents every field. Everything read is validated;
every error is a :class:`~uvms_dyn.errors.ModelError` naming the file, line,
element and value. The angle map and the actuator parameters check themselves
(their constructors); this reader adds the file, line and element to their message.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree

from uvms_dyn import assets
from uvms_dyn.errors import InputError, ModelError
from uvms_dyn.plant.actuator import ActuatorParams
from uvms_dyn.plant.arm import AngleMap, ArmModel, JointInfo
from uvms_dyn.plant.envelope import derive_link_hydro
from uvms_dyn.plant.hydro import CD_AXIAL, CD_NORMAL, DRAG_STRIPS, LinkHydro, strip_added_mass
from uvms_dyn.plant.water import ConstantCurrent, Water

logger = logging.getLogger(__name__)

_AXES = {
    "x": np.array([1.0, 0.0, 0.0]),
    "y": np.array([0.0, 1.0, 0.0]),
    "z": np.array([0.0, 0.0, 1.0]),
}

#: <actuator> child, attribute → ActuatorParams field; required (child and attribute) or not
#: (then an absent value keeps its default).
_ACTUATOR_ATTRIBUTES = (
    ("voltage", "max", "voltage_max", True),
    ("voltage", "deadband", "deadband", False),
    ("dead_time", "value", "dead_time", True),
    ("spool", "time_constant", "spool_time_constant", True),
    ("valve", "no_load_speed", "no_load_speed", True),
    ("valve", "pressure_gain", "pressure_gain", True),
    ("valve", "torque_max", "torque_max", True),
    ("friction", "viscous", "viscous", False),
    ("friction", "coulomb", "coulomb", False),
    ("friction", "velocity_scale", "velocity_scale", False),
    ("friction", "stiction", "stiction", False),
    ("friction", "stribeck_speed", "stribeck_speed", False),
)
ACTUATOR_ATTRIBUTES = _ACTUATOR_ATTRIBUTES
"""The same table, public for the writer of calibrated arms (``uvms_dyn.calibrate.ship``)."""


def _frozen(array: Any) -> np.ndarray:
    out = np.array(array, dtype=float)
    out.setflags(write=False)
    return out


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


def _parse_water(reader: _Reader, root: Any) -> Water:
    """The declared water; defaults of :class:`Water` for what the URDF leaves out."""
    elements = root.findall("hydro_environment")
    defaults = Water()
    if not elements:
        return defaults
    if len(elements) > 1:
        raise reader.fail(elements[1], "more than one <hydro_environment>")
    element = elements[0]
    values: dict[str, Any] = {}
    fluid = element.find("fluid")
    if fluid is not None:
        values["density"] = reader.number(fluid, "density")
        if fluid.get("kinematic_viscosity") is not None:
            values["kinematic_viscosity"] = reader.number(fluid, "kinematic_viscosity")
    gravity = element.find("gravity")
    if gravity is not None:
        values["gravity"] = reader.number(gravity, "value")
    current = element.find("current")
    if current is not None:
        if current.get("frame", "world") != "world":
            raise reader.fail(current, f"frame={current.get('frame')!r}; only 'world' is supported")
        velocity = reader.numbers(current, current.get("xyz"), 3, "current xyz")
        values["current"] = ConstantCurrent(velocity)
    try:
        return defaults.replace(**values)
    except InputError as exc:
        raise reader.fail(element, str(exc)) from None


def _link_to_joint(model: pin.Model, link: str) -> tuple[int, np.ndarray]:
    """Joint id carrying URDF link ``link`` and the link frame's placement in that joint frame."""
    frame = model.frames[model.getFrameId(link, pin.FrameType.BODY)]
    return int(frame.parentJoint), frame.placement.homogeneous


def _parse_link_hydro(
    reader: _Reader,
    element: Any,
    model: pin.Model,
    water: Water,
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
        reader, element, water, radius, length, axis, masses.get(link, 0.0)
    )
    drag = element.find("drag")
    strips, cd_normal, cd_axial = DRAG_STRIPS, CD_NORMAL, CD_AXIAL
    if drag is not None:
        strips = int(reader.number(drag, "strips", default=DRAG_STRIPS, minimum=1))
        cd_normal = reader.number(drag, "cd_normal", default=CD_NORMAL, minimum=0.0)
        cd_axial = reader.number(drag, "cd_axial", default=CD_AXIAL, minimum=0.0)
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
    water: Water,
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
            water.density,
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
        values = {
            key: reader.number(angle_element, key)
            for key in ("sign", "offset")
            if angle_element.get(key) is not None
        }
        try:
            angle_map = AngleMap(**values)
        except InputError as exc:
            raise reader.fail(angle_element, str(exc)) from None
    actuator_element = element.find("actuator")
    if actuator_element is None:
        logger.info("joint %r: no <actuator>; default actuator from the URDF limits", name)
        return angle_map, _default_actuator(effort, velocity)
    fields: dict[str, Any] = {"deadband": 0.0}  # a <voltage> without deadband has none
    if actuator_element.get("model") is not None:
        fields["model"] = actuator_element.get("model")
    for tag, attribute, field, required in _ACTUATOR_ATTRIBUTES:
        child = reader.child(actuator_element, tag, required)
        if child is not None and (required or child.get(attribute) is not None):
            fields[field] = reader.number(child, attribute)
    try:
        return angle_map, ActuatorParams(**fields)
    except InputError as exc:
        raise reader.fail(actuator_element, f"joint {name!r}: {exc}") from None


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

    water = _parse_water(reader, root)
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
        _parse_link_hydro(reader, element, model, water, masses)
        for element in hydro_elements.values()
    )
    if not links:
        links = derive_link_hydro(model, collision_model, water, masses)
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
        water=water,
    )
