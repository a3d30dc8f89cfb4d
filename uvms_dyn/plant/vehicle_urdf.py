"""The vehicle reader: a URDF with a ``<vehicle_extension>`` → a validated :class:`Vehicle`.

A vehicle file is a URDF whose root link is the hull's rigid body (its ``<inertial>``, visual
and collision geometry). Fixed child links (ballast, thrusters drawn as cylinders, a camera)
are merged into it; any other joint is an error. The mass, the centre of gravity and the
inertia about it come from that merged body, as Pinocchio builds it on a free flyer
(``model.inertias[1]``). The hydrodynamics, the buoyancy, the thrusters and the arm's mount
are one top-level child of ``<robot>`` (urdfdom and Pinocchio ignore it), declared once in
:data:`VEHICLE_SCHEMA`::

    <vehicle_extension>
      <added_mass origin_xyz="x y z" origin_rpy="r p y">36 numbers, row-major</added_mass>
      <damping linear="6 numbers (the diagonal) or 36" quadratic="6 numbers"/>
      <buoyancy volume="V" center="x y z"/>
      <thruster name="..." xyz="x y z" direction="x y z" model="ideal" min="N" max="N"/>
      <passive dofs="roll pitch"/>
      <mount xyz="x y z" rpy="r p y"/>
    </vehicle_extension>

Frames and units: every position, direction and matrix is in the body frame B (FLU: x
forward, y to port, z up; origin the point of the hull the file chooses), SI units, angles in
radians; ``origin_*`` and ``rpy`` are URDF roll-pitch-yaw (the rotation R_z(y) R_y(p) R_x(r)).
The added mass is about the frame that ``origin_xyz``/``origin_rpy`` place in B, in that
frame's axes, blocks [kg | kg m | kg m²]; the damping is about the body origin, in B.

Required: ``<added_mass>``, ``<damping>`` (both attributes), ``<buoyancy>`` (both attributes)
and ``<mount>`` (``xyz``). A vehicle without added mass or damping would move as in vacuum
without a word, so zeros are written out, never implied. Defaults: ``origin_xyz``,
``origin_rpy`` and ``rpy`` 0; a thruster's ``model`` ``ideal`` and ``deadband`` 0. Zero or
more ``<thruster>`` elements (each a :class:`~uvms_dyn.plant.vehicle.Thruster`: ``min`` and
``max`` are f_min and f_max [N]; a ``direction`` that is not a unit vector is normalised; the
parameters of its model, :data:`~uvms_dyn.plant.vehicle.MODEL_PARAMETERS`, are required and
those of the other models are errors). An optional ``<passive dofs=...>`` names the DOFs
(:data:`~uvms_dyn.plant.vehicle.VEHICLE_DOFS`) the thrusters do not control.

Every error is a one-line :class:`~uvms_dyn.errors.ModelError` naming the file, line, element
and value: an unknown attribute or child (with the closest valid name), a missing element or
attribute, an added mass that is not symmetric positive semi-definite, negative damping, an
impossible inertia (of a link, or of the merged body), a volume that is not > 0, a thruster
direction of zero length, f_min > 0 or f_max < 0, an unknown thruster model, a passive DOF
that is not a DOF. The values check themselves (:mod:`uvms_dyn.plant.vehicle`); this reader
adds the file, line and element to their message.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree

from uvms_dyn.errors import InputError, ModelError
from uvms_dyn.plant.urdf_model import captured_output
from uvms_dyn.plant.urdf_xml import (
    ExtensionSchema,
    UrdfReader,
    check_extension,
    check_standard,
    parse_xml,
)
from uvms_dyn.plant.vehicle import (
    MODEL_PARAMETERS,
    THRUSTER_MODELS,
    Thruster,
    Vehicle,
    check_added_mass,
    check_damping_linear,
    check_damping_quadratic,
    check_inertia,
    check_passive,
)

#: Thruster attributes that name a :class:`~uvms_dyn.plant.vehicle.Thruster` field by another
#: name; every other attribute is the field's own name.
_THRUSTER_FIELDS = {"xyz": "position", "min": "f_min", "max": "f_max"}

#: The ``<vehicle_extension>`` and its children (the format of
#: :data:`~uvms_dyn.plant.urdf_xml.ExtensionSchema`).
VEHICLE_SCHEMA: ExtensionSchema = {
    "vehicle_extension": (
        {}, ("added_mass", "damping", "buoyancy", "thruster", "passive", "mount")
    ),
    "added_mass": ({"origin_xyz": 3, "origin_rpy": 3}, ()),
    "damping": ({"linear": (), "quadratic": 6}, ()),
    "buoyancy": ({"volume": 1, "center": 3}, ()),
    "thruster": (
        {
            "name": (), "xyz": 3, "direction": 3, "model": THRUSTER_MODELS, "min": 1, "max": 1,
            "deadband": 1, **{p: 1 for ps in MODEL_PARAMETERS.values() for p in ps},
        },
        (),
    ),
    "passive": ({"dofs": ()}, ()),
    "mount": ({"xyz": 3, "rpy": 3}, ()),
}  # fmt: skip
#: The children of ``<vehicle_extension>`` that may appear more than once.
REPEATABLE = ("thruster",)
#: The children every vehicle file has (module docstring).
REQUIRED = ("added_mass", "damping", "buoyancy", "mount")


def load_vehicle(path: str | Path) -> Vehicle:
    """Load and validate a vehicle file (the module docstring describes the format).

    Args:
        path: The vehicle's URDF file.

    Returns:
        The vehicle, immutable, every array read-only, every thruster direction a unit vector.

    Raises:
        ModelError: a missing or malformed file, a joint that is not fixed, no
            ``<vehicle_extension>``, or any invalid value (module docstring); the message names
            the file, line, element and value.
    """
    urdf = Path(path)
    reader = UrdfReader(urdf)
    root = parse_xml(urdf)
    check_standard(reader, root)
    for joint in root.findall("joint"):
        if joint.get("type") != "fixed":
            raise reader.fail(
                joint, f"type={joint.get('type')!r}: a vehicle's links are one rigid body, "
                "joined by fixed joints only",
            )
    for inertial in root.iter("inertial"):
        _check_link_inertial(reader, inertial)
    extensions = root.findall("vehicle_extension")
    if not extensions:
        raise ModelError(f"{urdf}: no <vehicle_extension> element: not a vehicle file")
    if len(extensions) > 1:
        raise reader.fail(
            extensions[1], f"second <vehicle_extension> (first at line {extensions[0].sourceline})"
        )
    extension = extensions[0]
    check_extension(reader, extension, VEHICLE_SCHEMA, REPEATABLE)
    for tag in REQUIRED:
        reader.child(extension, tag)
    mass, center_of_gravity, inertia = _rigid_body(reader, root)
    added_mass, added_mass_origin = _added_mass(reader, extension.find("added_mass"))
    damping_linear, damping_quadratic = _damping(reader, extension.find("damping"))
    buoyancy = extension.find("buoyancy")
    passive = extension.find("passive")
    try:
        return Vehicle(
            name=root.get("name") or urdf.stem,
            path=urdf,
            mass=mass,
            inertia=inertia,
            center_of_gravity=center_of_gravity,
            center_of_buoyancy=_numbers(reader, buoyancy, "center", 3),
            volume=reader.number(buoyancy, "volume", minimum=0.0, strict=True),
            added_mass=added_mass,
            added_mass_origin=added_mass_origin,
            damping_linear=damping_linear,
            damping_quadratic=damping_quadratic,
            thrusters=_thrusters(reader, extension.findall("thruster")),
            passive=() if passive is None else _passive(reader, passive),
            mount=_placement(reader, extension.find("mount"), "xyz", "rpy", required=True),
        )
    except InputError as exc:  # every field was checked at its element above
        raise ModelError(f"{urdf}: {exc}") from None


def _numbers(reader: UrdfReader, element: Any, attribute: str, count: int) -> np.ndarray:
    """A required attribute of ``count`` numbers."""
    raw = element.get(attribute)
    if raw is None:
        raise reader.fail(element, f"missing attribute {attribute!r}")
    return reader.numbers(element, raw, count, f"attribute {attribute}")


def _placement(
    reader: UrdfReader, element: Any, xyz: str, rpy: str, required: bool = False
) -> np.ndarray:
    """The homogeneous matrix of an element's ``xyz`` and ``rpy`` attributes [m, rad], (4, 4)."""
    matrix = np.eye(4)
    if required or element.get(xyz) is not None:
        matrix[:3, 3] = _numbers(reader, element, xyz, 3)
    if element.get(rpy) is not None:
        matrix[:3, :3] = pin.rpy.rpyToMatrix(*_numbers(reader, element, rpy, 3))
    return matrix


def _check_link_inertial(reader: UrdfReader, inertial: Any) -> None:
    """A link's ``<inertial>``: an inertia some rigid part can have, and none without mass."""
    mass = reader.number(reader.child(inertial, "mass"), "value", minimum=0.0)
    element = reader.child(inertial, "inertia")
    ixx, ixy, ixz, iyy, iyz, izz = (
        reader.number(element, k) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    )
    matrix = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    if mass == 0.0 and matrix.any():
        raise reader.fail(element, f"a non-zero inertia {matrix.tolist()} without mass")
    try:
        check_inertia(matrix, definite=False)
    except InputError as exc:
        raise reader.fail(element, f"link {inertial.getparent().get('name')!r}: {exc}") from None


def _rigid_body(reader: UrdfReader, root: Any) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], CG [m] (3,) and inertia about the CG [kg m²] (3, 3) of the merged links."""
    lines: list[str] = []
    try:
        with captured_output(lines):
            model = pin.buildModelFromXML(
                etree.tostring(root, encoding="unicode"), pin.JointModelFreeFlyer()
            )
    except (RuntimeError, ValueError) as exc:
        reason = "; ".join(lines) or " ".join(str(exc).split())
        raise ModelError(f"{reader.path}: Pinocchio could not build the hull: {reason}") from None
    body = model.inertias[1]
    children = {joint.find("child").get("link") for joint in root.findall("joint")}
    hull = next(link for link in root.findall("link") if link.get("name") not in children)
    if not body.mass > 0.0:
        raise reader.fail(hull, "the hull has no mass: give its links an <inertial>")
    try:
        inertia = check_inertia(body.inertia)
    except InputError as exc:
        raise reader.fail(hull, f"the merged rigid body of the hull: {exc}") from None
    return float(body.mass), np.array(body.lever), inertia


def _added_mass(reader: UrdfReader, element: Any) -> tuple[np.ndarray, np.ndarray]:
    """M_A (6, 6) and the placement of its frame in B (4, 4)."""
    matrix = reader.numbers(element, element.text, 36, "added_mass").reshape(6, 6)
    try:
        checked = check_added_mass(matrix)
    except InputError as exc:
        raise reader.fail(element, str(exc)) from None
    return checked, _placement(reader, element, "origin_xyz", "origin_rpy")


def _damping(reader: UrdfReader, element: Any) -> tuple[np.ndarray, np.ndarray]:
    """D_l (6, 6) (``linear``: its diagonal, or all 36 entries) and D_q (6,)."""
    raw = element.get("linear")
    if raw is None:
        raise reader.fail(element, "missing attribute 'linear'")
    count = len(raw.split())
    if count not in (6, 36):
        raise reader.fail(
            element, f"attribute linear: expected 6 numbers (the diagonal) or 36, got {count}: "
            f"{raw!r}",
        )
    values = reader.numbers(element, raw, count, "attribute linear")
    linear = np.diag(values) if count == 6 else values.reshape(6, 6)
    try:
        return (
            check_damping_linear(linear),
            check_damping_quadratic(_numbers(reader, element, "quadratic", 6)),
        )
    except InputError as exc:
        raise reader.fail(element, str(exc)) from None


def _thrusters(reader: UrdfReader, elements: list[Any]) -> tuple[Thruster, ...]:
    """The ``<thruster>`` elements, in the file's order, each a checked Thruster."""
    thrusters: list[Thruster] = []
    first: dict[str, Any] = {}
    for element in elements:
        name = element.get("name")
        if not name:
            raise reader.fail(element, "missing attribute 'name'")
        if name in first:
            raise reader.fail(
                element, f"second thruster named {name!r} (first at line {first[name].sourceline})"
            )
        first[name] = element
        model = element.get("model", "ideal")
        fields: dict[str, Any] = {"name": name, "model": model}
        for attribute in ("xyz", "direction", "min", "max"):
            count = 3 if attribute in ("xyz", "direction") else 1
            values = _numbers(reader, element, attribute, count)
            fields[_THRUSTER_FIELDS.get(attribute, attribute)] = (
                values if count == 3 else float(values[0])
            )
        fields["deadband"] = reader.number(element, "deadband", default=0.0)
        for other, parameters in MODEL_PARAMETERS.items():
            for parameter in parameters:
                if other == model:
                    fields[parameter] = reader.number(element, parameter)
                elif element.get(parameter) is not None:
                    raise reader.fail(
                        element, f"attribute {parameter}={element.get(parameter)!r} belongs to "
                        f"model {other!r}, not to model {model!r}",
                    )
        try:
            thrusters.append(Thruster(**fields))
        except InputError as exc:
            raise reader.fail(element, str(exc)) from None
    return tuple(thrusters)


def _passive(reader: UrdfReader, element: Any) -> tuple[str, ...]:
    """The DOF names of ``<passive dofs>``."""
    raw = element.get("dofs")
    if raw is None:
        raise reader.fail(element, "missing attribute 'dofs'")
    try:
        return check_passive(raw.split())
    except InputError as exc:
        raise reader.fail(element, str(exc)) from None
