"""Per-link hydrodynamics: added mass, its Coriolis term, drag, buoyancy."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from tests.support.reference_plant import ARM_NAMES, arm_by_name, random_state
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.hydro import (
    LINK_ADDED,
    congruence,
    link_table,
    motion_transform,
    spheroid_axial_coefficient,
    strip_added_mass,
)
from uvms_dyn.plant.kernels.spatial import force_cross


def test_strip_added_mass_matches_the_formula_sheet_table():
    """Spec §1.2 table, r = 0.05 m, L1 = 0.9 m: m_T = 7.07 kg, I_T = 0.477 kg m², m11 = 0.115 kg."""
    added = strip_added_mass(1000.0, 0.05, 0.9, np.array([1.0, 0.0, 0.0]))
    np.testing.assert_allclose(np.diag(added)[1:3], 7.07, rtol=1e-3)
    np.testing.assert_allclose(np.diag(added)[4:], 0.477, rtol=1e-3)
    np.testing.assert_allclose(added[0, 0], 0.115, rtol=5e-3)
    assert added[3, 3] == 0.0
    assert np.count_nonzero(added - np.diag(np.diag(added))) == 0
    fraction = strip_added_mass(
        1000.0, 0.05, 0.9, np.array([0.0, 0.0, 1.0]), axial="fraction", link_mass=2.0
    )
    np.testing.assert_allclose(fraction[2, 2], 0.2, rtol=1e-12)
    np.testing.assert_allclose(fraction[0, 0], added[1, 1], rtol=1e-12)


def test_spheroid_coefficient_limits():
    assert spheroid_axial_coefficient(1.0, 0.5) == 0.5  # a sphere
    np.testing.assert_allclose(spheroid_axial_coefficient(1.0, 0.4999), 0.5, atol=1e-3)
    assert spheroid_axial_coefficient(10.0, 0.05) < 0.01  # slender: the axial term vanishes


@pytest.mark.parametrize("name", ARM_NAMES)
def test_link_added_mass_symmetric_psd_in_both_frames(name):
    arm = arm_by_name(name)
    assert arm.links
    for link in arm.links:
        for matrix in (
            np.asarray(link.added_mass),
            congruence(np.asarray(link.joint_M_hydro), link.added_mass),
        ):
            scale = np.abs(matrix).max()
            np.testing.assert_allclose(matrix, matrix.T, rtol=0, atol=1e-14 * scale)
            assert np.linalg.eigvalsh(matrix).min() >= -1e-12 * scale


def test_motion_transform_and_congruence_agree_with_pinocchio():
    rng = np.random.default_rng(20)
    placement = pin.SE3(pin.exp3(rng.standard_normal(3)), rng.standard_normal(3))
    x = motion_transform(placement.rotation, placement.translation)
    np.testing.assert_allclose(x, placement.inverse().action, atol=1e-14)
    matrix = rng.standard_normal((6, 6))
    matrix = matrix @ matrix.T
    twist = rng.standard_normal(6)
    moved = congruence(placement.homogeneous, matrix)
    # kinetic energy is the same whichever frame the twist is written in
    np.testing.assert_allclose(
        twist @ moved @ twist, (x @ twist) @ matrix @ (x @ twist), rtol=1e-13
    )


@pytest.mark.parametrize("name", ARM_NAMES)
def test_added_mass_coriolis_does_no_work(name):
    """T5: ν ×* (M_A ν) matches pin.Motion.cross(pin.Force) and is orthogonal to ν, per link."""
    arm = arm_by_name(name)
    table = link_table(arm.links, arm.water.density, arm.water.gravity)
    rng = np.random.default_rng(21)
    for i in range(len(arm.links)):
        added = table.values[i, LINK_ADDED : LINK_ADDED + 36].reshape(6, 6)
        for _ in range(5):
            nu = rng.standard_normal(6)
            momentum = added @ nu
            coriolis = force_cross(nu, momentum)
            expected = pin.Motion(nu).cross(pin.Force(momentum)).vector
            np.testing.assert_allclose(
                coriolis, expected, atol=1e-13 * max(1.0, np.abs(expected).max())
            )
            assert abs(nu @ coriolis) <= 1e-12 * max(1.0, np.abs(nu).max() * np.abs(coriolis).max())


def test_strip_layout_integrates_the_whole_link():
    arm = arm_by_name("uvms_arm")
    table = link_table(arm.links, 1000.0, 9.81)
    for i, link in enumerate(arm.links):
        joint, first, count = table.ints[i]
        assert joint == link.joint_id - 1 and count == link.drag_strips
        offsets, coefficients = table.strips[first : first + count].T
        np.testing.assert_allclose(offsets.sum(), 0.0, atol=1e-14)
        assert np.all(np.abs(offsets) < link.length / 2)
        np.testing.assert_allclose(
            coefficients.sum(),
            0.5 * 1000.0 * link.cd_normal * 2 * link.radius * link.length,
            rtol=1e-12,
        )


def _world_up_in_joint(plant: Plant, q: np.ndarray, joint_id: int) -> np.ndarray:
    pin.forwardKinematics(plant.model, plant.data, q)
    return plant.data.oMi[joint_id].rotation.T @ np.array([0.0, 0.0, 1.0])


@pytest.mark.parametrize("name", ARM_NAMES)
def test_at_rest_in_still_water_only_buoyancy_acts(name):
    """T9a: q̇ = 0, v_c = 0 ⇒ added-mass and drag wrenches vanish; buoyancy is ρgV ẑ at the CoB."""
    plant = Plant(arm_by_name(name))
    q, _ = random_state(plant.arm, np.random.default_rng(22))
    wrenches = plant.link_wrenches(q, np.zeros(plant.nv))
    np.testing.assert_allclose(wrenches.relative_twist, 0.0, atol=0)
    np.testing.assert_allclose(wrenches.added_mass, 0.0, atol=0)
    np.testing.assert_allclose(wrenches.drag, 0.0, atol=0)
    for i, link in enumerate(plant.arm.links):
        force = (
            plant.water.density
            * plant.water.gravity
            * link.volume
            * _world_up_in_joint(plant, q, link.joint_id)
        )
        expected = np.concatenate([force, np.cross(link.center_of_buoyancy, force)])
        np.testing.assert_allclose(wrenches.buoyancy[i], expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(wrenches.total, wrenches.buoyancy, atol=0)


@pytest.mark.parametrize("name", ARM_NAMES)
def test_current_along_a_link_gives_only_axial_drag_on_it(name):
    """T9b: current along a link's axis, arm at rest ⇒ a force along the axis at the centroid."""
    arm = arm_by_name(name)
    q, _ = random_state(arm, np.random.default_rng(23))
    data = arm.create_data()
    pin.forwardKinematics(arm.model, data, q)
    for i, link in enumerate(arm.links):
        placement = np.asarray(link.joint_M_hydro)
        axis_joint = placement[:3, :3] @ np.asarray(link.axis)
        axis_world = data.oMi[link.joint_id].rotation @ axis_joint
        plant = Plant(arm, arm.water.replace(current=0.3 * axis_world))
        drag = plant.link_wrenches(q, np.zeros(arm.nv)).drag[i]
        force, moment = drag[:3], drag[3:]
        assert force @ axis_joint > 0.0  # the current pushes the link along itself
        np.testing.assert_allclose(
            np.cross(force, axis_joint), 0.0, atol=1e-12 * np.abs(force).max()
        )
        np.testing.assert_allclose(
            moment, np.cross(placement[:3, 3], force), atol=1e-12 * np.abs(force).max()
        )


@pytest.mark.parametrize("name", ARM_NAMES)
def test_drag_dissipates_on_some_link_in_a_current(name):
    """T6 (q̇ᵀτ_drag < 0 in still water, per-link power <= 0 in a current) is in
    uvms_dyn.testing; here: in a current, some link's power relative to the water is < 0."""
    arm = arm_by_name(name)
    flowing = Plant(arm, arm.water.replace(current=[0.4, 0.2, -0.1]))
    rng = np.random.default_rng(24)
    for _ in range(20):
        q, v = random_state(arm, rng)
        wrenches = flowing.link_wrenches(q, v)
        power = np.einsum("ij,ij->i", wrenches.drag, wrenches.relative_twist)
        assert power.min() < 0.0
