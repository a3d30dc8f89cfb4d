"""plant/system.py: the lone vehicle as a system of no joints, and a vehicle's rigid body is its
file's."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from tests.support.vehicles import BARE_BASE, system_by_name
from uvms_dyn import ModelError, load_arm
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ACTUATOR_MODELS, ActuatorBank
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.kernels.actuator import ACTUATOR_WIDTH
from uvms_dyn.plant.system import lone_vehicle, mount_arm
from uvms_dyn.plant.water import Water

LEVEL = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


def test_a_lone_vehicle_is_a_free_flyer_without_joints():
    vehicle = system_by_name("bluerov2_heavy").vehicle
    lone = lone_vehicle(vehicle)
    assert (lone.name, lone.path, lone.nv, lone.links, lone.vehicle) == (
        "bluerov2_heavy", vehicle.path, 0, (), vehicle)  # fmt: skip
    assert (lone.model.nq, lone.model.nv, lone.model.names[1]) == (7, 6, "bluerov2_heavy")
    assert (lone.water.density, lone.water.gravity) == (Water().density, Water().gravity)
    np.testing.assert_array_equal(lone.water.current.velocity(0.0), 0.0)
    assert all(f.name.startswith("bluerov2_heavy") for f in lone.model.frames[1:])


def test_the_lone_vehicles_mass_matrix_is_its_rigid_body_plus_its_added_mass():
    """The BlueROV2: CG at the origin, diagonal inertia and added mass: M = diag(m + X_u̇, …)."""
    vehicle = system_by_name("bluerov2_heavy").vehicle
    plant = Plant(lone_vehicle(vehicle))
    rigid = np.diag([vehicle.mass] * 3 + list(np.diag(vehicle.inertia)))
    np.testing.assert_allclose(plant.mass_matrix(LEVEL), rigid + vehicle.added_mass, rtol=1e-15)


@pytest.mark.parametrize("model", ACTUATOR_MODELS)
def test_a_lone_vehicle_runs_through_the_actuated_and_the_compiled_plant(model):
    """No actuator (a bank of shape (0, width)): ẏ = [q̇, ν̇], compiled and in Python alike."""
    lone = lone_vehicle(system_by_name("uvic1").vehicle)
    bank = ActuatorBank(lone, 1e-3, model)
    assert bank.packed.shape == (0, ACTUATOR_WIDTH)
    plant = ActuatedPlant(Plant(lone), bank)
    y = plant.state(LEVEL, np.array([0.5, 0.1, -0.2, 0.1, 0.3, -0.2]))
    assert y.shape == (13,)
    expected = plant.derivative(0.0, y, np.zeros(0))
    np.testing.assert_allclose(CompiledPlant(plant).derivative(0.0, y, np.zeros(0)), expected,
                               rtol=0, atol=1e-12 * np.abs(expected).max())  # fmt: skip


@pytest.mark.parametrize(
    ("field", "value"),
    [("mass", 21.0), ("center_of_gravity", np.array([0.0, 0.0, -0.05])),
     ("inertia", np.diag([0.4, 0.6, 0.8]))],
)  # fmt: skip
def test_a_vehicle_whose_rigid_body_is_not_its_files_is_refused(field, value):
    """The dynamics read the rigid body from the file: a replaced field would be ignored."""
    bare = system_by_name("bare_base").vehicle
    changed = dataclasses.replace(bare, **{field: value})
    message = rf"bare_base.urdf: the vehicle's {field} .* is not its file's"
    with pytest.raises(ModelError, match=message):
        mount_arm(load_arm(), changed)
    with pytest.raises(ModelError, match=message):
        lone_vehicle(changed)


def test_the_bare_base_mounts_the_arm_turned_and_offset():
    """tests/data/bare_base.urdf: the arm's base_link at the mount pose in the body frame."""
    system = load_arm(vehicle=BARE_BASE)
    data = system.model.createData()
    q = pin.neutral(system.model)
    pin.framesForwardKinematics(system.model, data, q)
    base = data.oMf[system.model.getFrameId("base_link")]
    np.testing.assert_allclose(base.homogeneous, system.vehicle.mount, rtol=0, atol=1e-15)
    np.testing.assert_allclose(system.vehicle.mount[:3, :3], pin.rpy.rpyToMatrix(0.2, -0.3, 0.5),
                               rtol=0, atol=1e-15)  # fmt: skip
