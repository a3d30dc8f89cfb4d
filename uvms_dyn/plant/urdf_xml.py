"""A URDF file's XML, read and checked before Pinocchio sees it: file:line messages.

:func:`parse_xml` reads the file with lxml (for line numbers); a :class:`UrdfReader` reads
its attributes and texts, each bad one a :class:`~uvms_dyn.errors.ModelError` (or a
:class:`~uvms_dyn.errors.UvmsWarning`) naming the file, line, element and value. The arm's
reader (:mod:`uvms_dyn.plant.urdf`), the vehicle's (:mod:`uvms_dyn.plant.vehicle_urdf`) and
the MuJoCo check (:mod:`uvms_dyn.testing.against_mujoco`) read their files through it; the
models are built from the checked text by :mod:`uvms_dyn.plant.urdf_model`.

* **Check** (:func:`check_standard`) every number and name urdfdom would read (origins,
  inertials, geometry, axes, limits, ...), so that a bad value is a
  :class:`~uvms_dyn.errors.ModelError` naming the file, line, element and value.
  (urdfdom itself prints ``Error:`` lines on the process's stderr and drops the
  element: an unparsable ``<box size="abc">`` would silently lose a collision body.)
* Inertias (:func:`link_masses`): an inertia no rigid body can have (a principal moment
  below zero, moments breaking the triangle inequality I1 + I2 ≥ I3, or a non-zero
  inertia without mass, which is then ignored) is a warning naming the link and the
  moments; links without mass (frames) are fine, on fixed joints (Pinocchio merges them
  into their parent body) and between the axes of a multi-axis joint. Masses in [kg],
  moments in [kg m²].
* Extension elements (the underwater data that urdfdom ignores: the arm's in
  :mod:`uvms_dyn.plant.urdf`, a vehicle's in :mod:`uvms_dyn.plant.vehicle_urdf`) are declared
  as an :data:`ExtensionSchema` and checked against it by :func:`check_extension`.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree

from uvms_dyn.errors import ModelError, UvmsWarning, did_you_mean

#: A decimal number as urdfdom reads one (no nan, inf, hex or digit separators).
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")

#: Joint types of the URDF format.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")

#: Standard elements: attribute → (count of numbers, smallest value or None, required).
_ATTRIBUTES: dict[str, dict[str, tuple[int, float | None, bool]]] = {
    "origin": {"xyz": (3, None, False), "rpy": (3, None, False)},
    "mass": {"value": (1, 0.0, True)},
    "inertia": {k: (1, None, True) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")},
    "box": {"size": (3, 0.0, True)},
    "cylinder": {"radius": (1, 0.0, True), "length": (1, 0.0, True)},
    "sphere": {"radius": (1, 0.0, True)},
    "capsule": {"radius": (1, 0.0, True), "length": (1, 0.0, True)},
    "mesh": {"scale": (3, None, False)},
    "color": {"rgba": (4, 0.0, True)},
    "axis": {"xyz": (3, None, False)},
    "limit": {
        "lower": (1, None, False),
        "upper": (1, None, False),
        "effort": (1, 0.0, False),
        "velocity": (1, 0.0, False),
    },
    "dynamics": {"damping": (1, None, False), "friction": (1, None, False)},
    "safety_controller": {
        "soft_lower_limit": (1, None, False),
        "soft_upper_limit": (1, None, False),
        "k_position": (1, None, False),
        "k_velocity": (1, None, False),
    },
    "calibration": {"rising": (1, None, False), "falling": (1, None, False)},
    "mimic": {"multiplier": (1, None, False), "offset": (1, None, False)},
}
#: Where each standard element is read (parent tag → children checked with _ATTRIBUTES).
_CHILDREN = {
    "link": ("inertial", "visual", "collision"),
    "inertial": ("origin", "mass", "inertia"),
    "visual": ("origin", "geometry", "material"),
    "collision": ("origin", "geometry"),
    "geometry": ("box", "cylinder", "sphere", "capsule", "mesh"),
    "material": ("color",),
    "joint": ("origin", "axis", "limit", "dynamics", "safety_controller", "calibration", "mimic"),
}


class UrdfReader:
    """Reads attributes and texts of one URDF file, with file:line error messages.

    Args:
        path: The URDF file (named in every message).
    """

    def __init__(self, path: Path):
        self.path = path

    def where(self, element: Any) -> str:
        """``FILE:LINE: <tag key="...">`` of an element."""
        tag = element.tag
        key = next(
            (f' {k}="{element.get(k)}"' for k in ("link", "joint", "name") if element.get(k)), ""
        )
        return f"{self.path}:{element.sourceline}: <{tag}{key}>"

    def fail(self, element: Any, message: str) -> ModelError:
        """The ModelError of ``message`` at ``element``."""
        return ModelError(f"{self.where(element)}: {message}")

    def warn(self, element: Any, message: str) -> None:
        """A :class:`~uvms_dyn.errors.UvmsWarning` of ``message`` at ``element``."""
        warnings.warn(f"{self.where(element)}: {message}", UvmsWarning, stacklevel=2)

    def child(self, element: Any, tag: str, required: bool = True) -> Any:
        """The first child ``tag`` of ``element`` (None when absent and not ``required``)."""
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
        """A finite number attribute (``default`` when absent; required when None)."""
        raw = element.get(attribute)
        if raw is None:
            if default is None:
                raise self.fail(element, f"missing attribute {attribute!r}")
            return default
        if not _NUMBER.fullmatch(raw.strip()):
            raise self.fail(element, f"attribute {attribute}={raw!r} is not a number")
        value = float(raw)
        if not np.isfinite(value):
            raise self.fail(element, f"attribute {attribute}={raw!r} is not finite")
        if minimum is not None and (value < minimum or (strict and value == minimum)):
            relation = ">" if strict else ">="
            raise self.fail(
                element, f"attribute {attribute}={raw!r} must be {relation} {minimum:g}"
            )
        return value

    def numbers(self, element: Any, text: str | None, count: int, what: str) -> np.ndarray:
        """Exactly ``count`` finite numbers separated by white space, shape (count,)."""
        fields = (text or "").split()
        if len(fields) != count:
            raise self.fail(
                element, f"{what}: expected {count} numbers, got {len(fields)}: {text!r}"
            )
        if not all(_NUMBER.fullmatch(x) for x in fields):
            raise self.fail(element, f"{what}: non-numeric entry in {text!r}")
        values = np.array([float(x) for x in fields])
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


#: Extension elements: tag → (attribute → how many numbers it holds, or its valid names, or
#: () for a value checked where it is read; the valid children).
ExtensionSchema = dict[str, tuple[dict[str, int | tuple[str, ...]], tuple[str, ...]]]


def check_extension(
    reader: UrdfReader, element: Any, schema: ExtensionSchema, repeatable: tuple[str, ...] = ()
) -> None:
    """An extension element against ``schema``, its children recursively.

    Args:
        reader: The file's reader (for the messages).
        element: The element; its tag is a key of ``schema``.
        schema: The extension's declaration.
        repeatable: Child tags that may appear more than once (every other child at most once).

    Raises:
        ModelError: an unknown attribute or child (with the closest valid name), a child given
            twice, a value outside its choices, an attribute that should hold numbers and
            does not.
    """
    attributes, children = schema[element.tag]
    for attribute, raw in element.attrib.items():
        if attribute not in attributes:
            hint = did_you_mean(attribute, attributes)
            raise reader.fail(
                element, f"unknown attribute {attribute!r}{hint}; valid: {sorted(attributes)}"
            )
        choices = attributes[attribute]
        if choices == 1:
            reader.number(element, attribute)
        elif isinstance(choices, int):
            reader.numbers(element, raw, choices, f"attribute {attribute}")
        elif choices and raw not in choices:
            hint = did_you_mean(raw, choices)
            raise reader.fail(
                element, f"{attribute}={raw!r}{hint}; expected one of {list(choices)}"
            )
    seen: dict[str, Any] = {}
    for child in element:
        if not isinstance(child.tag, str):  # comments and processing instructions
            continue
        if child.tag not in children:
            hint = did_you_mean(child.tag, children)
            raise reader.fail(
                child, f"unknown element <{child.tag}> in <{element.tag}>{hint}; "
                f"valid: {list(children)}",
            )
        if child.tag in seen and child.tag not in repeatable:
            raise reader.fail(
                child, f"second <{child.tag}> (first at line {seen[child.tag].sourceline})"
            )
        seen.setdefault(child.tag, child)
        check_extension(reader, child, schema, repeatable)


def parse_xml(path: Path) -> Any:
    """The ``<robot>`` element of a URDF file (lxml, with line numbers).

    Raises:
        ModelError: missing or unreadable file, malformed XML, another root element.
    """
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path}")
    try:
        root = etree.parse(str(path), etree.XMLParser(resolve_entities=False)).getroot()
    except etree.XMLSyntaxError as exc:
        line = exc.lineno if exc.lineno is not None else "?"
        raise ModelError(f"{path}:{line}: malformed XML: {exc.msg}") from None
    except OSError as exc:
        raise ModelError(f"{path}: cannot read the URDF: {exc}") from None
    if root.tag != "robot":
        raise ModelError(
            f"{path}:{root.sourceline}: root element is <{root.tag}>, expected <robot>"
        )
    return root


def _check_element(reader: UrdfReader, element: Any) -> None:
    """The numbers of one standard element (see ``_ATTRIBUTES``)."""
    for attribute, (count, minimum, required) in _ATTRIBUTES[element.tag].items():
        raw = element.get(attribute)
        if raw is None:
            if required:
                raise reader.fail(element, f"missing attribute {attribute!r}")
            continue
        values = reader.numbers(element, raw, count, f"attribute {attribute}")
        if minimum is not None and np.any(values < minimum):
            raise reader.fail(element, f"attribute {attribute}={raw!r} must be >= {minimum:g}")


def _check_children(reader: UrdfReader, element: Any) -> None:
    for tag in _CHILDREN[element.tag]:
        for child in element.findall(tag):
            if child.tag in _ATTRIBUTES:
                _check_element(reader, child)
            if child.tag in _CHILDREN:
                _check_children(reader, child)
    if element.tag == "geometry":
        shapes = [c for c in element if isinstance(c.tag, str)]
        if len(shapes) != 1 or shapes[0].tag not in _CHILDREN["geometry"]:
            found = [c.tag for c in shapes]
            raise reader.fail(
                element, f"expected one of <box>, <cylinder>, <sphere>, <mesh>; found {found}"
            )
        if shapes[0].tag == "mesh" and not shapes[0].get("filename"):
            raise reader.fail(shapes[0], "missing attribute 'filename'")


def _named(reader: UrdfReader, root: Any, tag: str) -> dict[str, Any]:
    found: dict[str, Any] = {}
    for element in root.findall(tag):
        name = element.get("name")
        if not name:
            raise reader.fail(element, "missing attribute 'name'")
        if name in found:
            raise reader.fail(
                element, f"second <{tag}> named {name!r} (first at line {found[name].sourceline})"
            )
        found[name] = element
    return found


def check_standard(reader: UrdfReader, root: Any) -> None:
    """Check every standard element urdfdom reads (module docstring, step 1).

    Raises:
        ModelError: a missing, non-numeric or out-of-range value, an unknown joint type,
            a joint naming a link that does not exist, a link with two parent joints, not
            one root link, a loop of joints, a zero joint axis.
    """
    links = _named(reader, root, "link")
    for link in links.values():
        _check_children(reader, link)
    parents: dict[str, Any] = {}
    for joint in _named(reader, root, "joint").values():
        kind = joint.get("type")
        if kind not in JOINT_TYPES:
            raise reader.fail(joint, f"type={kind!r}; expected one of {list(JOINT_TYPES)}")
        _check_children(reader, joint)
        for end in ("parent", "child"):
            element = reader.child(joint, end)
            if element.get("link") not in links:
                raise reader.fail(
                    element, f"link={element.get('link')!r} is not a <link> of this robot"
                )
        child = joint.find("child").get("link")
        if child in parents:
            raise reader.fail(
                joint, f"link {child!r} is the child of a second joint (first: "
                f"{parents[child].get('name')!r} at line {parents[child].sourceline})",
            )
        parents[child] = joint
        axis = joint.find("axis")
        if kind in ("revolute", "continuous", "prismatic") and axis is not None:
            xyz = reader.numbers(axis, axis.get("xyz", "1 0 0"), 3, "attribute xyz")
            if not np.linalg.norm(xyz) > 1e-12:
                raise reader.fail(axis, f"joint axis xyz={axis.get('xyz')!r} has no direction")
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint") is None:
            raise reader.fail(mimic, "missing attribute 'joint'")
    _check_tree(reader, root, links, parents)


def _check_tree(
    reader: UrdfReader, root: Any, links: dict[str, Any], parents: dict[str, Any]
) -> None:
    """One root link, and every link reached from it (no loop of joints)."""
    if not links:
        raise reader.fail(root, "the robot has no <link> elements")
    roots = [name for name in links if name not in parents]
    if len(roots) != 1:
        found = "no root link (the joints form a loop)" if not roots else f"root links {roots}"
        raise reader.fail(root, f"expected one root link, found {found}")
    children: dict[str, list[str]] = {}
    for child, joint in parents.items():
        children.setdefault(joint.find("parent").get("link"), []).append(child)
    reached, todo = set(), [roots[0]]
    while todo:
        link = todo.pop()
        reached.add(link)
        todo += [c for c in children.get(link, ()) if c not in reached]
    if len(reached) != len(links):
        lost = [name for name in links if name not in reached]
        raise reader.fail(
            parents[lost[0]],
            f"links {lost} are not connected to the root link {roots[0]!r} (their joints "
            "form a loop)",
        )


def link_masses(reader: UrdfReader, root: Any) -> dict[str, float]:
    """Every link's mass [kg]; a warning for each inertia no rigid body can have.

    Links without ``<inertial>`` have mass 0 (frames). The inertia of a link without mass
    is set to zero in ``root`` (a body without mass has none; MuJoCo ignores it too).
    """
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
        ixx, ixy, ixz, iyy, iyz, izz = (reader.number(inertia, k) for k in names)
        matrix = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        if not matrix.any():
            continue
        moments = np.linalg.eigvalsh(matrix)
        scale = abs(moments).max()
        shown = np.array2string(moments, precision=6)
        where = f'link "{link.get("name")}"'
        if mass == 0.0:
            reader.warn(
                inertia, f"{where}: zero mass with a non-zero inertia (moments {shown} kg m^2); "
                "the inertia is ignored",
            )
            for name in names:
                inertia.set(name, "0")
        elif moments[0] < -1e-9 * scale:
            reader.warn(
                inertia,
                f"{where}: inertia matrix is not positive semi-definite (principal moments "
                f"{shown} kg m^2); no physical body has it",
            )
        elif moments[0] + moments[1] < moments[2] - 1e-9 * scale:
            reader.warn(
                inertia,
                f"{where}: principal moments {shown} kg m^2 violate the triangle inequality "
                "I1 + I2 >= I3 (no physical body has them)",
            )
    return masses
