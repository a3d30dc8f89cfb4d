"""The standard part of a checked URDF: normalised, then built into Pinocchio's models.

:func:`~uvms_dyn.plant.urdf.load_arm` reads and checks the file first
(:mod:`uvms_dyn.plant.urdf_xml`: :func:`~uvms_dyn.plant.urdf_xml.parse_xml` with a
:class:`~uvms_dyn.plant.urdf_xml.UrdfReader` for the file:line messages, then
:func:`~uvms_dyn.plant.urdf_xml.check_standard`), then calls two steps in turn:

1. **Normalise** (:func:`normalise`) what a careful user would accept, each with a
   :class:`~uvms_dyn.errors.UvmsWarning` where it changes the meaning:

   * ``continuous`` joints become revolute joints without limits (±inf). The plant
     integrates joint angles (nq = nv everywhere: one angle per joint, no
     cos/sin pair), so an unbounded revolute joint is exactly a continuous one; the
     angle maps, the divergence margins and the viewers treat ±inf limits as "none".
     No warning: nothing is lost.
   * ``lower == upper`` limits (URDF writers' "no limit") become ±inf, with a warning.
   * ``revolute``/``prismatic`` joints without ``<limit>`` get ±inf limits and no
     effort or velocity limit, with a warning.
   * ``floating`` joints are mounted fixed (the arm's base is the world frame; a
     vehicle's own motion is not modelled), with a warning; ``planar`` joints are an error.
   * a ``<robot>`` without a name gets the file's stem, with a warning.
   * ``mimic`` joints move independently (each one is actuated), with a warning.
   * mesh file names are resolved (``package://`` in the package folders, relative ones
     from the URDF's folder); a mesh file that does not exist is left out, with a warning.
2. **Build** (:func:`build_models`) the models with Pinocchio from the normalised text, with
   the process's stderr captured: anything urdfdom reports as an error becomes the reason
   of one one-line ModelError.

A joint that moves nothing (no mass, inertia or hydrodynamic envelope in all it carries) is
an error naming the joint and its links (:func:`check_moving_bodies`, on the built model).
:func:`captured_output` (what C++ code prints on the process's stderr, caught) serves the
vehicle reader (:mod:`uvms_dyn.plant.vehicle_urdf`) and the MuJoCo check too.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree

from uvms_dyn.errors import ModelError
from uvms_dyn.plant.urdf_xml import UrdfReader

#: Placeholder limits written for an unbounded joint (Pinocchio's limits are set to ±inf after).
_UNBOUNDED = ("-1", "1")


@dataclass(frozen=True)
class Normalised:
    """A URDF's text as Pinocchio reads it, and the joints whose limits are ±inf.

    Attributes:
        xml: The normalised URDF text.
        unbounded: Names of the joints without position limits (±inf).
        continuous: Names of those that were ``continuous`` joints in the file.
    """

    xml: str
    unbounded: tuple[str, ...]
    continuous: tuple[str, ...]


def _unbounded_limit(joint: Any) -> None:
    """Give ``joint`` placeholder position limits (set to ±inf once Pinocchio has built it)."""
    limit = joint.find("limit")
    if limit is None:
        limit = etree.SubElement(joint, "limit")
    limit.set("lower", _UNBOUNDED[0])
    limit.set("upper", _UNBOUNDED[1])
    for attribute in ("effort", "velocity"):
        if limit.get(attribute) is None:
            limit.set(attribute, "0")


def mesh_file(filename: str, folder: Path, package_dirs: list[str]) -> Path | None:
    """The file a mesh's ``filename`` names, or None when there is none.

    ``package://PKG/PATH`` is searched in every package folder (``DIR/PKG/PATH``),
    ``file://PATH`` and absolute paths are taken as they are, relative ones from ``folder``.
    """
    if filename.startswith("package://"):
        relative = filename.removeprefix("package://")
        candidates = [Path(d) / relative for d in package_dirs]
    elif filename.startswith("file://"):
        candidates = [Path(filename.removeprefix("file://"))]
    else:
        candidates = [folder / filename]
    return next((c.resolve() for c in candidates if c.is_file()), None)


def normalise(reader: UrdfReader, root: Any, package_dirs: list[str]) -> Normalised:
    """Rewrite what a careful user would accept into what urdfdom reads (module docstring).

    ``root`` is changed in place (line numbers stay those of the file). Mesh file names
    become absolute paths; a visual or collision whose mesh file does not exist is left
    out with a warning (a collision mesh left out takes the link's hydrodynamic envelope
    with it).

    Raises:
        ModelError: a planar joint, or limits with lower > upper.
    """
    if not root.get("name"):
        reader.warn(root, f"the robot has no name; named {reader.path.stem!r} after the file")
        root.set("name", reader.path.stem)
    unbounded, continuous = [], []
    for joint in root.findall("joint"):
        name, kind = joint.get("name"), joint.get("type")
        if kind == "planar":
            raise reader.fail(
                joint,
                "planar joints (3 DOF) are not supported; make it fixed, or two prismatic "
                "joints and a revolute one",
            )
        if kind == "floating":
            reader.warn(
                joint,
                "floating joint mounted fixed: the arm's base is the world frame (the "
                "vehicle's own motion is not modelled)",
            )
            joint.set("type", "fixed")
            continue
        if joint.find("mimic") is not None:
            reader.warn(joint, "mimic joint moves independently (it gets its own actuator)")
        if kind == "continuous":
            joint.set("type", "revolute")
            _unbounded_limit(joint)
            unbounded.append(name)
            continuous.append(name)
        elif kind in ("revolute", "prismatic"):
            limit = joint.find("limit")
            if limit is None:
                reader.warn(joint, "no <limit>: position unbounded, no effort or velocity limit")
                _unbounded_limit(joint)
                unbounded.append(name)
                continue
            lower = reader.number(limit, "lower", default=0.0)
            upper = reader.number(limit, "upper", default=0.0)
            if lower > upper:
                raise reader.fail(limit, f"limits lower={lower:g} > upper={upper:g}")
            if lower == upper:
                reader.warn(limit, f"lower = upper = {lower:g}: read as no position limit")
                _unbounded_limit(joint)
                unbounded.append(name)
    for link in root.findall("link"):
        for element in [*link.findall("visual"), *link.findall("collision")]:
            mesh = element.find("geometry/mesh")
            if mesh is None:
                continue
            found = mesh_file(mesh.get("filename"), reader.path.parent, package_dirs)
            if found is None:
                reader.warn(
                    mesh,
                    f"mesh file {mesh.get('filename')!r} not found (package folders "
                    f"{package_dirs}); this <{element.tag}> is left out",
                )
                link.remove(element)
            else:
                mesh.set("filename", str(found))
    return Normalised(etree.tostring(root, encoding="unicode"), tuple(unbounded), tuple(continuous))


@contextlib.contextmanager
def captured_output(lines: list[str], descriptors: tuple[int, ...] = (2,)) -> Iterator[None]:
    """Capture what C++ code prints on the process's stderr (file descriptor 2) into ``lines``.

    Args:
        lines: Filled with the printed lines when the block ends, also when it raises.
        descriptors: The file descriptors to capture (2: stderr; 1: stdout).
    """
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in descriptors]
    try:
        with tempfile.TemporaryFile() as sink:
            for fd in descriptors:
                os.dup2(sink.fileno(), fd)
            try:
                yield
            finally:
                for fd, copy in zip(descriptors, saved, strict=True):
                    os.dup2(copy, fd)
                sink.seek(0)
                lines.extend(sink.read().decode("utf-8", "replace").splitlines())
    finally:
        for copy in saved:
            os.close(copy)


def _urdfdom_errors(lines: list[str]) -> list[str]:
    """The error messages urdfdom printed, without the lines naming its own sources."""
    return [
        " ".join(line.split(":", 1)[1].split())
        for line in lines
        if line.strip().startswith("Error:")
    ]


def _reason(exc: Exception) -> str:
    """An exception's message in one line, without the C++ source location coal puts first."""
    text = " ".join(str(exc).split())
    return text.split(" message: ", 1)[-1]


def build_models(
    reader: UrdfReader, normalised: Normalised, package_dirs: list[str]
) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel]:
    """Pinocchio's model, collision and visual geometry of the normalised URDF.

    Unbounded joints get limits ±inf.

    Raises:
        ModelError: urdfdom or Pinocchio reject the file (urdfdom's reason in one line).
    """
    lines: list[str] = []
    try:
        with captured_output(lines):
            model = pin.buildModelFromXML(normalised.xml)
            geometry = [
                pin.buildGeomFromUrdfString(model, normalised.xml, kind, package_dirs=package_dirs)
                for kind in (pin.GeometryType.COLLISION, pin.GeometryType.VISUAL)
            ]
    except (RuntimeError, ValueError, OSError) as exc:
        reason = "; ".join(_urdfdom_errors(lines)) or _reason(exc)
        raise ModelError(f"{reader.path}: Pinocchio could not build the model: {reason}") from None
    errors = _urdfdom_errors(lines)
    if errors:
        raise ModelError(f"{reader.path}: urdfdom rejected the file: {'; '.join(errors)}")
    for name in normalised.unbounded:
        index = model.joints[model.getJointId(name)].idx_q
        model.lowerPositionLimit[index] = -np.inf
        model.upperPositionLimit[index] = np.inf
    return model, geometry[0], geometry[1]


def check_moving_bodies(reader: UrdfReader, model: pin.Model, wetted: set[int]) -> None:
    """Every joint moves something: mass or inertia in its subtree, or a wetted link.

    A body of zero mass in the middle of a chain is fine (the "virtual" links between the
    axes of a multi-axis joint); a joint whose whole subtree has no mass, no inertia and no
    hydrodynamic link would make the mass matrix singular.

    Args:
        reader: The URDF's reader (for the file name).
        model: The rigid-body model.
        wetted: Ids of the joints that carry a hydrodynamic link (added mass).

    Raises:
        ModelError: a joint that moves nothing (the message names it and its links).
    """
    for joint_id in range(1, model.njoints):
        subtree = list(model.subtrees[joint_id])
        inertias = [model.inertias[j] for j in subtree]
        if any(i.mass > 0.0 or np.any(i.inertia != 0.0) for i in inertias) or wetted & set(subtree):
            continue
        links = [
            frame.name
            for frame in model.frames
            if frame.type == pin.FrameType.BODY and frame.parentJoint in subtree
        ]
        raise ModelError(
            f"{reader.path}: joint {model.names[joint_id]!r} moves no mass: its links {links} "
            "have no mass, no inertia and no collision geometry; give one of them an "
            "<inertial> with a mass"
        )
