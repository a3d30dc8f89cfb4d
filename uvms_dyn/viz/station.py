"""A vehicle in dynamic positioning in the viewer: its thrusters' arrows and its set-point's ghost.

:class:`StationScene` is the :class:`~uvms_dyn.viz.scene.ArmScene` of an arm on a vehicle that
holds station with its thrusters (``[base] kind = "dp"``). Besides what the arm's scene draws,
:meth:`StationScene.poses` takes each thruster's thrust and the DP's set-point of the instant
(a run record's ``thrust`` and ``dp_setpoint`` rows). Scene graph, added under ``/uvms``:

* ``vehicle/thrusters/<thruster>/<sign>/{shaft,head}``: per thruster, the force f·d its thrust
  f [N] puts on the vehicle, an arrow from the thruster's position r along its direction d
  (``forward``, f > 0, :data:`FORWARD_COLOR`) or along −d (``reverse``, f < 0,
  :data:`REVERSE_COLOR`), |f| · :attr:`StationScene.thrust_scale` long. Children of the
  vehicle's node, their transforms are in the body frame (FLU, [m]), so they move with the
  vehicle. An arrow shorter than twice its head is the full-size arrow of twice the head's
  length scaled down about r, so that it shrinks smoothly to nothing; the arrow of the other
  sign, and both at f = 0, sit collapsed on r (scale 1e-6): no arrow for no thrust, and in a
  playback an arrow whose thrust changes sign shrinks into r while the other grows out of it.
  Each arrow carries an x-ray copy (``…/shaft/xray``, ``…/head/xray``; translucent, drawn
  over everything), so that the parts inside the hull or behind it still show, faintly.
* ``setpoint/<geometry>``: the ghost of the vehicle, a translucent copy of its own visual
  geometry (not the arm's base) in :data:`SETPOINT_COLOR`, slightly inflated (as the ghost
  arm) so that it wraps the hull where both coincide; node ``setpoint`` is the set-point's
  pose in the world.

The scale: an arrow as long as the hull is half the full thrust, ``thrust_scale`` =
2 L / f_full [m/N], with L the hull's length (the extent along body x of the vehicle's box,
cylinder and sphere shapes and of its thrusters' positions; meshes are not read) and f_full
the largest thrust limit, max(f_max, −f_min), of its thrusters. The UVIC-I: L = 1.8 m,
f_full = 100 N, 0.036 m/N. A DP at station in a current of a few decimetres per second asks
1–10 N of a thruster (4–36 cm of arrow); a third of the hull at full thrust would leave
those arrows a few centimetres long, hidden by the thrusters' own bodies.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from uvms_dyn.errors import InputError
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.validate import vector
from uvms_dyn.viz.backend import import_meshcat
from uvms_dyn.viz.scene import (
    GHOST_INFLATE,
    HIDDEN,
    ROOT,
    VEHICLE_PATH,
    ArmScene,
    pose_matrix,
    send_poses,
    unit_pose,
)

if TYPE_CHECKING:
    from collections.abc import Mapping

    from uvms_dyn.viz.scene import VisualShape

FORWARD_COLOR = 0x5CC81E
"""Colour of the arrow of a positive thrust (along the thruster's direction d): lime green."""
REVERSE_COLOR = 0xE0306A
"""Colour of the arrow of a negative thrust (along −d): rose."""
XRAY_OPACITY = 0.4
"""Opacity of an arrow's copy drawn over everything."""
SETPOINT_COLOR = 0xA8D8F0
"""Colour of the set-point's ghost: pale blue."""
SETPOINT_OPACITY = 0.25
"""Opacity of the set-point's ghost (fainter than the ghost arm's: it wraps a whole hull)."""
HULLS_PER_FULL_THRUST = 2.0
"""Length of a full-thrust arrow, in hull lengths."""
#: Scene node of the DP's set-point (the vehicle's ghost).
SETPOINT_PATH = f"{ROOT}/setpoint"
#: Scene node holding the thrusters' arrows, a child of the vehicle's node.
THRUSTERS_PATH = f"{VEHICLE_PATH}/thrusters"
#: The signs of a thrust, in the order of the arrows' scene paths.
SIGNS = ("forward", "reverse")

# The thrust arrows' proportions, of the hull's length L (UVIC-I: a 7.2 cm head of radius
# 3.6 cm, a shaft of radius 1.5 cm).
_HEAD_LENGTH = 1.0 / 25.0
_HEAD_RADIUS = 1.0 / 50.0
_SHAFT_RADIUS = 1.0 / 120.0
_COLLAPSED = 1e-6
_Y_AXIS = np.array([0.0, 1.0, 0.0])


def hull_length(shapes: list[VisualShape], positions: np.ndarray) -> float:
    """The extent [m] along body x of a vehicle's primitive shapes and of some points.

    Args:
        shapes: The vehicle's visual shapes, placed in its body frame (meshes are skipped).
        positions: Points in the body frame [m], shape (k, 3) (its thrusters' positions).
    """
    low, high = float(np.min(positions[:, 0])), float(np.max(positions[:, 0]))
    for shape in shapes:
        if shape.kind == "mesh":
            continue
        if shape.kind == "box":
            half = 0.5 * np.array(shape.size)
        elif shape.kind == "cylinder":  # along its local y
            half = np.array([shape.size[0], 0.5 * shape.size[1], shape.size[0]])
        else:
            half = np.full(3, shape.size[0])
        reach = float(np.abs(shape.local[0, :3]) @ half)
        low, high = min(low, shape.local[0, 3] - reach), max(high, shape.local[0, 3] + reach)
    return high - low


def arrow_along(
    origin: np.ndarray, rotation: np.ndarray, length: float, head_length: float
) -> tuple[np.ndarray, np.ndarray]:
    """Transforms of a thrust arrow's shaft (unit-height cylinder) and head (cone), shape (4, 4).

    The arrow runs from ``origin`` along ``rotation``'s y axis; an arrow shorter than twice
    its head is the arrow of twice the head's length scaled down about the origin (by a
    factor of at least 1e-6, so that no transform is singular).

    Args:
        origin: The arrow's tail [m], shape (3,).
        rotation: Rotation taking the meshcat cylinder's y axis onto the arrow, shape (3, 3).
        length: The arrow's length [m], >= 0.
        head_length: The height of the head's cone [m] (the arrow's full-size head).
    """
    size = 1.0
    shaft_length = length - head_length
    if length < 2.0 * head_length:
        size = max(length / (2.0 * head_length), _COLLAPSED)
        shaft_length = size * head_length
    shaft = np.eye(4)
    shaft[:3, :3] = rotation @ np.diag([size, shaft_length, size])
    shaft[:3, 3] = origin + 0.5 * shaft_length * rotation[:, 1]
    head = np.eye(4)
    head[:3, :3] = size * rotation
    head[:3, 3] = origin + (shaft_length + 0.5 * size * head_length) * rotation[:, 1]
    return shaft, head


class StationScene(ArmScene):
    """The scene of an arm on a vehicle in dynamic positioning: thrust arrows and set-point ghost.

    Args:
        arm: The system of an arm mounted on a vehicle with thrusters (``arm.vehicle`` set).
        **options: The keyword arguments of :class:`~uvms_dyn.viz.scene.ArmScene`
            (``current``, ``force_scale``, ``tip_frame``, ``pool``, ``vehicle_start``).

    Attributes:
        vehicle: The vehicle (``arm.vehicle``).
        thrusters: The vehicle's thrusters, in its file's order (that of a record's
            ``thrust`` columns).
        hull_length: L, the hull's length along body x [m] (see :func:`hull_length`).
        full_thrust: f_full, the largest thrust limit of the thrusters [N].
        thrust_scale: Length of a thrust arrow per newton,
            :data:`HULLS_PER_FULL_THRUST` · L / f_full [m/N].
        head_length: Height of a full-size thrust arrow's head [m].
        ghost_shapes: The vehicle's own visual shapes, which its ghost copies.

    Raises:
        InputError: an arm with a fixed base, a vehicle without thrusters or whose thrust
            limits are all 0, and what :class:`~uvms_dyn.viz.scene.ArmScene` refuses.
        ViewerError: what :class:`~uvms_dyn.viz.scene.ArmScene` refuses.
    """

    def __init__(self, arm: ArmModel, **options: Any):
        if arm.vehicle is None:
            raise InputError(f"arm {arm.name!r}: a fixed base holds no station; a scene of "
                             "dynamic positioning needs an arm on a vehicle")
        super().__init__(arm, **options)
        self.vehicle = vehicle = arm.vehicle
        self.thrusters = vehicle.thrusters
        if not self.thrusters:
            raise InputError(f"vehicle {vehicle.name!r} ({vehicle.path}) has no thrusters; "
                             "nothing to draw of dynamic positioning")
        self.full_thrust = max(max(t.f_max, -t.f_min) for t in self.thrusters)
        if not self.full_thrust > 0.0:
            raise InputError(f"vehicle {vehicle.name!r}: every thrust limit is 0 N")
        prefix = f"{vehicle.name}/"  # the vehicle's geometry, on its free flyer
        self.ghost_shapes = [shape for shapes in self.shapes.values() for shape in shapes
                             if shape.path.startswith(prefix)]  # fmt: skip
        positions = np.array([thruster.position for thruster in self.thrusters])
        self.hull_length = hull_length(self.ghost_shapes, positions)
        self.thrust_scale = HULLS_PER_FULL_THRUST * self.hull_length / self.full_thrust
        self.head_length = _HEAD_LENGTH * self.hull_length
        self._rotations = {
            (thruster.name, sign): pin.Quaternion.FromTwoVectors(
                _Y_AXIS, side * np.asarray(thruster.direction)).matrix()
            for thruster in self.thrusters
            for sign, side in zip(SIGNS, (1.0, -1.0), strict=True)
        }  # fmt: skip

    @staticmethod
    def arrow_path(thruster: str, sign: str) -> str:
        """Scene path of the arrow of ``thruster`` for a thrust of ``sign`` (of :data:`SIGNS`)."""
        return f"{THRUSTERS_PATH}/{thruster}/{sign}"

    def poses(
        self,
        q: np.ndarray,
        q_des: np.ndarray | None = None,
        link_forces: Mapping[str, np.ndarray] | None = None,
        vehicle_pose: np.ndarray | None = None,
        thrust: np.ndarray | None = None,
        setpoint: np.ndarray | None = None,
    ) -> dict[str, np.ndarray]:
        """Node transforms for one instant, with the thrust arrows and the set-point's ghost.

        Args:
            q: Joint positions [rad], shape (nv,).
            q_des: Desired joint positions [rad] (the ghost arm), shape (nv,), or None.
            link_forces: Hydrodynamic force on each link, world frame [N], shape (3,) each.
            vehicle_pose: The vehicle's body frame in the world [x y z [m], quaternion
                (x, y, z, w)], shape (7,).
            thrust: Each thruster's thrust [N], shape (nt,), in :attr:`thrusters`' order;
                None: no arrows.
            setpoint: The DP's set-point in the world [x y z [m], quaternion (x, y, z, w)],
                shape (7,) (quaternion normalised); None hides the ghost.

        Returns:
            Those of :meth:`ArmScene.poses <uvms_dyn.viz.scene.ArmScene.poses>`, and the
            arrows' transforms in the body frame, the ghost's in the world, shape (4, 4) each.

        Raises:
            InputError: wrong shapes, non-finite values or a zero quaternion, and what
                :meth:`ArmScene.poses <uvms_dyn.viz.scene.ArmScene.poses>` refuses.
        """
        out = super().poses(q, q_des, link_forces, vehicle_pose)
        out.update(self.thrust_arrows(thrust))
        out[SETPOINT_PATH] = HIDDEN if setpoint is None else pose_matrix(
            unit_pose("setpoint", setpoint))  # fmt: skip
        return out

    def thrust_arrows(self, thrust: np.ndarray | None) -> dict[str, np.ndarray]:
        """The arrows' transforms in the body frame, shape (4, 4), for thrusts [N], shape (nt,).

        None: every arrow collapsed on its thruster.

        Raises:
            InputError: not nt finite numbers.
        """
        forces = np.zeros(len(self.thrusters)) if thrust is None else vector(
            "thrust", thrust, len(self.thrusters))  # fmt: skip
        out = {}
        for thruster, force in zip(self.thrusters, forces, strict=True):
            for sign, length in zip(SIGNS, (max(force, 0.0), max(-force, 0.0)), strict=True):
                shaft, head = arrow_along(
                    np.asarray(thruster.position), self._rotations[thruster.name, sign],
                    self.thrust_scale * length, self.head_length,
                )  # fmt: skip
                path = self.arrow_path(thruster.name, sign)
                out[f"{path}/shaft"], out[f"{path}/head"] = shaft, head
        return out

    def draw(self, vis: Any) -> None:
        """Draw the arm's scene (:meth:`ArmScene.draw`), the thrust arrows and the ghost.

        The arrows are left collapsed and the ghost hidden; call
        :func:`~uvms_dyn.viz.scene.send_poses`.
        """
        super().draw(vis)
        geometry = import_meshcat().geometry
        shaft = geometry.Cylinder(1.0, _SHAFT_RADIUS * self.hull_length)
        head = geometry.Cylinder(self.head_length, radiusTop=0.0,
                                 radiusBottom=_HEAD_RADIUS * self.hull_length)  # fmt: skip
        for thruster in self.thrusters:
            for sign, color in zip(SIGNS, (FORWARD_COLOR, REVERSE_COLOR), strict=True):
                path = self.arrow_path(thruster.name, sign)
                xray = geometry.MeshBasicMaterial(color=color, opacity=XRAY_OPACITY,
                                                  transparent=True, depthTest=False)  # fmt: skip
                for part, shape in (("shaft", shaft), ("head", head)):
                    vis[f"{path}/{part}"].set_object(shape, geometry.MeshLambertMaterial(
                        color=color))  # fmt: skip
                    vis[f"{path}/{part}/xray"].set_object(shape, xray)
        for shape in self.ghost_shapes:
            node = vis[f"{SETPOINT_PATH}/{shape.path}"]
            node.set_object(self._meshcat_geometry(shape), geometry.MeshLambertMaterial(
                color=SETPOINT_COLOR, opacity=SETPOINT_OPACITY, transparent=True,
                depthWrite=False))  # fmt: skip
            node.set_transform(shape.local @ np.diag([GHOST_INFLATE] * 3 + [1.0]))
        send_poses(vis, {**self.thrust_arrows(None), SETPOINT_PATH: HIDDEN})
