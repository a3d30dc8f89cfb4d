"""A system: an arm mounted on a vehicle, one Pinocchio model with a free-flyer root.

:func:`mount_arm` turns a fixed-base :class:`~uvms_dyn.plant.arm.ArmModel` into the
floating-base one of the same arm on a :class:`~uvms_dyn.plant.vehicle.Vehicle`:

* the vehicle's URDF is built by Pinocchio with a free flyer at its root link (joint 1,
  named after the vehicle; its frames and geometry are named ``<vehicle>/<name>``):
  q[0:7] = [p_W (3) [m], quaternion (x, y, z, w)], v[0:6] = the LOCAL body twist
  [v_b; ω_b], Fossen's ν;
* the arm's model is appended at the mount pose in the vehicle's body frame
  (``pin.appendModel``): the arm's ``base_link`` (and whatever the fixed-base arm held fixed
  to the world, e.g. its base's mass) rides on the vehicle's body, and the arm's joints
  follow the free flyer in q and v, in their own order (``JointInfo.idx_q = 7 + index``,
  ``idx_v = 6 + index``);
* the visual and collision geometry of both are joined the same way;
* the arm's hydrodynamic links keep their placements in their joints' frames, with the
  system's joint ids; the vehicle's own hydrodynamics stay data of the vehicle
  (:func:`uvms_dyn.plant.vehicle.with_vehicle` packs them as one more row).

:func:`lone_vehicle` is the same free-flyer model with no arm: the vehicle alone as a system of
no joints (q = [p_W, quaternion], v = ν), the rigid body and fluid of Kirchhoff's problem.

:func:`replace_vehicle` puts a changed version of the vehicle (a heavier one, its CG moved:
:func:`uvms_dyn.plant.vehicle.override_vehicle`) under a built system: the one way a rigid body
other than the file's enters the model, so that mass, CG and inertia of the vehicle's body part
change together and the arm's base riding on it stays as it is.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from uvms_dyn.errors import ModelError
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.plant.payload import default_link
from uvms_dyn.plant.vehicle import Vehicle
from uvms_dyn.plant.water import Water

FREE_FLYER_Q = 7
"""Configuration entries of the free flyer: position (3) and quaternion (4)."""
FREE_FLYER_V = 6
"""Velocity entries of the free flyer: the body twist [v_b; ω_b]."""


def placement_matrix(xyz: np.ndarray, rpy: np.ndarray) -> np.ndarray:
    """The homogeneous pose (shape (4, 4)) of a translation xyz [m] and URDF roll-pitch-yaw [rad].

    The rotation is URDF's: R = R_z(yaw) R_y(pitch) R_x(roll).
    """
    out = np.eye(4)
    out[:3, :3] = pin.rpy.rpyToMatrix(np.asarray(rpy, dtype=float))
    out[:3, 3] = np.asarray(xyz, dtype=float)
    return out


def pose_configuration(xyz: np.ndarray, rpy: np.ndarray) -> np.ndarray:
    """A free flyer's q of a position xyz [m] and URDF roll-pitch-yaw [rad], shape (7,).

    [p (3), quaternion (x, y, z, w)], the quaternion of R = R_z(yaw) R_y(pitch) R_x(roll).
    """
    rotation = pin.rpy.rpyToMatrix(np.asarray(rpy, dtype=float))
    return np.concatenate([np.asarray(xyz, dtype=float), pin.Quaternion(rotation).coeffs()])


def _root_body_frame(model: pin.Model, vehicle: Vehicle) -> int:
    """The frame id of the vehicle's root link (the body frame, carried by the free flyer)."""
    for frame_id, frame in enumerate(model.frames):
        if frame.parentJoint == 1 and frame.type == pin.FrameType.BODY:
            return frame_id
    raise ModelError(f"{vehicle.path}: no link is carried by the vehicle's root")


def _prefix_names(
    model: pin.Model, geometries: tuple[pin.GeometryModel, ...], prefix: str
) -> None:
    """Name the vehicle's joint, frames and geometry ``prefix/…`` (in place, on its own model).

    Arms and vehicles alike name their root link ``base_link``; Pinocchio refuses to join
    models whose names meet. The free flyer is named ``prefix`` itself.
    """
    model.names[1] = prefix
    for frame_id in range(1, len(model.frames)):
        frame = model.frames[frame_id]
        frame.name = prefix if frame.type == pin.FrameType.JOINT else f"{prefix}/{frame.name}"
        model.frames[frame_id] = frame
    for geometry in geometries:
        for index in range(geometry.ngeoms):
            item = geometry.geometryObjects[index]
            item.name = f"{prefix}/{item.name}"


def _vehicle_models(
    vehicle: Vehicle,
) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel]:
    """The vehicle's model on a free flyer, and its visual and collision geometry.

    Its joint, frames and geometry are named ``<vehicle>/…`` (:func:`_prefix_names`).

    Raises:
        ModelError: Pinocchio cannot build the vehicle, or the vehicle's rigid body is not its
            file's (:func:`_check_rigid_body`).
    """
    path = str(vehicle.path)
    dirs = [str(vehicle.path.parent)]
    try:
        model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
        visual, collision = (
            pin.buildGeomFromUrdf(model, path, kind, package_dirs=dirs)
            for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION)
        )
    except (RuntimeError, ValueError, OSError) as exc:
        raise ModelError(f"{path}: Pinocchio cannot build the vehicle: {exc}") from None
    _prefix_names(model, (visual, collision), vehicle.name)
    _check_rigid_body(model.inertias[1], vehicle)
    return model, visual, collision


def _check_rigid_body(body: pin.Inertia, vehicle: Vehicle) -> None:
    """The vehicle's mass, CG and inertia are those of its file's rigid body (``body``).

    The dynamics take the rigid body from the file (Pinocchio's model of it); a
    :class:`Vehicle` whose rigid-body fields were replaced would otherwise be simulated
    silently with its file's.

    Raises:
        ModelError: a field unlike the file's (named, with both values).
    """
    # each compared to 1e-9 of its magnitude (the CG to at least 1 nm: it may sit at the origin)
    fields = (
        ("mass", vehicle.mass, float(body.mass), "kg", 0.0),
        ("center_of_gravity", np.asarray(vehicle.center_of_gravity), np.array(body.lever), "m",
         1.0),
        ("inertia", np.asarray(vehicle.inertia), np.array(body.inertia), "kg m^2", 0.0),
    )  # fmt: skip
    for name, given, built, unit, floor in fields:
        scale = max(float(np.abs(built).max()), floor)
        if not np.allclose(given, built, rtol=0.0, atol=1e-9 * scale):
            raise ModelError(
                f"{vehicle.path}: the vehicle's {name} {np.round(given, 9).tolist()} {unit} is "
                f"not its file's ({np.round(built, 9).tolist()} {unit}): the rigid body is read "
                "from the vehicle file; change it with replace_vehicle on the built system"
            )


def mount_arm(arm: ArmModel, vehicle: Vehicle, mount: np.ndarray | None = None) -> ArmModel:
    """The arm on the vehicle: the floating-base system as an :class:`ArmModel`.

    Args:
        arm: A fixed-base arm (``arm.vehicle`` is None); not modified.
        vehicle: The vehicle.
        mount: The pose of the arm's base in the vehicle's body frame, homogeneous [m],
            shape (4, 4); default ``vehicle.mount``.

    Returns:
        The same arm (joints, links, water, angle maps, actuators) with ``model`` the
        system's, ``visual_model`` and ``collision_model`` joined, and ``vehicle`` set.

    Raises:
        ModelError: the arm already rides a vehicle, Pinocchio cannot build the vehicle, or the
            vehicle's mass, CG or inertia is not its file's.
    """
    if arm.vehicle is not None:
        raise ModelError(f"{arm.path}: the arm already rides the vehicle {arm.vehicle.name!r}")
    placement = pin.SE3(np.asarray(vehicle.mount if mount is None else mount, dtype=float))
    vehicle_model, visual, collision = _vehicle_models(vehicle)
    frame = _root_body_frame(vehicle_model, vehicle)
    model, visual_model = pin.appendModel(
        vehicle_model, arm.model, visual, arm.visual_model, frame, placement
    )
    _, collision_model = pin.appendModel(
        vehicle_model, arm.model, collision, arm.collision_model, frame, placement
    )
    joints = tuple(
        dataclasses.replace(
            joint,
            idx_q=model.joints[model.getJointId(joint.name)].idx_q,
            idx_v=model.joints[model.getJointId(joint.name)].idx_v,
        )
        for joint in arm.joints
    )
    links = tuple(
        dataclasses.replace(link, joint_id=int(model.getJointId(link.joint))) for link in arm.links
    )
    return dataclasses.replace(
        arm,
        model=model,
        visual_model=visual_model,
        collision_model=collision_model,
        joints=joints,
        links=links,
        vehicle=vehicle,
    )


def body_inertia(vehicle: Vehicle) -> pin.Inertia:
    """The vehicle's rigid body as a Pinocchio inertia about the body origin (mass, CG, inertia)."""
    return pin.Inertia(
        float(vehicle.mass),
        np.asarray(vehicle.center_of_gravity, dtype=float),
        np.asarray(vehicle.inertia, dtype=float),
    )


def replace_vehicle(system: ArmModel, vehicle: Vehicle) -> ArmModel:
    """The system on ``vehicle``, a changed version of its own vehicle.

    The free flyer's body (joint 1 of the model) is the vehicle's body and everything that
    rides on it without a joint of its own (the arm's ``base_link`` and its mass). Only the
    vehicle's share is replaced, in the dynamic parameters π = [m, m c, I_origin (6)] that add
    over the rigid parts of one body: π₁' = π₁ − π(``system.vehicle``) + π(``vehicle``); the
    vehicle's mass, CG and inertia so change together, in the mass matrix and the gravity
    alike. The hydrodynamics, the buoyancy and the thrusters are ``vehicle``'s data, read by
    the plant.

    Args:
        system: A system (``system.vehicle`` set: an arm on a vehicle, or a lone vehicle); not
            modified.
        vehicle: The same vehicle file's vehicle, changed
            (:func:`~uvms_dyn.plant.vehicle.override_vehicle`).

    Returns:
        A new system with ``vehicle`` (a copied Pinocchio model when the rigid body changed;
        ``system`` itself when ``vehicle`` is its vehicle).

    Raises:
        ModelError: a fixed-base system, or a vehicle of another file or name.
    """
    current = system.vehicle
    if current is None:
        raise ModelError(f"{system.path}: a fixed-base system has no vehicle to replace")
    if vehicle is current:
        return system
    if (vehicle.path, vehicle.name) != (current.path, current.name):
        raise ModelError(
            f"{system.path}: vehicle {vehicle.name!r} ({vehicle.path}) is not a version of the "
            f"system's vehicle {current.name!r} ({current.path})"
        )
    same_body = (
        vehicle.mass == current.mass
        and np.array_equal(vehicle.center_of_gravity, current.center_of_gravity)
        and np.array_equal(vehicle.inertia, current.inertia)
    )
    if same_body:
        return dataclasses.replace(system, vehicle=vehicle)
    model = pin.Model(system.model)
    parameters = (
        model.inertias[1].toDynamicParameters()
        - body_inertia(current).toDynamicParameters()
        + body_inertia(vehicle).toDynamicParameters()
    )
    model.inertias[1] = pin.Inertia.FromDynamicParameters(parameters)
    return dataclasses.replace(system, model=model, vehicle=vehicle)


def lone_vehicle(vehicle: Vehicle, water: Water | None = None) -> ArmModel:
    """The vehicle alone, as a system with no arm: an :class:`ArmModel` of no joints.

    Its ``model`` is the vehicle's on a free flyer, exactly as :func:`mount_arm` builds it
    before the arm is appended: q = [p_W (3) [m], quaternion (x, y, z, w)], v = ν = [v_b; ω_b]
    (nq = 7, nv = 6); no joints, no hydrodynamic links of an arm (the vehicle's own
    hydrodynamics are its row of the plant's table). A :class:`~uvms_dyn.plant.dynamics.Plant`
    of it is the vehicle's Fossen model M ν̇ + C(ν)ν + D(ν)ν + g(η) = τ; an
    :class:`~uvms_dyn.plant.actuated.ActuatedPlant` of it has no actuator state.

    Args:
        vehicle: The vehicle.
        water: The water around it (density, gravity, current); default ``Water()``, fresh
            water at rest under standard gravity. The vehicle's added mass and damping are
            taken as declared for this water's density.

    Returns:
        The system, named after the vehicle, its path the vehicle file.

    Raises:
        ModelError: Pinocchio cannot build the vehicle, or its mass, CG or inertia is not its
            file's.
    """
    model, visual, collision = _vehicle_models(vehicle)
    return ArmModel(
        name=vehicle.name,
        path=vehicle.path,
        model=model,
        visual_model=visual,
        collision_model=collision,
        joints=(),
        links=(),
        water=Water() if water is None else water,
        vehicle=vehicle,
    )


def tool_positions(arm: ArmModel, joints: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """World position of the tool at each sample [m], shape (N, 3).

    The tool is the child link of the arm's last joint (the claw; its frame's origin).

    Args:
        arm: The arm on its vehicle (``arm.vehicle`` set).
        joints: Joint positions [rad | m], shape (N, arm.nv).
        poses: The vehicle's position [m] and quaternion (x, y, z, w), shape (N, 7), or (7,)
            for one pose at every sample.
    """
    model = arm.model
    data = model.createData()
    frame = model.getFrameId(default_link(model))
    joints = np.asarray(joints, dtype=float)
    poses = np.broadcast_to(np.asarray(poses, dtype=float), (joints.shape[0], FREE_FLYER_Q))
    out = np.empty((joints.shape[0], 3))
    q = np.empty(model.nq)
    for k in range(joints.shape[0]):
        q[:FREE_FLYER_Q] = poses[k]
        q[FREE_FLYER_Q:] = joints[k]
        pin.forwardKinematics(model, data, q)
        out[k] = pin.updateFramePlacement(model, data, frame).translation
    return out
