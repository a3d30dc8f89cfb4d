"""The shipped arm's fastest mode stays inside RK4's stability region at the scenarios' step."""

from __future__ import annotations

import numpy as np

from uvms_dyn import load_arm
from uvms_dyn.assets import SCENARIO_DIR
from uvms_dyn.experiment.scenario import load_scenario
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.dynamics import ActuatedPlant, Plant

#: |λh| where RK4's stability region meets the negative real axis.
RK4_REAL_LIMIT = 2.785


def _jacobian(plant: ActuatedPlant, y: np.ndarray, command: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian of the state derivative at y."""
    jac = np.empty((y.size, y.size))
    for i in range(y.size):
        step = np.zeros_like(y)
        step[i] = 1e-7
        forward = plant.derivative(0.0, y + step, command)
        backward = plant.derivative(0.0, y - step, command)
        jac[:, i] = (forward - backward) / 2e-7
    return jac


def test_stiffest_mode_at_rest_is_stable_for_rk4():
    """At rest (where the friction's tanh is steepest) over seeded random poses, |λ h| < 2.785."""
    scenarios = [load_scenario(path) for path in sorted(SCENARIO_DIR.glob("*.toml"))]
    step = max(scenario.simulation.plant_step for scenario in scenarios)
    arm = load_arm()
    plant = ActuatedPlant(Plant(arm), ActuatorBank(arm, step))
    rng = np.random.default_rng(11)
    low, high = arm.model.lowerPositionLimit, arm.model.upperPositionLimit
    # The straight arm, up and down, puts the least inertia on the neck (no added mass in roll).
    straight = [[90, 180, 180, 180, 90], [90, 0, 180, 180, 90], [0, 90, 180, 180, 0]]
    poses = [arm.to_joint(np.array(eta, dtype=float)) for eta in straight]
    poses += [rng.uniform(low, high) for _ in range(200)]
    fastest = 0.0
    for q in poses:
        y = plant.state(q, np.zeros(arm.nv))
        eigenvalues = np.linalg.eigvals(_jacobian(plant, y, np.zeros(arm.nv)))
        # Slow positive modes exist (gravity tips the unheld arm); the fast ones are damped.
        fastest = max(fastest, float(-eigenvalues.real.min()))
    assert fastest * step < RK4_REAL_LIMIT, f"fastest mode {fastest:.0f} 1/s at step {step} s"
