"""The computed-torque oracle's model is the plant in paper units, by the inverse dynamics;
its compiled twin gives the same terms and, with the compiled law, the same voltage."""

from __future__ import annotations

import numpy as np
import pytest
import uvms_control as uc
from uvms_control.laws import law_step

from uvms_dyn.experiment.build import build_plant, make_controller_for
from uvms_dyn.experiment.loop import _Run, simulate
from uvms_dyn.experiment.oracle import PaperUnitsPlant
from uvms_dyn.experiment.oracle_kernel import model_terms_into
from uvms_dyn.experiment.scenario import load_scenario, with_duration


@pytest.mark.parametrize("seed", [0, 1])
def test_oracle_model_is_the_plant_in_paper_units(seed):
    """mass_matrix·η̈ + bias equals S·(τ + B_h q̇ + friction) from the plant's inverse dynamics."""
    scenario = load_scenario("paper_step1")
    plant = build_plant(scenario)
    model = PaperUnitsPlant(plant, scenario)
    arm = scenario.arm.model
    rng = np.random.default_rng(seed)
    eta = rng.uniform([10, 20, 0, 20], [170, 160, 170, 250])
    eta_dot = rng.normal(0.0, 10.0, 4)
    eta_ddot = rng.normal(0.0, 30.0, 4)
    q = arm.to_joint(np.append(eta, 90.0))
    q_dot = arm.rate_to_joint(np.append(eta_dot, 0.0))
    q_ddot = arm.rate_to_joint(np.append(eta_ddot, 0.0))
    tau = plant.plant.inverse_dynamics(q, q_dot, q_ddot)[:4]
    valves = plant.actuators.params[:4]
    friction = [p.viscous * v + p.coulomb * np.tanh(v / p.velocity_scale)
                for p, v in zip(valves, q_dot[:4], strict=True)]  # fmt: skip
    damping = np.array([p.pressure_gain for p in valves])
    signs = np.array([j.angle_map.sign for j in arm.joints])[:4]
    expected = signs * (tau + damping * q_dot[:4] + np.array(friction))
    got = model.mass_matrix(eta) @ eta_ddot + model.bias(eta, eta_dot)
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)


# ---------------------------------------------------------------- the compiled model


MODEL_SCENARIOS = [
    "paper_step1",  # fixed base, valves, the claw held
    "sine_current",  # a current: the model's bias takes the current of t = 0
    "sine_lag",  # the lag actuator: no valve damping, no friction
    "passive_vehicle_sine",  # floating base: the vehicle held at its set-point in the model
    "dp_current",  # floating base in DP (thrusters in the tables), the claw held
    "dp_station_bluerov2",  # another arm: a held prismatic jaw
]


def random_state(scenario, rng):
    """Seeded paper angles within the controlled joints' limits and rates [deg, deg/s]."""
    arm = scenario.arm.model
    columns = [arm.joint_index(name) for name in scenario.arm.controlled]
    lower = np.array([arm.joints[j].lower for j in columns])
    upper = np.array([arm.joints[j].upper for j in columns])
    q = rng.uniform(np.maximum(lower, -3.0), np.minimum(upper, 3.0))
    angle_map = arm.angle_map(columns)
    return angle_map.to_paper(q), rng.normal(0.0, 20.0, len(columns))


@pytest.mark.parametrize("name", MODEL_SCENARIOS)
def test_the_compiled_model_gives_the_python_models_terms(name):
    """model_terms_into: M(η) and b(η, η̇) of PaperUnitsPlant (Pinocchio) to 1e-9, per state."""
    scenario = load_scenario(name)
    model = PaperUnitsPlant(build_plant(scenario), scenario)
    n = scenario.n
    compiled = model.compiled(np.zeros((n, n)), np.zeros(n))
    rng = np.random.default_rng(11)
    for _ in range(20):
        eta, eta_dot = random_state(scenario, rng)
        model_terms_into(compiled, eta, eta_dot)
        mass, bias = model.mass_matrix(eta), model.bias(eta, eta_dot)
        np.testing.assert_allclose(compiled.mass, mass, rtol=1e-9, atol=1e-12 * np.abs(mass).max())
        np.testing.assert_allclose(compiled.bias, bias, rtol=1e-9, atol=1e-9 * np.abs(bias).max())


@pytest.mark.parametrize("compensation", ["sign", "smooth", "none"])
@pytest.mark.parametrize("name", ["paper_step1", "passive_vehicle_sine", "dp_current"])
def test_the_compiled_oracle_gives_the_python_oracles_voltage(name, compensation):
    """The same inputs give the same unsaturated U to 1e-9 (compiled model + law vs Python)."""
    scenario = load_scenario(name)
    plant = build_plant(scenario)
    n, period = scenario.n, scenario.simulation.control_period
    built = make_controller_for(scenario, "computed_torque", plant)
    context = {"actuator_gain": built.actuator_gain, "actuator_deadband": built.actuator_deadband}
    python, fast = (
        uc.make_controller(
            "computed_torque",
            n,
            period,
            model=PaperUnitsPlant(plant, scenario),
            deadband_compensation=compensation,
            **context,
        )
        for _ in range(2)
    )
    oracle = fast.model.compiled(*fast.model_terms)
    law = fast.compiled_law
    rng = np.random.default_rng(5)
    unsaturated, s, H_hat, rho_hat = (np.empty(n) for _ in range(4))
    for k in range(50):
        t = k * period
        eta, eta_dot = random_state(scenario, rng)
        ref = uc.Reference(*(eta + rng.normal(0.0, 5.0, n), rng.normal(0.0, 10.0, n),
                             rng.normal(0.0, 50.0, n)))  # fmt: skip
        python(t, eta, eta_dot, ref)
        model_terms_into(oracle, eta, eta_dot)
        law_step(
            law.code, law.params, law.state, n, t, k == 0, ref.eta_d - eta,
            ref.eta_d_dot - eta_dot, ref.eta_d_ddot, np.zeros(n), unsaturated, s, H_hat, rho_hat,
        )  # fmt: skip
        expected = python.diagnostics.u_unsaturated
        np.testing.assert_allclose(unsaturated, expected, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    ("name", "plant_sets"),
    [
        ("paper_step1", []),
        ("passive_vehicle_sine", []),
        ("dp_current", []),
        ("paper_sine", ["payload.mass=0.5", "payload.volume=0.0002"]),  # a perturbed plant
    ],
)
def test_a_compiled_oracle_run_gives_the_python_oracles_voltage_at_every_sample(
    name, plant_sets, monkeypatch
):
    """Per sample of a compiled run, the Python oracle on the logged inputs gives the logged U.

    Whole trajectories are not compared: the sign of the deadband compensation makes them
    chaotic. With plant_sets the run's plant differs from the oracle's (the nominal one).
    """
    scenario = with_duration(load_scenario(name), 2.0)
    nominal = build_plant(scenario)
    plant = build_plant(with_duration(load_scenario(name, plant_sets), 2.0))

    def refuse(self, k):
        raise AssertionError("the oracle took the per-sample Python path")

    monkeypatch.setattr(_Run, "run_python", refuse)
    record = simulate(scenario, "computed_torque", plant=plant, oracle_plant=nominal,
                      progress=False)  # fmt: skip
    python = make_controller_for(scenario, "computed_torque", nominal)
    U = np.array([
        python(t, eta, eta_dot, uc.Reference(*ref))
        for t, eta, eta_dot, *ref in zip(
            record.t, record.eta_measured, record.eta_dot_measured, record.eta_des,
            record.eta_des_dot, record.eta_des_ddot, strict=True,
        )
    ])  # fmt: skip
    assert record.status == "completed" and record.t.size == 201
    np.testing.assert_allclose(record.U, U, rtol=0, atol=1e-9)
