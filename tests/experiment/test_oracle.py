"""The computed-torque oracle's model is the plant in paper units, by the inverse dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_dyn.experiment.build import build_plant
from uvms_dyn.experiment.oracle import PaperUnitsPlant
from uvms_dyn.experiment.scenario import load_scenario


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
