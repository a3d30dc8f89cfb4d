"""A payload held at the claw: a point mass with its buoyancy, rigidly attached to one link.

The payload is a point P of mass m [kg] displacing a volume V [m³], fixed in the frame
of a body link of the arm (by default the child link of the arm's last joint, the claw).
It adds to the plant's data, not to its equations:

* its weight: a spatial inertia of mass m at P with no rotational inertia, added to the
  body of the joint that carries the link (Pinocchio's ``Model.appendBodyToJoint``), so
  that M_RB, C_RB q̇ and g contain J_Pᵀ m J_P and −J_Pᵀ m g;
* its buoyancy: an extra hydrodynamic link (:class:`~uvms_dyn.plant.hydro.LinkHydro`)
  with volume V and its centre of buoyancy at P, and no added mass or drag, so that b_B
  contains −J_Pᵀ ρgV ẑ.

:func:`payload_body` computes both from a Pinocchio model; the plant
(:class:`~uvms_dyn.plant.dynamics.Plant`) applies them to its own copy of the model and to
its link list, so the compiled kernels see the payload through the tables they already take.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from uvms_dyn.errors import InputError, ModelError
from uvms_dyn.plant.hydro import LinkHydro

PAYLOAD_LINK = "payload"
"""The name of the payload's buoyancy link in the plant's link list."""


@dataclass(frozen=True, eq=False)
class Payload:
    """A point mass with its buoyancy, rigidly held by one link.

    Attributes:
        mass: m [kg], >= 0.
        volume: Displaced volume V [m³], >= 0; the buoyancy ρgV acts at the same point.
        offset: The point P in the frame of ``link`` [m], read-only, shape (3,).
        link: The URDF link that holds it, a body of the arm's model; ``""`` for the child
            link of the arm's last joint (:func:`default_link`).

    Raises:
        InputError: a mass or volume that is not a finite number >= 0, or an offset that is
            not three finite numbers (the message names the field and the value).
    """

    mass: float = 0.0
    volume: float = 0.0
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    link: str = ""

    def __post_init__(self) -> None:
        for name in ("mass", "volume"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
                or value < 0.0
            ):
                raise InputError(f"payload {name}={value!r}, expected a finite number >= 0")
            object.__setattr__(self, name, float(value))
        try:
            offset = np.array(self.offset, dtype=float)
        except (TypeError, ValueError):
            offset = np.array([np.nan])
        if offset.shape != (3,) or not np.all(np.isfinite(offset)):
            raise InputError(f"payload offset={self.offset!r}, expected three finite numbers [m]")
        offset.setflags(write=False)
        object.__setattr__(self, "offset", offset)


class PayloadBody(NamedTuple):
    """What a payload adds to a model: a point inertia on a joint and a buoyancy link.

    Attributes:
        joint_id: The Pinocchio joint whose body holds the payload (1-based).
        point: P in that joint's frame [m], shape (3,).
        inertia: The point mass at P, about the joint origin, in the joint frame.
        buoyancy: The buoyancy link (:data:`PAYLOAD_LINK`): volume V at P, no added mass,
            no drag.
    """

    joint_id: int
    point: np.ndarray
    inertia: pin.Inertia
    buoyancy: LinkHydro


class _Frame(NamedTuple):
    joint_id: int
    placement: pin.SE3


def default_link(model: pin.Model) -> str:
    """The child link of the model's last joint (its first body frame).

    Raises:
        ModelError: the last joint carries no body frame.
    """
    last = model.njoints - 1
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint == last:
            return str(frame.name)
    raise ModelError(f"joint {model.names[last]!r} carries no link to hold a payload")


def body_links(model: pin.Model) -> list[str]:
    """Every link (body frame) of the model that moves with a joint, in frame order."""
    return [str(f.name) for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint > 0]


def _frame(model: pin.Model, link: str) -> _Frame:
    valid = body_links(model)
    if link not in valid:
        raise InputError(f"payload link {link!r} is not a moving link of the arm; links: {valid}")
    frame = model.frames[model.getFrameId(link, pin.FrameType.BODY)]
    return _Frame(int(frame.parentJoint), frame.placement)


def payload_body(model: pin.Model, payload: Payload) -> PayloadBody:
    """The payload's inertia and buoyancy link on ``model`` (which is not modified).

    Raises:
        InputError: ``payload.link`` is not a moving body of the model.
    """
    link = payload.link or default_link(model)
    frame = _frame(model, link)
    point = frame.placement.act(np.asarray(payload.offset, dtype=float))
    inertia = pin.Inertia(payload.mass, point, np.zeros((3, 3)))
    placement = np.eye(4)
    placement[:3, 3] = point
    buoyancy = LinkHydro(
        link=PAYLOAD_LINK,
        joint=str(model.names[frame.joint_id]),
        joint_id=frame.joint_id,
        joint_M_hydro=placement,
        radius=0.0,
        length=0.0,
        axis=np.array([1.0, 0.0, 0.0]),
        volume=payload.volume,
        center_of_buoyancy=point.copy(),
        added_mass=np.zeros((6, 6)),
        drag_strips=1,
        cd_normal=0.0,
        cd_axial=0.0,
        linear_damping=np.zeros(6),
        link_mass=payload.mass,
        source="payload",
    )
    return PayloadBody(frame.joint_id, point, inertia, buoyancy)
