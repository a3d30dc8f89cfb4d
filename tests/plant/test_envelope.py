"""Hydrodynamic links derived from collision geometry (arms without <hydrodynamics>)."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from tests.support.reference_plant import arm_by_name
from uvms_dyn.errors import ModelError
from uvms_dyn.plant.envelope import LINEARISATION_SPEED, derive_link_hydro
from uvms_dyn.plant.hydro import (
    CD_AXIAL,
    CD_NORMAL,
    DRAG_STRIPS,
    LINK_AXIAL,
    congruence,
    link_table,
)
from uvms_dyn.plant.water import Water


def test_envelope_of_the_shipped_cylinders_is_the_cylinders_themselves():
    arm = arm_by_name("uvms_arm")
    masses = {link.link: link.link_mass for link in arm.links}
    derived = {
        link.link: link
        for link in derive_link_hydro(arm.model, arm.collision_model, arm.water, masses)
    }
    assert set(derived) == {link.link for link in arm.links}
    for declared in arm.links:
        link = derived[declared.link]
        assert link.source == "geometry"
        np.testing.assert_allclose(
            link.volume, np.pi * declared.radius**2 * declared.length, rtol=1e-12
        )
        if declared.length < 2.0 * declared.radius:
            # The flat neck turret: its longest extent, the envelope's axis by construction
            # (module docstring of envelope.py), is a diameter, not the cylinder's axis.
            assert declared.link == "neck_link"
            np.testing.assert_allclose(link.length, 2.0 * declared.radius, rtol=1e-9)
            continue
        declared_axis = np.asarray(declared.joint_M_hydro)[:3, :3] @ np.asarray(declared.axis)
        axis = np.asarray(link.joint_M_hydro)[:3, :3] @ np.asarray(link.axis)
        np.testing.assert_allclose(abs(axis @ declared_axis), 1.0, atol=1e-9)
        np.testing.assert_allclose(link.radius, declared.radius, rtol=1e-9)
        np.testing.assert_allclose(link.length, declared.length, rtol=1e-9)
        np.testing.assert_allclose(
            np.asarray(link.joint_M_hydro)[:3, 3],
            np.asarray(declared.joint_M_hydro)[:3, 3],
            atol=1e-12,
        )
        np.testing.assert_allclose(  # the same operator in the joint frame (H axes may differ)
            congruence(np.asarray(link.joint_M_hydro), link.added_mass),
            congruence(np.asarray(declared.joint_M_hydro), declared.added_mass),
            rtol=1e-9,
            atol=1e-12,
        )


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_example_robots_get_envelopes_from_their_collision_geometry(name):
    arm = arm_by_name(name)
    by_link: dict[str, float] = {}
    for geometry_object in arm.collision_model.geometryObjects:
        if geometry_object.parentJoint == 0:
            continue
        link = arm.model.frames[geometry_object.parentFrame].name
        geometry = geometry_object.geometry
        if isinstance(geometry, coal.Box):
            volume = 8.0 * float(np.prod(geometry.halfSide))
        else:
            volume = geometry.computeVolume()  # coal's own mesh volume, independent of trimesh
        by_link[link] = by_link.get(link, 0.0) + volume
    assert {link.link for link in arm.links} == set(by_link)
    for link in arm.links:
        assert link.source == "geometry"
        np.testing.assert_allclose(link.volume, by_link[link.link], rtol=1e-9)
        np.testing.assert_allclose(np.pi * link.radius**2 * link.length, link.volume, rtol=1e-12)
        assert link.joint_id > 0 and link.length > 2 * link.radius * 0.2


def test_unsupported_collision_geometry_is_a_model_error():
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "spin")
    frame = model.addBodyFrame("cone_link", joint, pin.SE3.Identity(), 0)
    geometry = pin.GeometryModel()
    geometry.addGeometryObject(
        pin.GeometryObject("cone_0", joint, frame, pin.SE3.Identity(), coal.Cone(0.1, 0.3))
    )
    with pytest.raises(
        ModelError, match=r"link 'cone_link' geometry 'cone_0'.*Cone is not supported"
    ):
        derive_link_hydro(model, geometry, Water(), {})


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_derived_linear_damping_is_the_plants_quadratic_drag_linearised(name):
    """Default drag on every derived link; its linear damping is the plant's drag at 1 cm/s.

    The link table's axial coefficient and summed strip coefficients (what the
    kernel integrates) times the linearisation speed are the axial and transverse
    damping; the rotational one, c L⁴/32 (c the cross-flow coefficient per unit
    length), is the strips' Σ c_k |s_k|³ to within the midpoint rule's error.
    """
    arm = arm_by_name(name)
    density = arm.water.density
    table = link_table(arm.links, density, arm.water.gravity)
    for i, link in enumerate(arm.links):
        assert (link.drag_strips, link.cd_normal, link.cd_axial) == (
            DRAG_STRIPS,
            CD_NORMAL,
            CD_AXIAL,
        )
        _, first, count = table.ints[i]
        offsets, coefficients = table.strips[first : first + count].T
        axial, transverse, _, roll, pitch, yaw = link.linear_damping
        np.testing.assert_allclose(axial, LINEARISATION_SPEED * table.values[i, LINK_AXIAL])
        np.testing.assert_allclose(
            [transverse, link.linear_damping[2]],
            LINEARISATION_SPEED * coefficients.sum(),
            rtol=1e-12,
        )
        assert roll == 0.0 and pitch == yaw
        strip_moment = np.sum(coefficients * np.abs(offsets) ** 3)
        np.testing.assert_allclose(pitch, LINEARISATION_SPEED * strip_moment, rtol=0.02)
