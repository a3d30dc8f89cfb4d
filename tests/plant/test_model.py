"""The shipped arm against Table 1, an independent FK, and the loader's validation rules."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from uvms_dyn import ModelError, load_arm
from uvms_dyn.assets import SHIPPED_ARM, URDF_DIR
from uvms_dyn.cli import main
from uvms_dyn.paper import experiment_angles

SHIPPED_TEXT = SHIPPED_ARM.read_text()


@pytest.fixture(scope="module")
def arm():
    return load_arm()


def test_joint_order_and_names(arm):
    assert arm.joint_names == ("neck", "shoulder", "elbow", "wrist", "claw")
    assert [joint.index for joint in arm.joints] == [0, 1, 2, 3, 4]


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


def test_angle_maps_accept_every_paper_experiment_angle(arm):
    angles = experiment_angles()
    assert sorted(angles) == ["elbow", "neck", "shoulder", "wrist"]
    arm.check_paper_angles(angles, "paper.toml")  # raises on any angle outside the limits


def test_angle_map_round_trip(arm):
    rng = np.random.default_rng(3)
    q = rng.uniform(arm.model.lowerPositionLimit, arm.model.upperPositionLimit, size=(7, arm.nv))
    np.testing.assert_allclose(arm.to_joint(arm.to_paper(q)), q, rtol=0, atol=1e-13)
    np.testing.assert_allclose(arm.rate_to_joint(arm.rate_to_paper(q)), q, rtol=0, atol=1e-13)
    # Documented zeros: the shoulder at eta = 90 deg holds the upper arm horizontal.
    np.testing.assert_allclose(arm.to_paper(np.zeros(arm.nv)), [90, 90, 180, 180, 90])


def test_loaded_arm_is_immutable(arm):
    with pytest.raises(AttributeError):
        arm.links = ()  # type: ignore[misc]
    with pytest.raises(ValueError):
        arm.links[0].added_mass[0, 0] = 1.0


def test_added_mass_matches_strip_formulas(arm):
    """Upper arm, r = 0.05 m, L = 0.9 m: the formula sheet lists 7.07 kg, 0.477 kg m², 0.115 kg."""
    upper = next(link for link in arm.links if link.link == "upper_arm")
    np.testing.assert_allclose(
        upper.added_mass.diagonal(), [0.115, 7.07, 7.07, 0, 0.477, 0.477], atol=5e-3
    )


# --------------------------------------------------------------------- validation rules


def _variant(tmp_path: Path, old: str, new: str, count: int = 1) -> Path:
    """Write the shipped URDF with ``old`` replaced by ``new`` (which must occur)."""
    assert SHIPPED_TEXT.count(old) >= count, f"fixture text not found: {old!r}"
    path = tmp_path / "variant.urdf"
    path.write_text(SHIPPED_TEXT.replace(old, new, count))
    return path


def _line_of(path: Path, needle: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if needle in line)


def test_missing_file(tmp_path):
    with pytest.raises(ModelError, match=r"not found.*nothing\.urdf"):
        load_arm(tmp_path / "nothing.urdf")


def test_malformed_xml_names_file_and_line(tmp_path):
    path = _variant(tmp_path, '<link name="forearm">', '<link name="forearm"')
    line = _line_of(path, '<link name="forearm"')
    with pytest.raises(ModelError, match=rf"variant.urdf:({line}|{line + 1}): malformed XML"):
        load_arm(path)


def test_extension_naming_unknown_link(tmp_path):
    path = _variant(tmp_path, '<hydrodynamics link="forearm">', '<hydrodynamics link="fore_arm">')
    with pytest.raises(ModelError, match=r"link='fore_arm' is not a link.*'forearm'"):
        load_arm(path)


def test_extension_naming_unknown_joint(tmp_path):
    path = _variant(tmp_path, '<joint_extension joint="elbow">', '<joint_extension joint="elbw">')
    with pytest.raises(ModelError, match=r"joint='elbw' is not a joint.*'elbow'"):
        load_arm(path)


def test_missing_field(tmp_path):
    path = _variant(tmp_path, '<volume value="0.0012"/>', "")
    with pytest.raises(
        ModelError, match=r'<hydrodynamics link="forearm">: missing child element <volume>'
    ):
        load_arm(path)


def test_non_numeric_field(tmp_path):
    path = _variant(tmp_path, '<volume value="0.0012"/>', '<volume value="1.2 L"/>')
    with pytest.raises(ModelError, match=r"<volume>: attribute value='1.2 L' is not a number"):
        load_arm(path)


def test_wrong_number_of_entries(tmp_path):
    old = '<linear_damping frame="hydro">0.5 0.5 0.5 0.01 0.01 0.01</linear_damping>'
    path = _variant(tmp_path, old, '<linear_damping frame="hydro">0.5 0.5 0.5</linear_damping>')
    with pytest.raises(ModelError, match=r"linear_damping: expected 6 numbers, got 3"):
        load_arm(path)


def _matrix_element(matrix: np.ndarray) -> str:
    return (
        '<added_mass frame="hydro">' + " ".join(f"{x:g}" for x in matrix.ravel()) + "</added_mass>"
    )


STRIP = '<added_mass frame="hydro" model="strip" ca="1.0" axial="spheroid"/>'


def test_explicit_added_mass_is_used(tmp_path):
    matrix = np.diag([0.2, 5.0, 5.0, 0.0, 0.3, 0.3])
    arm = load_arm(_variant(tmp_path, STRIP, _matrix_element(matrix)))
    np.testing.assert_array_equal(arm.links[0].added_mass, matrix)


def test_added_mass_not_symmetric(tmp_path):
    matrix = np.diag([0.2, 5.0, 5.0, 0.0, 0.3, 0.3])
    matrix[1, 5] = 0.4
    with pytest.raises(
        ModelError, match=r"<added_mass>: added_mass is not symmetric: entry \(1,5\) = 0.4"
    ):
        load_arm(_variant(tmp_path, STRIP, _matrix_element(matrix)))


def test_added_mass_not_psd(tmp_path):
    matrix = np.diag([0.2, 5.0, -5.0, 0.0, 0.3, 0.3])
    with pytest.raises(ModelError, match=r"not positive semi-definite \(smallest eigenvalue -5\)"):
        load_arm(_variant(tmp_path, STRIP, _matrix_element(matrix)))


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            '<mass value="1.5"/>',
            '<mass value="-1.5"/>',
            r"<mass>: attribute value='-1.5' must be >= 0",
        ),
        ('<volume value="0.0012"/>', '<volume value="-0.0012"/>', r"value='-0.0012' must be >= 0"),
        (
            '<shape type="cylinder" radius="0.05" length="0.6" axis="x"/>',
            '<shape type="cylinder" radius="-0.05" length="0.6" axis="x"/>',
            r"<shape>: attribute radius='-0.05' must be > 0",
        ),
        (
            '<shape type="cylinder" radius="0.05" length="0.6" axis="x"/>',
            '<shape type="cylinder" radius="0.05" length="0" axis="x"/>',
            r"<shape>: attribute length='0' must be > 0",
        ),
    ],
    ids=["mass", "volume", "radius", "length"],
)
def test_negative_quantities(tmp_path, old, new, message):
    path = _variant(tmp_path, old, new)
    with pytest.raises(ModelError, match=message) as info:
        load_arm(path)
    assert f"variant.urdf:{_line_of(path, new)}:" in str(info.value)


def test_inertia_not_positive_definite(tmp_path):
    old = '<inertia ixx="0.00375" ixy="0" ixz="0" iyy="0.046875" iyz="0" izz="0.046875"/>'
    new = '<inertia ixx="-0.00375" ixy="0" ixz="0" iyy="0.046875" iyz="0" izz="0.046875"/>'
    with pytest.raises(
        ModelError, match=r'link "forearm": inertia matrix is not positive definite'
    ):
        load_arm(_variant(tmp_path, old, new))


def test_inertia_violates_triangle_inequality(tmp_path):
    old = '<inertia ixx="0.00375" ixy="0" ixz="0" iyy="0.046875" iyz="0" izz="0.046875"/>'
    new = '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.046875" iyz="0" izz="0.046875"/>'
    with pytest.raises(
        ModelError, match=r'link "forearm": principal moments .* triangle inequality'
    ):
        load_arm(_variant(tmp_path, old, new))


def test_angle_map_outside_limits_is_caught(tmp_path):
    """With Table 1's wrist range (90..270 deg) step set 1's initial 60 deg is unreachable."""
    old = '<limit lower="-3.141592653589793" upper="1.5707963267948966" effort="24"'
    new = '<limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="24"'
    arm = load_arm(_variant(tmp_path, old, new))
    with pytest.raises(
        ModelError, match=r"paper.toml: joint 'wrist' angle 60.0 deg .* \[90, 270\]"
    ):
        arm.check_paper_angles(experiment_angles(), "paper.toml")


def test_angle_map_sign_must_be_unit(tmp_path):
    path = _variant(
        tmp_path, '<angle_map sign="1" offset="180"/>', '<angle_map sign="2" offset="180"/>'
    )
    with pytest.raises(ModelError, match=r"<angle_map>: sign='2'; expected 1 or -1"):
        load_arm(path)


def test_unknown_actuator_model(tmp_path):
    path = _variant(tmp_path, '<actuator model="valve">', '<actuator model="servo">')
    with pytest.raises(
        ModelError, match=r"model='servo'; expected one of \['valve', 'lag', 'ideal'\]"
    ):
        load_arm(path)


# ------------------------------------------------------------------------------- CLI


def test_cli_model_text(capsys):
    assert main(["model"]) == 0
    out = capsys.readouterr().out
    assert "upper_arm" in out and "shoulder" in out and "[-30, 180]" in out


def test_cli_model_json(capsys):
    assert main(["model", str(SHIPPED_ARM), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert [link["name"] for link in summary["links"]][:2] == ["neck_link", "upper_arm"]
    assert [joint["name"] for joint in summary["joints"]] == list(load_arm().joint_names)
    upper = summary["links"][1]
    # Net weight in water: (2.0 kg - 1000 kg/m^3 * 0.0016 m^3) * 9.81 m/s^2.
    assert upper["net_weight_in_water_N"] == pytest.approx(0.4 * 9.81, rel=1e-12)


def test_cli_reports_model_errors(tmp_path, capsys):
    assert main(["model", str(tmp_path / "none.urdf")]) == 2
    assert "error: URDF file not found" in capsys.readouterr().err
