"""The plant: identities of the joint-space model, the reference implementation, MuJoCo."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from tests.support.reference_plant import (
    ARM_NAMES,
    ReferencePlant,
    arm_by_name,
    random_state,
    without_drag,
)
from uvms_dyn.errors import InputError, ModelError
from uvms_dyn.plant.dynamics import DynamicsTerms, Plant, chain_layout
from uvms_dyn.plant.integrate import rk4_solve
from uvms_dyn.plant.kernels.kinematics import chain_kinematics
from uvms_dyn.plant.water import SinusoidalCurrent
from uvms_dyn.testing import TOLERANCES, assert_dynamics_identities

CURRENT = np.array([0.25, -0.15, 0.1])


def plant_with_current(name: str) -> Plant:
    arm = arm_by_name(name)
    return Plant(arm, arm.water.replace(current=CURRENT))


def scale_of(*arrays: np.ndarray) -> float:
    return max(1.0, *(float(np.abs(a).max()) for a in arrays))


@pytest.mark.parametrize("name", ARM_NAMES)
def test_kernel_kinematics_match_pinocchio(name):
    arm = arm_by_name(name)
    plant = Plant(arm)
    rng = np.random.default_rng(1)
    model, data = plant.model, plant.data
    chain, tree = chain_layout(model)
    for _ in range(5):
        q, v = random_state(arm, rng)
        rotation, position, twist, bias, jacobian = chain_kinematics(chain, tree, q, v, arm.nv)
        pin.forwardKinematics(model, data, q, v, np.zeros(arm.nv))
        pin.computeJointJacobians(model, data, q)
        for j in range(1, model.njoints):
            np.testing.assert_allclose(rotation[j - 1], data.oMi[j].rotation, atol=1e-12)
            np.testing.assert_allclose(position[j - 1], data.oMi[j].translation, atol=1e-12)
            np.testing.assert_allclose(twist[j - 1], data.v[j].vector, atol=1e-12)
            np.testing.assert_allclose(bias[j - 1], data.a[j].vector, atol=1e-12)
            local = pin.getJointJacobian(model, data, j, pin.LOCAL)
            np.testing.assert_allclose(jacobian[j - 1], local, atol=1e-12)


@pytest.mark.parametrize("name", ARM_NAMES)
def test_plant_matches_rnea_reference_with_current(name):
    """T2 and the whole model against the rnea-with-fext reference (H-frame wrenches)."""
    plant = plant_with_current(name)
    arm = plant.arm
    reference = ReferencePlant(arm, plant.water.density, plant.water.gravity)
    rng = np.random.default_rng(2)
    for _ in range(10):
        q, v = random_state(arm, rng)
        qdd = rng.standard_normal(arm.nv)
        tau = 5.0 * rng.standard_normal(arm.nv)
        terms = plant.terms(q, v)
        parts = reference.generalized(q, v, CURRENT)
        for field in ("added_mass", "drag", "buoyancy"):
            expected = parts[field]
            np.testing.assert_allclose(
                getattr(terms, field), expected, rtol=1e-9, atol=1e-9 * scale_of(expected)
            )
        expected_mass = reference.mass_matrix(q)
        np.testing.assert_allclose(
            terms.mass, expected_mass, rtol=1e-9, atol=1e-12 * scale_of(expected_mass)
        )
        expected_bias = reference.bias(q, v, CURRENT)
        np.testing.assert_allclose(
            plant.bias(q, v), expected_bias, rtol=1e-9, atol=1e-9 * scale_of(expected_bias)
        )
        # rnea(q, q̇, q̈, fext_full) = M q̈ + b
        expected_tau = reference.inverse_dynamics(q, v, qdd, CURRENT)
        np.testing.assert_allclose(
            plant.inverse_dynamics(q, v, qdd),
            expected_tau,
            rtol=1e-9,
            atol=1e-9 * scale_of(expected_tau),
        )
        expected_qdd = reference.forward_dynamics(q, v, tau, CURRENT)
        np.testing.assert_allclose(
            plant.forward_dynamics(q, v, tau),
            expected_qdd,
            rtol=1e-8,
            atol=1e-9 * scale_of(expected_qdd),
        )


@pytest.mark.parametrize("name", ARM_NAMES)
def test_terms_sum_to_bias_and_dynamics_invert(name):
    plant = plant_with_current(name)
    arm = plant.arm
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, v = random_state(arm, rng)
        tau = 5.0 * rng.standard_normal(arm.nv)
        terms = plant.terms(q, v, t=1.5)
        parts = (
            terms.coriolis_rigid + terms.gravity + terms.buoyancy + terms.added_mass + terms.drag
        )
        np.testing.assert_allclose(
            parts, plant.bias(q, v, t=1.5), rtol=0, atol=1e-12 * scale_of(parts)
        )
        np.testing.assert_allclose(
            terms.mass_rigid + terms.mass_added, plant.mass_matrix(q), rtol=0, atol=1e-12
        )
        qdd = plant.forward_dynamics(q, v, tau)
        np.testing.assert_allclose(plant.inverse_dynamics(q, v, qdd), tau, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(
            plant.acceleration(q, v, tau, CURRENT), qdd, rtol=0, atol=1e-12 * scale_of(qdd)
        )


@pytest.mark.parametrize("name", ARM_NAMES)
def test_every_dynamics_identity_of_the_public_helper_holds(name):
    """uvms_dyn.testing at 10 states: M SPD, M_A PSD, Ṁ − 2C, Christoffel C, energy, drag,
    the buoyancy and gravity gradients, MuJoCo's rigid part (each identity ran)."""
    report = assert_dynamics_identities(arm_by_name(name), states=10, seed=4)
    assert [row.name for row in report.identities if row.passed] == list(TOLERANCES)


def _added_mass_matrix(plant: Plant, q: np.ndarray) -> np.ndarray:
    return plant.terms(q, np.zeros(plant.nv)).mass_added


@pytest.mark.parametrize("name", ARM_NAMES)
def test_added_mass_bias_is_christoffel_term_of_the_added_mass(name):
    """T3: b_A = Σ (∂M_A,kj/∂q_i − ½ ∂M_A,ij/∂q_k) q̇_i q̇_j, the added mass on its own."""
    plant = Plant(arm_by_name(name))  # no current: b_A is then purely the velocity-quadratic term
    rng = np.random.default_rng(5)
    step = 1e-5
    n = plant.nv
    for _ in range(3):
        q, v = random_state(plant.arm, rng)
        derivatives = np.empty((n, n, n))  # derivatives[i] = ∂M_A/∂q_i
        for i in range(n):
            dq = np.zeros(n)
            dq[i] = step
            derivatives[i] = (
                _added_mass_matrix(plant, q + dq) - _added_mass_matrix(plant, q - dq)
            ) / (2 * step)
        christoffel = np.einsum("ikj,i,j->k", derivatives, v, v) - 0.5 * np.einsum(
            "kij,i,j->k", derivatives, v, v
        )
        terms = plant.terms(q, v)
        np.testing.assert_allclose(
            terms.added_mass, christoffel, rtol=1e-6, atol=1e-7 * scale_of(christoffel)
        )
    # q̇ᵀ(Ṁ − 2C)q̇ = 0 for the whole M: uvms_dyn.testing (test_every_dynamics_identity_...)


def _neutral_arm(name: str):
    """Each joint body carries one link with ρV = m and the CoB at the CoM."""
    arm = arm_by_name(name)
    density = arm.water.density
    template = arm.links[0]
    links = []
    for joint_id in range(1, arm.model.njoints):
        inertia = arm.model.inertias[joint_id]
        links.append(
            dataclasses.replace(
                template,
                link=f"neutral_{joint_id}",
                joint=arm.model.names[joint_id],
                joint_id=joint_id,
                volume=inertia.mass / density,
                center_of_buoyancy=inertia.lever.copy(),
            )
        )
    return dataclasses.replace(arm, links=tuple(links))


@pytest.mark.parametrize("name", ARM_NAMES)
def test_neutral_links_have_no_static_torque(name):
    """T7: ρV_i = m_i and CoB = CoM on every body ⇒ g(q) + b_B(q) = 0."""
    plant = Plant(_neutral_arm(name))
    rng = np.random.default_rng(6)
    for _ in range(10):
        q, _ = random_state(plant.arm, rng)
        terms = plant.terms(q, np.zeros(plant.nv))
        assert np.abs(terms.gravity).max() > 1e-3  # the test is not vacuous
        np.testing.assert_allclose(
            terms.gravity + terms.buoyancy, 0.0, atol=1e-12 * scale_of(terms.gravity)
        )
        np.testing.assert_allclose(
            plant.bias(q, np.zeros(plant.nv)), 0.0, atol=1e-12 * scale_of(terms.gravity)
        )


def _free_motion(plant: Plant, y0: np.ndarray, seconds: float, step: float) -> np.ndarray:
    n = plant.nv
    tau = np.zeros(n)
    current = np.zeros(3)

    def derivative(t, y):
        return np.concatenate([y[n:], plant.acceleration(y[:n], y[n:], tau, current)])

    _, states = rk4_solve(derivative, y0, step, round(seconds / step))
    return states


@pytest.mark.parametrize("name", ARM_NAMES)
def test_kinetic_energy_conserved_without_dissipation(name):
    """T4: no gravity, buoyancy, drag, current or torque ⇒ ½q̇ᵀMq̇ constant (RK4, 1 ms, 2 s)."""
    arm = without_drag(arm_by_name(name))
    plant = Plant(arm, arm.water.replace(gravity=0.0, current=np.zeros(3)))
    rng = np.random.default_rng(8)
    q, v = random_state(arm, rng, speed=0.5)
    states = _free_motion(plant, np.concatenate([q, v]), 2.0, 1e-3)
    energies = np.array([plant.energy(y[: arm.nv], y[arm.nv :]).kinetic for y in states[::50]])
    assert np.abs(states[-1, : arm.nv] - q).max() > 0.05  # the arm really moved
    drift = np.abs(energies - energies[0]).max() / energies[0]
    assert drift < 1e-8


@pytest.mark.parametrize("name", ARM_NAMES)
def test_energy_decreases_monotonically_with_drag_only(name):
    arm = arm_by_name(name)
    plant = Plant(arm, arm.water.replace(gravity=0.0, current=np.zeros(3)))
    rng = np.random.default_rng(9)
    q, v = random_state(arm, rng, speed=0.5)
    states = _free_motion(plant, np.concatenate([q, v]), 1.0, 1e-3)
    energies = np.array([plant.energy(y[: arm.nv], y[arm.nv :]).total for y in states[::10]])
    steps = np.diff(energies)
    assert np.all(steps <= 1e-12 * energies[0])
    assert energies[-1] < 0.99 * energies[0]


@pytest.mark.parametrize("name", ARM_NAMES)
def test_added_mass_placement_is_frame_invariant(name):
    """T8: the same added-mass operator given in another hydro frame gives the same M_A and b_A."""
    arm = without_drag(arm_by_name(name))
    rng = np.random.default_rng(10)
    moved = []
    for link in arm.links:
        shift = pin.SE3(pin.exp3(rng.standard_normal(3)), 0.2 * rng.standard_normal(3))  # H' in H
        action = shift.action  # ν_H = action · ν_H'
        moved.append(
            dataclasses.replace(
                link,
                joint_M_hydro=np.asarray(link.joint_M_hydro) @ shift.homogeneous,
                added_mass=action.T @ np.asarray(link.added_mass) @ action,
            )
        )
    water = arm.water.replace(current=CURRENT)
    original = Plant(arm, water)
    transformed = Plant(dataclasses.replace(arm, links=tuple(moved)), water)
    for _ in range(5):
        q, v = random_state(arm, rng)
        a, b = original.terms(q, v), transformed.terms(q, v)
        np.testing.assert_allclose(
            b.mass_added, a.mass_added, rtol=1e-9, atol=1e-12 * scale_of(a.mass_added)
        )
        np.testing.assert_allclose(
            b.added_mass, a.added_mass, rtol=1e-9, atol=1e-9 * scale_of(a.added_mass)
        )


def test_density_override_scales_added_mass_drag_and_buoyancy():
    arm = arm_by_name("uvms_arm")
    fresh, sea = Plant(arm), Plant(arm, arm.water.replace(density=1025.0))
    q, v = random_state(arm, np.random.default_rng(11))
    a, b = fresh.terms(q, v), sea.terms(q, v)
    for field in ("mass_added", "added_mass", "drag", "buoyancy"):
        np.testing.assert_allclose(
            getattr(b, field), 1.025 * getattr(a, field), rtol=1e-12, atol=1e-12
        )
    np.testing.assert_allclose(b.mass_rigid, a.mass_rigid, rtol=0, atol=0)


# --------------------------------------------------------------------------- boundary


@pytest.mark.parametrize(
    ("method", "arguments", "bad"),
    [
        (
            "forward_dynamics",
            {"q": [np.nan, 0, 0, 0, 0], "v": np.zeros(5), "tau": np.zeros(5)},
            "q",
        ),
        ("forward_dynamics", {"q": np.zeros(5), "v": np.zeros(4), "tau": np.zeros(5)}, "v"),
        (
            "forward_dynamics",
            {"q": np.zeros(5), "v": np.zeros(5), "tau": [0, 0, np.inf, 0, 0]},
            "tau",
        ),
        (
            "forward_dynamics",
            {"q": np.zeros(5), "v": np.zeros(5), "tau": np.zeros(5), "t": np.nan},
            "t",
        ),
        ("inverse_dynamics", {"q": np.zeros(5), "v": np.zeros(5), "qdd": "fast"}, "qdd"),
        ("terms", {"q": np.zeros((5, 1)), "v": np.zeros(5)}, "q"),
        ("mass_matrix", {"q": None}, "q"),
        ("energy", {"q": np.zeros(5), "v": [1, 2, 3, 4, 5, 6]}, "v"),
    ],
)
def test_bad_input_names_the_argument(method, arguments, bad):
    plant = Plant(arm_by_name("uvms_arm"))
    with pytest.raises(InputError, match=rf"^{bad}: "):
        getattr(plant, method)(**arguments)


def test_unsupported_joint_is_rejected():
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(ModelError, match=r"ball.*not a 1-DOF joint"):
        chain_layout(model)


def test_links_without_hydrodynamics_give_the_rigid_plant():
    arm = dataclasses.replace(arm_by_name("uvms_arm"), links=())
    rigid = Plant(arm)
    q, v = random_state(arm, np.random.default_rng(13))
    terms = rigid.terms(q, v)
    np.testing.assert_allclose(terms.mass_added, 0.0, atol=0)
    np.testing.assert_allclose(terms.buoyancy + terms.added_mass + terms.drag, 0.0, atol=0)
    tau = np.ones(arm.nv)
    expected = pin.aba(rigid.model, rigid.model.createData(), q, v, tau)
    np.testing.assert_allclose(rigid.forward_dynamics(q, v, tau), expected, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("name", ARM_NAMES)
def test_terms_along_a_trajectory_equal_the_terms_at_each_sample(name):
    """The batch terms (validated once, one compiled hydrodynamics loop) against terms()."""
    arm = arm_by_name(name)
    current = SinusoidalCurrent(mean=CURRENT, amplitude=[0.1, 0.2, -0.05], period=7.0)
    plant = Plant(arm, arm.water.replace(current=current))
    rng = np.random.default_rng(11)
    states = [random_state(arm, rng) for _ in range(50)]
    q, v = np.array([s[0] for s in states]), np.array([s[1] for s in states])
    t = np.sort(rng.uniform(0.0, 20.0, 50))
    along = plant.terms_along(q, v, t)
    still = plant.terms_along(q, v, t, np.zeros((50, 3)))
    calm_plant = Plant(arm, arm.water.replace(current=np.zeros(3)))
    for k in range(50):
        for batch, reference in ((along, plant.terms(q[k], v[k], t[k])),
                                 (still, calm_plant.terms(q[k], v[k], t[k]))):  # fmt: skip
            for field in DynamicsTerms._fields:
                expected = getattr(reference, field)
                np.testing.assert_allclose(
                    getattr(batch, field)[k], expected, rtol=0, atol=1e-12 * scale_of(expected)
                )
    assert np.abs(along.drag - still.drag).max() > 1e-3  # the current matters here


def test_terms_along_rejects_bad_trajectories():
    plant = Plant(arm_by_name("uvms_arm"))
    q = np.zeros((4, plant.nv))
    with pytest.raises(InputError, match=r"v: expected shape \(4, 5\), got shape \(3, 5\)"):
        plant.terms_along(q, np.zeros((3, plant.nv)), np.zeros(4))
    with pytest.raises(InputError, match=r"t: expected shape \(4,\)"):
        plant.terms_along(q, q, np.zeros((4, 1)))
    bad = q.copy()
    bad[2, 1] = np.nan
    with pytest.raises(InputError, match=r"q: entry \[2, 1\] is nan"):
        plant.terms_along(bad, q, np.zeros(4))
    with pytest.raises(InputError, match=r"currents: expected shape \(4, 3\)"):
        plant.terms_along(q, q, np.zeros(4), np.zeros(3))
