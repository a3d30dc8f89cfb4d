"""The arm model: joint order, paper-angle maps, paper limits, immutability."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tests.support.urdf_variants import variant
from uvms_dyn import ModelError, load_arm
from uvms_dyn.errors import InputError
from uvms_dyn.paper import experiment_angles
from uvms_dyn.plant.arm import AngleMap


@pytest.fixture(scope="module")
def arm():
    return load_arm()


def test_joint_order_and_names(arm):
    assert arm.joint_names == ("neck", "shoulder", "elbow", "wrist", "claw")
    assert [joint.index for joint in arm.joints] == [0, 1, 2, 3, 4]
    assert [arm.joint_index(name) for name in arm.joint_names] == [0, 1, 2, 3, 4]
    with pytest.raises(ModelError, match=r"unknown joint 'knee'; joints: \['neck'"):
        arm.joint_index("knee")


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


def test_angle_map_of_joints_converts_like_each_joints_own_map():
    """The arm's map (all joints, or joints [3, 0]) converts column by column like JointInfo's."""
    shipped = load_arm()
    joints = list(shipped.joints)
    joints[3] = dataclasses.replace(joints[3], angle_map=AngleMap(-1.0, 200.0))
    arm = dataclasses.replace(shipped, joints=tuple(joints))
    rng = np.random.default_rng(4)
    q = rng.uniform(-1.0, 1.0, size=(6, arm.nv))
    eta = arm.to_paper(q)
    for j, joint in enumerate(arm.joints):
        single = joint.angle_map
        np.testing.assert_array_equal(eta[:, j], single.to_paper(q[:, j]))
        np.testing.assert_array_equal(arm.to_joint(eta)[:, j], single.to_joint(eta[:, j]))
        np.testing.assert_array_equal(arm.rate_to_paper(q)[:, j], single.rate_to_paper(q[:, j]))
        np.testing.assert_array_equal(arm.rate_to_joint(eta)[:, j], single.rate_to_joint(eta[:, j]))
    np.testing.assert_allclose(arm.to_paper(np.radians([0, 0, 0, 10.0, 0]))[3], 190.0, atol=1e-12)
    subset = arm.angle_map([3, 0])
    np.testing.assert_array_equal(subset.sign, [-1.0, 1.0])
    np.testing.assert_array_equal(subset.offset, [200.0, 90.0])
    np.testing.assert_array_equal(subset.to_paper(q[:, [3, 0]]), eta[:, [3, 0]])
    np.testing.assert_array_equal(subset.to_joint(eta[:, [3, 0]]), arm.to_joint(eta)[:, [3, 0]])
    np.testing.assert_array_equal(arm.angle_map().sign, [1.0, 1.0, 1.0, -1.0, 1.0])
    with pytest.raises(ValueError):
        arm.angle_map().sign[0] = -1.0  # read-only
    with pytest.raises(InputError, match=r"^joints: index 5 is not in 0\.\.4"):
        arm.angle_map([0, 5])


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"sign": 2.0}, r"^angle map sign=2\.0, expected 1 or -1"),
        ({"sign": 0.0}, r"^angle map sign=0\.0, expected 1 or -1"),
        ({"offset": math.inf}, r"^angle map offset=inf, expected a finite number"),
        ({"sign": "up"}, r"^angle map sign='up', offset=0\.0, expected numbers"),
        (
            {"sign": np.ones(3), "offset": np.zeros(2)},
            r"^angle map sign shape \(3,\), offset shape \(2,\)",
        ),
        ({"sign": np.array([1.0, -2.0]), "offset": np.zeros(2)}, r"sign=array\(\[ 1\., -2\.\]\)"),
    ],
    ids=["two", "zero", "infinite_offset", "text", "shapes", "array_sign"],
)
def test_angle_map_rejects_bad_values(arguments, message):
    with pytest.raises(InputError, match=message):
        AngleMap(**arguments)


def test_angle_map_outside_limits_is_caught(tmp_path):
    """With Table 1's wrist range (90..270 deg) step set 1's initial 60 deg is unreachable."""
    old = '<limit lower="-3.141592653589793" upper="1.5707963267948966" effort="24"'
    new = '<limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="24"'
    arm = load_arm(variant(tmp_path, old, new))
    with pytest.raises(
        ModelError, match=r"paper.toml: joint 'wrist' angle 60.0 deg .* \[90, 270\]"
    ):
        arm.check_paper_angles(experiment_angles(), "paper.toml")


def test_loaded_arm_is_immutable(arm):
    with pytest.raises(AttributeError):
        arm.links = ()  # type: ignore[misc]
    with pytest.raises(ValueError):
        arm.links[0].added_mass[0, 0] = 1.0
    with pytest.raises(AttributeError):
        arm.joints[0].angle_map.sign = -1.0  # type: ignore[misc]
