"""A vehicle changed from its file: override_vehicle, override_thruster and replace_vehicle.

The identities: a mass scaled by s adds (s − 1) Y_v to the free flyer's 6×6 block of M_RB and
(s − 1) Y_v a_g to its gravity rows (Y_v the vehicle body's spatial inertia about the body
origin, a_g = [−Rᵀg; 0] the gravity's spatial acceleration in the body frame), and nothing to
the joints' rows; a CG moved from c to c' (mass and inertia about the CG kept) changes only the
gravity moment, by m (c' − c) × (−Rᵀg). The arm's base riding on the body stays.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from tests.support.vehicles import system_by_name
from uvms_dyn import InputError, ModelError, load_arm
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.plant.system import body_inertia, replace_vehicle
from uvms_dyn.plant.vehicle import override_thruster, override_vehicle

GRAVITY = np.array([0.0, 0.0, -9.81])


def random_states(system, count, seed):
    """Seeded configurations (unit quaternion, joints within ±1 rad) of the system."""
    rng = np.random.default_rng(seed)
    model = system.model
    out = []
    for _ in range(count):
        q = np.concatenate([rng.normal(size=3), pin.Quaternion(*rng.normal(size=4)).normalized()
                            .coeffs(), rng.uniform(-1.0, 1.0, model.nq - 7)])  # fmt: skip
        out.append(q)
    return out


def body_gravity(q):
    """[−Rᵀg; 0], gravity's spatial acceleration in the body frame, shape (6,)."""
    rotation = pin.Quaternion(q[3:7]).toRotationMatrix()
    return np.concatenate([-rotation.T @ GRAVITY, np.zeros(3)])


@pytest.mark.parametrize("scale", [0.9, 1.1])
def test_a_scaled_mass_scales_the_vehicle_block_of_the_mass_matrix_and_its_gravity(scale):
    system = system_by_name("uvic1")
    vehicle = system.vehicle
    changed = replace_vehicle(system, override_vehicle(vehicle, {"mass_scale": scale}))
    before, after = Plant(system), Plant(changed)
    spatial = body_inertia(vehicle).matrix()
    for q in random_states(system, 5, seed=11):
        v = np.zeros(system.model.nv)
        old, new = before.terms(q, v), after.terms(q, v)
        delta_mass = new.mass_rigid - old.mass_rigid
        scale_of = np.abs(old.mass_rigid).max()
        np.testing.assert_allclose(delta_mass[:6, :6], (scale - 1.0) * spatial,
                                   rtol=0, atol=1e-13 * scale_of)  # fmt: skip
        np.testing.assert_array_equal(delta_mass[6:], 0.0)
        np.testing.assert_array_equal(delta_mass[:6, 6:], 0.0)
        delta_gravity = new.gravity - old.gravity
        expected = (scale - 1.0) * spatial @ body_gravity(q)
        np.testing.assert_allclose(delta_gravity[:6], expected, rtol=0,
                                   atol=1e-12 * np.abs(old.gravity).max())  # fmt: skip
        np.testing.assert_array_equal(delta_gravity[6:], 0.0)
        np.testing.assert_array_equal(new.buoyancy, old.buoyancy)


def test_a_moved_cg_changes_only_the_gravity_moment():
    system = system_by_name("uvic1")
    vehicle = system.vehicle
    moved = np.array([0.01, -0.005, -0.06])
    changed = replace_vehicle(system, override_vehicle(vehicle, {"center_of_gravity": moved}))
    before, after = Plant(system), Plant(changed)
    shift = moved - np.asarray(vehicle.center_of_gravity)
    for q in random_states(system, 5, seed=12):
        v = np.zeros(system.model.nv)
        old, new = before.terms(q, v), after.terms(q, v)
        delta = new.gravity - old.gravity
        tolerance = 1e-12 * np.abs(old.gravity).max()
        np.testing.assert_allclose(delta[:3], 0.0, rtol=0, atol=tolerance)
        expected = vehicle.mass * np.cross(shift, body_gravity(q)[:3])
        np.testing.assert_allclose(delta[3:6], expected, rtol=0, atol=tolerance)
        np.testing.assert_array_equal(delta[6:], 0.0)


def test_the_arm_base_riding_on_the_body_stays_and_the_arm_is_untouched():
    """Joint 1's body is the hull, its ballast and the arm's 10 kg base: only the hull changes."""
    system = system_by_name("uvic1")
    vehicle = system.vehicle
    rider = system.model.inertias[1].mass - vehicle.mass
    assert rider == pytest.approx(10.0, abs=1e-9)  # the arm's base (the uvic1 file's comment)
    changed = replace_vehicle(system, override_vehicle(vehicle, {"mass_scale": 1.5}))
    assert changed.model.inertias[1].mass == pytest.approx(1.5 * vehicle.mass + rider, rel=1e-14)
    assert changed.vehicle.mass == 1.5 * vehicle.mass
    for j in range(2, system.model.njoints):
        np.testing.assert_array_equal(changed.model.inertias[j].matrix(),
                                      system.model.inertias[j].matrix())  # fmt: skip
    assert system.model.inertias[1].mass == pytest.approx(vehicle.mass + rider, rel=1e-15)


def test_an_unchanged_rigid_body_keeps_the_model_and_the_same_vehicle_the_system():
    system = system_by_name("uvic1")
    assert replace_vehicle(system, system.vehicle) is system
    wetter = override_vehicle(system.vehicle, {"added_mass_scale": 1.2})
    changed = replace_vehicle(system, wetter)
    assert changed.model is system.model and changed.vehicle is wetter


def test_replace_vehicle_refuses_a_fixed_base_and_another_vehicle():
    with pytest.raises(ModelError, match="a fixed-base system has no vehicle"):
        replace_vehicle(load_arm(), system_by_name("uvic1").vehicle)
    with pytest.raises(ModelError, match="is not a version of the system's vehicle 'uvic1'"):
        replace_vehicle(system_by_name("uvic1"), system_by_name("bare_base").vehicle)


def test_override_vehicle_scales_and_moves_what_it_names():
    vehicle = system_by_name("uvic1").vehicle
    changes = {
        "mass_scale": 1.25, "added_mass_scale": 0.5, "damping_linear_scale": 2.0,
        "damping_quadratic_scale": 0.0, "center_of_gravity": [0.0, 0.0, -0.1],
        "center_of_buoyancy": [0.0, 0.0, 0.02],
    }  # fmt: skip
    changed = override_vehicle(vehicle, changes)
    assert changed.mass == 1.25 * vehicle.mass
    np.testing.assert_array_equal(changed.inertia, 1.25 * np.asarray(vehicle.inertia))
    np.testing.assert_array_equal(changed.added_mass, 0.5 * np.asarray(vehicle.added_mass))
    np.testing.assert_array_equal(changed.damping_linear, 2.0 * np.asarray(vehicle.damping_linear))
    np.testing.assert_array_equal(changed.damping_quadratic, 0.0)
    np.testing.assert_array_equal(changed.center_of_gravity, [0.0, 0.0, -0.1])
    np.testing.assert_array_equal(changed.center_of_buoyancy, [0.0, 0.0, 0.02])
    assert (changed.volume, changed.thrusters) == (vehicle.volume, vehicle.thrusters)
    same = override_vehicle(vehicle, {})
    for field in dataclasses.fields(vehicle):
        np.testing.assert_array_equal(getattr(same, field.name), getattr(vehicle, field.name))


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"mass_scale": 0.0}, r"vehicle 'uvic1': mass_scale=0, expected a finite number > 0"),
        ({"added_mass_scale": -1.0}, r"added_mass_scale=-1, expected a finite number >= 0"),
        ({"center_of_gravity": [0.0, 1.0]}, r"center_of_gravity: expected shape \(3,\)"),
        ({"mass": 2.0}, r"unknown change\(s\) \['mass'\]; valid: \['mass_scale'"),
    ],
)
def test_a_bad_vehicle_change_is_one_line(changes, message):
    with pytest.raises(InputError, match=message) as error:
        override_vehicle(system_by_name("uvic1").vehicle, changes)
    assert "\n" not in str(error.value)


def test_override_thruster_replaces_its_limits_and_its_models_parameter():
    thruster = system_by_name("uvic1").vehicle.thrusters[0]
    changed = override_thruster(thruster, {"f_min": -60.0, "f_max": 80.0, "time_constant": 0.3})
    assert (changed.f_min, changed.f_max, changed.time_constant) == (-60.0, 80.0, 0.3)
    np.testing.assert_array_equal(changed.position, thruster.position)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"time_constant": 0.0}, r"'surge_port': time_constant=0, expected a finite number > 0"),
        ({"f_min": 5.0}, r"f_min=5 N, expected <= 0"),
        ({"alpha": 0.1}, r"alpha=0.1 belongs to another model than its model 'first_order'"),
        ({"speed": 1.0}, r"unknown change\(s\) \['speed'\]"),
    ],
)
def test_a_bad_thruster_change_is_one_line(changes, message):
    with pytest.raises(InputError, match=message) as error:
        override_thruster(system_by_name("uvic1").vehicle.thrusters[0], changes)
    assert "\n" not in str(error.value)
