"""The plant's rigid part against MuJoCo's, on the same URDF: an independent rigid-body engine.

On a fixed base MuJoCo reads the arm's URDF (:func:`rigid_urdf_text`) with its root welded to
the world, and the rows compare M_RB, C_RB q̇ + g and the rigid q̈. On a floating base it reads
one URDF of the whole system (:func:`system_urdf_text`): the vehicle's links, the arm's at the
mount, and a ``floating`` joint from a ``world`` link to the vehicle's root, which MuJoCo makes
a free joint. Its free joint's coordinates are not Pinocchio's, and the rows map them
(:func:`free_joint_map`):

* qpos = [p_W, quaternion (w, x, y, z)] against Pinocchio's [p_W, quaternion (x, y, z, w)];
* qvel = [R v_b (world linear velocity), ω_b (body angular velocity)], i.e. qvel = T v with
  T = diag(R, 1, 1) and Pinocchio's v = [v_b; ω_b; q̇];
* so qacc = T v̇ + Ṫ v, Ṫ v = [R (ω_b × v_b); 0; 0]: the acceleration, and with it the bias,
  does not map by T alone;
* generalized forces by power, τ = Tᵀ f: Pinocchio's M = Tᵀ M_mj T, its bias C v + g =
  Tᵀ (M_mj Ṫ v + c_mj), and its inverse dynamics rnea(q, v, v̇) = Tᵀ mj_inverse(q, T v,
  T v̇ + Ṫ v).

A row that cannot run (MuJoCo missing, or rejecting the model) says why.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from uvms_dyn.errors import UvmsWarning
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.urdf_model import captured_output, normalise
from uvms_dyn.plant.urdf_xml import UrdfReader, link_masses, parse_xml
from uvms_dyn.testing.report import Identity, identity, not_run, relative

#: The rows on a fixed base and on a floating one.
FIXED_NAMES = ("MuJoCo: M_RB", "MuJoCo: C_RB q̇ + g", "MuJoCo: rigid q̈")
FREE_NAMES = (
    "MuJoCo free joint: M_RB",
    "MuJoCo free joint: C_RB v + g",
    "MuJoCo free joint: inverse dynamics",
)
#: The name of the world link and of the free joint in :func:`system_urdf_text`.
WORLD, FREE_JOINT = "world", "free_flyer"
_INSTALL = "mujoco not installed: pip install 'uvms-dyn[check]'"

States = Sequence[tuple[np.ndarray, np.ndarray]]


def _root_link(root: Any) -> str:
    """The name of the URDF's root link (the one no joint has as its child)."""
    children = {joint.find("child").get("link") for joint in root.findall("joint")}
    names = [link.get("name") for link in root.findall("link")]
    return next(name for name in names if name not in children)


def rigid_urdf_text(arm: ArmModel) -> str:
    """The arm's URDF as the loader normalises it, without what the rigid dynamics ignore.

    What MuJoCo reads for the comparison of the rigid part: no visual or collision
    geometry (it would only add contacts and mesh files), no underwater elements, no
    ``<mimic>`` (the plant moves mimic joints independently), and, on a fixed base, no
    ``<inertial>`` on the links fixed to the world (they move nothing; MuJoCo would still
    check them; on a vehicle they ride on it and stay).
    """
    from lxml import etree

    path = Path(arm.path)
    reader = UrdfReader(path)
    root = parse_xml(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UvmsWarning)
        link_masses(reader, root)
        normalise(reader, root, [])
    model = arm.model
    fixed = {f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == 0}
    for link in root.findall("link"):
        tags = ("visual", "collision", "inertial") if link.get("name") in fixed else ("visual",
                                                                                      "collision")
        for tag in tags:
            for element in link.findall(tag):
                link.remove(element)
    for joint in root.findall("joint"):
        for mimic in joint.findall("mimic"):
            joint.remove(mimic)
    for element in list(root):
        if element.tag not in ("link", "joint"):
            root.remove(element)
    return etree.tostring(root, encoding="unicode")


def system_urdf_text(arm: ArmModel) -> str:
    """One URDF of an arm on its vehicle, for MuJoCo: the rigid bodies of both and a free joint.

    The vehicle's links and fixed joints (their names prefixed ``<vehicle>__``, no geometry,
    no ``<vehicle_extension>``), the arm's of :func:`rigid_urdf_text`, a fixed joint
    ``mount`` from the vehicle's root link to the arm's at the vehicle's mount pose, and a
    ``floating`` joint :data:`FREE_JOINT` from a link :data:`WORLD` to the vehicle's root.

    Raises:
        ValueError: ``arm`` rides no vehicle.
    """
    from lxml import etree

    vehicle = arm.vehicle
    if vehicle is None:
        raise ValueError(f"{arm.path}: the arm rides no vehicle")
    prefix = f"{vehicle.name}__"
    hull = parse_xml(Path(vehicle.path))
    arm_root = etree.fromstring(rigid_urdf_text(arm).encode("utf-8"))
    vehicle_root, arm_base = prefix + _root_link(hull), _root_link(arm_root)
    system = etree.Element("robot", name=f"{arm.name}_on_{vehicle.name}")
    etree.SubElement(system, "link", name=WORLD)
    for link in hull.findall("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
        link.set("name", prefix + link.get("name"))
        system.append(link)
    for joint in hull.findall("joint"):
        joint.set("name", prefix + joint.get("name"))
        for tag in ("parent", "child"):
            end = joint.find(tag)
            end.set("link", prefix + end.get("link"))
        system.append(joint)
    for element in list(arm_root):
        system.append(element)
    mount = np.asarray(vehicle.mount)
    joint = etree.SubElement(system, "joint", name="mount", type="fixed")
    etree.SubElement(joint, "parent", link=vehicle_root)
    etree.SubElement(joint, "child", link=arm_base)
    etree.SubElement(joint, "origin", xyz=" ".join(repr(float(x)) for x in mount[:3, 3]),
                     rpy=" ".join(repr(float(x)) for x in pin.rpy.matrixToRpy(mount[:3, :3])))
    free = etree.SubElement(system, "joint", name=FREE_JOINT, type="floating")
    etree.SubElement(free, "parent", link=WORLD)
    etree.SubElement(free, "child", link=vehicle_root)  # fmt: skip
    return etree.tostring(system, encoding="unicode")


def mujoco_model(arm: ArmModel) -> Any:
    """MuJoCo's model of the arm (or of the system on its vehicle), constraints and passive off.

    MuJoCo reads a URDF ``<inertial>`` relative to the link frame and diagonalises the full
    inertia; on a fixed base the root link is welded to the world, on a floating one the
    vehicle's root has a free joint (:func:`system_urdf_text`); damping, friction loss and
    limits become constraints and passive forces, all disabled here.

    Raises:
        ValueError: MuJoCo rejects the model.
    """
    import mujoco

    lines: list[str] = []  # MuJoCo prints its warnings on stdout, and logs them in the cwd
    # before the chdir: the arm's path may be relative
    text = rigid_urdf_text(arm) if arm.vehicle is None else system_urdf_text(arm)
    with (
        tempfile.TemporaryDirectory() as folder,
        contextlib.chdir(folder),
        captured_output(lines, (1, 2)),
    ):
        urdf = os.path.join(folder, "arm.urdf")
        with open(urdf, "w", encoding="utf-8") as handle:
            handle.write(text)
        model = mujoco.MjModel.from_xml_path(urdf)
    for flag in (
        "CONTACT", "CONSTRAINT", "EQUALITY", "LIMIT", "FRICTIONLOSS", "SPRING", "DAMPER",
        "ACTUATION",
    ):  # fmt: skip
        model.opt.disableflags |= getattr(mujoco.mjtDisableBit, f"mjDSBL_{flag}")
    return model


def _model_or_rows(plant: Plant, names: tuple[str, ...]) -> tuple[Any, list[Identity]]:
    """(MuJoCo's model, []) or (None, the rows that cannot run, saying why)."""
    try:
        import mujoco  # noqa: F401  (only to know that it is there)
    except ImportError:
        return None, [not_run(n, _INSTALL) for n in names]
    arm = plant.arm
    try:
        model = mujoco_model(arm)
    except ValueError as exc:
        reason = " ".join(str(exc).split())
        return None, [not_run(n, f"MuJoCo rejected the model: {reason}") for n in names]
    joints = {model.joint(j).name for j in range(model.njnt)}
    expected = set(arm.joint_names) | ({FREE_JOINT} if arm.vehicle is not None else set())
    if model.nv != plant.model.nv or joints != expected:
        note = f"MuJoCo built {model.nv} velocities, the plant {plant.model.nv}"
        return None, [not_run(n, note) for n in names]
    model.opt.gravity[:] = (0.0, 0.0, -plant.water.gravity)
    return model, []


def fixed_base_rows(plant: Plant, states: States) -> list[Identity]:
    """M_RB, C_RB q̇ + g and the rigid q̈ of the arm on a fixed base against MuJoCo's."""
    model, rows = _model_or_rows(plant, FIXED_NAMES)
    if model is None:
        return rows
    import mujoco

    arm = plant.arm
    data = mujoco.MjData(model)
    joints = {model.joint(j).name: j for j in range(model.njnt)}
    dofs = [model.jnt_dofadr[joints[name]] for name in arm.joint_names]
    full = np.zeros((model.nv, model.nv))
    rng = np.random.default_rng(0)
    worst = [0.0, 0.0, 0.0]
    for q, v in states:
        tau = 5.0 * rng.standard_normal(arm.nv)
        data.qpos[:], data.qvel[:], data.qfrc_applied[:] = 0.0, 0.0, 0.0
        data.qpos[[model.jnt_qposadr[joints[n]] for n in arm.joint_names]] = q
        data.qvel[dofs], data.qfrc_applied[dofs] = v, tau
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        terms = plant.terms(q, v)
        rigid_bias = terms.coriolis_rigid + terms.gravity
        mass = full[np.ix_(dofs, dofs)]
        worst[0] = max(worst[0], relative(np.abs(mass - terms.mass_rigid).max(),
                                          np.abs(terms.mass_rigid).max()))
        worst[1] = max(worst[1], relative(np.abs(data.qfrc_bias[dofs] - rigid_bias).max(),
                                          max(1.0, np.abs(rigid_bias).max())))
        # the rigid acceleration, as the residual of M_RB q̈ = τ − (C_RB q̇ + g)
        qdd = data.qacc[dofs]
        force = tau - rigid_bias
        residual = np.abs(terms.mass_rigid @ qdd - force).max()
        scale = max(1.0, np.abs(force).max(), np.abs(terms.mass_rigid).max() * np.abs(qdd).max())
        worst[2] = max(worst[2], relative(residual, scale))  # fmt: skip
    return [identity(name, value) for name, value in zip(FIXED_NAMES, worst, strict=True)]


class FreeJointMap(NamedTuple):
    """Pinocchio's (q, v, v̇) of a floating system in MuJoCo's coordinates, and back.

    Attributes:
        qpos: MuJoCo's configuration, shape (model.nq,).
        qvel: T v, shape (nv,).
        qacc: T v̇ + Ṫ v, shape (nv,).
        transform: T, shape (nv, nv), in Pinocchio's velocity order (rows: MuJoCo's dofs in
            that order); generalized forces map back as τ = Tᵀ f.
        bias_shift: Ṫ v, shape (nv,).
    """

    qpos: np.ndarray
    qvel: np.ndarray
    qacc: np.ndarray
    transform: np.ndarray
    bias_shift: np.ndarray


def free_joint_map(
    q: np.ndarray, v: np.ndarray, a: np.ndarray, qpos_rows: np.ndarray, nq_mujoco: int
) -> FreeJointMap:
    """Map Pinocchio's (q, v, v̇) of a free-flyer system to MuJoCo's (module docstring).

    Args:
        q: [p_W, quaternion (x, y, z, w), joints], shape (7 + n,).
        v: [v_b, ω_b, joint rates], shape (6 + n,).
        a: v̇, shape (6 + n,).
        qpos_rows: Where each joint's position goes in MuJoCo's qpos, shape (n,).
        nq_mujoco: The size of MuJoCo's qpos (its free joint first).

    Returns:
        The mapped vectors in Pinocchio's velocity order (MuJoCo's dofs must be reordered
        to it by the caller).
    """
    rotation = pin.XYZQUATToSE3(q[:7]).rotation
    qpos = np.zeros(nq_mujoco)
    qpos[:3] = q[:3]
    qpos[3:7] = (q[6], q[3], q[4], q[5])
    qpos[qpos_rows] = q[7:]
    transform = np.eye(len(v))
    transform[:3, :3] = rotation
    shift = np.zeros(len(v))
    shift[:3] = rotation @ np.cross(v[3:6], v[:3])
    return FreeJointMap(qpos, transform @ v, transform @ a + shift, transform, shift)


def free_joint_rows(plant: Plant, states: States) -> list[Identity]:
    """M_RB, C_RB v + g and the inverse dynamics of a system on a vehicle against MuJoCo's."""
    model, rows = _model_or_rows(plant, FREE_NAMES)
    if model is None:
        return rows
    import mujoco

    arm, pinocchio_model = plant.arm, plant.model
    pinocchio_data = pinocchio_model.createData()
    data = mujoco.MjData(model)
    joints = {model.joint(j).name: j for j in range(model.njnt)}
    free = model.jnt_dofadr[joints[FREE_JOINT]]
    dofs = np.concatenate([free + np.arange(6), [model.jnt_dofadr[joints[n]] for n in
                                                 arm.joint_names]]).astype(int)  # fmt: skip
    qpos_rows = np.array([model.jnt_qposadr[joints[n]] for n in arm.joint_names], dtype=int)
    full = np.zeros((model.nv, model.nv))
    rng = np.random.default_rng(0)
    worst = [0.0, 0.0, 0.0]
    for q, v in states:
        a = rng.standard_normal(len(v))
        mapped = free_joint_map(q, v, a, qpos_rows, model.nq)
        transform = mapped.transform
        data.qpos[:] = mapped.qpos
        data.qvel[:] = 0.0
        data.qvel[dofs] = mapped.qvel
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        mass_mujoco = full[np.ix_(dofs, dofs)]
        terms = plant.terms(q, v)
        mass = transform.T @ mass_mujoco @ transform
        worst[0] = max(worst[0], relative(np.abs(mass - terms.mass_rigid).max(),
                                          np.abs(terms.mass_rigid).max()))
        rigid_bias = terms.coriolis_rigid + terms.gravity
        bias = transform.T @ (mass_mujoco @ mapped.bias_shift + data.qfrc_bias[dofs])
        worst[1] = max(worst[1], relative(np.abs(bias - rigid_bias).max(),
                                          max(1.0, np.abs(rigid_bias).max())))
        data.qacc[:] = 0.0
        data.qacc[dofs] = mapped.qacc
        mujoco.mj_inverse(model, data)
        force = transform.T @ data.qfrc_inverse[dofs]
        expected = pin.rnea(pinocchio_model, pinocchio_data, q, v, a)
        worst[2] = max(worst[2], relative(np.abs(force - expected).max(),
                                          max(1.0, np.abs(expected).max())))  # fmt: skip
    return [identity(name, value) for name, value in zip(FREE_NAMES, worst, strict=True)]


def mujoco_rows(plant: Plant, states: States) -> list[Identity]:
    """The MuJoCo rows of the plant's base: :func:`fixed_base_rows` or :func:`free_joint_rows`."""
    return free_joint_rows(plant, states) if plant.floating else fixed_base_rows(plant, states)
