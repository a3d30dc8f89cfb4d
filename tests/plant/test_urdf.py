"""The URDF reader: the shipped arm against Table 1 and an independent FK, and its error table."""

from __future__ import annotations

import itertools
import re
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from tests.support.urdf_variants import line_of, variant
from uvms_dyn import ModelError, load_arm
from uvms_dyn.assets import SHIPPED_ARM, URDF_DIR
from uvms_dyn.plant.actuator import ActuatorParams
from uvms_dyn.plant.urdf import DERIVED_SPEED_MAX
from uvms_dyn.plant.water import Water


@pytest.fixture(scope="module")
def arm():
    return load_arm()


def test_table1_masses(arm):
    masses = {link.link: link.link_mass for link in arm.links}
    assert masses == {
        "neck_link": 5.5,
        "upper_arm": 2.0,
        "forearm": 1.5,
        "wrist_link": 1.0,
        "claw_link": 1.0,
    }
    # The same masses reach Pinocchio's inertias (one body per joint).
    body_masses = [arm.model.inertias[i].mass for i in range(1, arm.model.njoints)]
    np.testing.assert_allclose(body_masses, [5.5, 2.0, 1.5, 1.0, 1.0], rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_table1_link_lengths_from_forward_kinematics(arm, seed):
    """Distances between consecutive joint origins are a0..a4 of Table 1, in any configuration."""
    data = arm.create_data()
    rng = np.random.default_rng(seed)
    low, high = arm.model.lowerPositionLimit, arm.model.upperPositionLimit
    pin.framesForwardKinematics(arm.model, data, rng.uniform(low, high))
    origins = [data.oMi[i].translation for i in range(1, arm.model.njoints)]
    origins.append(data.oMf[arm.model.getFrameId("claw_tip")].translation)
    lengths = [np.linalg.norm(b - a) for a, b in itertools.pairwise(origins)]
    np.testing.assert_allclose(lengths, [0.0, 0.9, 0.6, 0.4, 0.48], rtol=0, atol=1e-12)


def test_forward_kinematics_matches_yourdfpy(arm):
    """Pinocchio's FK against yourdfpy's independent implementation at 50 random configurations."""
    robot = yourdfpy.URDF.load(str(SHIPPED_ARM), build_scene_graph=True, load_meshes=False)
    assert list(robot.actuated_joint_names) == list(arm.joint_names)
    data = arm.create_data()
    rng = np.random.default_rng(42)
    low, high = arm.model.lowerPositionLimit, arm.model.upperPositionLimit
    frames = ["neck_link", "upper_arm", "forearm", "wrist_link", "claw_link", "claw_tip"]
    for _ in range(50):
        q = rng.uniform(low, high)
        pin.framesForwardKinematics(arm.model, data, q)
        robot.update_cfg(q)
        for frame in frames:
            expected = robot.get_transform(frame)
            actual = data.oMf[arm.model.getFrameId(frame)].homogeneous
            np.testing.assert_allclose(actual, expected, rtol=0, atol=1e-12, err_msg=frame)


@pytest.mark.parametrize("urdf", sorted(URDF_DIR.glob("*.urdf")), ids=lambda p: p.name)
def test_every_shipped_urdf_loads(urdf):
    arm = load_arm(urdf)
    assert arm.nv == arm.model.nv > 0
    assert len(arm.links) > 0


def test_added_mass_matches_strip_formulas(arm):
    """Upper arm, r = 0.05 m, L = 0.9 m: docs/model.md lists 7.07 kg, 0.477 kg m², 0.115 kg."""
    upper = next(link for link in arm.links if link.link == "upper_arm")
    np.testing.assert_allclose(
        upper.added_mass.diagonal(), [0.115, 7.07, 7.07, 0, 0.477, 0.477], atol=5e-3
    )


def test_declared_water_is_read_and_defaults_fill_what_is_left_out(arm, tmp_path):
    assert (arm.water.density, arm.water.gravity, arm.water.kinematic_viscosity) == (
        1000.0,
        9.81,
        1.0e-6,
    )
    np.testing.assert_array_equal(arm.water.current.velocity(12.0), [0.0, 0.0, 0.0])
    sea = load_arm(
        variant(
            tmp_path,
            '<fluid density="1000.0" kinematic_viscosity="1.0e-6"/>\n'
            '    <gravity value="9.81"/>\n'
            '    <current frame="world" xyz="0 0 0"/>',
            '<fluid density="1025.0"/>\n    <current frame="world" xyz="0.2 0 -0.1"/>',
        )
    )
    assert (sea.water.density, sea.water.gravity) == (1025.0, Water().gravity)
    assert sea.water.kinematic_viscosity == Water().kinematic_viscosity
    np.testing.assert_array_equal(sea.water.current.velocity(3.0), [0.2, 0.0, -0.1])


def test_joint_without_actuator_gets_a_valve_from_its_urdf_limits(tmp_path):
    """No <actuator>: stall torque = effort limit, no-load speed = velocity limit."""
    block = (
        '<actuator model="valve">\n'
        '      <voltage max="40.0" deadband="3.0"/>\n'
        '      <dead_time value="0.05"/>\n'
        '      <spool time_constant="0.03"/>\n'
        '      <valve no_load_speed="0.25" pressure_gain="120.0" torque_max="30.0"/>\n'
        '      <friction viscous="1.0" coulomb="1.0" velocity_scale="0.05"/>\n'
        "    </actuator>"
    )
    neck = load_arm(variant(tmp_path, block, "")).joints[0]
    params = neck.actuator
    assert (params.model, params.torque_max, params.no_load_speed) == (
        "valve",
        neck.effort,
        neck.velocity,
    )
    assert params.pressure_gain == neck.effort / neck.velocity


def test_a_derived_valve_is_no_faster_than_a_hydraulic_one(tmp_path):
    """A URDF velocity limit above DERIVED_SPEED_MAX (an electric arm's) is capped; the stall
    torque stays the effort limit."""
    path = tmp_path / "fast.urdf"
    path.write_text(
        '<robot name="fast"><link name="a"/><link name="b"><inertial><mass value="1"/>'
        '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
        '<limit lower="-1" upper="1" effort="80" velocity="30"/></joint></robot>'
    )
    joint = load_arm(path).joints[0]
    assert joint.velocity == 30.0
    assert (joint.actuator.no_load_speed, joint.actuator.torque_max) == (DERIVED_SPEED_MAX, 80.0)
    assert joint.actuator.pressure_gain == 80.0 / DERIVED_SPEED_MAX


def test_optional_actuator_values_take_their_defaults(tmp_path):
    """No deadband attribute: none (0 V); no <friction>: the ActuatorParams defaults."""
    path = variant(
        tmp_path,
        '<voltage max="40.0" deadband="3.0"/>',
        '<voltage max="40.0"/>',
    )
    path.write_text(
        path.read_text().replace(
            '<friction viscous="1.0" coulomb="1.0" velocity_scale="0.05"/>', "", 1
        )
    )
    neck = load_arm(path).joints[0].actuator
    defaults = ActuatorParams()
    assert neck.deadband == 0.0
    assert (neck.viscous, neck.coulomb, neck.velocity_scale) == (
        defaults.viscous,
        defaults.coulomb,
        defaults.velocity_scale,
    )
    assert (neck.voltage_max, neck.torque_max, neck.dead_time) == (40.0, 30.0, 0.05)


def test_explicit_added_mass_is_used(tmp_path):
    matrix = np.diag([0.2, 5.0, 5.0, 0.0, 0.3, 0.3])
    arm = load_arm(variant(tmp_path, STRIP, _matrix_element(matrix)))
    np.testing.assert_array_equal(arm.links[0].added_mass, matrix)


def test_missing_file(tmp_path):
    with pytest.raises(ModelError, match=r"not found.*nothing\.urdf"):
        load_arm(tmp_path / "nothing.urdf")


# --------------------------------------------------------------------- validation rules


def _matrix_element(matrix: np.ndarray) -> str:
    return (
        '<added_mass frame="hydro">' + " ".join(f"{x:g}" for x in matrix.ravel()) + "</added_mass>"
    )


STRIP = '<added_mass frame="hydro" model="strip" ca="1.0" axial="spheroid"/>'
_ASYMMETRIC = np.diag([0.2, 5.0, 5.0, 0.0, 0.3, 0.3])
_ASYMMETRIC[1, 5] = 0.4
_FOREARM_INERTIA = '<inertia ixx="0.00375" ixy="0" ixz="0" iyy="0.046875" iyz="0" izz="0.046875"/>'
_CYLINDER = '<shape type="cylinder" radius="0.05" length="0.6" axis="x"/>'


class Broken(NamedTuple):
    """One mutation of the shipped URDF and the ModelError it must give.

    Attributes:
        old: Text of the shipped URDF (its first occurrence is replaced).
        new: Replacement text.
        message: Regular expression the message must contain (element, value, rule).
        at: Text on the line the message must name (default: ``new``).
        later: The message may name up to this many lines after that one (XML
            parsers report a broken tag where they notice it).
    """

    old: str
    new: str
    message: str
    at: str | None = None
    later: int = 0


BROKEN = {
    "malformed_xml": Broken(
        '<link name="forearm">', '<link name="forearm"', r"malformed XML", later=1
    ),
    "unknown_link": Broken(
        '<hydrodynamics link="forearm">',
        '<hydrodynamics link="fore_arm">',
        r"link='fore_arm' is not a link.*'forearm'",
    ),
    "unknown_joint": Broken(
        '<joint_extension joint="elbow">',
        '<joint_extension joint="elbw">',
        r"joint='elbw' is not a joint.*'elbow'",
    ),
    "missing_field": Broken(
        '<volume value="0.0012"/>',
        "",
        r'<hydrodynamics link="forearm">: missing child element <volume>',
        at='<hydrodynamics link="forearm">',
    ),
    "non_numeric_field": Broken(
        '<volume value="0.0012"/>',
        '<volume value="1.2 L"/>',
        r"<volume>: attribute value='1.2 L' is not a number",
    ),
    "wrong_number_of_entries": Broken(
        '<linear_damping frame="hydro">0.5 0.5 0.5 0.01 0.01 0.01</linear_damping>',
        '<linear_damping frame="hydro">0.5 0.5 0.5</linear_damping>',
        r"<linear_damping>: linear_damping: expected 6 numbers, got 3",
    ),
    "added_mass_not_symmetric": Broken(
        STRIP,
        _matrix_element(_ASYMMETRIC),
        r"<added_mass>: added_mass is not symmetric: entry \(1,5\) = 0.4",
    ),
    "added_mass_not_psd": Broken(
        STRIP,
        _matrix_element(np.diag([0.2, 5.0, -5.0, 0.0, 0.3, 0.3])),
        r"<added_mass>: added_mass is not positive semi-definite \(smallest eigenvalue -5\)",
    ),
    "negative_mass": Broken(
        '<mass value="1.5"/>',
        '<mass value="-1.5"/>',
        r"<mass>: attribute value='-1.5' must be >= 0",
    ),
    "negative_volume": Broken(
        '<volume value="0.0012"/>',
        '<volume value="-0.0012"/>',
        r"<volume>: attribute value='-0.0012' must be >= 0",
    ),
    "negative_radius": Broken(
        _CYLINDER,
        _CYLINDER.replace('radius="0.05"', 'radius="-0.05"'),
        r"<shape>: attribute radius='-0.05' must be > 0",
    ),
    "zero_length": Broken(
        _CYLINDER,
        _CYLINDER.replace('length="0.6"', 'length="0"'),
        r"<shape>: attribute length='0' must be > 0",
    ),
    "box_size_not_numbers": Broken(
        '<box size="0.60 0.40 0.15"/>',
        '<box size="abc"/>',
        r"<box>: attribute size: expected 3 numbers, got 1: 'abc'",
    ),
    "box_size_non_numeric_entry": Broken(
        '<box size="0.60 0.40 0.15"/>',
        '<box size="0.60 0.40 nan"/>',
        r"<box>: attribute size: non-numeric entry in '0.60 0.40 nan'",
    ),
    "origin_with_commas": Broken(
        '<origin xyz="0.45 0 0" rpy="0 0 0"/>',
        '<origin xyz="0,0,0" rpy="0 0 0"/>',
        r"<origin>: attribute xyz: expected 3 numbers, got 1: '0,0,0'",
    ),
    "negative_box_size": Broken(
        '<box size="0.60 0.40 0.15"/>',
        '<box size="0.60 -0.40 0.15"/>',
        r"<box>: attribute size='0.60 -0.40 0.15' must be >= 0",
    ),
    "cylinder_without_length": Broken(
        '<cylinder radius="0.15" length="0.16"/>',
        '<cylinder radius="0.15"/>',
        r"<cylinder>: missing attribute 'length'",
    ),
    "geometry_without_shape": Broken(
        '<geometry><cylinder radius="0.15" length="0.16"/></geometry>',
        "<geometry></geometry>",
        r"<geometry>: expected one of <box>, <cylinder>, <sphere>, <mesh>; found \[\]",
    ),
    "inertia_missing_moment": Broken(
        _FOREARM_INERTIA,
        _FOREARM_INERTIA.replace(' izz="0.046875"', ""),
        r"<inertia>: missing attribute 'izz'",
    ),
    "zero_joint_axis": Broken(
        '<axis xyz="1 0 0"/>',
        '<axis xyz="0 0 0"/>',
        r'<axis>: joint axis xyz=\'0 0 0\' has no direction',
    ),
    "unknown_joint_type": Broken(
        '<joint name="claw" type="revolute">',
        '<joint name="claw" type="ball">',
        r'<joint name="claw">: type=\'ball\'; expected one of \[\'revolute\', \'continuous\'',
    ),
    "planar_joint": Broken(
        '<joint name="claw" type="revolute">',
        '<joint name="claw" type="planar">',
        r'<joint name="claw">: planar joints \(3 DOF\) are not supported',
    ),
    "joint_of_an_unknown_link": Broken(
        '<child link="claw_link"/>',
        '<child link="claw"/>',
        r"<child link=\"claw\">: link='claw' is not a <link> of this robot",
    ),
    "link_with_two_parents": Broken(
        '<joint name="claw_tip_joint" type="fixed">\n    <parent link="claw_link"/>\n'
        '    <child link="claw_tip"/>',
        '<joint name="claw_tip_joint" type="fixed">\n    <parent link="claw_link"/>\n'
        '    <child link="forearm"/>',
        r"<joint name=\"claw_tip_joint\">: link 'forearm' is the child of a second joint "
        r"\(first: 'elbow'",
        at='<joint name="claw_tip_joint" type="fixed">',
    ),
    "limits_reversed": Broken(
        'lower="-1.5707963267948966" upper="1.5707963267948966" effort="1"',
        'lower="1.5707963267948966" upper="-1.5707963267948966" effort="1"',
        r"<limit>: limits lower=1\.5708 > upper=-1\.5708",
    ),
    "drag_model_nan": Broken(
        '<drag model="strip" strips="12" cd_normal="1.1" cd_axial="0.9"/>',
        '<drag model="nan" strips="12" cd_normal="1.1" cd_axial="0.9"/>',
        r"<drag>: model='nan'; expected one of \['strip'\]",
    ),
    "unknown_extension_attribute": Broken(
        '<volume value="0.0012"/>',
        '<volume value="0.0012" unit="m3"/>',
        r"<volume>: unknown attribute 'unit'; valid: \['value'\]",
    ),
    "unknown_extension_child": Broken(
        '<volume value="0.0012"/>',
        '<volume value="0.0012"/>\n    <buoyancy value="1"/>',
        r"<buoyancy>: unknown element <buoyancy> in <hydrodynamics> "
        r"\(did you mean 'center_of_buoyancy'\?\)",
        at="<buoyancy",
    ),
    "extension_child_twice": Broken(
        '<volume value="0.0012"/>',
        '<volume value="0.0012"/><volume value="0.001"/>',
        r"<volume>: second <volume> \(first at line",
    ),
    "non_finite_extension_number": Broken(
        '<drag model="strip" strips="12" cd_normal="1.1" cd_axial="0.9"/>',
        '<drag model="strip" strips="12" cd_normal="inf" cd_axial="0.9"/>',
        r"<drag>: attribute cd_normal='inf' is not a number",
    ),
    "angle_map_sign_not_unit": Broken(
        '<angle_map sign="1" offset="180"/>',
        '<angle_map sign="2" offset="180"/>',
        r"<angle_map>: angle map sign=2\.0, expected 1 or -1",
    ),
    "unknown_actuator_model": Broken(
        '<actuator model="valve">',
        '<actuator model="servo">',
        r"<actuator>: joint 'neck': actuator model 'servo'; valid: \['valve', 'lag', 'ideal'\]",
    ),
    "actuator_deadband_above_saturation": Broken(
        '<voltage max="40.0" deadband="3.0"/>',
        '<voltage max="40.0" deadband="50.0"/>',
        r"<actuator>: joint 'neck': actuator deadband=50\.0 V must be below voltage_max=40\.0 V",
        at='<actuator model="valve">',
    ),
    "actuator_zero_torque_clip": Broken(
        'pressure_gain="120.0" torque_max="30.0"',
        'pressure_gain="120.0" torque_max="0"',
        r"<actuator>: joint 'neck': actuator torque_max=0\.0, expected > 0",
        at='<actuator model="valve">',
    ),
    "actuator_missing_dead_time": Broken(
        '<dead_time value="0.05"/>',
        "",
        r"<actuator>: missing child element <dead_time>",
        at='<actuator model="valve">',
    ),
    "negative_water_density": Broken(
        '<fluid density="1000.0"',
        '<fluid density="-1000.0"',
        r"<hydro_environment>: water density: expected a finite number >= 0, got -1000\.0",
        at="<hydro_environment>",
    ),
}


@pytest.mark.parametrize("case", BROKEN.values(), ids=BROKEN.keys())
def test_invalid_urdf_is_a_model_error_naming_file_line_element_and_value(tmp_path, case):
    path = variant(tmp_path, case.old, case.new)
    line = line_of(path, case.at if case.at is not None else case.new)
    lines = "|".join(str(line + k) for k in range(case.later + 1))
    with pytest.raises(ModelError, match=case.message) as info:
        load_arm(path)
    assert re.search(rf"{re.escape(str(path))}:({lines}): ", str(info.value)), str(info.value)
