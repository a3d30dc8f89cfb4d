"""The payload held at the claw, and per-link hydrodynamic overrides: identities against point
Jacobians, the payload as a body Pinocchio builds itself from a URDF, the compiled plant."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

from tests.support.reference_plant import ARM_NAMES, arm_by_name, random_state, without_drag
from uvms_dyn.errors import InputError
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.hydro import HYDRO_PARAMETERS, override_link
from uvms_dyn.plant.payload import PAYLOAD_LINK, Payload, default_link

MASS, VOLUME = 2.5, 0.0011
OFFSET = np.array([0.48, 0.02, -0.03])
CURRENT = np.array([0.2, -0.1, 0.05])


def point_jacobian(model: pin.Model, q: np.ndarray, link: str, offset: np.ndarray) -> np.ndarray:
    """J_v of the point ``offset`` of ``link``, world-aligned, shape (3, nv): a frame Pinocchio
    places there and differentiates itself."""
    model = pin.Model(model)
    parent = model.frames[model.getFrameId(link, pin.FrameType.BODY)]
    placement = parent.placement * pin.SE3(np.eye(3), offset)
    frame = model.addFrame(pin.Frame("P", parent.parentJoint, placement, pin.FrameType.OP_FRAME))
    data = model.createData()
    return pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3]


@pytest.mark.parametrize("name", ARM_NAMES)
def test_payload_at_rest_is_its_weight_and_buoyancy_through_the_point_jacobian(name):
    """Δ(g + b_B) = −J_vᵀ (−m g ẑ + ρ g V ẑ) and ΔM = m J_vᵀ J_v at random configurations."""
    arm = arm_by_name(name)
    water = arm.water.replace(current=np.zeros(3))
    payload = Payload(MASS, VOLUME, OFFSET)
    bare, loaded = Plant(arm, water), Plant(arm, water, payload=payload)
    link = default_link(arm.model)
    rho, g = water.density, water.gravity
    rng = np.random.default_rng(41)
    zero = np.zeros(arm.nv)
    for _ in range(6):
        q, _ = random_state(arm, rng)
        before, after = bare.terms(q, zero), loaded.terms(q, zero)
        jacobian = point_jacobian(arm.model, q, link, OFFSET)
        weight = np.array([0.0, 0.0, -MASS * g])
        lift = np.array([0.0, 0.0, rho * g * VOLUME])
        np.testing.assert_allclose(after.gravity - before.gravity, -jacobian.T @ weight, atol=1e-11)
        np.testing.assert_allclose(after.buoyancy - before.buoyancy, -jacobian.T @ lift, atol=1e-11)
        np.testing.assert_allclose(
            after.mass_rigid - before.mass_rigid, MASS * jacobian.T @ jacobian, atol=1e-12
        )
        np.testing.assert_array_equal(after.mass_added, before.mass_added)  # a point: no M_A
        np.testing.assert_array_equal(after.drag, before.drag)


def _with_payload_link(urdf: str, parent: str, mass: float, offset: np.ndarray) -> str:
    """The URDF text with a point mass as a fixed child link of ``parent``."""
    root = etree.fromstring(urdf.encode())
    link = etree.SubElement(root, "link", name="held_payload")
    inertial = etree.SubElement(link, "inertial")
    etree.SubElement(inertial, "origin", xyz=" ".join(f"{x:.17g}" for x in offset), rpy="0 0 0")
    etree.SubElement(inertial, "mass", value=f"{mass:.17g}")
    etree.SubElement(inertial, "inertia", ixx="0", ixy="0", ixz="0", iyy="0", iyz="0", izz="0")
    joint = etree.SubElement(root, "joint", name="held_payload_joint", type="fixed")
    etree.SubElement(joint, "parent", link=parent)
    etree.SubElement(joint, "child", link="held_payload")
    return etree.tostring(root).decode()


@pytest.mark.parametrize("link", ["claw_link", "claw_tip"])
def test_payload_equals_the_body_pinocchio_builds_from_a_urdf(link):
    """The rigid terms with the payload equal Pinocchio's model of the URDF with the payload as a
    fixed link (merged into its parent body by Pinocchio's URDF parser); in vacuum the forward
    dynamics equal ``pin.aba`` of that model."""
    arm = arm_by_name("uvms_arm")
    text = _with_payload_link(arm.path.read_text(), link, MASS, OFFSET)
    model = pin.buildModelFromXML(text)
    model.armature = arm.model.armature
    model.gravity = pin.Motion(np.array([0.0, 0.0, -arm.water.gravity, 0.0, 0.0, 0.0]))
    data = model.createData()
    vacuum = Plant(arm, arm.water.replace(density=0.0), payload=Payload(MASS, 0.0, OFFSET, link))
    rng = np.random.default_rng(42)
    for _ in range(6):
        q, v = random_state(arm, rng)
        tau = 5.0 * rng.standard_normal(arm.nv)
        terms = vacuum.terms(q, v)
        mass = pin.crba(model, data, q)
        np.testing.assert_allclose(terms.mass_rigid, np.triu(mass) + np.triu(mass, 1).T, atol=1e-12)
        gravity = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(terms.gravity, gravity, atol=1e-11)
        nonlinear = pin.nonLinearEffects(model, data, q, v)
        np.testing.assert_allclose(terms.coriolis_rigid, nonlinear - gravity, atol=1e-11)
        np.testing.assert_allclose(
            vacuum.forward_dynamics(q, v, tau), pin.aba(model, data, q, v, tau), atol=1e-9
        )


def test_payload_buoyancy_is_in_the_energy_and_the_links():
    """∂(U_g + U_B)/∂q = g + b_B with the payload (central differences), and the buoyancy link."""
    arm = arm_by_name("uvms_arm")
    plant = Plant(
        arm, arm.water.replace(current=np.zeros(3)), payload=Payload(MASS, VOLUME, OFFSET)
    )
    assert plant.links[-1].link == PAYLOAD_LINK and len(plant.links) == len(arm.links) + 1
    rng = np.random.default_rng(43)
    q, _ = random_state(arm, rng)
    zero = np.zeros(arm.nv)

    def potential(x: np.ndarray) -> float:
        energy = plant.energy(x, zero)
        return energy.potential_gravity + energy.potential_buoyancy

    step = 1e-6
    gradient = [
        (potential(q + step * e) - potential(q - step * e)) / (2 * step) for e in np.eye(arm.nv)
    ]
    terms = plant.terms(q, zero)
    np.testing.assert_allclose(gradient, terms.gravity + terms.buoyancy, atol=1e-6)


def test_compiled_plant_carries_the_payload_and_the_overrides():
    arm = arm_by_name("uvms_arm")
    links = tuple(override_link(link, {"cd_normal": 1.4, "volume": 0.001}) for link in arm.links)
    plant = ActuatedPlant(
        Plant(arm, arm.water.replace(current=CURRENT), links, Payload(MASS, VOLUME, OFFSET)),
        ActuatorBank(arm, 1e-3),
    )
    compiled = CompiledPlant(plant)
    bare = CompiledPlant(ActuatedPlant(Plant(arm, arm.water.replace(current=CURRENT)),
                                       ActuatorBank(arm, 1e-3)))  # fmt: skip
    rng = np.random.default_rng(44)
    for _ in range(5):
        q, v = random_state(arm, rng)
        y = plant.state(q, v, rng.uniform(-1.0, 1.0, arm.nv))
        command = rng.uniform(-25.0, 25.0, arm.nv)
        expected = plant.derivative(0.3, y, command)
        np.testing.assert_allclose(compiled.derivative(0.3, y, command), expected, atol=1e-9)
        assert np.abs(bare.derivative(0.3, y, command) - expected).max() > 1e-3


def _scaled(arm, **changes):
    return tuple(override_link(link, changes) for link in arm.links)


def test_hydro_overrides_scale_their_terms():
    """Added mass and its velocity terms scale with added_mass_scale, drag with C_D (no linear
    damping), buoyancy with the volume; each term alone."""
    arm = without_drag(arm_by_name("uvms_arm"))
    arm = dataclasses.replace(
        arm,
        links=tuple(dataclasses.replace(link, cd_normal=1.1, cd_axial=0.9) for link in arm.links),
    )
    water = arm.water.replace(current=np.zeros(3))
    base = Plant(arm, water)
    rng = np.random.default_rng(46)
    q, v = random_state(arm, rng)
    ref = base.terms(q, v)
    added = Plant(arm, water, _scaled(arm, added_mass_scale=2.0)).terms(q, v)
    np.testing.assert_allclose(added.mass_added, 2.0 * ref.mass_added, rtol=1e-12)
    np.testing.assert_allclose(added.added_mass, 2.0 * ref.added_mass, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(added.drag, ref.drag)
    drag = Plant(arm, water, _scaled(arm, cd_normal=3.3, cd_axial=2.7)).terms(q, v)
    np.testing.assert_allclose(drag.drag, 3.0 * ref.drag, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(drag.mass_added, ref.mass_added)
    volume = [2.0 * link.volume for link in arm.links]
    doubled = [
        override_link(link, {"volume": x}) for link, x in zip(arm.links, volume, strict=True)
    ]
    lifted = Plant(arm, water, doubled).terms(q, v)
    np.testing.assert_allclose(lifted.buoyancy, 2.0 * ref.buoyancy, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(lifted.gravity, ref.gravity)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"cd_normall": 1.0}, "unknown hydrodynamic parameter(s) ['cd_normall']"),
        ({"volume": -1.0}, "volume=-1.0, expected a finite number >= 0"),
        ({"added_mass_scale": float("nan")}, "added_mass_scale=nan"),
        ({"cd_axial": True}, "cd_axial=True"),
    ],
)
def test_bad_hydro_overrides_name_the_link_and_parameter(changes, message):
    link = arm_by_name("uvms_arm").links[1]
    with pytest.raises(InputError) as caught:
        override_link(link, changes)
    assert message in str(caught.value) and repr(link.link) in str(caught.value)


def test_hydro_parameters_are_link_fields_or_the_scale():
    fields = {spec.name for spec in dataclasses.fields(arm_by_name("uvms_arm").links[0])}
    assert set(HYDRO_PARAMETERS) - fields == {"added_mass_scale"}


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"mass": -1.0}, "payload mass=-1.0"),
        ({"volume": float("inf")}, "payload volume=inf"),
        ({"offset": [0.0, 1.0]}, "payload offset=[0.0, 1.0], expected three finite numbers"),
        ({"offset": "near"}, "payload offset='near'"),
    ],
)
def test_bad_payloads_name_the_field(kwargs, message):
    with pytest.raises(InputError) as caught:
        Payload(**kwargs)
    assert message in str(caught.value)


def test_payload_on_an_unknown_link():
    arm = arm_by_name("uvms_arm")
    with pytest.raises(InputError, match=r"payload link 'gripper' is not a moving link .*claw_tip"):
        Plant(arm, payload=Payload(1.0, 0.0, OFFSET, "gripper"))
    with pytest.raises(InputError, match="'base_link' is not a moving link"):
        Plant(arm, payload=Payload(1.0, 0.0, OFFSET, "base_link"))
