"""The loader on what vendors' URDFs hold: continuous and prismatic joints, massless frames,
doubtful values (a UvmsWarning each; errors with strict=True), urdfdom's own reasons."""

from __future__ import annotations

import math
import re
import warnings
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import pytest

from tests.support.reference_plant import arm_by_name
from tests.support.urdf_variants import SHIPPED_TEXT, line_of, variant
from uvms_dyn import ModelError, load_arm
from uvms_dyn.assets import shipped_arms
from uvms_dyn.errors import UvmsWarning
from uvms_dyn.plant.urdf_model import captured_output

MIXED = shipped_arms()["mixed_arm"]
_FOREARM_INERTIA = '<inertia ixx="0.00375" ixy="0" ixz="0" iyy="0.046875" iyz="0" izz="0.046875"/>'
_CLAW_LIMIT = (
    '<limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1" velocity="1.0"/>'
)


def load_quietly(path):
    with warnings.catch_warnings():
        warnings.simplefilter("error", UvmsWarning)
        return load_arm(path)


# --------------------------------------------------------------------------- the mixed arm


def test_mixed_arm_loads_without_a_warning_with_one_coordinate_per_joint():
    arm = load_quietly(MIXED)
    assert arm.model.nq == arm.model.nv == arm.nv == 5
    assert arm.joint_names == ("turret", "slide", "shoulder", "elbow", "wrist")
    kinds = {joint.name: (joint.kind, joint.continuous, joint.bounded) for joint in arm.joints}
    assert kinds == {
        "turret": ("revolute", True, False),
        "slide": ("prismatic", False, True),
        "shoulder": ("revolute", False, True),
        "elbow": ("revolute", False, True),
        "wrist": ("revolute", True, False),
    }
    turret = arm.joints[0]
    assert (turret.lower, turret.upper) == (-math.inf, math.inf)
    assert turret.paper_limits == (-math.inf, math.inf)
    assert (turret.effort, turret.velocity) == (40.0, 0.5)  # read from the continuous <limit>
    assert arm.joints[1].lower == 0.0 and arm.joints[1].upper == 0.3


def test_fixed_links_are_merged_into_their_moving_body_and_massless_frames_are_kept():
    arm = load_quietly(MIXED)
    model = arm.model
    wrist = model.getJointId("wrist")
    # the wrist body is wrist_link (0.4 kg) and the gripper on its fixed joint (0.5 kg)
    np.testing.assert_allclose(model.inertias[wrist].mass, 0.9, rtol=0, atol=1e-12)
    for frame in ("tool_frame", "camera_frame", "gripper"):
        assert model.existFrame(frame)
    assert model.frames[model.getFrameId("camera_frame")].parentJoint == model.getJointId("slide")
    assert {link.link for link in arm.links} >= {"wrist_link", "gripper", "turret_link"}


def test_continuous_joint_turns_past_any_angle_and_stays_consistent_with_pinocchio():
    """An unbounded revolute joint: q = θ + 2π gives the same pose; the angle is kept, unwrapped."""
    arm = arm_by_name("mixed_arm")
    data = arm.create_data()
    q = np.array([0.4, 0.1, 0.3, -0.5, 2.0])
    turned = q + np.array([2 * np.pi, 0, 0, 0, -4 * np.pi])
    pin.framesForwardKinematics(arm.model, data, q)
    tip = data.oMf[arm.model.getFrameId("tool_frame")].homogeneous.copy()
    pin.framesForwardKinematics(arm.model, data, turned)
    np.testing.assert_allclose(data.oMf[arm.model.getFrameId("tool_frame")].homogeneous, tip,
                               rtol=0, atol=1e-12)  # fmt: skip
    assert arm.to_paper(turned)[0] == pytest.approx(np.degrees(turned[0]))


def test_any_joint_type_is_rewritten_only_as_far_as_needed(tmp_path):
    """Continuous -> unbounded revolute keeps its effort and velocity; nothing else changes."""
    text = SHIPPED_TEXT.replace('<joint name="claw" type="revolute">',
                                '<joint name="claw" type="continuous">')  # fmt: skip
    path = tmp_path / "continuous.urdf"
    path.write_text(text)
    arm, shipped = load_quietly(path), arm_by_name("uvms_arm")
    claw = arm.joints[-1]
    assert claw.continuous and (claw.lower, claw.upper) == (-math.inf, math.inf)
    assert (claw.effort, claw.velocity) == (1.0, 1.0)
    for joint, original in zip(arm.joints[:-1], shipped.joints[:-1], strict=True):
        assert joint == original


# --------------------------------------------------------------------------- doubtful values


class Doubtful(NamedTuple):
    """One change of the shipped URDF that loads with a UvmsWarning (an error when strict).

    Attributes:
        old: Text of the shipped URDF (its first occurrence is replaced).
        new: Replacement text.
        message: Regular expression the warning must contain.
        at: Text on the line the warning must name (default: ``new``).
    """

    old: str
    new: str
    message: str
    at: str | None = None


DOUBTFUL = {
    "triangle_inequality": Doubtful(
        _FOREARM_INERTIA,
        _FOREARM_INERTIA.replace('ixx="0.00375"', 'ixx="0.1"'),
        r'<inertia>: link "forearm": principal moments .* violate the triangle inequality',
    ),
    "inertia_not_positive_semi_definite": Doubtful(
        _FOREARM_INERTIA,
        _FOREARM_INERTIA.replace('ixx="0.00375"', 'ixx="-0.00375"'),
        r'<inertia>: link "forearm": inertia matrix is not positive semi-definite \(principal '
        r"moments \[-0.00375",
    ),
    "inertia_without_mass": Doubtful(
        '<mass value="1.5"/>',
        '<mass value="0"/>',
        r'<inertia>: link "forearm": zero mass with a non-zero inertia .*; the inertia is ignored',
        at=_FOREARM_INERTIA,
    ),
    "equal_limits": Doubtful(
        _CLAW_LIMIT,
        '<limit lower="0" upper="0" effort="1" velocity="1.0"/>',
        r"<limit>: lower = upper = 0: read as no position limit",
    ),
    "no_limit_element": Doubtful(
        _CLAW_LIMIT, "", r'<joint name="claw">: no <limit>: position unbounded',
        at='<joint name="claw" type="revolute">',
    ),
    "floating_joint": Doubtful(
        '<joint name="claw_tip_joint" type="fixed">',
        '<joint name="claw_tip_joint" type="floating">',
        r'<joint name="claw_tip_joint">: floating joint mounted fixed',
    ),
    "mimic_joint": Doubtful(
        _CLAW_LIMIT,
        _CLAW_LIMIT + '\n    <mimic joint="wrist"/>',
        r'<joint name="claw">: mimic joint moves independently',
        at='<joint name="claw" type="revolute">',
    ),
    "robot_without_name": Doubtful(
        '<robot name="uvms_arm">', "<robot>", r"<robot>: the robot has no name; named 'variant'"
    ),
    "missing_mesh_file": Doubtful(
        '<geometry><box size="0.08 0.015 0.04"/></geometry>',
        '<geometry><mesh filename="meshes/missing_claw.stl"/></geometry>',
        r"<mesh>: mesh file 'meshes/missing_claw.stl' not found .*; this <visual> is left out",
    ),
}


@pytest.mark.parametrize("case", DOUBTFUL.values(), ids=DOUBTFUL.keys())
def test_doubtful_values_warn_naming_file_line_and_value_and_fail_when_strict(tmp_path, case):
    path = variant(tmp_path, case.old, case.new)
    line = line_of(path, case.at if case.at is not None else case.new)
    where = rf"^{re.escape(str(path))}:{line}: "
    with pytest.warns(UvmsWarning, match=where + ".*" + case.message):
        arm = load_arm(path)
    assert arm.nv == 5
    with pytest.raises(ModelError, match=where + ".*" + case.message + r".*\(strict\)$"):
        load_arm(path, strict=True)


def test_equal_limits_and_floating_joints_are_what_the_warning_says(tmp_path):
    equal = variant(tmp_path, _CLAW_LIMIT, '<limit lower="0" upper="0" effort="1" velocity="1"/>')
    with pytest.warns(UvmsWarning):
        claw = load_arm(equal).joints[-1]
    assert not claw.bounded and not claw.continuous
    floating = variant(tmp_path, '<joint name="claw_tip_joint" type="fixed">',
                       '<joint name="claw_tip_joint" type="floating">')  # fmt: skip
    with pytest.warns(UvmsWarning):
        arm = load_arm(floating)
    assert arm.joint_names == arm_by_name("uvms_arm").joint_names
    assert arm.model.existFrame("claw_tip")


def _two_axis_joint(tmp_path, end_mass: str):
    """base → j1 (yaw) → virtual link without <inertial> → j2 (pitch) → end (``end_mass`` kg)."""
    path = tmp_path / "two_axes.urdf"
    inertial = (f'<inertial><origin xyz="0.2 0 0"/><mass value="{end_mass}"/><inertia ixx="0.01" '
                'ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>')  # fmt: skip
    path.write_text(
        '<robot name="two_axes"><link name="base"/><link name="virtual"/>'
        f'<link name="end">{inertial}</link>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="virtual"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="5" velocity="1"/></joint>'
        '<joint name="j2" type="revolute"><parent link="virtual"/><child link="end"/>'
        '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="5" velocity="1"/></joint>'
        "</robot>"
    )
    return path


def test_a_virtual_link_without_mass_between_two_axes_is_accepted(tmp_path):
    """A massless body in the middle of a chain (as between the axes of a 2-axis joint)."""
    arm = load_quietly(_two_axis_joint(tmp_path, "1.5"))
    assert arm.model.inertias[arm.model.getJointId("j1")].mass == 0.0
    mass = pin.crba(arm.model, arm.create_data(), np.array([0.3, 0.4]))
    assert np.linalg.eigvalsh(np.triu(mass) + np.triu(mass, 1).T).min() > 0.0


def test_a_joint_that_moves_nothing_is_an_error_naming_it_and_its_links(tmp_path):
    message = (r"joint 'j1' moves no mass: its links \['virtual', 'end'\] have no mass, no "
               r"inertia and no collision geometry")  # fmt: skip
    with pytest.raises(ModelError, match=message), pytest.warns(UvmsWarning, match="zero mass"):
        load_arm(_two_axis_joint(tmp_path, "0"))


# --------------------------------------------------------------------------- urdfdom's reason


def test_urdfdom_reason_reaches_the_one_line_message_and_nothing_reaches_stderr(tmp_path, capfd):
    path = variant(tmp_path, _CLAW_LIMIT, '<limit lower="-1" upper="1"/>')
    with pytest.raises(ModelError) as info:
        load_arm(path)
    message = str(info.value)
    assert message.startswith(f"{path}: Pinocchio could not build the model: ")
    assert "joint [claw]: limit has no effort" in message
    assert "\n" not in message and ".cpp" not in message
    assert capfd.readouterr().err == ""


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("", r':2: <robot name="r">: the robot has no <link> elements'),
        ('<link name="a"/><link name="b"/>', r":2: <robot name=\"r\">: expected one root link, "
                                             r"found root links \['a', 'b'\]"),
    ],
)  # fmt: skip
def test_a_robot_that_is_not_one_tree_is_an_error(tmp_path, body, message):
    path = tmp_path / "robot.urdf"
    path.write_text(f'<?xml version="1.0"?>\n<robot name="r">{body}</robot>\n')
    with pytest.raises(ModelError, match=re.escape(str(path)) + message):
        load_arm(path)


def test_captured_output_restores_the_descriptors_after_an_exception(capfd):
    import os

    lines: list[str] = []
    with pytest.raises(RuntimeError), captured_output(lines, (1, 2)):
        os.write(2, b"Error: from C\n")
        os.write(1, b"printed\n")
        raise RuntimeError
    os.write(2, b"after\n")
    assert lines == ["Error: from C", "printed"]
    assert capfd.readouterr().err == "after\n"
