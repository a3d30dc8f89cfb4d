"""The plant integrators keep their order on a floating base (the free flyer's Lie group).

On the uvic1 system (the shipped arm on the UVIC-I AUV, ``lag`` actuators without dead time,
the vehicle started with a twist, the joints driven by a command held over 20 ms samples),
the global error after 0.5 s at plant steps of 2.5 and 1.25 ms against the same method at
20/128 ms falls by 2⁴ for RK4 and by 2³ for ROS34PW2: the embedding (position, quaternion
renormalised) costs neither its order. ``benchmarks/lie_group_order.py`` prints the whole
study, with the naive stage-wise ``pin.integrate`` RK4 beside (second order).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from uvms_dyn import load_arm
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.dynamics import Plant

PERIOD = 0.02


def final_state(arm, method: str, h: float, seconds: float = 0.5):
    """(plant, y) after ``seconds`` of the compiled method at plant step h [s]."""
    bank = ActuatorBank(arm, h, "lag", {joint: {"dead_time": 0.0} for joint in arm.joint_names})
    plant = ActuatedPlant(Plant(arm), bank)
    compiled = CompiledPlant(plant, method)
    q = pin.neutral(plant.plant.model)
    q[7:] = arm.to_joint(np.array([90.0, 90.0, 120.0, 150.0, 90.0]))
    v = np.zeros(plant.plant.model.nv)
    v[:6] = (0.2, -0.1, 0.05, 0.1, -0.15, 0.3)
    y = plant.state(q, v)
    fifo = plant.actuators.delay_line()
    substeps = round(PERIOD / h)
    for k in range(round(seconds / PERIOD)):
        t = k * PERIOD
        held = 4.0 * np.sin(2.0 * t + np.arange(arm.nv))
        compiled.advance(y, held, fifo, compiled.current_table(t, substeps), substeps)
    return plant, y


def error(plant, y, reference) -> float:
    nq = plant.plant.model.nq
    dq = pin.difference(plant.plant.model, reference[:nq], y[:nq])
    return float(np.linalg.norm(np.concatenate([dq, y[nq:] - reference[nq:]])))


@pytest.mark.parametrize(("method", "order"), [("rk4", 4.0), ("rosenbrock", 3.0)])
def test_the_integrators_keep_their_order_on_the_free_flyer(method, order):
    arm = load_arm(vehicle="uvic1")
    _, reference = final_state(arm, method, PERIOD / 128)
    coarse = error(*final_state(arm, method, 0.0025), reference)
    fine = error(*final_state(arm, method, 0.00125), reference)
    measured = np.log2(coarse / fine)
    assert abs(measured - order) < 0.3, f"{method}: measured order {measured:.2f}"
    assert np.isclose(np.linalg.norm(final_state(arm, method, 0.0025)[1][3:7]), 1.0, atol=1e-14)
