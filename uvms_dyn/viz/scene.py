"""The arm's meshcat scene: arm, ghost arm, AUV, pool, current and force arrows, tip trail.

:class:`ArmScene` turns an :class:`~uvms_dyn.plant.arm.ArmModel` into meshcat
objects and a configuration into node transforms. Computing the transforms
(:meth:`ArmScene.poses`) needs only Pinocchio; drawing needs meshcat, imported
lazily. The same transforms drive the live view (sent to a server) and the
recorded playback (keyframes of a meshcat animation).

Scene graph (all under ``/uvms``, world frame = ``base_link``, z up, [m]):

* ``arm/<joint>/<geometry>``: the URDF's visual geometry with its colours;
  node ``arm/<joint>`` is the placement of the joint frame in the world.
* ``ghost/<joint>/<geometry>``: the same moving geometry, translucent, at the
  desired configuration.
* ``auv``: the vehicle hull above the mount (the mount itself, ``base_link``,
  is part of the URDF's visual geometry).
* ``pool``: the 8 × 5 × 5 m pool of the paper's Section 4 as faint edges and floor.
* ``current``: an arrow along the water current, 2 m per (m/s).
* ``forces/<link>``: an arrow per hydrodynamic link at its hydro-frame
  origin, ``force_scale`` metres per newton (hidden until forces are given).
* ``trail/<k>``: pieces of the claw-tip path.

Assumptions (decoration only, not in the paper): the AUV hull is a 1.8 m long,
0.25 m radius cylinder resting on the mount, ending 0.1 m behind the neck axis
so that the raised arm clears it; the mount sits 1.5 m below the water
surface, centred across the pool, 3.2 m from the pool's rear wall.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from uvms_dyn.errors import InputError, ViewerError
from uvms_dyn.plant.arm import ArmModel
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
FORCE_COLOR = 0x7030A0
CURRENT_COLOR = 0x00A896
AUV_COLOR = 0xB8BEC6
POOL_EDGE_COLOR = 0x4F6B80
POOL_FLOOR_COLOR = 0x8FA6B5
BACKGROUND_TOP = [0.80, 0.89, 0.93]
BACKGROUND_BOTTOM = [0.38, 0.50, 0.59]

_HIDDEN = np.diag([1e-6, 1e-6, 1e-6, 1.0])
_HIDDEN.setflags(write=False)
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
    """One visual geometry of the arm, ready to become a meshcat object.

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
        return _HIDDEN.copy(), _HIDDEN.copy()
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


class ArmScene:
    """The meshcat scene of one arm.

    Args:
        arm: The arm to draw (its ``visual_model`` gives shapes and colours).
        current: Water current velocity in the world frame [m/s], shape (3,);
            default: the current of the arm's water at t = 0.
        force_scale: Length of the per-link force arrows [m/N].
        tip_frame: Frame whose origin draws the trail; default ``"claw_tip"``
            when the arm has it, else the model's last frame.

    Raises:
        ViewerError: a visual geometry that cannot be drawn, or an unknown tip frame.
        InputError: a non-finite current or a non-positive force scale.
    """

    def __init__(
        self,
        arm: ArmModel,
        current: np.ndarray | None = None,
        force_scale: float = 0.05,
        tip_frame: str | None = None,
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
        self.shapes: dict[int, list[VisualShape]] = {}
        for geometry_object in arm.visual_model.geometryObjects:
            self.shapes.setdefault(geometry_object.parentJoint, []).append(
                _visual_shape(geometry_object)
            )
        self.body_joints = sorted(self.shapes)
        self.moving_joints = [joint for joint in self.body_joints if joint > 0]
        self.force_links = [link.link for link in arm.links]

    # ------------------------------------------------------------------ paths

    def body_path(self, joint_id: int, ghost: bool = False) -> str:
        """Scene path of the body carried by joint ``joint_id`` (0: the fixed base)."""
        return f"{ROOT}/{'ghost' if ghost else 'arm'}/{self._model.names[joint_id]}"

    @staticmethod
    def force_path(link: str) -> str:
        """Scene path of the force arrow of hydrodynamic link ``link``."""
        return f"{ROOT}/forces/{link}"

    @staticmethod
    def trail_path(index: int) -> str:
        """Scene path of trail piece ``index``."""
        return f"{ROOT}/trail/{index:05d}"

    # ------------------------------------------------------------- kinematics

    def _check_q(self, name: str, q: np.ndarray) -> np.ndarray:
        return vector(name, q, self._model.nq)

    def _joint_placements(self, q: np.ndarray) -> list[np.ndarray]:
        pin.forwardKinematics(self._model, self._data, q)
        return [self._data.oMi[j].homogeneous for j in range(self._model.njoints)]

    def tip_position(self, q: np.ndarray) -> np.ndarray:
        """World position [m], shape (3,), of the trail frame at joint positions q [rad]."""
        q = self._check_q("q", q)
        pin.framesForwardKinematics(self._model, self._data, q)
        return self._data.oMf[self._tip_id].translation.copy()

    def poses(
        self,
        q: np.ndarray,
        q_des: np.ndarray | None = None,
        link_forces: Mapping[str, np.ndarray] | None = None,
    ) -> dict[str, np.ndarray]:
        """Node transforms for one instant.

        Args:
            q: Joint positions [rad], shape (nq,).
            q_des: Desired joint positions [rad] for the ghost arm, shape (nq,);
                None hides the ghost.
            link_forces: Hydrodynamic force on each link in the world frame [N],
                shape (3,) per link name; links left out have no arrow.

        Returns:
            Scene path → homogeneous transform in the world, shape (4, 4), for
            every moving node (bodies, ghost bodies, force arrows).

        Raises:
            InputError: wrong shapes, non-finite values, or an unknown link name.
        """
        q = self._check_q("q", q)
        placements = self._joint_placements(q)
        out = {self.body_path(j): placements[j] for j in self.body_joints}
        if q_des is None:
            out.update({self.body_path(j, ghost=True): _HIDDEN for j in self.moving_joints})
        else:
            ghost = self._joint_placements(self._check_q("q_des", q_des))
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
        self._draw_surroundings(vis)
        self._draw_camera_and_lights(vis)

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

    @staticmethod
    def current_arrow(current: np.ndarray) -> dict[str, np.ndarray]:
        """Node transforms (4, 4) of the current arrow for a world current [m/s], shape (3,)."""
        shaft, head = arrow_transforms(
            CURRENT_ARROW_ORIGIN, CURRENT_SCALE * vector("current", current, 3)
        )
        return {f"{ROOT}/current/shaft": shaft, f"{ROOT}/current/head": head}

    def set_current(self, vis: Any, current: np.ndarray) -> None:
        """Point the current arrow along ``current`` [m/s], world frame, shape (3,)."""
        self.current = vector("current", current, 3)
        send_poses(vis, self.current_arrow(self.current))

    @staticmethod
    def _draw_surroundings(vis: Any) -> None:
        geometry = import_meshcat().geometry
        hull = vis[f"{ROOT}/auv"]
        hull.set_object(geometry.Cylinder(AUV_HULL_LENGTH, AUV_HULL_RADIUS),
                        geometry.MeshPhongMaterial(color=AUV_COLOR))
        # The hull's axis along x: rotate meshcat's y axis onto x.
        hull_pose = _translation(AUV_HULL_CENTER)
        hull_pose[:3, :3] = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        hull.set_transform(hull_pose)
        half = 0.5 * POOL_SIZE
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        edges = [(a, b) for a in range(8) for b in range(a + 1, 8)
                 if np.count_nonzero(corners[a] != corners[b]) == 1]
        points = np.array([POOL_CENTER + half * corners[i] for edge in edges for i in edge])
        vis[f"{ROOT}/pool/edges"].set_object(
            geometry.LineSegments(
                geometry.PointsGeometry(points.T.astype(np.float32)),
                geometry.LineBasicMaterial(color=POOL_EDGE_COLOR, opacity=0.6),
            )
        )
        floor = vis[f"{ROOT}/pool/floor"]
        floor.set_object(geometry.Box([POOL_SIZE[0], POOL_SIZE[1], 0.01]),
                         geometry.MeshLambertMaterial(color=POOL_FLOOR_COLOR, opacity=0.45))
        floor.set_transform(_translation(POOL_CENTER - np.array([0.0, 0.0, half[2]])))

    @staticmethod
    def _draw_camera_and_lights(vis: Any) -> None:
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        vis["/Background"].set_property("top_color", BACKGROUND_TOP)
        vis["/Background"].set_property("bottom_color", BACKGROUND_BOTTOM)
        # meshcat's orbit controls look at the viewer's origin: shift the
        # scene so that the workspace centre CAMERA_TARGET sits there. The
        # camera node is rotated so that its local y is the world's z: a world
        # offset (x, y, z) is (x, z, -y) there.
        vis[ROOT].set_transform(_translation(-CAMERA_TARGET))
        dx, dy, dz = CAMERA_OFFSET
        camera = vis["/Cameras/default/rotated/<object>"]
        camera.set_property("position", [float(dx), float(dz), float(-dy)])
        camera.set_property("fov", CAMERA_FOV_DEG)

    @staticmethod
    def clear_trail(vis: Any) -> None:
        """Delete every trail piece."""
        vis[f"{ROOT}/trail"].delete()

    def draw_trail(self, vis: Any, index: int, points: np.ndarray) -> None:
        """Draw trail piece ``index`` through ``points`` [m], world frame, shape (k, 3), k ≥ 2."""
        geometry = import_meshcat().geometry
        vis[self.trail_path(index)].set_object(
            geometry.Line(
                geometry.PointsGeometry(np.asarray(points, dtype=np.float32).T),
                geometry.LineBasicMaterial(color=TRAIL_COLOR),
            )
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
