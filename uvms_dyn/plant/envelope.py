"""Hydrodynamic parameters of any arm, derived from its collision geometry.

For a URDF without ``<hydrodynamics>`` elements, :func:`derive_link_hydro`
gives every moving link with collision geometry a :class:`LinkHydro`:

* the displaced volume V, its centroid (the centre of buoyancy) and its second
  moment of volume, from every collision geometry of the link: boxes,
  cylinders, capsules, spheres and ellipsoids analytically, meshes with
  trimesh on the triangles Pinocchio loaded (closed meshes as they are, open
  ones through their convex hull); the collision geometry is taken to be the
  sealed, displaced volume;
* an equivalent cylinder envelope for added mass and drag: its axis is the
  principal axis of least second moment (the long axis), its length L the
  extent of the geometry along that axis, its radius r = √(V/(πL)) (same
  volume), its frame H at the middle of that extent on the axis through the
  volume centroid, with x along the axis;
* default coefficients: strip added mass (C_a = 1, prolate-spheroid axial
  term), the default drag of :mod:`uvms_dyn.plant.hydro` (``DRAG_STRIPS``
  strips, ``CD_NORMAL``, ``CD_AXIAL``), and a linear damping equal to the
  quadratic drag linearised at 0.01 m/s (0.01 rad/s for rotation), which is
  the small low-speed term of the shipped arm.

Links fixed to the base are skipped (the vehicle's hydrodynamics are not
modelled), as are links without collision geometry.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from uvms_dyn.errors import ModelError
from uvms_dyn.plant.hydro import (
    CD_AXIAL,
    CD_NORMAL,
    DRAG_STRIPS,
    LinkHydro,
    axial_drag_coefficient,
    cross_flow_coefficient,
    strip_added_mass,
)
from uvms_dyn.plant.water import Water

logger = logging.getLogger(__name__)

#: Speed [m/s] (and rate [rad/s]) at which the linear damping equals the quadratic drag.
LINEARISATION_SPEED = 0.01


@dataclass(frozen=True)
class Solid:
    """Volume properties of one collision geometry, in its joint frame.

    Attributes:
        volume: V [m³].
        centroid: Volume centroid [m], shape (3,).
        second_moment: ∫(|r|²I − r rᵀ) dV about the centroid [m⁵], shape (3, 3).
        points: Points whose convex hull is the geometry (meshes), shape (k, 3), or None.
        rotation: Orientation of the primitive's own frame in the joint frame, shape (3, 3).
        kind: Primitive name (``box``, ``cylinder``, ...) or ``mesh``.
        size: Primitive dimensions (half sides, radius, half length, radii), shape (3,).
    """

    volume: float
    centroid: np.ndarray
    second_moment: np.ndarray
    points: np.ndarray | None
    rotation: np.ndarray
    kind: str
    size: np.ndarray

    def support(self, direction: np.ndarray) -> float:
        """Half extent of the geometry along the unit ``direction`` about its centroid [m]."""
        local = self.rotation.T @ direction
        if self.kind == "mesh":
            projections = (self.points - self.centroid) @ direction
            return float(max(projections.max(), -projections.min()))
        if self.kind == "box":
            return float(np.abs(local) @ self.size)
        if self.kind == "ellipsoid":
            return float(np.linalg.norm(local * self.size))
        radius, half = self.size[0], self.size[1]
        along = abs(local[2])
        if self.kind == "cylinder":
            return float(half * along + radius * np.sqrt(max(0.0, 1.0 - along**2)))
        return float(half * along + radius)  # capsule and sphere (half = 0)


def _primitive(kind: str, size: np.ndarray, placement: pin.SE3) -> Solid:
    """Volume and second moment of a primitive about its centre, moved to the joint frame."""
    if kind == "box":
        a, b, c = size
        volume = 8.0 * a * b * c
        local = volume / 3.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    elif kind == "ellipsoid":
        a, b, c = size
        volume = 4.0 / 3.0 * np.pi * a * b * c
        local = volume / 5.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    else:
        radius, half = size[0], size[1]
        length = 2.0 * half
        cylinder = np.pi * radius**2 * length
        axial = cylinder * radius**2 / 2.0
        transverse = cylinder * (radius**2 / 4.0 + length**2 / 12.0)
        if kind in ("capsule", "sphere"):
            ball = 4.0 / 3.0 * np.pi * radius**3
            axial += ball * 2.0 / 5.0 * radius**2
            # two hemispheres whose flat faces sit at ±L/2 (centroids 3r/8 further out)
            transverse += ball * (
                2.0 / 5.0 * radius**2 + length**2 / 4.0 + 3.0 * length * radius / 8.0
            )
            cylinder += ball
        volume = cylinder
        local = np.diag([transverse, transverse, axial])
    rotation = placement.rotation
    return Solid(
        volume,
        placement.translation.copy(),
        rotation @ local @ rotation.T,
        None,
        rotation.copy(),
        kind,
        np.asarray(size, dtype=float),
    )


def _mesh(geometry: Any, placement: pin.SE3, where: str) -> Solid:
    """Volume properties of a coal BVH mesh (the triangles Pinocchio loaded, already scaled)."""
    import trimesh  # heavy; only meshes need it

    vertices = np.asarray(geometry.vertices(), dtype=np.float64)
    triangles = [geometry.tri_indices(i) for i in range(geometry.num_tris)]
    faces = np.array([[t[0], t[1], t[2]] for t in triangles], dtype=np.int64)
    mesh = trimesh.Trimesh(vertices, faces, process=True)
    if not mesh.is_volume:
        logger.info("%s: collision mesh is not a closed volume; using its convex hull", where)
        mesh = mesh.convex_hull
    if not mesh.volume > 0.0:
        raise ModelError(f"{where}: collision mesh encloses no volume")
    rotation = placement.rotation
    centroid = placement.act(np.asarray(mesh.center_mass, dtype=float))
    second = (
        rotation @ np.asarray(mesh.moment_inertia, dtype=float) @ rotation.T
    )  # density 1 ⇒ volume moments
    points = np.array([placement.act(p) for p in np.asarray(mesh.vertices)])
    return Solid(float(mesh.volume), centroid, second, points, rotation.copy(), "mesh", np.zeros(3))


def _solid(geometry_object: pin.GeometryObject, where: str) -> Solid:
    geometry = geometry_object.geometry
    kind = type(geometry).__name__
    placement = geometry_object.placement
    if kind == "Box":
        return _primitive("box", np.asarray(geometry.halfSide, dtype=float), placement)
    if kind == "Cylinder":
        return _primitive(
            "cylinder", np.array([geometry.radius, geometry.halfLength, 0.0]), placement
        )
    if kind == "Capsule":
        return _primitive(
            "capsule", np.array([geometry.radius, geometry.halfLength, 0.0]), placement
        )
    if kind == "Sphere":
        return _primitive("sphere", np.array([geometry.radius, 0.0, 0.0]), placement)
    if kind == "Ellipsoid":
        return _primitive("ellipsoid", np.asarray(geometry.radii, dtype=float), placement)
    if kind.startswith("BVHModel"):
        return _mesh(geometry, placement, where)
    raise ModelError(
        f"{where}: collision geometry of type {kind} is not supported for the hydrodynamic "
        "envelope (box, cylinder, capsule, sphere, ellipsoid, mesh); add a <hydrodynamics> "
        "element for this link"
    )


def _combine(solids: list[Solid]) -> tuple[float, np.ndarray, np.ndarray]:
    """Total volume, centroid and second moment about it of several solids."""
    volume = float(sum(s.volume for s in solids))
    centroid = np.sum([s.volume * s.centroid for s in solids], axis=0) / volume
    second = np.zeros((3, 3))
    for s in solids:
        d = s.centroid - centroid
        second += s.second_moment + s.volume * (d @ d * np.eye(3) - np.outer(d, d))
    return volume, centroid, second


def _frame_with_x(axis: np.ndarray) -> np.ndarray:
    """A rotation whose first column is the unit ``axis``."""
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    y = np.cross(axis, helper)
    y /= np.linalg.norm(y)
    return np.column_stack([axis, y, np.cross(axis, y)])


def _linear_damping(density: float, radius: float, length: float) -> np.ndarray:
    """Quadratic drag of the envelope linearised at LINEARISATION_SPEED, diagonal in H."""
    per_length = cross_flow_coefficient(density, CD_NORMAL, radius)
    cross_flow = per_length * length
    axial = axial_drag_coefficient(density, CD_AXIAL, radius)
    rotation = per_length * length**4 / 32.0  # ∫ |s|³ ds over the length: L⁴/32
    return LINEARISATION_SPEED * np.array([axial, cross_flow, cross_flow, 0.0, rotation, rotation])


def _link_hydro(
    link: str, solids: list[Solid], joint_id: int, model: pin.Model, water: Water, mass: float
) -> LinkHydro:
    """The envelope and default coefficients of one link from the solids of its geometry."""
    volume, centroid, second = _combine(solids)
    if not volume > 0.0:
        raise ModelError(f"link {link!r}: collision geometry encloses no volume")
    _, vectors = np.linalg.eigh(second)
    axis = vectors[:, 0]
    offset = float(centroid @ axis)
    low = min(s.centroid @ axis - s.support(axis) for s in solids) - offset
    high = max(s.centroid @ axis + s.support(axis) for s in solids) - offset
    length = high - low
    if not length > 0.0:
        raise ModelError(f"link {link!r}: collision geometry has no extent")
    radius = float(np.sqrt(volume / (np.pi * length)))
    placement = np.eye(4)
    placement[:3, :3] = _frame_with_x(axis)
    placement[:3, 3] = centroid + 0.5 * (low + high) * axis
    x_axis = np.array([1.0, 0.0, 0.0])
    for array in (placement, x_axis, centroid):
        array.setflags(write=False)
    added = strip_added_mass(water.density, radius, length, x_axis)
    added.setflags(write=False)
    damping = _linear_damping(water.density, radius, length)
    damping.setflags(write=False)
    return LinkHydro(
        link=link,
        joint=model.names[joint_id],
        joint_id=joint_id,
        joint_M_hydro=placement,
        radius=radius,
        length=length,
        axis=x_axis,
        volume=volume,
        center_of_buoyancy=centroid,
        added_mass=added,
        drag_strips=DRAG_STRIPS,
        cd_normal=CD_NORMAL,
        cd_axial=CD_AXIAL,
        linear_damping=damping,
        link_mass=mass,
        source="geometry",
    )


def derive_link_hydro(
    model: pin.Model,
    collision_model: pin.GeometryModel,
    water: Water,
    masses: Mapping[str, float],
) -> tuple[LinkHydro, ...]:
    """Hydrodynamic links of an arm from its collision geometry (module docstring).

    Args:
        model: The arm's rigid-body model.
        collision_model: Its collision geometry (placements in the joint frames).
        water: Its density is that of the added mass and drag defaults.
        masses: Rigid mass per URDF link name [kg] (recorded on each link).

    Returns:
        One :class:`LinkHydro` per moving link with collision geometry, in
        the order the geometry appears (``source="geometry"``).

    Raises:
        ModelError: an unsupported geometry type, a geometry without volume or extent, or
            one too small or too large for the arithmetic of the envelope (the link named).
    """
    grouped: dict[str, list[pin.GeometryObject]] = {}
    for geometry_object in collision_model.geometryObjects:
        if geometry_object.parentJoint == 0:
            continue
        link = model.frames[geometry_object.parentFrame].name
        grouped.setdefault(link, []).append(geometry_object)
    links = []
    for link, objects in grouped.items():
        solids = [_solid(o, f"link {link!r} geometry {o.name!r}") for o in objects]
        joint_id, mass = int(objects[0].parentJoint), float(masses.get(link, 0.0))
        with np.errstate(divide="raise", over="raise", invalid="raise"):
            try:
                links.append(_link_hydro(link, solids, joint_id, model, water, mass))
            except FloatingPointError as exc:
                raise ModelError(
                    f"link {link!r}: collision geometry too small or too large for an "
                    f"envelope ({exc})"
                ) from None
    return tuple(links)
