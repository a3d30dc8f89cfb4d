"""The arm's meshcat scene: arm, ghost arm, vehicle or AUV, pool, current and force arrows, trails.

:class:`ArmScene` turns an :class:`~uvms_dyn.plant.arm.ArmModel` into meshcat
objects and a configuration into node transforms. Computing the transforms
(:meth:`ArmScene.poses`) needs only Pinocchio; drawing needs meshcat, imported
lazily. The same transforms drive the live view (sent to a server) and the
recorded playback (keyframes of a meshcat animation).

A fixed-base arm's world frame is its ``base_link``. An arm on a vehicle (a floating
base, :mod:`uvms_dyn.plant.system`) is one Pinocchio model whose configuration is
[vehicle pose, joint angles]: every transform comes from that system configuration, in
the run's world frame, so the vehicle and the arm move together.

Scene graph (all under ``/uvms``, world frame z up, [m]):

* ``arm/<joint>/<geometry>``: the URDF's visual geometry with its colours;
  node ``arm/<joint>`` is the placement of the joint frame in the world.
* ``ghost/<joint>/<geometry>``: the same moving geometry, translucent, at the
  desired joint angles (on the vehicle where it is, on a floating base).
* ``vehicle/<geometry>`` (floating base): what the vehicle's free flyer carries, its
  visual geometry (``<vehicle>/<name>``, its URDF's colours) and the arm's base; node
  ``vehicle`` is the vehicle's body frame in the world.
* ``auv`` (fixed base): a decorative vehicle hull above the mount (the mount itself,
  ``base_link``, is part of the URDF's visual geometry).
* ``pool``: the pool as faint edges and floor: on a fixed base the 8 × 5 × 5 m pool of
  the paper's Section 4, on a floating base the box the vehicle's origin must stay in.
* ``current``: an arrow along the water current, 2 m per (m/s).
* ``forces/<link>``: an arrow per hydrodynamic link at its hydro-frame
  origin, ``force_scale`` metres per newton (hidden until forces are given).
* ``trail/<k>``: pieces of the claw-tip path.
* ``vehicle_trail/<k>`` (floating base): pieces of the path of the vehicle's origin,
  drawn over everything (the origin lies inside the hull), from the dot
  ``vehicle_start`` (where the origin started) to the dot ``vehicle/origin`` (where it is).

A vehicle in dynamic positioning adds its thrust arrows (``vehicle/thrusters/…``) and its
set-point's ghost (``setpoint/…``): :class:`~uvms_dyn.viz.station.StationScene`.

Assumptions (decoration only, not in the paper): the AUV hull of a fixed base is a 1.8 m
long, 0.25 m radius cylinder resting on the mount, ending 0.1 m behind the neck axis so
that the raised arm clears it; the mount sits 1.5 m below the water surface, centred
across the pool, 3.2 m from the pool's rear wall. On a floating base the camera frames
the arm's base at the vehicle's start as it frames a fixed base (turned by the start's yaw).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from uvms_dyn.errors import InputError, ViewerError
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.plant.system import FREE_FLYER_Q
from uvms_dyn.validate import vector
from uvms_dyn.viz.backend import import_meshcat

ROOT = "/uvms"
POOL_SIZE = np.array([8.0, 5.0, 5.0])
POOL_CENTER = np.array([0.8, 0.0, -1.0])
AUV_HULL_CENTER = np.array([-1.0, 0.0, 0.48])
AUV_HULL_LENGTH = 1.8
AUV_HULL_RADIUS = 0.25
CURRENT_ARROW_ORIGIN = np.array([-0.6, 0.9, -1.2])
CURRENT_SCALE = 2.0
CAMERA_TARGET = np.array([0.8, 0.0, -0.3])
CAMERA_OFFSET = np.array([2.2, -3.6, 1.0])
CAMERA_FOV_DEG = 50.0

GHOST_COLOR = 0xD9F2FF
GHOST_OPACITY = 0.35
GHOST_INFLATE = 1.08
TRAIL_COLOR = 0xC0208A
VEHICLE_TRAIL_COLOR = 0x0B1E8C
FORCE_COLOR = 0x7030A0
CURRENT_COLOR = 0x00A896
AUV_COLOR = 0xB8BEC6
POOL_EDGE_COLOR = 0x4F6B80
POOL_FLOOR_COLOR = 0x8FA6B5
BACKGROUND_TOP = [0.80, 0.89, 0.93]
BACKGROUND_BOTTOM = [0.38, 0.50, 0.59]

#: Scene node of the vehicle's body frame (floating base).
VEHICLE_PATH = f"{ROOT}/vehicle"
#: Trail name → scene path of its pieces: the claw tip's, and the vehicle origin's.
TRAIL_ROOTS = {"tip": f"{ROOT}/trail", "vehicle": f"{ROOT}/vehicle_trail"}
#: Radius [m] of the dots at the start and the end of the vehicle's trail.
VEHICLE_DOT_RADIUS = 0.03

#: The transform of a hidden node: scaled to nothing at the world origin, shape (4, 4).
HIDDEN = np.diag([1e-6, 1e-6, 1e-6, 1.0])
HIDDEN.setflags(write=False)
_ARROW_SHAFT_RADIUS = 0.012
_ARROW_HEAD_RADIUS = 0.03
_ARROW_HEAD_LENGTH = 0.08
_Y_AXIS = np.array([0.0, 1.0, 0.0])
# meshcat cylinders lie along their local y; URDF/FCL cylinders along z.
_Z_TO_Y = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)


@dataclass(frozen=True)
class VisualShape:
    """One visual geometry of the arm (or of its vehicle), ready to become a meshcat object.

    Attributes:
        path: Scene path below the body node, e.g. ``"upper_arm_0"``.
        kind: ``"box"``, ``"cylinder"``, ``"sphere"`` or ``"mesh"``.
        size: Box edge lengths [m] (3,), or (radius, height) of a cylinder
            along the local meshcat y axis, or (radius,) of a sphere; empty for a mesh.
        mesh_file: Mesh file (``.stl``, ``.dae``, ``.obj``) or ``""``.
        local: Placement of the shape in its joint frame, with mesh scale and
            the cylinder axis correction folded in, shape (4, 4).
        color: RGB colour as 0xRRGGBB.
        opacity: 0 (invisible) .. 1 (opaque).
    """

    path: str
    kind: str
    size: tuple[float, ...]
    mesh_file: str
    local: np.ndarray
    color: int
    opacity: float


def rgb_to_hex(rgba: np.ndarray) -> int:
    """Colour (r, g, b[, a]) in [0, 1] → 0xRRGGBB."""
    r, g, b = (round(255 * float(np.clip(c, 0.0, 1.0))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _visual_shape(geometry_object: Any) -> VisualShape:
    geometry = geometry_object.geometry
    local = geometry_object.placement.homogeneous
    kind_name = type(geometry).__name__
    rgba = np.asarray(geometry_object.meshColor, dtype=float)
    common = {
        "path": geometry_object.name,
        "color": rgb_to_hex(rgba),
        "opacity": float(rgba[3]),
    }
    if kind_name == "Box":
        return VisualShape(kind="box", size=tuple(2.0 * geometry.halfSide), mesh_file="",
                           local=local, **common)
    if kind_name == "Cylinder":
        return VisualShape(kind="cylinder", size=(geometry.radius, 2.0 * geometry.halfLength),
                           mesh_file="", local=local @ _Z_TO_Y, **common)
    if kind_name == "Sphere":
        return VisualShape(kind="sphere", size=(geometry.radius,), mesh_file="", local=local,
                           **common)
    mesh_file = str(geometry_object.meshPath)
    if mesh_file.lower().endswith((".stl", ".dae", ".obj")):
        scaled = local @ np.diag([*np.asarray(geometry_object.meshScale, dtype=float), 1.0])
        return VisualShape(kind="mesh", size=(), mesh_file=mesh_file, local=scaled, **common)
    raise ViewerError(
        f"visual geometry {geometry_object.name!r}: cannot draw a {kind_name} "
        f"(mesh file {mesh_file!r}); supported: box, cylinder, sphere, .stl/.dae/.obj meshes"
    )


def arrow_transforms(origin: np.ndarray, vector_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Node transforms of an arrow's shaft and head.

    The shaft is a unit-height cylinder along local y centred at the origin,
    the head a cone of height ``_ARROW_HEAD_LENGTH`` centred at the origin.

    Args:
        origin: Arrow tail in the world [m], shape (3,).
        vector_m: Arrow from tail to tip in the world [m], shape (3,); an arrow
            shorter than 1 µm is hidden (scaled to nothing at the world origin).

    Returns:
        (shaft, head) homogeneous transforms, shape (4, 4) each.
    """
    length = float(np.linalg.norm(vector_m))
    if length < 1e-6:
        # Hidden at the world origin: the same transform whatever the origin,
        # so that a live view need not resend it.
        return HIDDEN.copy(), HIDDEN.copy()
    rotation = pin.Quaternion.FromTwoVectors(_Y_AXIS, vector_m / length).matrix()
    head_length = min(_ARROW_HEAD_LENGTH, 0.5 * length)
    shaft_length = length - head_length
    head_scale = head_length / _ARROW_HEAD_LENGTH
    shaft = np.eye(4)
    shaft[:3, :3] = rotation @ np.diag([1.0, shaft_length, 1.0])
    shaft[:3, 3] = origin + rotation @ np.array([0.0, 0.5 * shaft_length, 0.0])
    head = np.eye(4)
    head[:3, :3] = head_scale * rotation
    head[:3, 3] = origin + rotation @ np.array([0.0, shaft_length + 0.5 * head_length, 0.0])
    return shaft, head


def _translation(xyz: np.ndarray) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, 3] = xyz
    return matrix


def unit_pose(name: str, pose: Any) -> np.ndarray:
    """A pose [x y z [m], quaternion (x, y, z, w)], shape (7,), with its quaternion normalised.

    Raises:
        InputError: not 7 finite numbers, or a zero quaternion (``name`` in the message).
    """
    pose = vector(name, pose, FREE_FLYER_Q)
    norm = float(np.linalg.norm(pose[3:]))
    if norm < 1e-9:
        raise InputError(f"{name}: the quaternion (x, y, z, w) = {pose[3:].tolist()} has no "
                         "direction (norm 0)")
    return np.concatenate([pose[:3], pose[3:] / norm])


def pose_matrix(pose: np.ndarray) -> np.ndarray:
    """Homogeneous transform (4, 4) of a unit pose [x y z, qx qy qz qw], shape (7,)."""
    x, y, z, w = pose[3:]
    matrix = _translation(pose[:3])
    matrix[:3, :3] = pin.Quaternion(w, x, y, z).matrix()
    return matrix


class ArmScene:
    """The meshcat scene of one arm, fixed to the world or on a vehicle.

    Args:
        arm: The arm to draw (its ``visual_model`` gives shapes and colours): a fixed-base
            arm, or the system of an arm mounted on a vehicle (``arm.vehicle`` set).
        current: Water current velocity in the world frame [m/s], shape (3,);
            default: the current of the arm's water at t = 0.
        force_scale: Length of the per-link force arrows [m/N].
        tip_frame: Frame whose origin draws the trail; default ``"claw_tip"``
            when the arm has it, else the model's last frame.
        pool: The pool, low and high corners in the world [m], shape (2, 3); default: the
            paper's pool around a fixed base's mount, or :data:`POOL_SIZE` centred on the
            vehicle's start.
        vehicle_start: The vehicle's pose at t = 0 [x y z [m], quaternion (x, y, z, w)] in
            the world, shape (7,), where the camera looks (a floating base only); default:
            the world origin, level.

    Attributes:
        vehicle_joint: The vehicle's free-flyer joint id (1), or None on a fixed base.
        vehicle_start: The vehicle's start pose (quaternion normalised), shape (7,), or
            None on a fixed base.
        trails: The trails drawn, keys of :data:`TRAIL_ROOTS`: ``("tip",)``, and
            ``"vehicle"`` on a floating base.
        camera_target: The world point [m], shape (3,), the camera looks at (the
            viewer's origin).
        camera_offset: The camera's position relative to ``camera_target``, world
            frame [m], shape (3,).
        pool_center: The pool's centre in the world [m], shape (3,).
        pool_size: The pool's edge lengths along the world axes [m], shape (3,).
        current_origin: The current arrow's tail in the world [m], shape (3,).

    Raises:
        ViewerError: a visual geometry that cannot be drawn, or an unknown tip frame.
        InputError: a non-finite current, a non-positive force scale, a pool whose low
            corner is not below its high one, or a start pose on a fixed base.
    """

    def __init__(
        self,
        arm: ArmModel,
        current: np.ndarray | None = None,
        force_scale: float = 0.05,
        tip_frame: str | None = None,
        pool: np.ndarray | None = None,
        vehicle_start: np.ndarray | None = None,
    ):
        self.arm = arm
        self._model = arm.model
        self._data = arm.create_data()
        default_current = arm.water.current.velocity(0.0) if current is None else current
        self.current = vector("current", default_current, 3)
        if not (np.isfinite(force_scale) and force_scale > 0):
            raise InputError(f"force_scale: expected a finite number > 0 [m/N], got {force_scale}")
        self.force_scale = float(force_scale)
        names = [frame.name for frame in self._model.frames]
        if tip_frame is None:
            tip_frame = "claw_tip" if "claw_tip" in names else names[-1]
        if tip_frame not in names:
            raise ViewerError(f"tip frame {tip_frame!r} is not a frame of {arm.path}; "
                              f"frames: {names}")
        self.tip_frame = tip_frame
        self._tip_id = self._model.getFrameId(tip_frame)
        self.vehicle_joint = None if arm.vehicle is None else 1
        self._joint_count = self._model.nq - (0 if arm.vehicle is None else FREE_FLYER_Q)
        self.shapes: dict[int, list[VisualShape]] = {}
        for geometry_object in arm.visual_model.geometryObjects:
            self.shapes.setdefault(geometry_object.parentJoint, []).append(
                _visual_shape(geometry_object)
            )
        self.body_joints = sorted(self.shapes)
        self.moving_joints = [
            joint for joint in self.body_joints if joint > 0 and joint != self.vehicle_joint
        ]
        self.force_links = [link.link for link in arm.links]
        self.trails = ("tip",) if arm.vehicle is None else ("tip", "vehicle")
        self._place(pool, vehicle_start)

    def _place(self, pool: np.ndarray | None, vehicle_start: np.ndarray | None) -> None:
        """Set the vehicle's start, the camera, the pool and the current arrow's origin."""
        if self.vehicle_joint is None:
            if vehicle_start is not None:
                raise InputError(f"vehicle_start: the arm {self.arm.name!r} has a fixed base; "
                                 "a start pose needs a vehicle")
            self.vehicle_start = None
            self.camera_target, self.camera_offset = CAMERA_TARGET, CAMERA_OFFSET
            self.pool_center, self.pool_size = POOL_CENTER, POOL_SIZE
        else:
            start = unit_pose("vehicle_start", [0, 0, 0, 0, 0, 0, 1] if vehicle_start is None
                              else vehicle_start)  # fmt: skip
            self.vehicle_start = start
            body = pose_matrix(start)
            self.camera_target = (body @ self._mount() @ np.append(CAMERA_TARGET, 1.0))[:3]
            yaw = np.arctan2(body[1, 0], body[0, 0])
            self.camera_offset = pin.rpy.rpyToMatrix(0.0, 0.0, yaw) @ CAMERA_OFFSET
            self.pool_center, self.pool_size = start[:3], POOL_SIZE
        if pool is not None:
            box = np.asarray(pool, dtype=float)
            if box.shape != (2, 3) or not np.all(np.isfinite(box)) or np.any(box[0] >= box[1]):
                raise InputError(f"pool: expected finite corners [[x0, y0, z0], [x1, y1, z1]] "
                                 f"[m] with low < high, got {np.asarray(pool).tolist()}")
            self.pool_center, self.pool_size = 0.5 * (box[0] + box[1]), box[1] - box[0]
        self.current_origin = CURRENT_ARROW_ORIGIN + (self.camera_target - CAMERA_TARGET)

    def _mount(self) -> np.ndarray:
        """The arm's base in the vehicle's body frame, homogeneous [m], shape (4, 4)."""
        prefix = f"{self.arm.vehicle.name}/"
        for frame in self._model.frames:
            if (frame.parentJoint == self.vehicle_joint and frame.type == pin.FrameType.BODY
                    and not frame.name.startswith(prefix)):  # fmt: skip
                return frame.placement.homogeneous
        raise ViewerError(f"{self.arm.path}: no body of the arm rides the vehicle "
                          f"{self.arm.vehicle.name!r}")

    # ------------------------------------------------------------------ paths

    def body_path(self, joint_id: int, ghost: bool = False) -> str:
        """Scene path of the body carried by joint ``joint_id`` (0: the fixed base).

        The vehicle's free flyer carries :data:`VEHICLE_PATH`; it has no ghost.
        """
        if joint_id == self.vehicle_joint:
            return VEHICLE_PATH
        return f"{ROOT}/{'ghost' if ghost else 'arm'}/{self._model.names[joint_id]}"

    @staticmethod
    def force_path(link: str) -> str:
        """Scene path of the force arrow of hydrodynamic link ``link``."""
        return f"{ROOT}/forces/{link}"

    @staticmethod
    def trail_path(index: int, trail: str = "tip") -> str:
        """Scene path of piece ``index`` of trail ``trail`` (a key of :data:`TRAIL_ROOTS`)."""
        return f"{TRAIL_ROOTS[trail]}/{index:05d}"

    # ------------------------------------------------------------- kinematics

    def configuration(
        self, q: np.ndarray, vehicle_pose: np.ndarray | None = None, name: str = "q"
    ) -> np.ndarray:
        """The model's configuration: the joint angles, after the vehicle's pose if it floats.

        Args:
            q: Joint positions [rad], shape (nv,).
            vehicle_pose: The vehicle's body frame in the world [x y z [m], quaternion
                (x, y, z, w)], shape (7,): required on a floating base, refused on a fixed
                one. The quaternion is normalised.
            name: The joint positions' name in error messages.

        Returns:
            [vehicle pose, q] on a floating base, q on a fixed one, shape (model.nq,).

        Raises:
            InputError: wrong shapes, non-finite values, a zero quaternion, or a vehicle
                pose missing (floating base) or given (fixed base).
        """
        joints = vector(name, q, self._joint_count)
        if self.vehicle_joint is None:
            if vehicle_pose is not None:
                raise InputError(f"vehicle_pose: the arm {self.arm.name!r} has a fixed base; "
                                 "got a vehicle pose")
            return joints
        if vehicle_pose is None:
            raise InputError(f"vehicle_pose: the arm rides the vehicle "
                             f"{self.arm.vehicle.name!r}; expected its pose, shape (7,)")
        return np.concatenate([unit_pose("vehicle_pose", vehicle_pose), joints])

    def _joint_placements(self, configuration: np.ndarray) -> list[np.ndarray]:
        pin.forwardKinematics(self._model, self._data, configuration)
        return [self._data.oMi[j].homogeneous for j in range(self._model.njoints)]

    def tip_position(self, q: np.ndarray, vehicle_pose: np.ndarray | None = None) -> np.ndarray:
        """World position [m], shape (3,), of the trail frame at joint positions q [rad].

        ``vehicle_pose`` as in :meth:`configuration`.
        """
        pin.framesForwardKinematics(self._model, self._data, self.configuration(q, vehicle_pose))
        return self._data.oMf[self._tip_id].translation.copy()

    def trail_points(
        self, q: np.ndarray, vehicle_pose: np.ndarray | None = None
    ) -> dict[str, np.ndarray]:
        """Trail name → the world point [m], shape (3,), it draws now (see :attr:`trails`).

        The claw tip's (``"tip"``), and on a floating base the vehicle's origin
        (``"vehicle"``); arguments as in :meth:`configuration`.
        """
        points = {"tip": self.tip_position(q, vehicle_pose)}
        if self.vehicle_joint is not None:
            points["vehicle"] = unit_pose("vehicle_pose", vehicle_pose)[:3]
        return points

    def poses(
        self,
        q: np.ndarray,
        q_des: np.ndarray | None = None,
        link_forces: Mapping[str, np.ndarray] | None = None,
        vehicle_pose: np.ndarray | None = None,
    ) -> dict[str, np.ndarray]:
        """Node transforms for one instant.

        Args:
            q: Joint positions [rad], shape (nv,).
            q_des: Desired joint positions [rad] for the ghost arm, shape (nv,);
                None hides the ghost. On a floating base the ghost rides the vehicle
                at ``vehicle_pose``.
            link_forces: Hydrodynamic force on each link in the world frame [N],
                shape (3,) per link name; links left out have no arrow.
            vehicle_pose: The vehicle's pose (floating base only), see :meth:`configuration`.

        Returns:
            Scene path → homogeneous transform in the world, shape (4, 4), for
            every moving node (bodies and the vehicle, ghost bodies, force arrows).

        Raises:
            InputError: wrong shapes, non-finite values, an unknown link name, or a
                vehicle pose missing or given where it does not belong.
        """
        placements = self._joint_placements(self.configuration(q, vehicle_pose))
        out = {self.body_path(j): placements[j] for j in self.body_joints}
        if q_des is None:
            out.update({self.body_path(j, ghost=True): HIDDEN for j in self.moving_joints})
        else:
            ghost = self._joint_placements(self.configuration(q_des, vehicle_pose, "q_des"))
            out.update({self.body_path(j, ghost=True): ghost[j] for j in self.moving_joints})
        forces = self._check_forces(link_forces)
        for link in self.arm.links:
            origin = placements[link.joint_id] @ np.append(link.joint_M_hydro[:3, 3], 1.0)
            shaft, head = arrow_transforms(origin[:3], self.force_scale * forces[link.link])
            out[f"{self.force_path(link.link)}/shaft"] = shaft
            out[f"{self.force_path(link.link)}/head"] = head
        return out

    def _check_forces(self, link_forces: Mapping[str, np.ndarray] | None) -> dict[str, np.ndarray]:
        forces = {link: np.zeros(3) for link in self.force_links}
        for name, force in (link_forces or {}).items():
            if name not in forces:
                raise InputError(f"link_forces: unknown link {name!r}; hydrodynamic links: "
                                 f"{self.force_links}")
            forces[name] = vector(f"link_forces[{name!r}]", force, 3)
        return forces

    # ---------------------------------------------------------------- drawing

    def draw(self, vis: Any) -> None:
        """Create every object of the scene, the camera, lights and background.

        Args:
            vis: A ``meshcat.Visualizer`` (connected to a server or recording).
                The arm is left at its home transforms; call :func:`send_poses`.
        """
        mc = import_meshcat()
        geometry = mc.geometry
        for joint in self.body_joints:
            for shape in self.shapes[joint]:
                node = vis[f"{self.body_path(joint)}/{shape.path}"]
                material = geometry.MeshPhongMaterial(color=shape.color, opacity=shape.opacity)
                node.set_object(self._meshcat_geometry(shape), material)
                node.set_transform(shape.local)
        for joint in self.moving_joints:
            for shape in self.shapes[joint]:
                node = vis[f"{self.body_path(joint, ghost=True)}/{shape.path}"]
                material = geometry.MeshLambertMaterial(
                    color=GHOST_COLOR, opacity=GHOST_OPACITY, transparent=True, depthWrite=False
                )
                node.set_object(self._meshcat_geometry(shape), material)
                # Slightly larger than the arm, so that it wraps the arm where
                # both coincide instead of flickering through its surface.
                node.set_transform(shape.local @ np.diag([GHOST_INFLATE] * 3 + [1.0]))
        for link in self.force_links:
            self._draw_arrow(vis, self.force_path(link), FORCE_COLOR)
        self._draw_arrow(vis, f"{ROOT}/current", CURRENT_COLOR)
        self.set_current(vis, self.current)
        if self.vehicle_joint is not None:
            self._draw_vehicle_dots(vis)
        self._draw_surroundings(vis)
        self._draw_camera_and_lights(vis)

    def _draw_vehicle_dots(self, vis: Any) -> None:
        """The dots at the ends of the vehicle's trail, drawn over everything."""
        geometry = import_meshcat().geometry
        for path in (f"{ROOT}/vehicle_start", f"{VEHICLE_PATH}/origin"):
            material = geometry.MeshBasicMaterial(
                color=VEHICLE_TRAIL_COLOR, transparent=True, depthTest=False
            )
            vis[path].set_object(geometry.Sphere(VEHICLE_DOT_RADIUS), material)
        vis[f"{ROOT}/vehicle_start"].set_transform(_translation(self.vehicle_start[:3]))

    def _meshcat_geometry(self, shape: VisualShape) -> Any:
        geometry = import_meshcat().geometry
        if shape.kind == "box":
            return geometry.Box(list(shape.size))
        if shape.kind == "cylinder":
            return geometry.Cylinder(shape.size[1], shape.size[0])
        if shape.kind == "sphere":
            return geometry.Sphere(shape.size[0])
        loaders = {
            ".stl": geometry.StlMeshGeometry,
            ".dae": geometry.DaeMeshGeometry,
            ".obj": geometry.ObjMeshGeometry,
        }
        suffix = shape.mesh_file[-4:].lower()
        try:
            return loaders[suffix].from_file(shape.mesh_file)
        except OSError as exc:
            raise ViewerError(f"visual geometry {shape.path!r}: cannot read mesh "
                              f"{shape.mesh_file}: {exc}") from None

    @staticmethod
    def _draw_arrow(vis: Any, path: str, color: int) -> None:
        geometry = import_meshcat().geometry
        material = geometry.MeshLambertMaterial(color=color)
        vis[f"{path}/shaft"].set_object(geometry.Cylinder(1.0, _ARROW_SHAFT_RADIUS), material)
        vis[f"{path}/head"].set_object(
            geometry.Cylinder(_ARROW_HEAD_LENGTH, radiusTop=0.0, radiusBottom=_ARROW_HEAD_RADIUS),
            material,
        )

    def current_arrow(self, current: np.ndarray) -> dict[str, np.ndarray]:
        """Node transforms (4, 4) of the current arrow for a world current [m/s], shape (3,).

        The arrow starts at :attr:`current_origin`, beside the camera's target.
        """
        shaft, head = arrow_transforms(
            self.current_origin, CURRENT_SCALE * vector("current", current, 3)
        )
        return {f"{ROOT}/current/shaft": shaft, f"{ROOT}/current/head": head}

    def set_current(self, vis: Any, current: np.ndarray) -> None:
        """Point the current arrow along ``current`` [m/s], world frame, shape (3,)."""
        self.current = vector("current", current, 3)
        send_poses(vis, self.current_arrow(self.current))

    def _draw_surroundings(self, vis: Any) -> None:
        geometry = import_meshcat().geometry
        if self.vehicle_joint is None:
            hull = vis[f"{ROOT}/auv"]
            hull.set_object(geometry.Cylinder(AUV_HULL_LENGTH, AUV_HULL_RADIUS),
                            geometry.MeshPhongMaterial(color=AUV_COLOR))
            # The hull's axis along x: rotate meshcat's y axis onto x.
            hull_pose = _translation(AUV_HULL_CENTER)
            hull_pose[:3, :3] = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
            hull.set_transform(hull_pose)
        center, size = self.pool_center, self.pool_size
        half = 0.5 * size
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        edges = [(a, b) for a in range(8) for b in range(a + 1, 8)
                 if np.count_nonzero(corners[a] != corners[b]) == 1]
        points = np.array([center + half * corners[i] for edge in edges for i in edge])
        vis[f"{ROOT}/pool/edges"].set_object(
            geometry.LineSegments(
                geometry.PointsGeometry(points.T.astype(np.float32)),
                geometry.LineBasicMaterial(color=POOL_EDGE_COLOR, opacity=0.6),
            )
        )
        floor = vis[f"{ROOT}/pool/floor"]
        floor.set_object(geometry.Box([size[0], size[1], 0.01]),
                         geometry.MeshLambertMaterial(color=POOL_FLOOR_COLOR, opacity=0.45))
        floor.set_transform(_translation(center - np.array([0.0, 0.0, half[2]])))

    def _draw_camera_and_lights(self, vis: Any) -> None:
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        vis["/Background"].set_property("top_color", BACKGROUND_TOP)
        vis["/Background"].set_property("bottom_color", BACKGROUND_BOTTOM)
        # meshcat's orbit controls look at the viewer's origin: shift the
        # scene so that the camera's target sits there. The camera node is
        # rotated so that its local y is the world's z: a world offset
        # (x, y, z) is (x, z, -y) there.
        vis[ROOT].set_transform(_translation(-self.camera_target))
        dx, dy, dz = self.camera_offset
        camera = vis["/Cameras/default/rotated/<object>"]
        camera.set_property("position", [float(dx), float(dz), float(-dy)])
        camera.set_property("fov", CAMERA_FOV_DEG)

    def clear_trails(self, vis: Any) -> None:
        """Delete every piece of every trail."""
        for trail in self.trails:
            vis[TRAIL_ROOTS[trail]].delete()

    def draw_trail(self, vis: Any, index: int, points: np.ndarray, trail: str = "tip") -> None:
        """Draw piece ``index`` of ``trail`` through ``points`` [m], world, shape (k, 3), k ≥ 2.

        The vehicle's trail is drawn over everything (no depth test, after the opaque
        objects): its points lie inside the hull.
        """
        geometry = import_meshcat().geometry
        if trail == "tip":
            material = geometry.LineBasicMaterial(color=TRAIL_COLOR)
        else:
            material = geometry.LineBasicMaterial(
                color=VEHICLE_TRAIL_COLOR, transparent=True, depthTest=False
            )
        vis[self.trail_path(index, trail)].set_object(
            geometry.Line(geometry.PointsGeometry(np.asarray(points, dtype=np.float32).T), material)
        )


def send_poses(
    vis: Any,
    poses: Mapping[str, np.ndarray],
    previous: Mapping[str, np.ndarray] | None = None,
) -> None:
    """Send node transforms to a visualizer, skipping those equal to ``previous``.

    Args:
        vis: A ``meshcat.Visualizer``.
        poses: Scene path → transform (4, 4), e.g. from :meth:`ArmScene.poses`.
        previous: The transforms sent last time (paths missing from it are sent).
    """
    for path, matrix in poses.items():
        if previous is not None and path in previous and np.array_equal(previous[path], matrix):
            continue
        vis[path].set_transform(matrix)
