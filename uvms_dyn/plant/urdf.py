"""The URDF reader: a URDF with underwater extension elements → a validated :class:`ArmModel`.

:func:`load_arm` reads the file with lxml (for line numbers), checks its standard part
(:mod:`uvms_dyn.plant.urdf_xml`), normalises it and builds the Pinocchio model and geometry
from it (:mod:`uvms_dyn.plant.urdf_model`: continuous joints become unbounded revolute joints,
massless frames are merged, doubtful inertias and limits are warnings), then reads the
extension elements (top-level children of ``<robot>``; Pinocchio and yourdfpy ignore them):

* ``<hydro_environment>``: the water the arm declares (:class:`~uvms_dyn.plant.water.Water`);
* ``<hydrodynamics link=…>``: a link's :class:`~uvms_dyn.plant.hydro.LinkHydro`; an
  arm without any gets them from its collision geometry
  (:func:`~uvms_dyn.plant.envelope.derive_link_hydro`);
* ``<joint_extension joint=…>``: a joint's :class:`~uvms_dyn.plant.arm.AngleMap` and
  :class:`~uvms_dyn.plant.actuator.ActuatorParams`.

``urdf/uvms_arm.urdf`` documents every field. Everything read is validated: an unknown
attribute or child of an extension element, or a value outside its choices, is an error
too (:data:`EXTENSION_SCHEMA`). Every error is a :class:`~uvms_dyn.errors.ModelError`
naming the file, line, element and value; every doubtful but accepted value a
:class:`~uvms_dyn.errors.UvmsWarning` (``strict=True`` makes them errors). The angle map
and the actuator parameters check themselves (their constructors); this reader adds the
file, line and element to their message.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from uvms_dyn import assets
from uvms_dyn.errors import InputError, ModelError, UvmsWarning
from uvms_dyn.plant.actuator import ActuatorParams
from uvms_dyn.plant.arm import AngleMap, ArmModel, JointInfo
from uvms_dyn.plant.envelope import derive_link_hydro
from uvms_dyn.plant.hydro import (
    CD_AXIAL,
    CD_NORMAL,
    DRAG_STRIPS,
    LinkHydro,
    link_table,
    strip_added_mass,
)
from uvms_dyn.plant.system import mount_arm
from uvms_dyn.plant.urdf_model import build_models, check_moving_bodies, normalise
from uvms_dyn.plant.urdf_xml import (
    ExtensionSchema,
    UrdfReader,
    check_extension,
    check_standard,
    link_masses,
    parse_xml,
)
from uvms_dyn.plant.vehicle_urdf import load_vehicle
from uvms_dyn.plant.water import ConstantCurrent, Water

logger = logging.getLogger(__name__)

_AXES = {
    "x": np.array([1.0, 0.0, 0.0]),
    "y": np.array([0.0, 1.0, 0.0]),
    "z": np.array([0.0, 0.0, 1.0]),
}

#: <actuator> child, attribute → ActuatorParams field; required (child and attribute) or not
#: (then an absent value keeps its default).
ACTUATOR_ATTRIBUTES = (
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

#: The arm's extension elements (checked by :func:`~uvms_dyn.plant.urdf_xml.check_extension`).
EXTENSION_SCHEMA: ExtensionSchema = {
    "hydro_environment": ({}, ("fluid", "gravity", "current")),
    "fluid": ({"density": 1, "kinematic_viscosity": 1}, ()),
    "gravity": ({"value": 1}, ()),
    "current": ({"frame": ("world",), "xyz": 3}, ()),
    "hydrodynamics": (
        {"link": ()},
        (
            "origin", "shape", "volume", "center_of_buoyancy", "added_mass", "drag",
            "linear_damping", "scaling",
        ),
    ),
    "origin": ({"xyz": 3, "rpy": 3}, ()),
    "shape": (
        {"type": ("cylinder",), "radius": 1, "length": 1, "axis": tuple(_AXES)}, ()
    ),
    "volume": ({"value": 1}, ()),
    "center_of_buoyancy": ({"frame": ("link", "hydro"), "xyz": 3}, ()),
    "added_mass": (
        {
            "frame": ("hydro",), "model": ("strip", "matrix"), "ca": 1,
            "axial": ("spheroid", "fraction"), "fraction": 1,
        },
        (),
    ),
    "drag": ({"model": ("strip",), "strips": 1, "cd_normal": 1, "cd_axial": 1}, ()),
    "linear_damping": ({"frame": ("hydro",)}, ()),
    "scaling": ({"added_mass": 1, "damping": 1, "volume": 1}, ()),
    "joint_extension": ({"joint": ()}, ("angle_map", "actuator")),
    "angle_map": ({"sign": 1, "offset": 1}, ()),
    "actuator": ({"model": ()}, ("voltage", "dead_time", "spool", "valve", "friction")),
    **{  # the actuator's children, each attribute one number, from the table above
        tag: ({a: 1 for t, a, _, _ in ACTUATOR_ATTRIBUTES if t == tag}, ())
        for tag in dict.fromkeys(t for t, *_ in ACTUATOR_ATTRIBUTES)
    },
}  # fmt: skip


def _frozen(array: Any) -> np.ndarray:
    out = np.array(array, dtype=float)
    out.setflags(write=False)
    return out


def _parse_water(reader: UrdfReader, root: Any) -> Water:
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
    reader: UrdfReader,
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


def _declared_link_hydro(
    reader: UrdfReader, element: Any, model: pin.Model, water: Water, masses: dict[str, float]
) -> LinkHydro:
    """:func:`_parse_link_hydro`, with a value too small or large for its arithmetic an error."""
    with np.errstate(divide="raise", over="raise", invalid="raise"):
        try:
            return _parse_link_hydro(reader, element, model, water, masses)
        except FloatingPointError as exc:
            raise reader.fail(element, f"values too small or too large ({exc})") from None


def _parse_added_mass(
    reader: UrdfReader,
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


#: The fastest no-load speed of a derived valve [rad/s (m/s)]: a hydraulic underwater arm's
#: (the shipped arm's valves reach 0.25 rad/s, work-class manipulators about 1 rad/s). The
#: velocity limits of electric arms' URDFs (up to 50 rad/s, 10 000 as a placeholder) would
#: make a valve hundreds of times faster than the one the default controllers are tuned on.
DERIVED_SPEED_MAX = 1.0


def _default_actuator(effort: float, velocity: float) -> ActuatorParams:
    """A valve whose stall torque and no-load speed are the URDF's effort and velocity limits.

    The no-load speed is at most :data:`DERIVED_SPEED_MAX`. A limit that is missing (0 in
    Pinocchio) falls back to 10 N m or 1 rad/s.
    """
    speed = min(velocity, DERIVED_SPEED_MAX) if velocity > 0 else 1.0
    torque = effort if effort > 0 else 10.0
    return ActuatorParams(no_load_speed=speed, torque_max=torque, pressure_gain=torque / speed)


def _parse_joint_extension(
    reader: UrdfReader, element: Any | None, name: str, effort: float, velocity: float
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
    for tag, attribute, field, required in ACTUATOR_ATTRIBUTES:
        child = reader.child(actuator_element, tag, required)
        if child is not None and (required or child.get(attribute) is not None):
            fields[field] = reader.number(child, attribute)
    try:
        return angle_map, ActuatorParams(**fields)
    except InputError as exc:
        raise reader.fail(actuator_element, f"joint {name!r}: {exc}") from None


def _keyed_elements(
    reader: UrdfReader, root: Any, tag: str, key: str, valid: list[str]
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
    path: str | Path | None = None,
    package_dirs: Iterable[str | Path] | None = None,
    strict: bool = False,
    *,
    vehicle: str | Path | None = None,
) -> ArmModel:
    """Load and validate an underwater arm.

    Continuous joints are loaded as revolute joints without limits (±inf): the plant
    integrates joint angles, one per joint (nq = nv), which is exact for a continuous
    joint and keeps every joint-space array, record and controller the same size as the
    velocity. Floating joints are mounted fixed (a warning); see
    :mod:`uvms_dyn.plant.urdf_model` for everything else the loader normalises.

    Args:
        path: URDF file; default the shipped UVIC-I arm ``urdf/uvms_arm.urdf``.
        package_dirs: Folders against which ``package://`` mesh URIs resolve;
            default the URDF's folder and example-robot-data's ``share`` folder
            when installed.
        strict: Turn every :class:`~uvms_dyn.errors.UvmsWarning` of the loader (a doubtful
            inertia or limit, a floating or mimic joint, ...) into a ModelError.
        vehicle: A vehicle to mount the arm on, at the vehicle file's mount: a shipped
            vehicle's name (``uvic1``, ``bluerov2_heavy``) or a vehicle file
            (:mod:`uvms_dyn.plant.vehicle_urdf`); the arm then rides a floating base
            (:func:`uvms_dyn.plant.system.mount_arm`).

    Returns:
        The validated, immutable arm model (on its vehicle when one is given).

    Raises:
        ModelError: missing file, malformed XML, a value urdfdom cannot read (with its
            reason), a moving body without mass, an unsupported joint, or an invalid
            extension element; the message names the file, line, element and offending
            value.
    """
    if not strict:
        arm = _load(path, package_dirs)
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("error", UvmsWarning)
            try:
                arm = _load(path, package_dirs)
            except UvmsWarning as warning:
                raise ModelError(f"{warning} (strict)") from None
    if vehicle is None:
        return arm
    return mount_arm(arm, load_vehicle(assets.vehicle_path(vehicle)))


def _check_link_arithmetic(reader: UrdfReader, link: LinkHydro, water: Water) -> None:
    """The plant's per-link arithmetic (:func:`~uvms_dyn.plant.hydro.link_table`) stays finite.

    Raises:
        ModelError: a value so small or large that it overflows (the link named).
    """
    with np.errstate(divide="raise", over="raise", invalid="raise"):
        try:
            table = link_table([link], water.density, water.gravity)
            finite = bool(np.all(np.isfinite(table.values)) and np.all(np.isfinite(table.strips)))
        except FloatingPointError as exc:
            finite, reason = False, str(exc)
        else:
            reason = "a non-finite coefficient"
    if not finite:
        raise ModelError(
            f"{reader.path}: link {link.link!r}: hydrodynamic values out of range ({reason})"
        )


def _package_dirs(urdf: Path, package_dirs: Iterable[str | Path] | None) -> list[str]:
    if package_dirs is not None:
        return [str(p) for p in package_dirs]
    dirs = [str(urdf.parent)]
    try:
        dirs.append(str(assets.example_robot_data_share()))
    except ModelError:
        pass
    return dirs


def _joint_kind(model: pin.Model, joint_id: int) -> str:
    """``"prismatic"`` or ``"revolute"``: what Pinocchio built for the joint."""
    joint = model.joints[joint_id]
    if joint.nq != 1 or joint.nv != 1:
        raise ModelError(f"joint {model.names[joint_id]!r} ({joint.shortname()}) is not 1-DOF")
    name = joint.shortname()
    prismatic = "Prismatic" in name or name in ("JointModelPX", "JointModelPY", "JointModelPZ")
    return "prismatic" if prismatic else "revolute"


def _load(path: str | Path | None, package_dirs: Iterable[str | Path] | None) -> ArmModel:
    urdf = Path(path) if path is not None else assets.SHIPPED_ARM
    reader = UrdfReader(urdf)
    root = parse_xml(urdf)
    for tag in ("hydro_environment", "hydrodynamics", "joint_extension"):
        for element in root.findall(tag):
            check_extension(reader, element, EXTENSION_SCHEMA)
    check_standard(reader, root)
    masses = link_masses(reader, root)
    dirs = _package_dirs(urdf, package_dirs)
    normalised = normalise(reader, root, dirs)
    model, collision_model, visual_model = build_models(reader, normalised, dirs)

    water = _parse_water(reader, root)
    joint_names = list(model.names[1:])
    link_names = [link.get("name") for link in root.findall("link")]
    joint_elements = _keyed_elements(reader, root, "joint_extension", "joint", joint_names)
    hydro_elements = _keyed_elements(reader, root, "hydrodynamics", "link", link_names)

    joints = []
    for joint_id in range(1, model.njoints):
        name = model.names[joint_id]
        kind = _joint_kind(model, joint_id)
        index = model.joints[joint_id].idx_v
        lower = float(model.lowerPositionLimit[index])
        upper = float(model.upperPositionLimit[index])
        effort, velocity = float(model.effortLimit[index]), float(model.velocityLimit[index])
        angle_map, actuator = _parse_joint_extension(
            reader, joint_elements.get(name), name, effort, velocity
        )
        joints.append(
            JointInfo(
                name, index, index, index, lower, upper, effort, velocity, angle_map, actuator,
                kind, continuous=name in normalised.continuous,
            )
        )  # fmt: skip
    joints.sort(key=lambda joint: joint.index)

    links = tuple(
        _declared_link_hydro(reader, element, model, water, masses)
        for element in hydro_elements.values()
    )
    if not links:
        try:
            links = derive_link_hydro(model, collision_model, water, masses)
        except ModelError as exc:
            raise ModelError(f"{urdf}: {exc}") from None
        logger.info(
            "%s: no <hydrodynamics> elements; derived %d hydrodynamic links from the collision "
            "geometry with default coefficients (uvms_dyn/plant/envelope.py)",
            urdf,
            len(links),
        )
    for link in links:
        _check_link_arithmetic(reader, link, water)
    check_moving_bodies(reader, model, {link.joint_id for link in links})
    return ArmModel(
        name=root.get("name"),
        path=urdf,
        model=model,
        visual_model=visual_model,
        collision_model=collision_model,
        joints=tuple(joints),
        links=links,
        water=water,
    )
