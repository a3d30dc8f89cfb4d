"""What a browser's rendering of a scene should show: link colours, projections, dots.

The projection writes out three.js's perspective camera as :mod:`uvms_dyn.viz.scene`
sets it (looking from ``camera_target + camera_offset`` at ``camera_target``, z up,
vertical field of view ``CAMERA_FOV_DEG``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from PIL import Image

from uvms_dyn.viz import scene as scene_module


def hues(image: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue [deg], saturation and value in [0, 1] of an RGB image, each of shape (H, W)."""
    hsv = np.asarray(Image.fromarray(image).convert("HSV")).astype(float)
    return hsv[..., 0] * 360 / 255, hsv[..., 1] / 255, hsv[..., 2] / 255


def colour_mask(image: np.ndarray, rgb, within_deg: float = 10.0) -> np.ndarray:
    """Pixels of a colour (r, g, b) in [0, 1] (hue within ``within_deg``, saturated, not dark)."""
    hue, saturation, value = hues(image)
    r, g, b = rgb[:3]
    target = np.degrees(np.arctan2(np.sqrt(3) * (g - b), 2 * r - g - b)) % 360
    distance = np.abs((hue - target + 180) % 360 - 180)
    return (distance < within_deg) & (saturation > 0.45) & (value > 0.2)


def hue_masks(image: np.ndarray, arm) -> dict[str, np.ndarray]:
    """Pixels of each arm link's URDF colour, by joint name (not the base, not a vehicle)."""
    masks = {}
    for geometry_object in arm.visual_model.geometryObjects:
        if geometry_object.parentJoint == 0 or (
            arm.vehicle is not None and geometry_object.parentJoint == 1
        ):
            continue
        joint = arm.model.names[geometry_object.parentJoint]
        masks[joint] = colour_mask(image, geometry_object.meshColor)
    return masks


def project(points: np.ndarray, shape: tuple[int, ...], scene=None) -> np.ndarray:
    """Pixel (column, row) of world points [m], shape (k, 3), in a scene's camera.

    ``scene``: an :class:`~uvms_dyn.viz.scene.ArmScene` (its camera target and offset);
    None: a fixed base's camera.
    """
    target = scene_module.CAMERA_TARGET if scene is None else scene.camera_target
    offset = scene_module.CAMERA_OFFSET if scene is None else scene.camera_offset
    eye = target + offset
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    relative = np.atleast_2d(points) - eye
    depth = relative @ forward
    height, width = shape[:2]
    focal = 1.0 / np.tan(np.radians(scene_module.CAMERA_FOV_DEG) / 2)
    x = focal * (relative @ right) / depth / (width / height)
    y = focal * (relative @ up) / depth
    return np.column_stack([(x + 1) / 2 * width, (1 - y) / 2 * height])


def footprint(points: np.ndarray, shape: tuple[int, ...], scene=None,
              radius_px: int = 3) -> np.ndarray:  # fmt: skip
    """Pixels (H, W) within ``radius_px`` of the projection of world points [m], shape (k, 3)."""
    height, width = shape[:2]
    mask = np.zeros((height, width), dtype=bool)
    for column, row in np.round(project(points, shape, scene)).astype(int):
        mask[max(row - radius_px, 0):row + radius_px + 1,
             max(column - radius_px, 0):column + radius_px + 1] = True  # fmt: skip
    return mask


def pose_matrix(pose) -> np.ndarray:
    """Homogeneous transform (4, 4) of a pose [x y z [m], quaternion (x, y, z, w)], shape (7,)."""
    x, y, z, w = np.asarray(pose[3:]) / np.linalg.norm(pose[3:])
    matrix = np.eye(4)
    matrix[:3, :3] = pin.Quaternion(w, x, y, z).matrix()
    matrix[:3, 3] = pose[:3]
    return matrix


def hull_surface(pose) -> np.ndarray:
    """World points [m], shape (k, 3), on uvic1's capsule hull (r 0.25 m, 1.8 m long)."""
    angles = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    ring = np.column_stack([np.zeros(24), 0.25 * np.cos(angles), 0.25 * np.sin(angles)])
    body = [ring + np.array([x, 0.0, 0.0]) for x in np.linspace(-0.65, 0.65, 14)]
    for end in (-0.65, 0.65):
        for polar in np.linspace(0.2, 1.4, 5):
            body.append(np.column_stack([end + np.sign(end) * 0.25 * np.sin(polar) * np.ones(24),
                                         np.cos(polar) * ring[:, 1], np.cos(polar) * ring[:, 2]]))
    points = np.concatenate(body)
    return (pose_matrix(pose) @ np.column_stack([points, np.ones(len(points))]).T).T[:, :3]


def link_midpoints(arm, configuration) -> dict[str, np.ndarray]:
    """World midpoint [m] of each arm link's envelope at a model configuration, by joint name."""
    data = arm.create_data()
    pin.forwardKinematics(arm.model, data, configuration)
    return {arm.model.names[link.joint_id]: data.oMi[link.joint_id].act(link.joint_M_hydro[:3, 3])
            for link in arm.links}


def assert_arm_drawn(image: np.ndarray, arm, configuration, tolerance_px: float = 20.0,
                     scene=None, ignore: np.ndarray | None = None) -> None:  # fmt: skip
    """Not uniform; each moving link's colour present, centred where its link projects.

    ``configuration``: the model's (on a vehicle: [vehicle pose, joint angles]); ``scene``
    as in :func:`project`; ``ignore``: pixels (H, W) left out (e.g. a vehicle's hull of a
    link's hue).
    """
    assert image.reshape(-1, 3).std(axis=0).max() > 10, "the page is uniform"
    masks = hue_masks(image, arm)
    if ignore is not None:
        masks = {joint: mask & ~ignore for joint, mask in masks.items()}
    expected = link_midpoints(arm, configuration)
    for joint in ("shoulder", "elbow", "wrist", "claw"):
        rows, cols = np.nonzero(masks[joint])
        assert rows.size > 40, f"{joint}: colour missing ({rows.size} pixels)"
        centroid = np.array([cols.mean(), rows.mean()])
        (where,) = project(expected[joint], image.shape, scene)
        assert np.linalg.norm(centroid - where) < tolerance_px, (
            f"{joint}: colour centred at {centroid}, link projects to {where}")
    assert masks["neck"].sum() > 40, "neck colour missing"
