"""The shipped arm's stiffness against the integrators' stability, at the scenarios' steps.

The valve's pressure feedback B_h·q̇ and the slope of the smoothed Coulomb friction give the
arm modes to ~2000 1/s. RK4 is stable for |λh| < 2.785 on the negative real axis; the
Rosenbrock step treats exactly this damping implicitly (W = −M⁻¹ diag(D), D the actuator
damping), so what it leaves to its explicit part must be slow at the plant step.
"""

from __future__ import annotations

import numpy as np
import pytest

from uvms_dyn import load_arm
from uvms_dyn.assets import SCENARIO_DIR
from uvms_dyn.experiment.scenario import load_scenario
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.dynamics import Plant

#: |λh| where RK4's stability region meets the negative real axis.
RK4_REAL_LIMIT = 2.785
#: The largest RK4 step the docs give as stable for the shipped arm [s] (checked when no
#: shipped scenario runs RK4).
RK4_STEP = 0.00125
#: Largest |λh| of the modes the Rosenbrock step leaves explicit (a wide margin: the
#: scheme's explicit part is a third-order Runge–Kutta method).
EXPLICIT_REMAINDER_LIMIT = 0.5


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


def _states(arm, rng):
    """The straight arm, up and down (least inertia on the neck), at rest and moving, and
    seeded random poses and rates."""
    straight = [[90, 180, 180, 180, 90], [90, 0, 180, 180, 90], [0, 90, 180, 180, 0]]
    poses = [arm.to_joint(np.array(eta, dtype=float)) for eta in straight]
    low, high = arm.model.lowerPositionLimit, arm.model.upperPositionLimit
    poses += [rng.uniform(low, high) for _ in range(60)]
    for q in poses:
        yield q, np.zeros(arm.nv)  # at rest the friction's tanh is steepest
        yield q, rng.normal(0.0, 0.3, arm.nv)


def _largest(integrator: str) -> float:
    steps = [
        scenario.simulation.plant_step
        for scenario in (load_scenario(path) for path in sorted(SCENARIO_DIR.glob("*.toml")))
        if scenario.simulation.integrator == integrator
    ]
    return max(steps, default=0.0)


@pytest.mark.parametrize("integrator", ["rk4", "rosenbrock"])
def test_the_fastest_mode_is_stable_for_the_scenarios_integrator(integrator):
    step = _largest(integrator) or (RK4_STEP if integrator == "rk4" else 0.0025)
    arm = load_arm()
    plant = ActuatedPlant(Plant(arm), ActuatorBank(arm, step))
    rng = np.random.default_rng(11)
    fastest = remainder = 0.0
    command = np.zeros(arm.nv)
    for q, v in _states(arm, rng):
        y = plant.state(q, v)
        jacobian = _jacobian(plant, y, command)
        # Slow positive modes exist (gravity tips the unheld arm); the fast ones are damped.
        fastest = max(fastest, float(-np.linalg.eigvals(jacobian).real.min()))
        mass, damping = plant.stiff_part(y, command)
        nv = arm.nv
        explicit = jacobian.copy()
        explicit[nv : 2 * nv, nv : 2 * nv] += np.linalg.solve(mass, np.diag(damping))
        remainder = max(remainder, float(np.abs(np.linalg.eigvals(explicit)).max()))
    if integrator == "rk4":
        assert fastest * step < RK4_REAL_LIMIT, f"fastest mode {fastest:.0f} 1/s at {step} s"
    else:
        # what makes the arm stiff is what the Rosenbrock step takes implicitly ...
        assert fastest * step > RK4_REAL_LIMIT, "the Rosenbrock step is not needed here"
        # ... and what it leaves explicit is slow
        assert remainder * step < EXPLICIT_REMAINDER_LIMIT, f"{remainder:.0f} 1/s at {step} s"
